"""Predictive mean and std of exact GPs at the cost of their arithmetic.

Per output the std needs ``|L^-1 k_*|^2``, n^2 flops a point (a triangular solve), which bounds any
exact std by the machine's float64 multiply rate. Everything else is kept small beside it:

- the cross-correlation ``rho(x_*, X)`` comes from squared distances in product form,
  ``|a|^2 + |b|^2 - 2 a.b`` (one small matrix product), on inputs centred on the unit cube and
  pre-scaled by ``sqrt(2 nu) log2(e) / ell``, so that ``rsqrt`` and ``exp2`` give the Matern
  argument and its exponential with no pass spent on constants, and the polynomial is evaluated in
  place (a fraction of what the solve costs; timings in ``docs/surrogate-costs.md``);
- the mean is one matrix-vector product with ``s^2 alpha``;
- the solve is OpenBLAS's ``dtrsm`` (the library scipy loads, called through ctypes) on a block
  of points, in place on the correlations, one BLAS thread per block, the blocks shared among
  ``torch.get_num_threads()`` workers (a block's arithmetic does not depend on which worker runs it, so neither does the
  result on the thread count). It runs closer to the DGEMM rate than MKL's solve (torch's) does
  (rates measured in ``docs/surrogate-costs.md``, "GP prediction with std").

The solve is kept rather than a product with a stored ``L^-T``: split into column panels so that
the zero triangle is mostly skipped (``n^2 (1 + panel / n)`` flops), the product ran no faster
than the solve (``docs/surrogate-costs.md``) and the inverse would double the memory held.

Accuracy. The product form rounds ``r^2`` to about ``4 eps max|a|^2`` absolute, where differences
keep its relative accuracy. For the Matern kernels of nu >= 3/2 and the RBF, ``rho`` is smooth in
``r^2`` at 0, so ``rho`` moves by as much; for nu = 1/2 (``exp(-r)``, slope 1 at r = 0) it would
move by the square root of it, so that kernel, and any output whose ``max|a|^2`` exceeds
PRODUCT_FORM_MAX (length scales below ~0.5 of the cube), keeps the differences. The mean and the
std then differ from those computed with differences by what the conditioning of K allows
(``tests/surrogates/test_gp_predict.py`` states the sizes).
"""
from __future__ import annotations

import ctypes
import math
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager
from itertools import repeat

import torch
from threadpoolctl import threadpool_limits

POINTS_PER_BLOCK = 2**19  # points x training points of a block: 512 x 1000, 4 MB of correlations an output
PRODUCT_FORM_MAX = 100.0  # largest |a|^2 of a training point for the product form of the distance
LOG2E = 1.0 / math.log(2.0)
# rho = P(a) exp(-a) with a = sqrt(2 nu) r: the coefficients of P in powers of a (R&W 2006, eq. 4.16)
POLYNOMIALS = {0.5: (1.0,), 1.5: (1.0, 1.0), 2.5: (1.0, 1.0, 1.0 / 3.0), 3.5: (1.0, 1.0, 0.4, 1.0 / 15.0)}


@contextmanager
def torch_threads(n: int | None):
    """torch's intra-op thread count set to ``n`` inside the block (None: left as it is)."""
    before = torch.get_num_threads()
    if n is not None:
        torch.set_num_threads(int(n))
    try:
        yield
    finally:
        torch.set_num_threads(before)


@contextmanager
def one_thread_workers(n: int):
    """A pool of ``n`` Python threads that each run torch on one thread (and torch's own count is 1
    inside the block, so that no worker's BLAS call starts threads of its own)."""
    with torch_threads(1), ThreadPoolExecutor(int(n), initializer=torch.set_num_threads, initargs=(1,)) as pool:
        yield pool


def openblas_dtrsm():
    """``cblas_dtrsm`` of the (32-bit integer) OpenBLAS that scipy loads, through ctypes, or None.

    ctypes releases the GIL for the call, which ``scipy.linalg.blas.dtrsm`` does not (two workers
    would take turns)."""
    import scipy.linalg.blas  # noqa: F401 (loads its OpenBLAS)
    from threadpoolctl import threadpool_info

    for info in threadpool_info():
        if info.get("internal_api") != "openblas":
            continue
        library = ctypes.CDLL(info["filepath"])
        for name in ("scipy_cblas_dtrsm", "cblas_dtrsm"):  # the 64-bit integer builds carry a 64_ suffix
            function = getattr(library, name, None)
            if function is not None:
                function.restype = None
                function.argtypes = [ctypes.c_int] * 7 + [ctypes.c_double, ctypes.c_void_p, ctypes.c_int,
                                                          ctypes.c_void_p, ctypes.c_int]
                return function
    return None


DTRSM = openblas_dtrsm()
COL_MAJOR, LEFT, UPPER, TRANSPOSE, NON_UNIT = 102, 141, 121, 112, 131  # CBLAS enums


def solve_lower(L: torch.Tensor, rho: torch.Tensor) -> torch.Tensor:
    """L^-1 rho^T (n, c) for a lower-triangular L (n, n) and rho (c, n), both C-contiguous, in place
    on rho where OpenBLAS is found (rho's memory is rho^T in column-major order; L's is L^T)."""
    if DTRSM is None or not (L.is_contiguous() and rho.is_contiguous()):
        return torch.linalg.solve_triangular(L, rho.T, upper=False)
    c, n = rho.shape
    DTRSM(COL_MAJOR, LEFT, UPPER, TRANSPOSE, NON_UNIT, n, c, 1.0, L.data_ptr(), n, rho.data_ptr(), n)
    return rho.T


def block_points(n: int) -> int:
    """Points per block at n training points: 512 up to n = 1000, fewer above (multiples of 64)."""
    return max(64, min(512, POINTS_PER_BLOCK // max(n, 1) // 64 * 64))


class CrossCorrelation:
    """rho(x_*, X) of one output's GP for blocks of points: (c, d) -> (c, n).

    Parameters
    ----------
    Z : Tensor (n, d), training inputs on the unit cube
    ell : Tensor (d,), length scales
    nu : float, smoothness (inf: the squared exponential)
    """

    def __init__(self, Z: torch.Tensor, ell: torch.Tensor, nu: float):
        self.nu = float(nu)
        if math.isinf(self.nu):  # exp(-r^2 / 2) = 2^-s with s = |x - x'|^2 log2(e) / 2 in scaled units
            self.scale = math.sqrt(0.5 * LOG2E) / ell
            self.coefficients = []
        else:  # exp(-sqrt(2 nu) r) = 2^-u with u = sqrt(2 nu) log2(e) r = |x - x'| in scaled units
            self.scale = math.sqrt(2.0 * self.nu) * LOG2E / ell
            # P(a) = sum_i c_i a^i with a = u ln 2, written in w = -u: sum_i c_i (-ln 2)^i w^i
            self.coefficients = [c * (-math.log(2.0)) ** i for i, c in enumerate(POLYNOMIALS[self.nu])]
        self.train = (Z - 0.5) * self.scale  # (n, d), centred: |a|^2 is at most d / 4 of the scale^2
        self.norms = (self.train * self.train).sum(-1)  # (n,)
        self.product_form = self.nu != 0.5 and float(self.norms.max()) <= PRODUCT_FORM_MAX
        self.constants = [torch.tensor(c, dtype=Z.dtype) for c in self.coefficients]
        self.zero = torch.tensor(0.0, dtype=Z.dtype)

    def __call__(self, part: torch.Tensor) -> torch.Tensor:
        a = (part - 0.5) * self.scale  # (c, d)
        if not self.product_form:  # differences: r keeps its relative accuracy
            r = torch.cdist(a, self.train, compute_mode="donot_use_mm_for_euclid_dist")
            return r.square_().neg_().exp2_() if math.isinf(self.nu) else self.matern(r.neg_())
        if math.isinf(self.nu):  # -s = 2 a.b - |b|^2 - |a|^2
            s = torch.addmm(self.norms, a, self.train.T, alpha=2.0, beta=-1.0)
            return s.sub_((a * a).sum(-1, keepdim=True)).clamp_max_(0.0).exp2_()
        s = torch.addmm(self.norms, a, self.train.T, alpha=-2.0)  # |b|^2 - 2 a.b
        s.add_((a * a).sum(-1, keepdim=True)).clamp_min_(1e-300)  # u^2 (> 0 for rsqrt; u = 1e-150 gives rho = 1)
        w = torch.rsqrt(s)
        torch.addcmul(self.zero, s, w, value=-1.0, out=w)  # w = -u = -s / sqrt(s)
        return self.matern(w, spare=s)

    def matern(self, w: torch.Tensor, spare: torch.Tensor | None = None) -> torch.Tensor:
        """P(-w ln 2) 2^w from w = -u (c, n), by Horner in place; ``spare`` is a buffer it may overwrite."""
        e = torch.exp2(w)
        if len(self.constants) == 1:  # nu = 1/2
            return e
        *lower, _top = self.constants
        t = spare if spare is not None else torch.empty_like(w)
        torch.add(lower[-1], w, alpha=self.coefficients[-1], out=t)
        for c in reversed(lower[:-1]):
            torch.addcmul(c, t, w, out=t)
        return t.mul_(e)


class Predictor:
    """Mean and std of the GPs of all outputs at new points (the arithmetic of the module doc).

    Parameters
    ----------
    Z : Tensor (n, d), training inputs on the unit cube
    ell : Tensor (k, d), length scales per output
    nu : float
    amplitude, noise : Tensor (k,), s^2 and sigma^2 per output
    alpha : Tensor (k, n), K^-1 t
    L : Tensor (k, n, n), the Cholesky factors of the training covariances
    """

    def __init__(self, Z, ell, nu, amplitude, noise, alpha, L):
        self.cross = [CrossCorrelation(Z, ell[j], nu) for j in range(len(ell))]
        self.amplitude, self.noise = amplitude, noise
        self.L = [L[j].contiguous() for j in range(len(L))]
        self.weights = amplitude[:, None] * alpha  # mean = rho . (s^2 alpha)
        self.block_points = block_points(Z.shape[0])

    def predict(self, Zs: torch.Tensor, return_std: bool = True):
        """(mean (m, k), std (m, k) or None), standardised, the noise term included in the std."""
        parts = Zs.split(self.block_points)
        workers = min(torch.get_num_threads(), len(parts))
        with threadpool_limits(limits=1, user_api="blas"):  # one BLAS thread per worker
            if workers > 1:
                with one_thread_workers(workers) as pool:
                    blocks = list(pool.map(self.block, parts, repeat(return_std)))
            else:
                blocks = [self.block(part, return_std) for part in parts]
        mean = torch.cat([b[0] for b in blocks])
        return (mean, torch.cat([b[1] for b in blocks])) if return_std else (mean, None)

    def block(self, part: torch.Tensor, return_std: bool = True):
        """(mean (c, k), std (c, k) or None) of one block of points."""
        with torch.no_grad():  # grad mode is per thread
            c, k = len(part), len(self.cross)
            mean = torch.empty(c, k, dtype=part.dtype)
            var = torch.empty(c, k, dtype=part.dtype) if return_std else None
            for j, cross in enumerate(self.cross):
                rho = cross(part)  # (c, n)
                torch.mv(rho, self.weights[j], out=mean[:, j])
                if return_std:  # V = L^-1 rho^T, overwriting rho (rho^T is column-major: solved in place)
                    V = solve_lower(self.L[j], rho)
                    s2 = self.amplitude[j]
                    var[:, j] = torch.linalg.vector_norm(V, dim=0).square_().mul_(-s2 * s2).add_(s2 + self.noise[j])
            if not return_std:
                return mean, None
            # var >= sigma^2 exactly (the noise term plus a non-negative latent variance); where the
            # cancellation of s^2 - s^4 |v|^2 rounds below it (near the data), the floor keeps std > 0
            return mean, torch.maximum(var, self.noise).sqrt_()
