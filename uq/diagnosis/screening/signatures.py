"""Screening the effect catalogue: signatures, identifiability, null threshold, smallest detectable effect.

Everything here is linear algebra about the calibrated baseline (step 1 of the diagnosis, docs/measurements.md):
the standardised signature s_j = d(f/sigma)/d phi_j at the neutral value, the nuisance Jacobian
J per prior standard deviation, the identifiability iota_j = |s~_j|^2/|s_j|^2 with the span of J
projected out, the linearised parametric bootstrap of the best delta BIC on null data, and the
size of each effect whose expected delta BIC reaches that threshold.
"""
from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear

from uq.diagnosis.calibration.evidence import delta_bic
from uq.diagnosis.calibration.fit import Calibration
from uq.diagnosis.calibration.forward_support import SupportForward
from uq.diagnosis.measurements.support import Measurements
from uq.diagnosis.screening.gates import MATERIAL


def _rows(meas: Measurements, pred: np.ndarray) -> np.ndarray:
    """(m, 2) at conditions -> (2n,) standardised by the row sigmas."""
    return (pred[meas.condition] / meas.sigma).ravel()


def nuisance_jacobian(meas: Measurements, base: Calibration, fw: SupportForward) -> np.ndarray:
    """(2n, p_n) derivative of the standardised prediction per prior standard deviation of each nuisance."""
    p = len(base.theta)
    h = 1e-3 * fw.sd
    theta = np.vstack([base.theta, base.theta + np.diag(h)])
    preds = fw.predict(theta)
    f0 = _rows(meas, preds[0])
    return np.stack([(_rows(meas, preds[i + 1]) - f0) / 1e-3 for i in range(p)], axis=1)


def signature(meas: Measurements, base: Calibration, effect, forward=SupportForward) -> np.ndarray:
    """(2n, k) signature s = d(f / sigma)/d phi per unit of each effect parameter at its neutral value
    (``forward``: a factory (conditions, effects) -> forward model)."""
    fw = forward(meas.conditions, [effect])
    neutral = np.array([q.neutral for q in effect.parameters])
    step = np.array([0.1 * q.typical if q.neutral + 0.1 * q.typical <= q.bounds[1] else -0.1 * q.typical
                     for q in effect.parameters])
    phis = np.vstack([neutral, neutral + np.diag(step)])
    theta = np.hstack([np.tile(base.theta, (len(phis), 1)), phis])
    preds = fw.predict(theta)
    f0 = _rows(meas, preds[0])
    return np.stack([(_rows(meas, preds[i + 1]) - f0) / step[i] for i in range(len(step))], axis=1)


def identifiability(s: np.ndarray, J: np.ndarray) -> np.ndarray:
    """iota = |s~|^2 / |s|^2 per column of s (2n, k), s~ = s with the span of J (2n, p) projected out."""
    coef = np.linalg.lstsq(J, s, rcond=None)[0]
    s_t = s - J @ coef
    return np.sum(s_t**2, axis=0) / np.maximum(np.sum(s**2, axis=0), 1e-300)


def _project_out(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    return v - A @ np.linalg.lstsq(A, v, rcond=None)[0]


def null_threshold(J: np.ndarray, u_hat: np.ndarray, sigs: dict, effects, n_obs: int, n_boot: int = 1000,
                   quantile: float = 0.95, seed=0) -> tuple[float, np.ndarray]:
    """95 % quantile of the best delta BIC over the catalogue on null data, and the samples.

    Linearised parametric bootstrap about the calibrated baseline: null data z ~ N(0, I) in the
    standardised residuals, nuisances through their Jacobian J (2n, p_n) with the prior rows,
    each candidate through its signature with its bounds and weak prior (a box-constrained
    quadratic, :func:`_box_quadratic_min`). ``seed``: int, Generator or None (the null draws).
    """
    rng = np.random.default_rng(seed)
    two_n, p_n = J.shape
    A = np.vstack([J, np.eye(p_n)])
    b = np.concatenate([rng.standard_normal((n_boot, two_n)), np.tile(-u_hat, (n_boot, 1))], axis=1)
    r0 = _project_out(A, b.T).T
    best = np.full(n_boot, -np.inf)
    for effect in effects:
        S = np.vstack([sigs[effect.name], np.zeros((p_n, len(effect.parameters)))])
        S_t = _project_out(A, S)
        sd = np.array([q.prior_sd for q in effect.parameters])
        lo = np.array([q.bounds[0] - q.neutral for q in effect.parameters])
        hi = np.array([q.bounds[1] - q.neutral for q in effect.parameters])
        base = np.sum(r0**2, axis=1)
        rest = _box_quadratic_min(S_t, sd, lo, hi, r0)
        best = np.maximum(best, delta_bic(base - rest, len(sd), n_obs))
    return float(np.quantile(best, quantile)), best


def _box_quadratic_min(S: np.ndarray, sd: np.ndarray, lo: np.ndarray, hi: np.ndarray, R: np.ndarray) -> np.ndarray:
    """min over lo <= phi <= hi of |r - S phi|^2 + |phi / sd|^2 for every row r of R (B, 2n); k <= 2 vectorised.

    The objective is a convex quadratic, so its box minimum is the interior stationary point when
    feasible, else the clipped one-dimensional minimum on one of the edges (k = 2).
    """
    H = S.T @ S + np.diag(1.0 / sd**2)
    g = R @ S  # (B, k)
    rr = np.sum(R**2, axis=1)

    def value(phi):
        return rr - 2 * np.sum(g * phi, axis=1) + np.einsum("bi,ij,bj->b", phi, H, phi)

    k = S.shape[1]
    if k == 1:
        return value(np.clip(g / H[0, 0], lo, hi))
    if k == 2:
        inner = np.linalg.solve(H, g.T).T
        feasible = np.all((inner >= lo) & (inner <= hi), axis=1)
        best = np.where(feasible, value(inner), np.inf)
        for i in range(2):
            j = 1 - i
            for bound in (lo[i], hi[i]):
                phi = np.empty_like(inner)
                phi[:, i] = bound
                phi[:, j] = np.clip((g[:, j] - H[j, i] * bound) / H[j, j], lo[j], hi[j])
                best = np.minimum(best, value(phi))
        return best
    M = np.vstack([S, np.diag(1.0 / sd)])
    return np.array([2.0 * lsq_linear(M, np.concatenate([r, np.zeros(k)]), bounds=(lo, hi)).cost for r in R])


def smallest_detectable(s: np.ndarray, J: np.ndarray, threshold: float, n_obs: int, k: int) -> np.ndarray:
    """Size of each parameter (alone) whose expected chi2 fall earns a step.

    The information on phi after the nuisances (with their priors) is I = s.s - s.J (J.J + I)^-1 J.s;
    an effect of size phi shifts chi2 by phi^2 I. A step needs both gates of
    :func:`uq.diagnosis.screening.gates.step_gates` that depend on the size: delta BIC above the threshold
    (phi^2 I >= threshold + k ln N) and chi2/nu falling by :data:`uq.diagnosis.screening.gates.MATERIAL` of a
    baseline consistent with the noise (phi^2 I >= MATERIAL (N - nuisances)). On data near the noise
    the second is the larger for a few hundred observations.
    """
    G = J.T @ J + np.eye(J.shape[1])
    Js = J.T @ s
    info = np.sum(s * s, axis=0) - np.sum(Js * np.linalg.solve(G, Js), axis=0)
    needed = max(max(threshold, 0.0) - delta_bic(0.0, k, n_obs), MATERIAL * (n_obs - J.shape[1]))
    return np.sqrt(needed) / np.sqrt(np.maximum(info, 1e-300))


