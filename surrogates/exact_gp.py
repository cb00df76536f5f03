"""Exact Gaussian processes in plain torch (float64), batched over outputs and optimiser restarts.

One batch member ``b`` is a zero-mean GP on inputs scaled to the unit cube with the kernel ::

    k_b(x, x') = s_b^2 rho(r) + (sigma_b^2 + JITTER) [x = x'],   r = |(x - x') / ell_b|

where ``rho`` is the Matern correlation (nu = 1/2, 3/2, 5/2, 7/2, closed forms, Rasmussen &
Williams 2006, eq. 4.17 and the half-integer form of eq. 4.16) or the squared exponential
``exp(-r^2 / 2)``; ``ell_b`` holds one length scale per input (ARD). This is scikit-learn's
``ConstantKernel * Matern + WhiteKernel`` with ``alpha = JITTER`` term for term, so the same
hyper-parameters give the same predictions (tests/surrogates/test_gp.py checks it to 1e-8).

Fitting maximises the exact log marginal likelihood (R&W eq. 2.30) of every member at once: the
negative log-likelihoods of the ``B`` independent members are summed, so that one L-BFGS-B run
(scipy, bounds in log space, analytic gradients from the batched Cholesky factor)
optimises all outputs and all restarts together; each output keeps its best restart.

Prediction (:mod:`surrogates.gp_predict`): ``mean = k_*^T alpha`` and
``var = s^2 + sigma^2 - |L^-1 k_*|^2`` (R&W Algorithm 2.1), in blocks shared among
``torch.get_num_threads()`` one-thread workers. The variance is exact, O(n^2) per point and output:
the posterior std is 1e-5-1e-3 of the prior std here, so ``k_*^T K^-1 k_*`` must be right to
1e-8-1e-11 of itself for a 1 % std, which no low-rank cache, local conditioning or float32
reaches (measurements in ``docs/surrogate-costs.md``). The training covariance (``joint``,
``cross``) keeps distances computed from differences, not the ``|a|^2 + |b|^2 - 2 a.b`` expansion
(which loses ~1e-11 of r^2 next to the data).
"""
from __future__ import annotations

import math
from contextlib import nullcontext

import numpy as np
import torch
from scipy.optimize import minimize
from threadpoolctl import threadpool_limits

from physics.numerics.checks import InputError
from surrogates import gp_predict
from surrogates.gp_predict import one_thread_workers, torch_threads

KERNELS = ("matern", "rbf")
NUS = (0.5, 1.5, 2.5, 3.5)
JITTER = 1e-10  # added to the training diagonal, as scikit-learn's alpha
AMPLITUDE_BOUNDS = (1e-3, 1e6)  # s^2 of the standardised output
LENGTH_SCALE_BOUNDS = (1e-2, 1e3)  # on the unit cube
NOISE_BOUNDS = (1e-10, 1e-1)  # sigma^2 of the standardised output
WARM_SUBSET = 128  # points of the warm-start fit (see fit_hyperparameters)
FAILED_NLL = 1e6  # per point, where a covariance is not positive definite
NLL_TOL = 1e-4  # per member: L-BFGS-B stops when an iteration lowers -log p by less (see optimise)
GTOL = 1e-6  # projected gradient of -log p per point


def check_kernel(kernel: str, nu: float) -> float:
    """The smoothness used: ``inf`` for ``"rbf"`` (or a Matern of nu = inf), else one of NUS."""
    if kernel not in KERNELS:
        raise InputError(f"kernel = {kernel!r}; choose one of {KERNELS}")
    if kernel == "rbf" or np.isinf(nu):
        return math.inf
    if float(nu) not in NUS:
        raise InputError(f"nu = {nu!r}: the Matern kernel has closed forms for nu in {NUS} (or use kernel='rbf')")
    return float(nu)


def distance(A: torch.Tensor, B: torch.Tensor) -> torch.Tensor:
    """Euclidean distances (..., na, nb) of the already length-scaled rows of A and B."""
    return torch.cdist(A, B, compute_mode="donot_use_mm_for_euclid_dist")


def correlation(r: torch.Tensor, nu: float, inplace: bool = False) -> torch.Tensor:
    """rho(r) of the Matern family (nu in NUS) or the squared exponential (nu = inf).

    ``inplace`` overwrites ``r`` (prediction: one pass less over a large block)."""
    a = r if inplace else r.clone()
    if math.isinf(nu):
        return a.mul_(a).mul_(-0.5).exp_()
    if nu == 0.5:
        return a.neg_().exp_()
    if nu == 1.5:
        a.mul_(math.sqrt(3.0))
        return a.neg().exp_().mul_(a.add_(1.0))
    if nu == 2.5:
        a.mul_(math.sqrt(5.0))
        e = a.neg().exp_()
        return a.mul(a).div_(3.0).add_(a).add_(1.0).mul_(e)
    a.mul_(math.sqrt(7.0))  # nu = 7/2: (1 + a + 2 a^2 / 5 + a^3 / 15) exp(-a)
    e = a.neg().exp_()
    return a.div(15.0).add_(0.4).mul_(a).add_(1.0).mul_(a).add_(1.0).mul_(e)


def unpack(theta: torch.Tensor):
    """(amplitude (B,), length scales (B, d), noise (B,)) from log parameters (B, d + 2)."""
    return theta[:, 0].exp(), theta[:, 1:-1].exp(), theta[:, -1].exp()


def covariance(Z: torch.Tensor, theta: torch.Tensor, nu: float) -> torch.Tensor:
    """Training covariance (B, n, n) with the noise and jitter on the diagonal."""
    amplitude, ell, noise = unpack(theta)
    scaled = Z.unsqueeze(0) / ell.unsqueeze(1)
    K = amplitude[:, None, None] * correlation(distance(scaled, scaled), nu)
    eye = torch.eye(Z.shape[0], dtype=Z.dtype)
    return K + (noise + JITTER)[:, None, None] * eye


def negative_log_likelihood(theta: torch.Tensor, Z: torch.Tensor, T: torch.Tensor, nu: float,
                            gradient: bool = False):
    """-log p(t_b | Z, theta_b) for each member (B,), and with ``gradient`` its derivative (B, d + 2).

    ``T`` (B, n) are the members' targets. A member whose covariance is not numerically positive
    definite gets +inf. The gradient is analytic (R&W eq. 5.9):
    d nll / d theta = 1/2 sum_ab W_ab dK_ab / d theta with W = K^-1 - alpha alpha^T. With
    c = sigma^2 + JITTER and dK / d log s^2 = K - c I, the amplitude's term is
    1/2 (n - t.alpha - c tr K^-1 + c |alpha|^2) (no pass over W); the noise's is
    1/2 sigma^2 (tr K^-1 - |alpha|^2); for a log length scale
    dK_ab / d log ell_j = s^2 g(r_ab) ((x_aj - x_bj) / ell_j)^2, g = -rho'(r) / r,
    so that sum_ab M_ab (u_aj - u_bj)^2 = 2 (u_j^2 . M 1 - u_j . M u_j) for symmetric M."""
    amplitude, ell, noise = unpack(theta)
    n = Z.shape[0]
    c = noise + JITTER
    scaled = Z.unsqueeze(0) / ell.unsqueeze(1)
    r = distance(scaled, scaled)
    if gradient:
        K, slope = correlation_and_slope(r, nu)
    else:
        K = correlation(r, nu, inplace=True)
    K.mul_(amplitude[:, None, None]).diagonal(dim1=-2, dim2=-1).add_(c[:, None])
    L, info = torch.linalg.cholesky_ex(K)
    del K
    ok = info == 0
    if not ok.all():
        L = torch.where(ok[:, None, None], L, torch.eye(n, dtype=Z.dtype))
    alpha = torch.cholesky_solve(T.unsqueeze(-1), L).squeeze(-1)
    t_alpha = (T * alpha).sum(-1)
    nll = 0.5 * t_alpha + torch.log(torch.diagonal(L, dim1=-2, dim2=-1)).sum(-1)
    nll = torch.where(ok, nll + 0.5 * n * math.log(2 * math.pi), torch.full_like(nll, math.inf))
    if not gradient:
        return nll
    W = torch.cholesky_inverse(L)
    trace_inverse = torch.diagonal(W, dim1=-2, dim2=-1).sum(-1)
    alpha_2 = (alpha * alpha).sum(-1)
    W.sub_(alpha.unsqueeze(-1) * alpha.unsqueeze(-2))
    M = slope.mul_(W).mul_(amplitude[:, None, None])
    ell_grad = (scaled * scaled * M.sum(-1, keepdim=True)).sum(1) - (scaled * (M @ scaled)).sum(1)
    grad = torch.empty_like(theta)
    grad[:, 0] = 0.5 * (n - t_alpha - c * trace_inverse + c * alpha_2)
    grad[:, 1:-1] = ell_grad
    grad[:, -1] = 0.5 * noise * (trace_inverse - alpha_2)
    return nll, grad


def correlation_and_slope(r: torch.Tensor, nu: float) -> tuple[torch.Tensor, torch.Tensor]:
    """(rho(r), g(r) = -rho'(r) / r) from one exponential; g is set to 0 at r = 0 for nu = 1/2 (no
    off-diagonal pair of distinct points has r = 0, and on the diagonal the differences vanish)."""
    if math.isinf(nu):
        rho = torch.exp(r * r * -0.5)
        return rho, rho.clone()
    a = r * math.sqrt(2 * nu)
    e = torch.exp(-a)
    if nu == 0.5:
        return e, torch.where(r > 0, e / r.clamp_min(1e-300), torch.zeros_like(r))
    if nu == 1.5:
        return (a + 1.0).mul_(e), e.mul(3.0)
    if nu == 2.5:  # rho = (1 + a + a^2 / 3) e, g = 5/3 (1 + a) e
        return a.div(3.0).add_(1.0).mul_(a).add_(1.0).mul_(e), (a + 1.0).mul_(e).mul_(5.0 / 3.0)
    # nu = 7/2: rho = (1 + a + 2 a^2 / 5 + a^3 / 15) e, g = 7/15 (3 + 3 a + a^2) e
    slope = (a + 3.0).mul_(a).add_(3.0).mul_(e).mul_(7.0 / 15.0)
    return a.div(15.0).add_(0.4).mul_(a).add_(1.0).mul_(a).add_(1.0).mul_(e), slope


def starting_points(d: int, k: int, n_restarts: int, noise: float, rng: np.random.Generator) -> np.ndarray:
    """Log parameters (k * (1 + n_restarts), d + 2), output-major.

    The first start of each output is scikit-learn's (s^2 = 1, every ell = 1, the given noise);
    the restarts draw log ell uniformly in [log 0.05, log 5] and log s^2 in [log 0.1, log 10],
    where the optimum of a standardised output on the unit cube lies (drawing over the whole
    bounds, as scikit-learn does, wastes most restarts on flat far corners)."""
    R = 1 + int(n_restarts)
    theta = np.zeros((k, R, d + 2))
    theta[:, :, -1] = np.log(noise)
    theta[:, 1:, 0] = rng.uniform(np.log(0.1), np.log(10.0), (k, R - 1))
    theta[:, 1:, 1:-1] = rng.uniform(np.log(0.05), np.log(5.0), (k, R - 1, d))
    return theta.reshape(k * R, d + 2)


def warm_sizes(n: int, warm_subset: int | None) -> list[int]:
    """Nested subset sizes of the warm-start stages: ``warm_subset``, then x3 while at most 0.8 n
    (a stage close to n would cost nearly a full evaluation per step)."""
    sizes = [int(warm_subset)] if warm_subset and n > 2 * warm_subset else []
    while sizes and 3 * sizes[-1] <= 0.8 * n:
        sizes.append(3 * sizes[-1])
    return sizes


def fit_hyperparameters(Z: np.ndarray, T: np.ndarray, nu: float, n_restarts: int = 0, noise: float = 1e-6,
                        seed=0, max_iter: int = 500, warm_subset: int | None = WARM_SUBSET):
    """Maximum-likelihood log parameters (k, d + 2) and their negative log-likelihoods (k,).

    ``Z`` (n, d) scaled inputs, ``T`` (n, k) standardised targets: one GP per column of ``T``,
    ``1 + n_restarts`` starts each, all ``k (1 + n_restarts)`` members optimised in one batch.
    Above ``2 warm_subset`` points the starts are first optimised on nested random subsets
    (:func:`warm_sizes`: 128 and 384 points for 480 <= n < 1440; an evaluation costs ~(m / n)^3 of
    a full one), each output keeping its best start for the next stage: the restarts cost little
    and the full-size run starts near its optimum. On ``torch.get_num_threads()`` > 1 threads the
    members are split among as many one-thread workers (at most one a member): the members are
    independent, so the result is the one-thread result to the last bit, on every thread count."""
    n, d = Z.shape
    rng = np.random.default_rng(seed)
    x0 = starting_points(d, T.shape[1], n_restarts, noise, rng)
    order = rng.permutation(n)
    for m in warm_sizes(n, warm_subset):
        x0, _ = optimise(Z[np.sort(order[:m])], T[np.sort(order[:m])], nu, x0, max_iter)
    return optimise(Z, T, nu, x0, max_iter)


def optimise(Z: np.ndarray, T: np.ndarray, nu: float, x0: np.ndarray, max_iter: int):
    """L-BFGS-B from the starts ``x0`` (k R, d + 2, output-major): best (theta (k, d + 2), nll (k,)).

    The run stops when an iteration lowers the summed -log p by less than about ``NLL_TOL`` per
    member (scipy's relative test on the per-point objective, whose size is 1-5): near an
    ill-conditioned optimum (Matern 5/2 at n = 1000: s^2 ~ 6e4 with the noise at its lower bound)
    -log p carries rounding noise of ~3e-4, and a tighter test spent 30-40 evaluations on line
    searches in that noise after the optimum was reached to 1e-3."""
    n, d = Z.shape
    k = T.shape[1]
    R = len(x0) // k
    Zt = torch.as_tensor(Z, dtype=torch.float64)
    Tt = torch.as_tensor(T.T, dtype=torch.float64).repeat_interleave(R, dim=0)  # (k R, n)
    bounds = [np.log(AMPLITUDE_BOUNDS)] + [np.log(LENGTH_SCALE_BOUNDS)] * d + [np.log(NOISE_BOUNDS)]
    lower, upper = np.array(bounds).T
    x0 = np.clip(x0, lower, upper)

    workers = min(torch.get_num_threads(), k * R)
    groups = np.array_split(np.arange(k * R), workers)

    def objective(flat: np.ndarray):
        theta = torch.as_tensor(flat.reshape(k * R, d + 2))
        if workers > 1:  # members split among one-thread workers: each member's arithmetic as on one thread
            parts = list(pool.map(lambda g: negative_log_likelihood(theta[g], Zt, Tt[g], nu, gradient=True), groups))
            nll, grad = torch.cat([part[0] for part in parts]), torch.cat([part[1] for part in parts])
        else:
            nll, grad = negative_log_likelihood(theta, Zt, Tt, nu, gradient=True)
        if not torch.isfinite(nll).all():  # a finite wall (inf breaks the line search's interpolation)
            return FAILED_NLL * k * R, np.zeros_like(flat)
        return float(nll.sum()) / n, grad.numpy().ravel() / n  # per point: tolerances independent of n

    # L-BFGS-B's tiny BLAS calls: threads only wait
    with threadpool_limits(limits=1, user_api="blas"), (one_thread_workers(workers) if workers > 1
                                                         else nullcontext()) as pool:
        result = minimize(objective, x0.ravel(), jac=True, method="L-BFGS-B",
                          bounds=list(zip(np.tile(lower, k * R), np.tile(upper, k * R))),
                          options={"maxiter": int(max_iter), "ftol": NLL_TOL * k * R / n, "gtol": GTOL})
    theta = np.stack([result.x, x0.ravel()]).reshape(2, k, R, d + 2)
    # each member keeps the better of its end and its start (a failed run: its start); on one thread where the
    # members were split, so that the choice is the one-thread one
    with torch.no_grad(), torch_threads(1 if workers > 1 else None):
        nll = negative_log_likelihood(torch.as_tensor(theta.reshape(2 * k * R, d + 2)), Zt, Tt.repeat(2, 1), nu).numpy()
    theta = theta.transpose(1, 0, 2, 3).reshape(k, 2 * R, d + 2)
    nll = nll.reshape(2, k, R).transpose(1, 0, 2).reshape(k, 2 * R)
    best = np.argmin(nll, axis=1)
    return theta[np.arange(k), best], nll[np.arange(k), best]


def leave_one_out(L: torch.Tensor, alpha: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """Leave-one-out residuals ``e_i`` and ``[K^-1]_ii`` (both (n, k)) of an exact GP, in closed form.

    With the hyper-parameters kept, deleting training point i gives the residual ``t_i - m_-i(x_i) =
    alpha_i / [K^-1]_ii`` and the predictive variance ``1 / [K^-1]_ii`` of the noisy observation
    (Dubrule 1983; Rasmussen & Williams 2006, eq. 5.12): O(n^3 / 3) once, no refit. ``L`` (k, n, n)
    are the Cholesky factors of the training covariances K (jitter included) and ``alpha = K^-1 t``
    (k, n); ``[K^-1]_ii`` is the squared norm of column i of ``L^-1``. This is the one
    implementation: the GP's interval calibration (:func:`surrogates.gp.leave_one_out_z`) and the
    adaptive designs' Q2 and error field (:mod:`uq.adaptive_imse`, :mod:`uq.adaptive_loo`) call it."""
    with torch.no_grad():
        eye = torch.eye(L.shape[-1], dtype=L.dtype).expand_as(L)
        L_inverse = torch.linalg.solve_triangular(L, eye, upper=False)
        diagonal = (L_inverse * L_inverse).sum(-2)  # [K^-1]_ii = sum_j (L^-1)_ji^2
        return (alpha / diagonal).numpy().T, diagonal.numpy().T


class Posterior:
    """The GPs of all outputs conditioned on their training data, ready to predict.

    Parameters
    ----------
    Z : ndarray (n, d), training inputs on the unit cube
    T : ndarray (n, k), standardised training targets
    theta : ndarray (k, d + 2), log (s^2, ell_1..ell_d, sigma^2) per output
    nu : float, smoothness (inf for the squared exponential)
    """

    def __init__(self, Z: np.ndarray, T: np.ndarray, theta: np.ndarray, nu: float, factor=None):
        self.nu = float(nu)
        self.Z = torch.as_tensor(Z, dtype=torch.float64)
        self.theta = torch.as_tensor(theta, dtype=torch.float64)
        self.amplitude, self.ell, self.noise = unpack(self.theta)
        self.scaled_train = self.Z.unsqueeze(0) / self.ell.unsqueeze(1)  # (k, n, d)
        if factor is None:
            self.L, self.alpha = self.factorise(T)
        else:  # a saved (L, alpha): restored as they were, bit for bit
            self.L, self.alpha = (torch.as_tensor(a, dtype=torch.float64) for a in factor)
        self.scaled_alpha = self.amplitude[:, None] * self.alpha
        self.predictor = None  # built at the first predict

    def factorise(self, T: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
        """Cholesky factors (k, n, n) of the training covariances and alpha = K^-1 t (k, n)."""
        K = covariance(self.Z, self.theta, self.nu)
        L, info = torch.linalg.cholesky_ex(K)
        if (info != 0).any():
            raise InputError(f"the training covariance of output(s) {np.flatnonzero(info.numpy()).tolist()} is not "
                             "positive definite: duplicated inputs with different outputs? raise the noise bound")
        T = torch.as_tensor(T.T, dtype=torch.float64)
        return L, torch.cholesky_solve(T.unsqueeze(-1), L).squeeze(-1)

    def cross(self, Zs: torch.Tensor, scaled: bool = True) -> torch.Tensor:
        """k(Zs, Z) without noise, (k, m, n); rho alone (no amplitude) with ``scaled=False``."""
        rho = correlation(distance(Zs.unsqueeze(0) / self.ell.unsqueeze(1), self.scaled_train), self.nu, inplace=True)
        return rho.mul_(self.amplitude[:, None, None]) if scaled else rho

    def predict(self, Zs: np.ndarray, return_std: bool = True):
        """Mean (m, k) and, with ``return_std``, std (m, k) including the noise term
        (:class:`surrogates.gp_predict.Predictor`; the result does not depend on the thread count)."""
        if self.predictor is None:
            self.predictor = gp_predict.Predictor(self.Z, self.ell, self.nu, self.amplitude, self.noise,
                                                  self.alpha, self.L)
        mean, std = self.predictor.predict(torch.as_tensor(Zs, dtype=torch.float64), return_std)
        return mean.numpy(), (std.numpy() if return_std else None)

    def joint(self, Zs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean (k, m) and posterior covariance (k, m, m) of the latent function (noise on the diagonal)."""
        Zs = torch.as_tensor(Zs, dtype=torch.float64)
        with torch.no_grad():
            Ks = self.cross(Zs)
            mean = torch.einsum("kcn,kn->kc", Ks, self.alpha)
            V = torch.linalg.solve_triangular(self.L, Ks.transpose(1, 2), upper=False)
            scaled = Zs.unsqueeze(0) / self.ell.unsqueeze(1)
            prior = self.amplitude[:, None, None] * correlation(distance(scaled, scaled), self.nu)
            prior = prior + self.noise[:, None, None] * torch.eye(len(Zs), dtype=torch.float64)
            cov = prior - V.transpose(1, 2) @ V
        return mean.numpy(), cov.numpy()

    def solve(self, residual: np.ndarray) -> np.ndarray:
        """K^-1 r for residuals (k, n) (the pathwise update of a prior draw)."""
        r = torch.as_tensor(residual, dtype=torch.float64).unsqueeze(-1)
        return torch.cholesky_solve(r, self.L).squeeze(-1).numpy()

    def cross_numpy(self, Zs: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            return self.cross(torch.as_tensor(Zs, dtype=torch.float64)).numpy()
