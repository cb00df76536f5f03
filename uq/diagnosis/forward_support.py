"""The support network as the diagnosis's forward model: (K, C) at the test conditions for batches of parameters.

:class:`SupportForward` evaluates the support network at the distinct conditions of a
measurement set for a *batch* of parameter vectors in one call (the conditions are tiled, each
parameter set repeated over them): the finite-difference Jacobian of p parameters is one
network solve of (p + 1) x m points.

Parameters are the nuisances (clearance, cage stiffness, bearing gap, rig mass; informative
normal priors, :data:`DEFAULT_NUISANCES`) and the parameters of the active effects (weak priors
about their neutral values, bounds from :mod:`physics.effects`).

The rig mass enters through the identification K = Re(F/z) + m_rig w^2 [Flexible supports,
Sec. 3.3]: if the true moving mass is m while the rig assumes the nominal m0, the identified
stiffness is K_support + (m0 - m) w^2.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from physics.effects import Parameter
from physics.effects.hooks import EffectError
from physics.support import ConvergenceError, SupportModel, network
from physics.support.reference import BEARING, CAGE_STIFFNESS_N_PER_M, CLEARANCE_M, RIG_MASS_KG
from uq.diagnosis.measurements import CONDITION_COLUMNS
from uq.diagnosis.parameters import ParameterisedForward

BEARING_GAP_M = BEARING["gap"]  # fit clearance of the reference bearing [m]

DEFAULT_NUISANCES = (
    Parameter("clearance_m", CLEARANCE_M, (0.10e-3, 0.20e-3), 0.03 * CLEARANCE_M, "m"),  # +-4.5 um machining
    Parameter("cage_stiffness_N_per_m", CAGE_STIFFNESS_N_PER_M, (1.5e7, 3.0e7), 0.05 * CAGE_STIFFNESS_N_PER_M,
              "N/m"),  # FE model +-5 %
    Parameter("bearing_gap_m", BEARING_GAP_M, (0.0, 20e-6), 2e-6, "m"),  # fit clearance of the bearing
    Parameter("mass_kg", RIG_MASS_KG, (305.0, 318.0), 0.3, "kg"),  # weighed moving mass
)


@lru_cache(maxsize=1)
def reference_model() -> SupportModel:
    """One shared reference model, so its bearing tables are built once per process."""
    return SupportModel.reference()


def solve_network(model: SupportModel, temperature_C, force_N, frequency_Hz, **params):
    """The network's converged state at arrays of conditions (the one solver call of the diagnosis)."""
    return network.solve(model, temperature_C, force_N, frequency_Hz, **params)


def check_network(temperature_C, force_N, frequency_Hz) -> None:
    """Raise ValueError where the reference network is invalid (e.g. eccentricity ratio >= 0.95)."""
    solve_network(reference_model(), temperature_C, force_N, frequency_Hz)


class SupportForward(ParameterisedForward):
    """Predict (K, C) at the distinct conditions of a measurement set for batches of parameters.

    Parameters
    ----------
    conditions : DataFrame (m, 3)
        temperature_C, force_N, frequency_Hz.
    effects : sequence of effects
        Active effects (their parameters follow the nuisances in the parameter vector).
    model : SupportModel
    nuisances : sequence of :class:`physics.effects.Parameter`
    """

    def __init__(self, conditions: pd.DataFrame, effects=(), model: SupportModel | None = None,
                 nuisances=DEFAULT_NUISANCES):
        super().__init__(nuisances, effects)
        self.model = model if model is not None else reference_model()
        self.conditions = conditions.reset_index(drop=True)

    def predict(self, theta: np.ndarray) -> np.ndarray:
        """(B, p) or (p,) parameters -> (B, m, 2) or (m, 2) predictions [N/m, N s/m].

        A parameter set at which the model is invalid (eccentricity >= 0.95, no convergence)
        gives NaN for that set only.
        """
        theta = np.asarray(theta, dtype=float)
        single = theta.ndim == 1
        theta = np.atleast_2d(theta)
        try:
            out = self._predict(theta)
        except EffectError:  # a user's hook misbehaved: no parameter set can mend that
            raise
        except (ValueError, ConvergenceError):
            out = np.full((len(theta), len(self.conditions), 2), np.nan)
            for b in range(len(theta)):
                try:
                    out[b] = self._predict(theta[b : b + 1])[0]
                except EffectError:
                    raise
                except (ValueError, ConvergenceError):
                    pass
        return out[0] if single else out

    def tiled(self, theta: np.ndarray) -> tuple[dict, dict]:
        """The conditions tiled over the B parameter sets and each parameter repeated over the m conditions."""
        B, m = len(theta), len(self.conditions)
        cond = {k: np.tile(self.conditions[k].to_numpy(float), B) for k in CONDITION_COLUMNS}
        return cond, {name: np.repeat(theta[:, i], m) for i, name in enumerate(self.names)}

    def _predict(self, theta: np.ndarray) -> np.ndarray:
        cond, values = self.tiled(theta)
        model = self.model.with_(effects=self.effect_values(values)) if self.effects else self.model
        kwargs = {q.name: values[q.name] for q in self.nuisances if q.name != "mass_kg"}
        with np.errstate(invalid="ignore"):  # trial parameters may make K < 0 (natural frequency NaN, unused)
            state = solve_network(model, cond["temperature_C"], cond["force_N"], cond["frequency_Hz"], **kwargs)
        K = state.stiffness_N_per_m
        if "mass_kg" in values:
            K = K + (RIG_MASS_KG - values["mass_kg"]) * (2.0 * np.pi * cond["frequency_Hz"]) ** 2
        return np.stack([K, state.damping_Ns_per_m], axis=-1).reshape(len(theta), len(self.conditions), 2)
