"""Calibration of nuisance and effect parameters against measurements: MAP with a Laplace covariance.

The forward model (:class:`SupportForward`) evaluates the support network at the distinct
conditions of a measurement set for a *batch* of parameter vectors in one call (the conditions
are tiled, each parameter set repeated over them): the finite-difference Jacobian of p
parameters is one network solve of (p + 1) x m points.

Parameters are the nuisances (clearance, cage stiffness, bearing gap, rig mass; informative
normal priors, :data:`DEFAULT_NUISANCES`) and the parameters of the active effects (weak priors
about their neutral values, bounds from :mod:`physics.effects.base`). The objective is

    J(theta) = sum_i ((y_i - f_i(theta)) / sigma_i)^2 + sum_k ((theta_k - mu_k) / s_k)^2

minimised by ``scipy.optimize.least_squares`` (trust-region reflective, bounds) in coordinates
scaled by the prior widths; the Laplace covariance is (J_r^T J_r)^-1 at the optimum.

The rig mass enters through the identification K = Re(F/z) + m_rig w^2: if the true moving mass
is m while the rig assumes the nominal m0, the identified stiffness is K_support + (m0 - m) w^2.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from physics.effects.base import BaseEffect
from physics.support.model import ConvergenceError, SupportModel
from uq.diagnosis.measurements import Measurements


@dataclass(frozen=True)
class Nuisance:
    """A nuisance parameter: a ``SupportModel.solve`` input with an informative normal prior."""

    name: str
    nominal: float
    prior_sd: float
    bounds: tuple[float, float]
    unit: str


DEFAULT_NUISANCES = (
    Nuisance("clearance_m", 0.15e-3, 0.03 * 0.15e-3, (0.10e-3, 0.20e-3), "m"),  # +-4.5 um machining
    Nuisance("cage_stiffness_N_per_m", 2.27e7, 0.05 * 2.27e7, (1.5e7, 3.0e7), "N/m"),  # FE model +-5 %
    Nuisance("bearing_gap_m", 6e-6, 2e-6, (0.0, 20e-6), "m"),  # fit clearance of the bearing
    Nuisance("mass_kg", 311.6, 0.3, (305.0, 318.0), "kg"),  # weighed moving mass
)
RIG_MASS = 311.6  # the mass the rig's identification assumes [kg]


@lru_cache(maxsize=1)
def reference_model() -> SupportModel:
    """One shared reference model, so its bearing tables are built once per process."""
    return SupportModel.reference()


@dataclass(frozen=True)
class ParameterInfo:
    """One fitted parameter: name, prior (mean, sd), bounds, unit; ``kind`` nuisance or effect."""

    name: str
    mean: float
    sd: float
    bounds: tuple[float, float]
    unit: str
    kind: str
    effect: str = ""
    short: str = ""


class SupportForward:
    """Predict (K, C) at the distinct conditions of a measurement set for batches of parameters.

    Parameters
    ----------
    conditions : DataFrame (m, 3)
        temperature_C, force_N, frequency_Hz.
    effects : sequence of effects
        Active effects (their parameters follow the nuisances in the parameter vector).
    model : SupportModel
    nuisances : sequence of :class:`Nuisance`
    """

    def __init__(self, conditions: pd.DataFrame, effects=(), model: SupportModel | None = None,
                 nuisances=DEFAULT_NUISANCES):
        self.model = model if model is not None else reference_model()
        self.conditions = conditions.reset_index(drop=True)
        self.effects = tuple(effects)
        self.nuisances = tuple(nuisances)
        info = [ParameterInfo(q.name, q.nominal, q.prior_sd, q.bounds, q.unit, "nuisance") for q in self.nuisances]
        for effect in self.effects:
            for q in effect.parameters:
                info.append(ParameterInfo(f"{effect.name}.{q.name}", q.neutral, q.prior_sd, q.bounds, q.unit,
                                          "effect", effect.name, q.name))
        self.info = tuple(info)
        self.names = tuple(p.name for p in info)
        self.mean = np.array([p.mean for p in info])
        self.sd = np.array([p.sd for p in info])
        self.lower = np.array([p.bounds[0] for p in info])
        self.upper = np.array([p.bounds[1] for p in info])

    @property
    def n_effect_params(self) -> int:
        return sum(p.kind == "effect" for p in self.info)

    def predict(self, theta: np.ndarray) -> np.ndarray:
        """(B, p) or (p,) parameters -> (B, m, 2) or (m, 2) predictions [N/m, N s/m].

        A parameter set at which the network is invalid (eccentricity >= 0.95, no convergence)
        gives NaN for that set only.
        """
        theta = np.asarray(theta, dtype=float)
        single = theta.ndim == 1
        theta = np.atleast_2d(theta)
        try:
            out = self._predict(theta)
        except (ValueError, ConvergenceError):
            out = np.full((len(theta), len(self.conditions), 2), np.nan)
            for b in range(len(theta)):
                try:
                    out[b] = self._predict(theta[b : b + 1])[0]
                except (ValueError, ConvergenceError):
                    pass
        return out[0] if single else out

    def _predict(self, theta: np.ndarray) -> np.ndarray:
        B, m = len(theta), len(self.conditions)
        cond = {k: np.tile(self.conditions[k].to_numpy(float), B) for k in self.conditions.columns}
        values = {p.name: np.repeat(theta[:, i], m) for i, p in enumerate(self.info)}
        spec = tuple(
            (e, {q.name: values[f"{e.name}.{q.name}"] for q in e.parameters}) for e in self.effects
        )
        model = self.model.with_(effects=spec) if spec else self.model
        kwargs = {q.name: values[q.name] for q in self.nuisances if q.name != "mass_kg"}
        with np.errstate(invalid="ignore"):  # trial parameters may make K < 0 (natural frequency NaN, unused)
            state = model.solve(cond["temperature_C"], cond["force_N"], cond["frequency_Hz"], **kwargs)
        K = state.stiffness_N_per_m
        if "mass_kg" in values:
            K = K + (RIG_MASS - values["mass_kg"]) * (2.0 * np.pi * cond["frequency_Hz"]) ** 2
        return np.stack([K, state.damping_Ns_per_m], axis=-1).reshape(B, m, 2)

    def start(self) -> np.ndarray:
        """Prior means (nuisances) and neutral values (effects)."""
        return self.mean.copy()


@dataclass(frozen=True)
class Calibration:
    """Result of :func:`calibrate`.

    Attributes
    ----------
    names : tuple of str (p,)
    theta : ndarray (p,)
        MAP estimate.
    cov : ndarray (p, p)
        Laplace covariance.
    chi2 : float
        Data part of the objective over the fitted rows.
    penalty : float
        Prior part of the objective.
    prediction : ndarray (m, 2)
        (K, C) at every distinct condition at the MAP.
    n_obs : int
        Number of fitted residuals (2 x rows).
    n_effect_params : int
    success : bool
    nfev : int
    effects : tuple of str
    """

    names: tuple
    theta: np.ndarray
    cov: np.ndarray
    chi2: float
    penalty: float
    prediction: np.ndarray
    n_obs: int
    n_effect_params: int
    success: bool
    nfev: int
    effects: tuple

    @property
    def objective(self) -> float:
        return self.chi2 + self.penalty

    @property
    def sd(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    def params(self, kind: str = "effect") -> dict[str, float]:
        """Fitted effect parameters as ``{"effect.param": value}`` (or ``kind="all"``)."""
        return {n: float(v) for n, v in zip(self.names, self.theta) if kind == "all" or "." in n}

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"name": self.names, "value": self.theta, "sd": self.sd})


def calibrate(
    meas: Measurements,
    effects=(),
    model: SupportModel | None = None,
    nuisances=DEFAULT_NUISANCES,
    rows: np.ndarray | None = None,
    x0: np.ndarray | None = None,
    forward: SupportForward | None = None,
    max_nfev: int = 60,
) -> Calibration:
    """MAP fit of nuisances and effect parameters to ``meas`` (see the module docstring).

    Parameters
    ----------
    meas : Measurements
    effects : sequence of effects (BaseEffect instances)
    rows : bool ndarray (n,), optional
        The rows to fit (grouped cross-validation leaves some out); default all.
    x0 : ndarray (p,), optional
        Start; default the prior means and neutral values, effect parameters nudged into their box.
    forward : SupportForward, optional
        Reuse a forward model built for the same conditions and effects.
    max_nfev : int
        Budget of residual evaluations of ``least_squares``.
    """
    fw = forward or SupportForward(meas.conditions, effects, model, nuisances)
    rows = np.ones(meas.n, bool) if rows is None else np.asarray(rows, bool)
    cond = meas.condition[rows]
    y, sigma = meas.y[rows], meas.sigma[rows]
    n_res = 2 * int(rows.sum())
    scale = fw.sd
    u_lo, u_hi = (fw.lower - fw.mean) / scale, (fw.upper - fw.mean) / scale

    def theta_of(u):
        return fw.mean + scale * u

    def residual_rows(pred):
        r = ((y - pred[cond]) / sigma).ravel()
        return np.where(np.isfinite(r), r, 1e3)

    cache = {}

    def fun(u):
        key = u.tobytes()
        if key not in cache:
            cache.clear()
            cache[key] = np.concatenate([residual_rows(fw.predict(theta_of(u))), u])
        return cache[key]

    def jac(u):
        h = 1e-4 * np.maximum(1.0, np.abs(u))
        step = np.where(u + h > u_hi, -h, h)
        U = u[None, :] + np.diag(step)
        preds = fw.predict(theta_of(np.vstack([u[None, :], U])))
        r0 = residual_rows(preds[0])
        J = np.stack([(residual_rows(p) - r0) / s for p, s in zip(preds[1:], step)], axis=1)
        return np.vstack([J, np.eye(len(u))])

    if x0 is None:
        u0 = np.zeros(len(fw.names))
        is_effect = np.array([p.kind == "effect" for p in fw.info])
        # start effect parameters a little inside their box, where the gradient is informative
        typical = np.array([_typical(fw, i) for i in range(len(fw.info))]) / scale
        u0 = np.where(is_effect, np.clip(0.5 * typical, u_lo, u_hi), u0)
    else:
        u0 = (np.asarray(x0, float) - fw.mean) / scale
    u0 = np.clip(u0, u_lo, u_hi)
    result = least_squares(fun, u0, jac=jac, bounds=(u_lo, u_hi), method="trf", x_scale=1.0,
                           xtol=1e-10, ftol=1e-10, gtol=1e-10, max_nfev=max_nfev)
    u = result.x
    J = result.jac
    cov_u = np.linalg.pinv(J.T @ J)
    theta = theta_of(u)
    r = fun(u)
    chi2 = float(np.sum(r[:n_res] ** 2))
    penalty = float(np.sum(u**2))
    return Calibration(fw.names, theta, cov_u * np.outer(scale, scale), chi2, penalty, fw.predict(theta),
                       n_res, fw.n_effect_params, bool(result.success), int(result.nfev),
                       tuple(e.name for e in fw.effects))


def _typical(fw: SupportForward, i: int) -> float:
    p = fw.info[i]
    if p.kind != "effect":
        return 0.0
    effect = next(e for e in fw.effects if e.name == p.effect)
    q = next(q for q in effect.parameters if q.name == p.short)
    return q.typical


def effect_objects(names) -> tuple[BaseEffect, ...]:
    """Effects from names or objects."""
    from physics.effects.base import get

    return tuple(get(n) if isinstance(n, str) else n for n in names)


# magnitudes of the hidden-effect demo: clear effects, each a few tens of smallest detectable sizes
DEMO_MAGNITUDES = {
    "end_seals": {"seal_fraction": 3e-3},
    "oring_support": {"K_o": 3e6, "C_o": 2e3},
    "interface_compliance": {"compliance": 5e-9},
    "thermal_clearance": {"expansion": 1.5e-3},
    "fluid_inertia": {"inertia_factor": 2.0},
    "full_film": {"film_blend": 0.3},
    "cage_softening": {"softening": 1.5e-3},
}


def hidden_effect_measurements(
    hidden: dict,
    conditions: pd.DataFrame | None = None,
    repeats: int = 5,
    noise: tuple[float, float] = (0.01, 0.02),
    rng=None,
    distortion=None,
    nuisances: dict | None = None,
) -> pd.DataFrame:
    """Measurements made by the network model with effects hidden in it.

    Parameters
    ----------
    hidden : {effect name: {parameter: value}}
        The hidden effects (empty: null data from the baseline); missing parameters neutral.
    conditions : DataFrame, optional
        Default :func:`uq.diagnosis.measurements.hidden_effect_matrix` (24 conditions).
    repeats, noise
        Repeats per condition; relative one-sigma noise on K and C (1 %, 2 %).
    rng : int, Generator or None
    distortion : callable (conditions DataFrame, truth (m, 2)) -> (m, 2), optional
        A change of the outputs outside the catalogue (e.g. damping rising with frequency).
    nuisances : {name: value}, optional
        True nuisance values of the data (clearance_m, cage_stiffness_N_per_m, bearing_gap_m,
        mass_kg); the others at their nominal values (the priors' means).

    The frame has the ``repeat`` column.
    """
    from physics.effects.base import get
    from uq.diagnosis.measurements import hidden_effect_matrix, synthetic_measurements

    conditions = hidden_effect_matrix() if conditions is None else conditions
    effects = [get(name) for name in hidden]
    fw = SupportForward(conditions, effects)
    values = [hidden[e.name].get(q.name, q.neutral) for e in effects for q in e.parameters]
    nuisances = nuisances or {}
    unknown = set(nuisances) - {q.name for q in fw.nuisances}
    if unknown:
        raise ValueError(f"unknown nuisances {sorted(unknown)}; known: {[q.name for q in fw.nuisances]}")
    theta = np.r_[[nuisances.get(q.name, q.nominal) for q in fw.nuisances], values]
    truth = fw.predict(theta)
    if not np.isfinite(truth).all():
        raise ValueError(f"the hidden effects {hidden} make the network invalid at some test condition")
    if distortion is not None:
        truth = np.asarray(distortion(fw.conditions, truth), dtype=float)
    return synthetic_measurements(truth, fw.conditions, repeats=repeats, noise=noise, rng=rng)
