"""Calibration of nuisance and effect parameters against measurements: MAP with a Laplace covariance.

The forward models (:mod:`uq.diagnosis.calibration.forward_support`, :mod:`uq.diagnosis.calibration.forward_rig`,
:mod:`uq.diagnosis.calibration.forward_drivetrain`) predict the measured outputs for a *batch* of parameter
vectors in one call, so a finite-difference Jacobian of p parameters is one model call of
(p + 1) x m points. Parameters are the nuisances (informative normal priors) and the parameters
of the active effects (weak priors about their neutral values, bounds from :mod:`physics.effects`).
The objective is

    J(theta) = sum_i ((y_i - f_i(theta)) / sigma_i)^2 + sum_k ((theta_k - mu_k) / s_k)^2

minimised by ``scipy.optimize.least_squares`` (trust-region reflective, bounds) in coordinates
scaled by the prior widths; the Laplace covariance is (J_r^T J_r)^-1 at the optimum.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from physics.support import SupportModel
from uq.diagnosis.calibration.evidence import chi2_per_dof
from uq.diagnosis.calibration.forward_drivetrain import DrivetrainForward, assign_modes, pick_modes
from uq.diagnosis.calibration.forward_support import SupportForward
from uq.diagnosis.measurements.modal import ModalMeasurements
from uq.diagnosis.measurements.support import Measurements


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
    owners : tuple of str (p,)
        "" for a nuisance, the effect's name for an effect parameter (the vector's flag,
        :class:`uq.diagnosis.calibration.parameters.ParameterVector`).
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
    owners: tuple = ()

    @property
    def objective(self) -> float:
        return self.chi2 + self.penalty

    @property
    def chi2_per_dof(self) -> float:
        """chi2/nu of this calibration (:func:`uq.diagnosis.calibration.evidence.chi2_per_dof`)."""
        return chi2_per_dof(self.chi2, self.n_obs, len(self.theta))

    @property
    def sd(self) -> np.ndarray:
        return np.sqrt(np.clip(np.diag(self.cov), 0.0, None))

    def params(self, kind: str = "effect") -> dict[str, float]:
        """Fitted effect parameters as ``{"effect.param": value}`` (or ``kind="all"``)."""
        return fitted_params(self, kind)

    def effect_params(self, effect: str) -> dict[str, float]:
        """The fitted parameters of ``effect`` by their short names."""
        return params_of(self, effect)

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"name": self.names, "value": self.theta, "sd": self.sd})


def calibrate(
    meas: Measurements,
    effects=(),
    model: SupportModel | None = None,
    nuisances=None,
    rows: np.ndarray | None = None,
    x0: np.ndarray | None = None,
    forward: SupportForward | None = None,
    max_nfev: int = 60,
) -> Calibration:
    """MAP fit of nuisances and effect parameters to ``meas`` (see the module docstring).

    Parameters
    ----------
    meas : Measurements
    effects : sequence of effects (:class:`physics.effects.Effect`)
    model, nuisances : the support model (default the reference) and its nuisances (default its own,
        :func:`uq.diagnosis.calibration.forward_support.support_nuisances`), where ``forward`` is not given
    rows : bool ndarray (n,), optional
        The rows to fit (grouped cross-validation leaves some out); default all.
    x0 : ndarray (p,), optional
        Start; default the prior means and neutral values, effect parameters nudged into their box.
    forward : SupportForward, optional
        Reuse a forward model built for the same conditions and effects (a RigForward for rig data).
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

    cache: dict = {}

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
        # start effect parameters a little inside their box, where the gradient is informative
        typical = fw.vector.typical / scale
        u0 = np.where(fw.vector.is_effect, np.clip(0.5 * typical, u_lo, u_hi), u0)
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
                       tuple(e.name for e in fw.effects), fw.vector.owners)


@dataclass(frozen=True)
class ModalCalibration:
    """Result of :func:`calibrate_modal`: prediction and standardized residuals per row, the Jacobian's data rows."""

    names: tuple
    theta: np.ndarray
    chi2: float
    penalty: float
    prediction: np.ndarray  # (n rows,) [Hz]
    standardized: np.ndarray  # (n rows,)
    effects: tuple
    jac: np.ndarray = field(repr=False)
    cov: np.ndarray = field(repr=False)  # Laplace covariance (p, p)
    owners: tuple = ()  # "" for a nuisance, the effect's name for an effect parameter

    @property
    def objective(self) -> float:
        return self.chi2 + self.penalty

    @property
    def n_obs(self) -> int:
        """Number of fitted residuals (one per row)."""
        return int(self.standardized.size)

    @property
    def chi2_per_dof(self) -> float:
        """chi2/nu of this calibration (:func:`uq.diagnosis.calibration.evidence.chi2_per_dof`)."""
        return chi2_per_dof(self.chi2, self.n_obs, len(self.theta))

    def params(self, kind: str = "effect") -> dict[str, float]:
        """Fitted effect parameters as ``{"effect.param": value}`` (or ``kind="all"``)."""
        return fitted_params(self, kind)

    def effect_params(self, effect: str) -> dict[str, float]:
        """The fitted parameters of ``effect`` by their short names."""
        return params_of(self, effect)


def fitted_params(cal: Calibration | ModalCalibration, kind: str = "effect") -> dict[str, float]:
    """A calibration's fitted effect parameters (``kind="all"``: every parameter) by their vector names."""
    return {n: float(v) for n, v, o in zip(cal.names, cal.theta, cal.owners) if kind == "all" or o}


def params_of(cal: Calibration | ModalCalibration, effect: str) -> dict[str, float]:
    """The fitted parameters of ``effect`` by their short names (the vector's name less "effect.")."""
    return {n[len(effect) + 1 :]: float(v) for n, v, o in zip(cal.names, cal.theta, cal.owners) if o == effect}


def calibrate_modal(meas: ModalMeasurements, effects=(), max_nfev: int = 30, x0=None,
                    model=None, nuisances=None, forward: DrivetrainForward | None = None) -> ModalCalibration:
    """MAP fit of the drivetrain's scale nuisances and the effects' parameters to modal frequencies.

    The finite differences keep the base point's Hungarian mode assignment
    (:func:`uq.diagnosis.calibration.forward_drivetrain.assign_modes`); ``x0``: a start (p,), default the
    nuisances' prior means and the effect parameters a little inside their box; ``model``: the
    DrivetrainModel (default the reference), ``nuisances`` its scales' priors (default its own); ``forward``: a
    forward model built for the same torques, modes and effects, to reuse.
    """
    fw = forward or DrivetrainForward(meas.torques, meas.mode.max() + 1, effects, model=model, nuisances=nuisances)
    y, s = meas.y, meas.sigma
    assign = lambda f: assign_modes(meas, f)  # noqa: E731
    rows = lambda f, idx: (y - pick_modes(meas, f, idx)) / s  # noqa: E731

    u_lo, u_hi = (fw.lower - fw.mean) / fw.sd, (fw.upper - fw.mean) / fw.sd
    theta_of = lambda u: fw.mean + fw.sd * u  # noqa: E731
    cache = {}

    def evaluate(u):
        h = 1e-3 * np.maximum(1.0, np.abs(u))
        step = np.where(u + h > u_hi, -h, h)
        preds = fw.predict(theta_of(np.vstack([u, u + np.diag(step)])), sorted_only=True)
        idx = assign(preds[0])  # the finite differences keep the base point's assignment
        r0 = rows(preds[0], idx)
        J = np.stack([(rows(p, idx) - r0) / d for p, d in zip(preds[1:], step)], axis=1)
        cache[u.tobytes()] = (np.r_[r0, u], np.vstack([J, np.eye(len(u))]))
        return cache[u.tobytes()]

    fun = lambda u: (cache.get(u.tobytes()) or evaluate(u))[0]  # noqa: E731
    jac = lambda u: (cache.get(u.tobytes()) or evaluate(u))[1]  # noqa: E731
    inward = np.where(u_hi > 1e-12, 1.0, -1.0)  # start effect parameters a little inside their box
    u0 = np.clip(0.5 * inward * fw.typical / fw.sd, u_lo, u_hi)
    u0[: len(fw.nuisances)] = 0.0
    if x0 is not None:
        u0 = np.clip((np.asarray(x0, float) - fw.mean) / fw.sd, u_lo, u_hi)
    res = least_squares(fun, u0, jac=jac, bounds=(u_lo, u_hi), method="trf", xtol=1e-8, ftol=1e-8, max_nfev=max_nfev)
    r, J = evaluate(res.x)
    n = meas.n
    pred = y - r[:n] * s
    cov = np.linalg.pinv(J.T @ J) * np.outer(fw.sd, fw.sd)  # data and prior rows: the Laplace covariance
    return ModalCalibration(fw.names, theta_of(res.x), float(np.sum(r[:n] ** 2)), float(np.sum(res.x**2)), pred,
                            r[:n], tuple(e.name for e in effects), J[:n], cov, fw.vector.owners)
