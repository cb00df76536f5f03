"""The integrated posterior variance of a fitted GP and its greedy batch reduction (IMSE / qNIPV).

For a zero-mean GP with kernel ``k`` (noise ``s_n^2`` on the observations) conditioned on the
training inputs ``X``, the posterior covariance is (Rasmussen & Williams 2006, eq. 2.24)::

    k_n(a, b) = k(a, b) - k(a, X) K^-1 k(X, b),    K = k(X, X) + s_n^2 I.

It does not depend on the observed values, so the design can be planned before the model runs.
Observing one more point ``x`` (noise ``s_n^2``) changes it by a rank-one term::

    k_{n+1}(a, b) = k_n(a, b) - k_n(a, x) k_n(x, b) / (k_n(x, x) + s_n^2),

and the integrated variance ``IMSE = mean_u k_n(u, u)`` over the integration points ``u`` falls by
``mean_u k_n(u, x)^2 / (k_n(x, x) + s_n^2)`` (Sacks et al. 1989, the IMSE criterion; its batch form
is BoTorch's qNegIntegratedPosteriorVariance). A batch of ``q`` points is chosen greedily: each
point maximises the fall over all candidates at once (one matrix of ``k_n(u, c)``), then the
matrix takes the rank-one update, with the hyper-parameters held fixed over the batch. A whole
batch ``B`` at once removes ``mean_u diag(k_n(u, B) (k_n(B, B) + s_n^2 I)^-1 k_n(B, u))``
(:func:`batch_reduction`), the sum of the greedy steps' falls.

Leave-one-out residuals of the exact GP without refitting (R&W eq. 5.12, Dubrule 1983):
``t_i - mu_{-i} = [K^-1 t]_i / [K^-1]_ii``, computed by :func:`surrogates.exact_gp.leave_one_out`
(the one implementation, shared with the GP's interval calibration) on the kernel's training covariance.

Everything is batched over the outputs (one kernel per output, the hyper-parameters of a
:class:`surrogates.GPSurrogate`), in the GP's standardised latent units, so that the outputs'
variances add. The kernel is evaluated here from the GP's public hyper-parameters
(``hyperparameters_``); :func:`kernel_of` reads them.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
from scipy.linalg import solve_triangular
from scipy.spatial.distance import cdist

from physics.numerics.checks import InputError
from surrogates import exact_gp


@dataclass(frozen=True)
class Kernel:
    """Stationary ARD kernels of ``k`` outputs on the unit cube: ``s^2 rho(|x - x'| / ell)``.

    Attributes
    ----------
    amplitude : ndarray (k,), s^2
    length_scales : ndarray (k, d), ell
    noise : ndarray (k,), s_n^2 of the observations (the GP's white noise plus its jitter)
    nu : float, Matern smoothness (0.5, 1.5, 2.5, 3.5) or inf for the squared exponential
    """

    amplitude: np.ndarray
    length_scales: np.ndarray
    noise: np.ndarray
    nu: float

    def __call__(self, A: np.ndarray, B: np.ndarray) -> np.ndarray:
        """k(A, B) without noise, (k, len(A), len(B))."""
        out = np.empty((len(self.amplitude), len(A), len(B)))
        for j, ell in enumerate(self.length_scales):  # k outputs (one or two): not a loop over points
            out[j] = self.amplitude[j] * correlation(cdist(A / ell, B / ell), self.nu)
        return out


def correlation(r: np.ndarray, nu: float) -> np.ndarray:
    """The GP's own correlation rho(r) (:func:`surrogates.exact_gp.correlation`: Matern nu in
    1/2, 3/2, 5/2, 7/2, or the squared exponential for nu = inf), on numpy arrays."""
    return exact_gp.correlation(torch.from_numpy(np.ascontiguousarray(r, dtype=float)), nu).numpy()


def kernel_of(gp) -> Kernel:
    """The kernels of a fitted :class:`surrogates.GPSurrogate`, from its public hyper-parameters."""
    h = [gp.hyperparameters_[name] for name in gp.output_names_]
    nu = math.inf if gp.kernel == "rbf" else float(gp.nu)
    return Kernel(np.array([v["amplitude"] for v in h]), np.array([v["length_scales"] for v in h]),
                  np.array([v["noise"] for v in h]) + exact_gp.JITTER, nu)


class VariancePlan:
    """Posterior covariances of a GP between integration points ``U`` and candidates ``C``.

    Parameters
    ----------
    kernel : Kernel
    Z : ndarray (n, d), training inputs on the unit cube (the GP's features)
    U : ndarray (m, d), integration points (a fixed space-filling set)
    C : ndarray (c, d), candidate points
    weights : ndarray (k, m), optional
        Weight of each output's variance at each integration point (default 1): the IMSE is
        ``mean_u w(u) k_n(u, u)``, summed over the outputs.
    """

    def __init__(self, kernel: Kernel, Z: np.ndarray, U: np.ndarray, C: np.ndarray, weights: np.ndarray | None = None):
        self.kernel, self.C = kernel, np.asarray(C, dtype=float)
        k = len(kernel.amplitude)
        self.weights = np.ones((k, len(U))) if weights is None else np.broadcast_to(weights, (k, len(U)))
        KZ = kernel(Z, Z) + kernel.noise[:, None, None] * np.eye(len(Z))
        self.L = np.linalg.cholesky(KZ)  # (k, n, n)
        kZU, kZC = kernel(Z, U), kernel(Z, self.C)
        # V = L^-1 k(Z, .), one triangular solve per output (one or two): the points are the columns
        VU = np.stack([solve_triangular(self.L[j], kZU[j], lower=True) for j in range(k)])
        self.VC = np.stack([solve_triangular(self.L[j], kZC[j], lower=True) for j in range(k)])
        self.cov_UC = kernel(U, self.C) - np.einsum("knm,knc->kmc", VU, self.VC)  # (k, m, c)
        self.var_U = kernel.amplitude[:, None] - np.einsum("knm,knm->km", VU, VU)  # (k, m)
        self.var_C = kernel.amplitude[:, None] - np.einsum("knc,knc->kc", self.VC, self.VC)  # (k, c)
        self.updates: list[np.ndarray] = []  # rank-one vectors over C of the points added so far
        self.chosen: list[int] = []

    @property
    def imse(self) -> np.ndarray:
        """Integrated (weighted) posterior variance per output (k,): the mean over the integration points."""
        return (self.weights * self.var_U).mean(axis=1)

    def reduction(self) -> np.ndarray:
        """Fall of the IMSE, summed over the outputs, from observing each candidate (c,)."""
        denominator = np.maximum(self.var_C, 0.0) + self.kernel.noise[:, None]
        fall = np.einsum("km,kmc->kc", self.weights, self.cov_UC**2) / len(self.var_U[0]) / denominator
        total = fall.sum(axis=0)
        total[self.chosen] = -np.inf
        return total

    def add(self, i: int) -> None:
        """Condition on candidate ``i`` (rank-one update of every covariance held)."""
        kern, C = self.kernel, self.C
        cov_Ci = kern(C, C[i : i + 1])[:, :, 0] - np.einsum("knc,kn->kc", self.VC, self.VC[:, :, i])
        for w in self.updates:
            cov_Ci -= w * w[:, i : i + 1]
        scale = np.sqrt(np.maximum(self.var_C[:, i], 0.0) + kern.noise)[:, None]
        wC, wU = cov_Ci / scale, self.cov_UC[:, :, i] / scale
        self.cov_UC -= wU[:, :, None] * wC[:, None, :]
        self.var_U -= wU**2
        self.var_C -= wC**2
        self.updates.append(wC)
        self.chosen.append(int(i))

    def greedy(self, q: int) -> tuple[list[int], list[float]]:
        """Choose ``q`` candidates one after the other; their indices and each step's IMSE fall."""
        if not 1 <= q <= len(self.C) - len(self.chosen):
            raise InputError(f"batch q = {q} must be between 1 and the {len(self.C) - len(self.chosen)} "
                             "candidates left")
        falls = []
        for _ in range(int(q)):  # greedy steps: each depends on the previous one
            gain = self.reduction()
            i = int(np.argmax(gain))
            falls.append(float(gain[i]))
            self.add(i)
        return self.chosen[-q:], falls


def batch_reduction(kernel: Kernel, Z: np.ndarray, U: np.ndarray, B: np.ndarray,
                    weights: np.ndarray | None = None) -> np.ndarray:
    """IMSE fall per output (k,) from observing the whole batch ``B`` at once (block update)."""
    plan = VariancePlan(kernel, Z, U, B, weights)
    k = len(kernel.amplitude)
    cov_BB = kernel(B, B) - np.einsum("kni,knj->kij", plan.VC, plan.VC) + kernel.noise[:, None, None] * np.eye(len(B))
    out = np.empty(k)
    for j in range(k):
        out[j] = np.sum(plan.weights[j][:, None] * plan.cov_UC[j] * np.linalg.solve(cov_BB[j], plan.cov_UC[j].T).T)
        out[j] /= len(U)
    return out


def loo_residuals(kernel: Kernel, Z: np.ndarray, T: np.ndarray) -> np.ndarray:
    """Leave-one-out residuals ``t_i - mu_{-i}`` (n, k) of standardised targets ``T`` (n, k), closed form."""
    return leave_one_out(kernel, Z, T)[0]


def leave_one_out(kernel: Kernel, Z: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leave-one-out residuals ``e_i = [K^-1 t]_i / [K^-1]_ii`` and ``[K^-1]_ii`` (both (n, k)) of
    standardised targets ``T`` (n, k); the predictive variance without point i is ``1 / [K^-1]_ii``
    (:func:`surrogates.exact_gp.leave_one_out` on the Cholesky factors of ``kernel``'s training covariance)."""
    n = len(Z)
    KZ = torch.from_numpy(kernel(Z, Z) + kernel.noise[:, None, None] * np.eye(n))
    L = torch.linalg.cholesky(KZ)
    alpha = torch.cholesky_solve(torch.as_tensor(np.asarray(T, dtype=float).T).unsqueeze(-1), L).squeeze(-1)
    return exact_gp.leave_one_out(L, alpha)
