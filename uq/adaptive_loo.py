"""A leave-one-out error field: the GP's variance recalibrated where its real error is.

The IMSE criterion (:mod:`uq.adaptive_imse`) spends runs where a stationary GP's posterior
variance is large, which depends on the inputs only, not on what the model returned. Where the
response is rougher or faster-changing than the fitted kernel says (non-stationary, or a
numerical floor), the GP's error there is larger than its variance; the leave-one-out residuals
show it. At training point ``i`` (closed form, R&W eq. 5.12, Dubrule 1983)::

    e_i = t_i - mu_{-i} = [K^-1 t]_i / [K^-1]_ii,    s_{-i}^2 = 1 / [K^-1]_ii,
    z_i^2 = e_i^2 / s_{-i}^2,

``z_i^2`` has mean 1 where the GP is calibrated. The field ``c(u)`` is the ``z^2`` of the
training point nearest to ``u`` in the GP's metric (its Voronoi cell, as in CV-Voronoi; an
average weighted by the GP's own correlation would be nearly constant: the fitted
length scales, 0.6-3 on the unit cube, span the whole box). The criterion
``mean_u w(u) c(u) k_n(u, u)`` is then the integrated variance recalibrated locally
(the IMSE's weights times ``c``): it equals the IMSE where ``c = 1`` and moves runs to where the
GP's leave-one-out error exceeds its variance (the idea of the leave-one-out-weighted designs:
CV-Voronoi, Xu et al. 2014; MEPE, Liu et al. 2017).
"""
from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from uq.adaptive_imse import Kernel, leave_one_out


def loo_z2(kernel: Kernel, Z: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Squared leave-one-out z-scores ``e_i^2 / s_{-i}^2`` (n, k) of standardised targets ``T`` (n, k)."""
    residual, diagonal = leave_one_out(kernel, Z, T)
    return residual**2 * diagonal  # e^2 / s^2 with s^2 = 1 / [K^-1]_ii


def error_field(kernel: Kernel, Z: np.ndarray, z2: np.ndarray, U: np.ndarray) -> np.ndarray:
    """The field ``c(u)`` (k, m) at points ``U`` (m, d): the ``z2`` (n, k) of the training point
    ``Z`` (n, d) nearest to each in the GP's metric (distances over each output's length scales)."""
    out = np.empty((len(kernel.amplitude), len(U)))
    for j, ell in enumerate(kernel.length_scales):  # one or two outputs
        out[j] = z2[np.argmin(cdist(U / ell, Z / ell), axis=1), j]
    return out
