"""The support network as the diagnosis's forward model: (K, C) at the test conditions for batches of parameters.

:class:`SupportForward` evaluates the support network at the distinct conditions of a
measurement set for a *batch* of parameter vectors in one call (the conditions are tiled, each
parameter set repeated over them): the finite-difference Jacobian of p parameters is one
network solve of (p + 1) x m points.

Parameters are the nuisances (clearance, cage stiffness, bearing gap, rig mass; informative
normal priors centred on the model's own values, :func:`support_nuisances`; the reference's are
:data:`DEFAULT_NUISANCES`) and the parameters of the active effects (weak priors about their
neutral values, bounds from :mod:`physics.effects`).

The rig mass enters through the identification K = Re(F/z) + m_rig w^2 [Flexible supports,
Sec. 3.3]: if the true moving mass is m while the rig assumes the model's nominal m0, the
identified stiffness is K_support + (m0 - m) w^2.
"""
from __future__ import annotations

import contextlib
from collections.abc import Iterable
from functools import lru_cache

import numpy as np
import pandas as pd

from physics.effects import Parameter
from physics.numerics.checks import OutsideValidity
from physics.rig import Rig
from physics.support import ConvergenceError, SupportModel, network
from physics.support.bearing_kinds import bearing_gap
from physics.support.reference import BEARING, CAGE_STIFFNESS_N_PER_M, CLEARANCE_M, RIG_MASS_KG, SAMPLING_RANGES
from physics.support.tolerances import NuisanceTolerances
from uq.diagnosis.calibration.parameters import ParameterisedForward
from uq.diagnosis.measurements.support import CONDITION_COLUMNS

BEARING_GAP_M = BEARING["gap"]  # fit clearance of the reference bearing [m]
REFERENCE_TOLERANCES = NuisanceTolerances()

DEFAULT_NUISANCES = (
    Parameter("clearance_m", CLEARANCE_M, (0.10e-3, 0.20e-3), 0.03 * CLEARANCE_M, "m"),  # +-4.5 um machining
    Parameter("cage_stiffness_N_per_m", CAGE_STIFFNESS_N_PER_M, (1.5e7, 3.0e7), 0.05 * CAGE_STIFFNESS_N_PER_M,
              "N/m"),  # FE model +-5 %
    Parameter("bearing_gap_m", BEARING_GAP_M, (0.0, 20e-6), 2e-6, "m"),  # fit clearance of the bearing
    Parameter("mass_kg", RIG_MASS_KG, (305.0, 318.0), 0.3, "kg"),  # weighed moving mass
)


def _relative(value: float, ref_value: float, ref_bound: float, width: float) -> float:
    """A bound at the reference's relative distance from the value, that distance times ``width`` (the prior's
    relative width over the reference's); written so that the reference's own bound comes out exactly."""
    return (value / ref_value) * (ref_bound + (ref_bound - ref_value) * (width - 1.0))


def _absolute(value: float, ref_value: float, ref_bound: float, width: float) -> float:
    """A bound at the reference's distance from the value times ``width``; the reference's comes out exactly."""
    return ref_bound + (value - ref_value) + (ref_bound - ref_value) * (width - 1.0)


def _pair(bounds: Iterable[float]) -> tuple[float, float]:
    """The two bounds ``(lower, upper)`` of a parameter, from the iterable that computes them."""
    lower, upper = bounds
    return lower, upper


def support_nuisances(model: SupportModel) -> tuple[Parameter, ...]:
    """The nuisance priors of ``model``: centred on its clearance, cage stiffness, bearing gap and moving mass,
    one sd from ``model.tolerances``, bounds as many sds away as the reference's (:data:`DEFAULT_NUISANCES`,
    which the reference model gives exactly); no gap where the bearing has no fit gap (a table or none)."""
    tol, ref = model.tolerances, {q.name: q for q in DEFAULT_NUISANCES}
    c, K, m = float(model.sfd.c), float(model.cage.K_sc), float(model.mass)
    gap = bearing_gap(model.bearing)
    w_c = tol.clearance_rel / REFERENCE_TOLERANCES.clearance_rel
    w_k = tol.cage_stiffness_rel / REFERENCE_TOLERANCES.cage_stiffness_rel
    w_m = tol.mass_kg / REFERENCE_TOLERANCES.mass_kg
    out = [
        Parameter("clearance_m", c, _pair(max(_relative(c, CLEARANCE_M, b, w_c), 0.1 * c)
                                          for b in ref["clearance_m"].bounds), tol.clearance_rel * c, "m"),
        Parameter("cage_stiffness_N_per_m", K, _pair(max(_relative(K, CAGE_STIFFNESS_N_PER_M, b, w_k), 0.1 * K)
                                                     for b in ref["cage_stiffness_N_per_m"].bounds),
                  tol.cage_stiffness_rel * K, "N/m"),
    ]
    if gap is not None:
        gap, w_g = float(gap), tol.bearing_gap_m / REFERENCE_TOLERANCES.bearing_gap_m
        lo, hi = (_absolute(gap, BEARING_GAP_M, b, w_g) for b in ref["bearing_gap_m"].bounds)
        out.append(Parameter("bearing_gap_m", gap, (lo if gap < 0 else max(lo, 0.0), hi), tol.bearing_gap_m, "m"))
    out.append(Parameter("mass_kg", m, _pair(max(_absolute(m, RIG_MASS_KG, b, w_m), 0.5 * m)
                                             for b in ref["mass_kg"].bounds), tol.mass_kg, "kg"))
    return tuple(out)


@lru_cache(maxsize=1)
def reference_model() -> SupportModel:
    """One shared reference model, so its bearing tables are built once per process."""
    return SupportModel.reference()


def solve_network(model: SupportModel, temperature_C, force_N, frequency_Hz, **params):
    """The network's converged state at arrays of conditions (the one solver call of the diagnosis)."""
    return network.solve(model, temperature_C, force_N, frequency_Hz, **params)


def check_network(temperature_C, force_N, frequency_Hz, model: SupportModel | None = None) -> None:
    """Raise :class:`physics.numerics.checks.OutsideValidity` where the network of ``model`` (default the reference)
    is invalid (e.g. eccentricity ratio >= 0.95)."""
    solve_network(model or reference_model(), temperature_C, force_N, frequency_Hz)


def design_grid(model: SupportModel | None = None) -> pd.DataFrame:
    """Conditions within the rig's range where tied candidates are told apart (:func:`uq.diagnosis.screening.steps.
    discriminating_point`): 30-100 degC, 500-3200 N, 20-320 Hz, or a configuration's own ranges
    (:func:`on_machine_ranges`)."""
    T, F, f = np.meshgrid(np.linspace(30, 100, 8), np.array([500, 1200, 2200, 3200.0]),
                          np.geomspace(20, 320, 9), indexing="ij")
    grid = pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})
    return on_machine_ranges(grid, model)


class SupportForward(ParameterisedForward):
    """Predict (K, C) at the distinct conditions of a measurement set for batches of parameters.

    Parameters
    ----------
    conditions : DataFrame (m, 3)
        temperature_C, force_N, frequency_Hz.
    effects : sequence of effects
        Active effects (their parameters follow the nuisances in the parameter vector).
    model : SupportModel
        Default the reference; held as ``support`` (the network solved) and ``model`` (what was handed: a
        :class:`uq.diagnosis.calibration.forward_rig.RigForward` puts its rig there).
    nuisances : sequence of :class:`physics.effects.Parameter`, optional
        Default :func:`support_nuisances` of the model.
    """

    def __init__(self, conditions: pd.DataFrame, effects=(), model: SupportModel | None = None, nuisances=None):
        model = model if model is not None else reference_model()
        super().__init__(support_nuisances(model) if nuisances is None else nuisances, effects)
        self.support: SupportModel = model
        self.model: SupportModel | Rig = model
        self.conditions = conditions.reset_index(drop=True)

    @property
    def nominal_mass(self) -> float:
        """The moving mass the identification assumes [kg]."""
        return float(self.support.mass)

    def predict(self, theta: np.ndarray) -> np.ndarray:
        """(B, p) or (p,) parameters -> (B, m, 2) or (m, 2) predictions [N/m, N s/m].

        A parameter set outside the model's validity (:class:`physics.numerics.checks.OutsideValidity`:
        eccentricity >= 0.95, ...) or without convergence gives NaN for that set only; any other error (a
        user's hook, a bad input, a bug) propagates.
        """
        theta = np.asarray(theta, dtype=float)
        single = theta.ndim == 1
        theta = np.atleast_2d(theta)
        try:
            out = self._predict(theta)
        except (OutsideValidity, ConvergenceError):  # some set has no answer: find which, one set at a time
            out = np.full((len(theta), len(self.conditions), 2), np.nan)
            for b in range(len(theta)):
                with contextlib.suppress(OutsideValidity, ConvergenceError):  # NaN: outside the model
                    out[b] = self._predict(theta[b : b + 1])[0]
        return out[0] if single else out

    def tiled(self, theta: np.ndarray) -> tuple[dict, dict]:
        """The conditions tiled over the B parameter sets and each parameter repeated over the m conditions."""
        B, m = len(theta), len(self.conditions)
        cond = {k: np.tile(self.conditions[k].to_numpy(float), B) for k in CONDITION_COLUMNS}
        return cond, {name: np.repeat(theta[:, i], m) for i, name in enumerate(self.names)}

    def _predict(self, theta: np.ndarray) -> np.ndarray:
        cond, values = self.tiled(theta)
        model = self.support.with_(effects=self.effect_values(values)) if self.effects else self.support
        kwargs = {q.name: values[q.name] for q in self.nuisances if q.name != "mass_kg"}
        with np.errstate(invalid="ignore"):  # trial parameters may make K < 0 (natural frequency NaN, unused)
            state = solve_network(model, cond["temperature_C"], cond["force_N"], cond["frequency_Hz"], **kwargs)
        K = state.stiffness_N_per_m
        if "mass_kg" in values:
            K = K + (self.nominal_mass - values["mass_kg"]) * (2.0 * np.pi * cond["frequency_Hz"]) ** 2
        return np.stack([K, state.damping_Ns_per_m], axis=-1).reshape(len(theta), len(self.conditions), 2)


def on_machine_ranges(conditions: pd.DataFrame, model: SupportModel | None) -> pd.DataFrame:
    """The reference's test conditions carried onto a configuration's own ``[ranges]``.

    A test matrix laid out for the paper's rig (30-100 degC, 500-3200 N, 20-320 Hz) asks a light
    damper test article for forces it cannot carry. Each operating coordinate whose range the
    configuration sets otherwise is mapped from the reference's range onto the machine's: the
    temperature linearly, force and frequency in their logarithms (the matrices space them so);
    the matrix keeps its shape, so what separates the effects on the reference separates them
    on the machine. A model without its own ranges, or with the reference's, keeps the conditions
    exactly.
    """
    ranges = getattr(model, "sampling_ranges", None)
    if ranges is None:
        return conditions
    ranges = dict(ranges)
    out = conditions.copy()
    for name in CONDITION_COLUMNS:
        if name not in ranges or tuple(ranges[name]) == tuple(SAMPLING_RANGES[name]):
            continue
        (lo, hi), (a, b) = SAMPLING_RANGES[name], ranges[name]
        x = out[name].to_numpy(dtype=float)
        if name == "temperature_C":
            out[name] = a + (x - lo) * (b - a) / (hi - lo)
        else:
            share = (np.log(x) - np.log(lo)) / (np.log(hi) - np.log(lo))
            out[name] = np.exp(np.log(a) + share * (np.log(b) - np.log(a)))
    return out
