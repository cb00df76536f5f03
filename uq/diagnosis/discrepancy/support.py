"""Where the missing physics sits: a smooth correction at each component hook (the hook-level discrepancy).

When the catalogue does not explain the data (and beside it when it does), each component hook of
the support (:data:`physics.effects.HOOKS`: the clearance, the cage stiffness, the film's K and C,
a K and a C in parallel with the film, the bearing stiffness, i.e. a compliance in series, and the
added mass) gets a correction g(x) that is a low-order Legendre polynomial (degree 0, 1 or 2) in
one operating variable x (the supply temperature, log force or log frequency, mapped to [-1, 1]
over the test matrix): a factor exp(g) on a component quantity, or an element g s in parallel
(s its unit scale). Because the hooks take per-point parameter values, g is evaluated per
condition and the whole correction is one more parameter vector of the forward model.

The search is linear first: one batched solve gives every hook's per-condition derivative of the
standardised outputs, and for each hook, input and degree a least-squares fit against the
calibrated model's residual (nuisances with their priors) gives the expected chi2 drop; its
BIC (weighed against the model-discrepancy variance, :func:`uq.diagnosis.screening.steps.misfit_scale`)
picks the input and degree. The best few hooks (the target's ``hook_top``) are then refitted in full
(:func:`uq.diagnosis.calibration.fit.calibrate`), and ranked by the share of the chi2 excess they
remove. Each entry is a :class:`~uq.diagnosis.discrepancy.rows.DiscrepancyRow`.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from physics.effects import BaseEffect, EffectValues, Parameter
from uq.diagnosis.calibration.evidence import calibrated_delta_bic, delta_bic, dof
from uq.diagnosis.calibration.fit import calibrate
from uq.diagnosis.calibration.forward_rig import RigForward
from uq.diagnosis.calibration.forward_support import SupportForward
from uq.diagnosis.discrepancy.rows import DiscrepancyRow, Shape
from uq.diagnosis.discrepancy.shapes import Coefficients, correction_shape, legendre
from uq.diagnosis.measurements.support import CONDITION_COLUMNS

DEGREES = (0, 1, 2)
PARALLEL_K_SCALE, PARALLEL_C_SCALE = 1e6, 1e3  # units of the additive parallel corrections: 1 MN/m, 1 kN s/m
ADDITIVE_SD, FACTOR_SD = 20.0, 1.0  # prior sd of a correction's coefficients: additive (in its unit), log factor
G = (Parameter("g", 0.0, (-1e4, 1e4), 1.0),)  # the per-point correction value the hooks read


def _tangential(F, motion, k_factor, c_factor):
    """The film force with its radial part times k_factor and its tangential part times c_factor."""
    r_hat, t_hat, _ = motion.frame()
    Fr = F[0] * r_hat[0] + F[1] * r_hat[1]
    Ft = F[0] * t_hat[0] + F[1] * t_hat[1]
    return tuple(k_factor * Fr * r_hat[k] + c_factor * Ft * t_hat[k] for k in (0, 1))


class ClearanceCorrection(BaseEffect):
    name, parameters = "discrepancy:clearance", G

    def clearance(self, p, c, T_f):
        return c * np.exp(p["g"])


class CageCorrection(BaseEffect):
    name, parameters = "discrepancy:cage_stiffness", G

    def cage_stiffness(self, p, K_sc, T_s):
        return K_sc * np.exp(p["g"])


class FilmKCorrection(BaseEffect):
    name, parameters = "discrepancy:film_K", G

    def film(self, p, K, C, film):
        return K * np.exp(p["g"]), C

    def film_force(self, p, F, motion):
        return _tangential(F, motion, np.exp(p["g"]), 1.0)


class FilmCCorrection(BaseEffect):
    name, parameters = "discrepancy:film_C", G

    def film(self, p, K, C, film):
        return K, C * np.exp(p["g"])

    def film_force(self, p, F, motion):
        return _tangential(F, motion, 1.0, np.exp(p["g"]))

    def film_damping(self, p, D, motion):
        return np.exp(p["g"])[..., None, None] * D


class ParallelKCorrection(BaseEffect):
    name, parameters = "discrepancy:parallel_K", G

    def parallel(self, p, T_s, omega):
        return PARALLEL_K_SCALE * p["g"], 0.0 * p["g"]


class ParallelCCorrection(BaseEffect):
    name, parameters = "discrepancy:parallel_C", G

    def parallel(self, p, T_s, omega):
        return 0.0 * p["g"], PARALLEL_C_SCALE * p["g"]


class BearingCorrection(BaseEffect):
    name, parameters = "discrepancy:bearing_stiffness", G

    def bearing_stiffness(self, p, K_b, T_s):
        return K_b * np.exp(p["g"])


class AddedMassCorrection(BaseEffect):
    name, parameters = "discrepancy:added_mass", G

    def added_mass(self, p, film):
        return 1.0 * p["g"]


@dataclass(frozen=True)
class Hook:
    """A support hook's correction: its effect, factor (exp g) or additive (g scale), the words and the unit."""

    name: str
    effect: BaseEffect
    additive: bool
    scale: float
    what: str
    unit: str

    @property
    def prior_sd(self) -> float:
        """The prior sd of each coefficient of its correction: in units of ``scale`` where additive (20 MN/m,
        20 kN s/m, 20 kg), of the log factor otherwise."""
        return ADDITIVE_SD if self.additive else FACTOR_SD


HOOK_CORRECTIONS = (
    Hook("clearance", ClearanceCorrection(), False, 1.0, "the squeeze-film clearance", "-"),
    Hook("cage_stiffness", CageCorrection(), False, 1.0, "the squirrel-cage stiffness", "-"),
    Hook("film_K", FilmKCorrection(), False, 1.0, "the film stiffness", "-"),
    Hook("film_C", FilmCCorrection(), False, 1.0, "the film damping", "-"),
    Hook("parallel_K", ParallelKCorrection(), True, PARALLEL_K_SCALE, "a stiffness in parallel with the film", "N/m"),
    Hook("parallel_C", ParallelCCorrection(), True, PARALLEL_C_SCALE, "a damping in parallel with the film", "N s/m"),
    Hook("bearing_stiffness", BearingCorrection(), False, 1.0,
         "the bearing stiffness (a compliance in series with the balls)", "-"),
    Hook("added_mass", AddedMassCorrection(), True, 1.0, "an added mass on the film", "kg"),
)
EFFECT_HOOK = {"film_K": "film", "film_C": "film", "parallel_K": "parallel", "parallel_C": "parallel"}


def physics_hook(hook: str) -> str:
    """The hook of :mod:`physics.effects.base` a correction acts through ("film_C" -> "film")."""
    return EFFECT_HOOK.get(hook, hook)


class _Corrected(SupportForward):
    """A forward model whose last 'effect' holds the coefficients of a hook correction g(x) = B c (the support's
    network, or with :class:`RigForward` before it the rig's first harmonic)."""

    def __init__(self, conditions, effects, hook: Hook, basis: np.ndarray, **kwargs):
        k = basis.shape[1]
        sd = hook.prior_sd
        self.holder = Coefficients(hook.effect.name, tuple(
            Parameter(f"c{j}", 0.0, (-10 * sd, 10 * sd), sd, scale=0.1 * sd) for j in range(k)))
        super().__init__(conditions, tuple(effects) + (self.holder,), **kwargs)
        self.hook, self.basis = hook, basis

    def effect_values(self, values: dict) -> tuple[EffectValues, ...]:
        m = self.basis.shape[0]
        out = []
        for ev in super().effect_values(values):
            if ev.effect is self.holder:
                B = len(ev.values["c0"]) // m
                g = sum(ev.values[f"c{j}"] * np.tile(self.basis[:, j], B) for j in range(self.basis.shape[1]))
                ev = EffectValues(self.hook.effect, {"g": g})
            out.append(ev)
        return tuple(out)


class CorrectedSupport(_Corrected, SupportForward):
    """The support network with a hook correction."""


class CorrectedRig(_Corrected, RigForward):
    """The rig's first harmonic with a hook correction."""



def inputs_of(conditions) -> dict[str, np.ndarray]:
    """Each operating variable mapped to [-1, 1] over the conditions (log for force and frequency)."""
    out = {}
    for name in CONDITION_COLUMNS:
        v = conditions[name].to_numpy(float)
        v = v if name == "temperature_C" else np.log(v)
        if np.ptp(v) > 0:
            out[name] = (v - 0.5 * (v.max() + v.min())) / (0.5 * np.ptp(v))
    return out


def hook_derivatives(meas, cal, effects, forward=SupportForward) -> dict[str, np.ndarray]:
    """d prediction / d g per condition (m, 2) for every hook: one batched solve at the calibrated model
    (``forward``: a factory (conditions, effects) -> forward model)."""
    fw = forward(meas.conditions, tuple(effects) + tuple(h.effect for h in HOOK_CORRECTIONS))
    n0 = len(cal.theta)
    step = np.array([0.5 if h.additive else 0.02 for h in HOOK_CORRECTIONS])
    theta = np.zeros((1 + len(step), n0 + len(step)))
    theta[:, :n0] = cal.theta
    theta[1:, n0:] = np.diag(step)
    preds = fw.predict(theta)
    return {h.name: (preds[i + 1] - preds[0]) / step[i] for i, h in enumerate(HOOK_CORRECTIONS)}


def linear_gain(r: np.ndarray, J: np.ndarray, u_hat: np.ndarray, S: np.ndarray, sd: float) -> float:
    """Expected drop of the objective when a signature S (2n, k) joins the nuisances J (2n, p) (priors on both)."""
    p, k = J.shape[1], S.shape[1]
    A = np.block([[J, S], [np.eye(p), np.zeros((p, k))], [np.zeros((k, p)), np.eye(k) / sd]])
    b = np.concatenate([r, -u_hat, np.zeros(k)])
    x = np.linalg.lstsq(A, b, rcond=None)[0]
    return float(b @ b - np.sum((b - A @ x) ** 2))


def hook_discrepancy(meas, cal, effects, J: np.ndarray, u_hat: np.ndarray, scale: float,
                     target) -> tuple[list[DiscrepancyRow], dict]:
    """The hook-level discrepancy on top of the calibrated model ``cal`` (with ``effects``), best first, and
    each hook's direction (rows,): the standardised change of the outputs per unit of its constant correction.

    ``J`` (2n, p_n): the nuisance Jacobian per prior sd, ``u_hat`` the nuisances in prior sds,
    ``scale``: the model-discrepancy variance factor that weighs the evidence; ``target``: a
    :class:`uq.diagnosis.targets.SupportTarget` or ``RigTarget`` (its forward model, its corrected forward
    model and how many hooks are refitted in full, ``hook_top``).
    """
    r = ((meas.y - cal.prediction[meas.condition]) / meas.sigma).ravel()
    D = hook_derivatives(meas, cal, effects, target.forward)
    xs = inputs_of(meas.conditions)
    screen, dirs = [], {}
    for hook in HOOK_CORRECTIONS:
        d = D[hook.name][meas.condition] / meas.sigma  # (n, 2)
        if not np.isfinite(d).all() or not np.any(d):
            continue
        dirs[hook.name] = d.ravel()
        sd = hook.prior_sd
        best = None
        for name, x in xs.items():
            for degree in DEGREES:
                B = legendre(x, degree)[meas.condition]  # (n, k)
                S = (d[:, :, None] * B[:, None, :]).reshape(-1, degree + 1)
                bic = delta_bic(linear_gain(r, J, u_hat, S, sd), degree + 1, r.size, scale)
                if np.isfinite(bic) and (best is None or bic > best[0] + 1e-9):
                    best = (bic, name, degree)
        if best is not None:  # None: no input varies over the conditions (a single one), nothing to fit
            screen.append((best[0], hook, best[1], best[2]))
    screen.sort(key=lambda s: -s[0])
    chi2_excess = max(cal.chi2 - dof(r.size, len(cal.theta)), 0.0)
    out = []
    for i, (_, hook, name, degree) in enumerate(screen[: target.hook_top]):
        degrees = sorted({degree, 2}) if i == 0 else [degree]
        fits = [_refit_hook(meas, cal, effects, hook, xs[name], d, target, scale) for d in degrees]
        bic, fit, d = max(fits, key=lambda f: f[0])
        coef, cov = fit.theta[-(d + 1):], fit.cov[-(d + 1):, -(d + 1):]
        v = meas.conditions[name].to_numpy(float)
        shape, words = correction_shape(name, v, coef, cov, hook.additive, hook.scale, hook.what, hook.unit)
        out.append(DiscrepancyRow(
            hook=hook.name, input=name, shape=shape, statement=words,
            explains=float(np.clip((cal.chi2 - fit.chi2) / chi2_excess, 0.0, 1.0)) if chi2_excess else 0.0,
            delta_bic=float(bic), degree=d, chi2_per_dof=float(fit.chi2_per_dof),
            physics_hook=physics_hook(hook.name), physical=physical(shape, hook), chi2_drop=float(cal.chi2 - fit.chi2)))
    return rank(out), dirs


def _refit_hook(meas, cal, effects, hook: Hook, x: np.ndarray, degree: int, target, scale: float):
    """(delta BIC weighed by ``scale``, calibration, degree) of the model with the hook's correction of ``degree``."""
    fw = target.corrected(meas.conditions, effects, hook, legendre(x, degree))
    fit = calibrate(meas, fw.effects, forward=fw, x0=np.r_[cal.theta, np.zeros(degree + 1)])
    return calibrated_delta_bic(cal, fit, degree + 1, scale), fit, degree


def physical(shape: Shape, hook: Hook) -> bool:
    """An element in parallel with the film cannot be negative: its shape stays above -2 sd everywhere."""
    if not hook.name.startswith("parallel"):
        return True
    y, sd = np.array(shape.y), np.array(shape.y_std)
    return bool(np.all(y >= -2.0 * sd))


def rank(entries: list[DiscrepancyRow]) -> list[DiscrepancyRow]:
    """Physical corrections first, then by the share of the chi2 excess removed, then by delta BIC."""
    return sorted(entries, key=lambda e: (not e.physical, -round(e.explains, 2), -e.delta_bic))
