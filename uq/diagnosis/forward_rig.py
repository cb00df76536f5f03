"""Diagnosis of data measured on the (virtual) rig: its first-harmonic model as the baseline.

On the rig the shakers control the force on the *shaft*; near the 40 Hz resonance the shaft
mass amplifies the orbit, so the support carries several times the shaker force and the
force-controlled network model (force_N = the support's force) does not describe the test.
The honest baseline for data identified on the rig at a given shaker force is the rig's own
first-harmonic balance (:func:`physics.rig.simulation.harmonic_balance`): the same component physics and
the same effects as the network model (the network hooks themselves), assembled as on the
rig (shaft mass m, journal mass, the force balance with the full complex impedance). It
matches the time-domain rig, identified as on the real rig, to a few 1e-4 (tests).

- :class:`RigForward`: the :class:`uq.diagnosis.calibration.SupportForward` interface with the harmonic
  balance as the model; the nuisances as there (clearance, cage stiffness, bearing gap, the
  true moving mass, which enters the dynamics while the identification assumes the nominal
  ``RIG_MASS``); ``diagnose(..., model="rig")`` uses it.
- :func:`rig_measurements`: measurements made by the virtual rig in the time domain with
  hidden effects, passed through a sensor chain with repeats and identified (seed Sec. 3.3).
- :func:`rig_test_matrix`: conditions where the rig's response is a unique, smooth first
  harmonic (below resonance, journal orbit eps <= 0.75, the bearing orbit above the balls'
  contact onset).
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from uq.diagnosis.calibration import DEFAULT_NUISANCES, RIG_MASS, SupportForward
from uq.diagnosis.measurements import CONDITION_COLUMNS, OUTPUT_COLUMNS


N_GRID = 40  # bracketing grid of the harmonic balance: the root is unique on the rig's test matrix (4x faster)


@lru_cache(maxsize=1)
def reference_rig():
    """One shared virtual rig (its bearing tables are built once)."""
    from physics.rig import Rig

    return Rig()


class RigForward(SupportForward):
    """(K, C) identified on the rig, predicted by its harmonic balance, for batches of parameters.

    Same constructor and interface as :class:`uq.diagnosis.calibration.SupportForward` (``model`` is a
    :class:`physics.rig.simulation.Rig`, default the reference rig). A parameter set whose orbit would
    reach the housing (no root of the harmonic balance) gives NaN.
    """

    def __init__(self, conditions: pd.DataFrame, effects=(), model=None, nuisances=DEFAULT_NUISANCES):
        super().__init__(conditions, effects, model=None, nuisances=nuisances)
        self.model = model if model is not None else reference_rig()

    def _predict(self, theta: np.ndarray) -> np.ndarray:
        from physics.rig import harmonic_balance

        B, m = len(theta), len(self.conditions)
        cond = {k: np.tile(self.conditions[k].to_numpy(float), B) for k in CONDITION_COLUMNS}
        values = {p.name: np.repeat(theta[:, i], m) for i, p in enumerate(self.info)}
        spec = tuple((e, {q.name: values[f"{e.name}.{q.name}"] for q in e.parameters}) for e in self.effects)
        rig = self.model.with_(effects=spec) if spec else self.model
        cond.update({q.name: values[q.name] for q in self.nuisances})
        hb = harmonic_balance(rig, cond, n_grid=N_GRID)
        omega = 2.0 * np.pi * cond["frequency_Hz"]
        Z = cond["force_N"] / hb.shaft_phasor  # F / z of the shaft, as identified
        K = np.where(hb.converged, Z.real + RIG_MASS * omega**2, np.nan)
        C = np.where(hb.converged, Z.imag / omega, np.nan)
        return np.stack([K, C], axis=-1).reshape(B, m, 2)


class RigValidity:
    """``check_validity`` adapter: ``solve(T, F, f)`` raises ValueError where the rig has no steady orbit."""

    def solve(self, temperature_C, force_N, frequency_Hz):
        from physics.rig import harmonic_balance

        hb = harmonic_balance(reference_rig(), dict(temperature_C=temperature_C, force_N=force_N,
                                                    frequency_Hz=frequency_Hz))
        if not hb.converged.all():
            raise ValueError("the rig's journal orbit reaches the housing (no first-harmonic steady state)")
        return hb


def rig_test_matrix() -> pd.DataFrame:
    """27 conditions: 30, 55, 80 degC x 500, 1200, 2200 N x 15, 20, 30 Hz (below the 40 Hz resonance).

    Temperatures separate the viscous from the thermal effects, forces the bearing from the
    film, frequencies what grows with frequency (inertia, damping forces) from what does not.
    The journal orbit stays at eps 0.18-0.74, the bearing orbit above 1.6 times the balls'
    contact onset; the response is a unique branch (no jump) at every condition.
    """
    T, F, f = np.meshgrid([30.0, 55.0, 80.0], [500.0, 1200.0, 2200.0], [15.0, 20.0, 30.0], indexing="ij")
    return pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})


def rig_measurements(hidden: dict, conditions: pd.DataFrame | None = None, repeats: int = 5, sensors=None,
                     duration_s: float = 0.4, settle_s: float = 0.2, rng=None, progress: bool = False) -> pd.DataFrame:
    """Identified K, C from time-domain runs of the virtual rig with effects hidden in its physics.

    Parameters
    ----------
    hidden : {effect name: {parameter: value}}
        Effects acting inside the rig (empty: the baseline rig).
    conditions : DataFrame, optional
        Default :func:`rig_test_matrix`.
    repeats : int
        Tests per condition: each passes the run's signals through the sensor chain with its own
        noise, gain errors (the seed's 1 % linearity, drawn per test) and lag calibration.
    sensors : physics.rig.sensors.Sensors, optional
        Default ``Sensors.seed_rig()``.
    duration_s, settle_s : float
        Record length after the discarded start-up, and the start-up [s].
    rng : seed or Generator of the sensor chain.

    Returns
    -------
    DataFrame
        The measurement columns of ``reference/measurements.md`` and ``repeat``, one row per test.
    """
    from physics.rig.identification import identify
    from physics.rig import simulate
    from physics.rig.sensors import Sensors, measure

    rng = np.random.default_rng(rng)
    conditions = rig_test_matrix() if conditions is None else conditions.reset_index(drop=True)
    sensors = Sensors.seed_rig() if sensors is None else sensors
    rig = reference_rig().with_(effects=tuple(hidden.items()), settle_s=settle_s)
    cond = {k: conditions[k].to_numpy(float) for k in CONDITION_COLUMNS}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(round(duration_s * rig.sample_rate_Hz)), desc="rig", unit="sample")
    record = simulate(rig, cond, duration_s, progress=None if bar is None else bar.update)
    if bar is not None:
        bar.close()
    frames = []
    for r in range(repeats):  # a handful of sensor passes; each is vectorised over the conditions
        meas = measure(sensors, record.time_s, record.force_N, record.disp_m, record.velocity_m_per_s,
                       cond["frequency_Hz"], rng)
        ident = identify(meas.force_N, meas.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], RIG_MASS,
                         meas.phase_lag_rad)
        frame = conditions[list(CONDITION_COLUMNS)].copy()
        frame["repeat"] = r + 1
        frame[OUTPUT_COLUMNS[0]] = ident.stiffness_N_per_m[:, 0]
        frame[OUTPUT_COLUMNS[1]] = ident.damping_Ns_per_m[:, 0]
        frames.append(frame)
    return pd.concat(frames, ignore_index=True).sort_values(list(CONDITION_COLUMNS) + ["repeat"],
                                                            kind="stable").reset_index(drop=True)


__all__ = ["RigForward", "RigValidity", "reference_rig", "rig_measurements", "rig_test_matrix"]
