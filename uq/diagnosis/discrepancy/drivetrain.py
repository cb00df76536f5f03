"""The drivetrain's hook-level discrepancy: where in the drivetrain the missing physics sits.

Hooks: the rate of each spring group of :attr:`physics.drivetrain.DrivetrainModel.springs`
(``rate:chain``, ``rate:mesh:0``, ``rate:housing``, ``rate:bearing:rotor:0``, ...) times exp(g(T)),
g a Legendre polynomial of degree 0-2 in log torque (mapped to [-1, 1] over the measured torques),
and the mass and the rotational inertia of each body (``mass:chainring``, ``inertia:output``, ...)
times exp(g), a constant (a body's mass does not change with the load), through the ``bodies``
hook (:func:`uq.diagnosis.calibration.forward_drivetrain.modes`). As for the support
(:mod:`uq.diagnosis.discrepancy.support`): a linear screen with every hook's per-row derivative from one
batched model call, then full refits (:func:`uq.diagnosis.calibration.fit.calibrate_modal`) of the
best :data:`TOP`, ranked by the share of the chi2 excess they remove.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects import DrivetrainEffect, Parameter
from uq.diagnosis.calibration.evidence import calibrated_delta_bic, delta_bic, dof
from uq.diagnosis.calibration.fit import calibrate_modal
from uq.diagnosis.calibration.forward_drivetrain import (
    DrivetrainForward,
    assign_modes,
    body_names,
    pick_modes,
    reference_drivetrain,
)
from uq.diagnosis.discrepancy.rows import DiscrepancyRow
from uq.diagnosis.discrepancy.shapes import correction_shape, legendre, mapped
from uq.diagnosis.discrepancy.support import linear_gain, rank

TOP = 3  # hooks refitted in full after the linear screen (each refit costs about a second of eigensolves)
REFIT_NFEV = 12  # the refits start at the calibrated model: a few trust-region steps suffice
DEGREES = (0, 1, 2)


BODY_PRIOR_SD = 0.2  # log factor: a body's mass and inertia are known to about 20 % (CAD, weighing)
RATE_PRIOR_SD = 1.0  # log factor: a contact or bushing rate is uncertain by a factor of e


def _coefficients(degree: int, sd: float = RATE_PRIOR_SD) -> tuple:
    return tuple(Parameter(f"c{j}", 0.0, (-5.0, 5.0), sd, scale=0.1 * sd) for j in range(degree + 1))


@dataclass(frozen=True)
class RateCorrection(DrivetrainEffect):
    """The rates of one spring group times exp(sum c_j P_j(x)), x the log torque mapped by ``T_range``."""

    group: str = "chain"
    degree: int = 0
    T_range: tuple = (2.0, 100.0)
    part: str = ""  # "translations" or "rotations": the first or last three springs of a six-spring bushing

    def __post_init__(self) -> None:
        """Its name and coefficients, set once from the fields (plain attributes, as every drivetrain effect's)."""
        object.__setattr__(self, "name", f"discrepancy:rate:{self.group}" + (f":{self.part}" if self.part else ""))
        object.__setattr__(self, "parameters", _coefficients(self.degree))

    def rates(self, p, k, group, T):
        B = legendre(mapped(T, np.asarray(self.T_range, float), log=True), self.degree)
        g = sum(np.asarray(p[f"c{j}"], float) * B[:, j] for j in range(self.degree + 1))
        k = k.copy()
        cols = np.flatnonzero(group == self.group)
        cols = {"": cols, "translations": cols[:3], "rotations": cols[3:]}[self.part]
        k[:, cols] *= np.exp(g)[:, None]
        return k


@dataclass(frozen=True)
class BodyCorrection(DrivetrainEffect):
    """One body's mass (``what="mass"``) or rotational inertia (``"inertia"``) times exp(c0)."""

    body: str = "chainring"
    what: str = "inertia"

    def __post_init__(self) -> None:
        """Its name and coefficient, set once from the fields (plain attributes, as every drivetrain effect's)."""
        object.__setattr__(self, "name", f"discrepancy:{self.what}:{self.body}")
        object.__setattr__(self, "parameters", _coefficients(0, BODY_PRIOR_SD))

    def bodies(self, p, mass_factor, inertia_factor, body, T):
        factor = np.exp(np.asarray(p["c0"], float))[:, None] * (body == self.body)[None, :]
        factor = np.where(factor == 0.0, 1.0, factor)
        if self.what == "mass":
            return mass_factor * factor, inertia_factor
        return mass_factor, inertia_factor * factor


def hooks(model, T_range) -> list:
    """Every drivetrain hook's correction of degree 0: the spring groups, then each body's mass and inertia."""
    names = model.springs.group.tolist()
    groups = list(dict.fromkeys(names))
    bushings = [g for g in groups if names.count(g) == 6]  # three translational and three rotational springs
    return ([RateCorrection(g, 0, T_range) for g in groups] +
            [RateCorrection(g, 0, T_range, part) for g in bushings for part in ("translations", "rotations")] +
            [BodyCorrection(b, w) for b in body_names(model) for w in ("mass", "inertia")])


def _words(hook) -> str:
    if isinstance(hook, RateCorrection):
        return f"the stiffness of the {hook.group} springs" + (f" ({hook.part})" if hook.part else "")
    return f"the {'mass' if hook.what == 'mass' else 'rotational inertia'} of the {hook.body}"


def modal_discrepancy(meas, cal, effects, scale: float, model=None) -> list[DiscrepancyRow]:
    """The hook-level discrepancy on top of the calibrated drivetrain ``cal`` (with ``effects``), best first;
    ``model``: the DrivetrainModel (default the reference)."""
    model = model if model is not None else reference_drivetrain()
    T_range = (float(meas.torques.min()), float(meas.torques.max()))
    candidates = hooks(model, T_range)
    fw = DrivetrainForward(meas.torques, meas.mode.max() + 1, tuple(effects) + tuple(candidates), model=model)
    n0, step = len(cal.theta), 0.02
    theta = np.zeros((1 + len(candidates), n0 + len(candidates)))
    theta[:, :n0] = cal.theta
    theta[1:, n0:] = step * np.eye(len(candidates))
    preds = fw.predict(theta, sorted_only=True)
    idx = assign_modes(meas, preds[0])
    f = lambda q: pick_modes(meas, q, idx) / meas.sigma  # noqa: E731
    D = np.stack([(f(q) - f(preds[0])) / step for q in preds[1:]], axis=1)  # (n, hooks)
    k0 = len(fw.nuisances)
    J = -cal.jac[:, :k0]  # d(f / sigma) / du of the nuisances
    u_hat = (cal.theta[:k0] - fw.mean[:k0]) / fw.sd[:k0]
    r = (meas.y - cal.prediction) / meas.sigma
    x = mapped(meas.torques[meas.condition], np.asarray(T_range), log=True)
    screen = []
    for j, hook in enumerate(candidates):
        if not np.any(D[:, j]):
            continue
        degrees = DEGREES if isinstance(hook, RateCorrection) else (0,)
        sd = hook.parameters[0].prior_sd
        best = max(((delta_bic(linear_gain(r, J, u_hat, D[:, j : j + 1] * legendre(x, d), sd), d + 1, meas.n, scale), d)
                    for d in degrees), key=lambda t: t[0])
        screen.append((best[0], hook, best[1]))
    screen.sort(key=lambda s: -s[0])
    excess = max(cal.chi2 - dof(meas.n, len(cal.theta)), 0.0)
    out = []
    for _, hook, degree in screen[:TOP]:
        if isinstance(hook, RateCorrection):
            hook = RateCorrection(hook.group, degree, T_range, hook.part)
        fit = calibrate_modal(meas, tuple(effects) + (hook,), max_nfev=REFIT_NFEV,
                              x0=np.r_[cal.theta, np.zeros(degree + 1)], model=model)
        k = degree + 1
        shape, words = correction_shape("torque_Nm", meas.torques, fit.theta[-k:], fit.cov[-k:, -k:], False, 1.0,
                                        _words(hook), "-")
        out.append(DiscrepancyRow(
            hook=hook.name.split(":", 1)[1], input="torque_Nm", shape=shape, statement=words,
            explains=float(np.clip((cal.chi2 - fit.chi2) / excess, 0.0, 1.0)) if excess else 0.0,
            delta_bic=calibrated_delta_bic(cal, fit, k, scale), degree=degree,
            chi2_per_dof=float(fit.chi2_per_dof), physical=True))
    return rank(out)
