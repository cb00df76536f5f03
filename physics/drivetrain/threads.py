"""One BLAS thread for the drivetrain's stacks of small matrices.

The modal analysis, the MAC and the tracking multiply and factor stacks of ~100 x 100 matrices: BLAS
threads only contend there (a stack of 49 products of 96 x 96 took 2.3 s on two threads of a loaded
two-core machine and 0.013 s on one). ``threadpool_limits`` finds the libraries anew at each entry
(~3 ms, the cost of a whole load step); one controller built at import enters in ~20 us.
"""
from __future__ import annotations

import scipy.linalg  # noqa: F401  (loads scipy's BLAS, so that the controller holds it too)
from threadpoolctl import ThreadpoolController

CONTROLLER = ThreadpoolController()  # the BLAS libraries loaded by numpy and scipy


def one_blas_thread():
    """A context in which numpy's and scipy's BLAS run on one thread (restored on exit)."""
    return CONTROLLER.limit(limits=1, user_api="blas")
