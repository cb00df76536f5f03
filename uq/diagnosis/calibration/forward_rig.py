"""The (virtual) rig's first-harmonic model as the diagnosis's forward model.

On the rig the shakers control the force on the *shaft*; near the 40 Hz resonance the shaft
mass amplifies the orbit, so the support carries several times the shaker force and the
force-controlled network model (force_N = the support's force) does not describe the test.
The honest baseline for data identified on the rig at a given shaker force is the rig's own
first-harmonic balance (:func:`physics.rig.harmonic_balance`): the same component physics and
the same effects as the network model (the network hooks themselves), assembled as on the
rig (shaft mass m, journal mass, the force balance with the full complex impedance). It
matches the time-domain rig, identified as on the real rig, to a few 1e-4 (tests).

:class:`RigForward` has the :class:`uq.diagnosis.calibration.forward_support.SupportForward` interface
with the harmonic balance as the model; the nuisances as there (clearance, cage stiffness,
bearing gap, the true moving mass, which enters the dynamics while the identification assumes
the support's nominal mass), centred on the rig's support (:func:`uq.diagnosis.calibration.forward_support.
support_nuisances`); ``diagnose(..., model="rig")`` or ``model=Rig(...)`` uses it. The rig's data are made
by :func:`uq.diagnosis.synthetic.rig_measurements`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from physics.numerics.checks import OutsideValidity
from physics.rig import Rig, harmonic_balance
from uq.diagnosis.calibration.forward_support import SupportForward, support_nuisances

N_GRID = 40  # bracketing grid of the harmonic balance: the root is unique on the rig's test matrix (4x faster)


@lru_cache(maxsize=1)
def reference_rig() -> Rig:
    """One shared virtual rig (its bearing tables are built once)."""
    return Rig()


class RigForward(SupportForward):
    """(K, C) identified on the rig, predicted by its harmonic balance, for batches of parameters.

    Same constructor and interface as :class:`uq.diagnosis.calibration.forward_support.SupportForward`
    (``model`` is a :class:`physics.rig.Rig`, default the reference rig). A parameter set whose
    orbit would reach the housing (no root of the harmonic balance) gives NaN.
    """

    def __init__(self, conditions: pd.DataFrame, effects=(), model: Rig | None = None, nuisances=None):
        rig = model if model is not None else reference_rig()
        super().__init__(conditions, effects, model=rig.support,
                         nuisances=support_nuisances(rig.support) if nuisances is None else nuisances)
        self.model: Rig = rig

    @property
    def nominal_mass(self) -> float:
        return float(self.model.support.mass)

    def _predict(self, theta: np.ndarray) -> np.ndarray:
        cond, values = self.tiled(theta)
        rig = self.model.with_(effects=self.effect_values(values)) if self.effects else self.model
        cond.update({q.name: values[q.name] for q in self.nuisances})
        hb = harmonic_balance(rig, cond, n_grid=N_GRID)
        omega = 2.0 * np.pi * cond["frequency_Hz"]
        Z = cond["force_N"] / hb.shaft_phasor  # F / z of the shaft, as identified
        K = np.where(hb.converged, Z.real + self.nominal_mass * omega**2, np.nan)
        C = np.where(hb.converged, Z.imag / omega, np.nan)
        return np.stack([K, C], axis=-1).reshape(len(theta), len(self.conditions), 2)


def check_rig(temperature_C, force_N, frequency_Hz, rig: Rig | None = None) -> None:
    """Raise :class:`physics.numerics.checks.OutsideValidity` where the rig (default the reference) has no steady
    first-harmonic orbit."""
    hb = harmonic_balance(rig or reference_rig(), dict(temperature_C=temperature_C, force_N=force_N,
                                                       frequency_Hz=frequency_Hz))
    if not hb.converged.all():
        raise OutsideValidity("the rig's journal orbit reaches the housing (no first-harmonic steady state)")


def design_grid() -> pd.DataFrame:
    """Shaker-force tests on the rig below its resonance where tied candidates are told apart
    (:func:`uq.diagnosis.synthetic.rig_test_matrix`'s range): 30-80 degC, 500-2200 N, 15-30 Hz."""
    T, F, f = np.meshgrid(np.linspace(30, 80, 6), np.array([500, 1200, 2200.0]),
                          np.linspace(15, 30, 4), indexing="ij")
    return pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})
