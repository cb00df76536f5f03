"""Synthetic measurements with effects hidden in the physics: the demos and the tier-3 tests of the diagnosis.

- :func:`hidden_effect_measurements`: the support network with hidden effects, over
  :func:`hidden_effect_matrix`, with relative Gaussian noise and repeats;
- :func:`rig_measurements`: the virtual rig in the time domain with hidden effects, its signals
  passed through a sensor chain with repeats and identified [Flexible supports, Sec. 3.3], over
  :func:`rig_test_matrix`;
- :func:`drivetrain_measurements`: tracked modal frequencies of the drivetrain with hidden effects;
- :data:`DISTORTIONS`: two changes of the support's outputs outside the catalogue.

Hidden effects are given as :class:`physics.effects.EffectValues` (or a mapping
``{name: {parameter: value}}`` of catalogue names); missing parameters are neutral. Every
generator takes ``seed`` (int, Generator or None).
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from physics.effects import catalogue, effect_values
from physics.numerics.checks import InputError
from physics.rig import simulate
from physics.rig.identification import identify
from physics.rig.sensors import Sensors, measure
from uq.diagnosis.calibration.forward_drivetrain import DrivetrainForward
from uq.diagnosis.calibration.forward_rig import reference_rig
from uq.diagnosis.calibration.forward_support import SupportForward, on_machine_ranges
from uq.diagnosis.measurements.support import CONDITION_COLUMNS, OUTPUT_COLUMNS

# magnitudes of the hidden-effect demo: clear effects, each a few tens of smallest detectable sizes
DEMO_MAGNITUDES = {
    "end_seals": {"seal_fraction": 3e-3},
    "oring_support": {"K_o": 3e6, "K_q": 7.8e5},
    "interface_compliance": {"compliance": 5e-9},
    "thermal_clearance": {"expansion": 1.5e-3},
    "fluid_inertia": {"inertia_factor": 2.0},
    "full_film": {"film_blend": 0.3},
    "cage_softening": {"softening": 3e-4},
}


def rising_damping(conditions: pd.DataFrame, y: np.ndarray) -> np.ndarray:
    """Damping growing with frequency, +15 % per 100 Hz (outside the catalogue); y (m, 2) [N/m, N s/m]."""
    return y * np.stack([np.ones(len(conditions)), 1.0 + 0.15 * conditions["frequency_Hz"] / 100.0], 1)


def force_squared(conditions: pd.DataFrame, y: np.ndarray) -> np.ndarray:
    """A stiffness offset growing as the square of the force, 3e5 N/m at 1 kN (outside the catalogue)."""
    return y + np.stack([3e5 * (conditions["force_N"] / 1000.0) ** 2, 0 * conditions["force_N"]], 1)


DISTORTIONS = {"rising_damping": rising_damping, "force_squared": force_squared}

# the test matrix of the hidden-effect studies (docstring of hidden_effect_matrix)
PAPER_CONDITIONS = [(T, 1200.0, 40.0) for T in (30.0, 50.0, 65.0, 80.0, 100.0)] + [
    (30.0, F, 40.0) for F in (2200.0, 3200.0)
]
SWEEP_FREQUENCIES = (20.0, 40.0, 80.0, 160.0, 320.0)
SWEEP_CONDITIONS = ((30.0, 1200.0), (30.0, 3200.0), (80.0, 1200.0), (80.0, 3200.0))


def demo_values(effect) -> dict:
    """The demo magnitude of an effect: :data:`DEMO_MAGNITUDES`, else three typical sizes of each parameter."""
    return DEMO_MAGNITUDES.get(effect.name, {q.name: 3 * q.typical for q in effect.parameters})


def hidden_effect_matrix() -> pd.DataFrame:
    """Conditions of the hidden-effect studies (24 distinct).

    The matrix of [Flexible supports, Sec. 3] (30, 50, 65, 80, 100 degC at 1200 N, 40 Hz; 1200,
    2200, 3200 N at 30 degC, 40 Hz) plus frequency sweeps 20, 40, 80, 160, 320 Hz at 30 and
    80 degC and at 1200 and 3200 N: the sweeps separate what grows with frequency (fluid
    inertia, rig mass) from what does not (cage stiffness), the two forces separate the bearing
    from the film, and the two temperatures the viscous from the thermal effects. Eccentricity
    stays below 0.8.
    """
    rows = list(PAPER_CONDITIONS)
    for T, F in SWEEP_CONDITIONS:
        rows += [(T, F, f) for f in SWEEP_FREQUENCIES]
    unique = list(dict.fromkeys(rows))
    return pd.DataFrame(unique, columns=list(CONDITION_COLUMNS))


def synthetic_measurements(
    truth: np.ndarray,
    conditions: pd.DataFrame,
    repeats: int = 5,
    noise: tuple[float, float] = (0.01, 0.02),
    seed: int | np.random.Generator | None = None,
) -> pd.DataFrame:
    """Noisy repeats of true (K, C) at ``conditions``: a measurement frame.

    truth : (m, 2) true stiffness [N/m] and damping [N s/m] at the m conditions.
    noise : relative one-sigma Gaussian noise on K and C.
    """
    rng = np.random.default_rng(seed)
    truth = np.asarray(truth, dtype=float)
    idx = np.repeat(np.arange(len(conditions)), repeats)
    y = truth[idx] * (1.0 + np.array(noise) * rng.standard_normal((len(idx), 2)))
    out = conditions.iloc[idx].reset_index(drop=True).copy()
    out["repeat"] = np.tile(np.arange(1, repeats + 1), len(conditions))
    out[list(OUTPUT_COLUMNS)] = y
    return out


def hidden_effect_measurements(
    hidden,
    conditions: pd.DataFrame | None = None,
    repeats: int = 5,
    noise: tuple[float, float] = (0.01, 0.02),
    seed=None,
    distortion=None,
    nuisances: dict | None = None,
    model=None,
) -> pd.DataFrame:
    """Measurements made by the network model with effects hidden in it.

    Parameters
    ----------
    hidden : sequence of EffectValues, or {catalogue name: {parameter: value}}
        The hidden effects (empty: null data from the baseline); missing parameters neutral.
    conditions : DataFrame, optional
        Default :func:`hidden_effect_matrix` (24 conditions), carried onto the model's own ``[ranges]``
        where its configuration sets them (:func:`uq.diagnosis.calibration.forward_support.on_machine_ranges`).
    repeats, noise
        Repeats per condition; relative one-sigma noise on K and C (1 %, 2 %).
    seed : int, Generator or None
    distortion : callable (conditions DataFrame, truth (m, 2)) -> (m, 2), optional
        A change of the outputs outside the catalogue (e.g. damping rising with frequency).
    nuisances : {name: value}, optional
        True nuisance values of the data (clearance_m, cage_stiffness_N_per_m, bearing_gap_m,
        mass_kg); the others at their nominal values (the priors' means).
    model : SupportModel, optional
        The machine that makes the data (default the reference).

    The frame has the ``repeat`` column.
    """
    hidden = effect_values(hidden, catalogue("support"))
    conditions = on_machine_ranges(hidden_effect_matrix(), model) if conditions is None else conditions
    fw = SupportForward(conditions, [h.effect for h in hidden], model=model)
    values = [h.values.get(q.name, q.neutral) for h in hidden for q in h.effect.parameters]
    nuisances = nuisances or {}
    unknown = set(nuisances) - {q.name for q in fw.nuisances}
    if unknown:
        raise InputError(f"unknown nuisances {sorted(unknown)}; known: {[q.name for q in fw.nuisances]}")
    theta = np.r_[[nuisances.get(q.name, q.neutral) for q in fw.nuisances], values]
    truth = fw.predict(theta)
    if not np.isfinite(truth).all():
        shown = {h.effect.name: dict(h.values) for h in hidden}
        raise InputError(f"the hidden effects {shown} make the network invalid at some test condition")
    if distortion is not None:
        truth = np.asarray(distortion(fw.conditions, truth), dtype=float)
    return synthetic_measurements(truth, fw.conditions, repeats=repeats, noise=noise, seed=seed)


def rig_test_matrix() -> pd.DataFrame:
    """27 conditions: 30, 55, 80 degC x 500, 1200, 2200 N x 15, 20, 30 Hz (below the 40 Hz resonance).

    Conditions where the rig's response is a unique, smooth first harmonic: temperatures
    separate the viscous from the thermal effects, forces the bearing from the film,
    frequencies what grows with frequency (inertia, damping forces) from what does not. The
    journal orbit stays at eps 0.18-0.74, the bearing orbit above 1.6 times the balls' contact
    onset; the response is a unique branch (no jump) at every condition.
    """
    T, F, f = np.meshgrid([30.0, 55.0, 80.0], [500.0, 1200.0, 2200.0], [15.0, 20.0, 30.0], indexing="ij")
    return pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})


def rig_measurements(hidden, conditions: pd.DataFrame | None = None, repeats: int = 5, sensors=None,
                     duration_s: float = 0.4, settle_s: float = 0.2, seed=None, progress: bool = False,
                     rig=None) -> pd.DataFrame:
    """Identified K, C from time-domain runs of the virtual rig with effects hidden in its physics.

    Parameters
    ----------
    hidden : sequence of EffectValues, or {catalogue name: {parameter: value}}
        Effects acting inside the rig (empty: the baseline rig).
    conditions : DataFrame, optional
        Default :func:`rig_test_matrix`.
    repeats : int
        Tests per condition: each passes the run's signals through the sensor chain with its own
        noise, gain errors (1 % linearity [Flexible supports, Sec. 3], drawn per test) and lag
        calibration.
    sensors : physics.rig.sensors.Sensors, optional
        Default ``Sensors.seed_rig()``.
    duration_s, settle_s : float
        Record length after the discarded start-up, and the start-up [s].
    seed : int, Generator or None (the sensor chain).
    progress : bool
        Show a progress bar of the time integration.
    rig : Rig, optional
        The rig that makes the data (default the reference); identified with its support's mass.

    Returns
    -------
    DataFrame
        The measurement columns of docs/measurements.md and ``repeat``, one row per test.
    """
    rng = np.random.default_rng(seed)
    conditions = rig_test_matrix() if conditions is None else conditions.reset_index(drop=True)
    sensors = Sensors.seed_rig() if sensors is None else sensors
    rig = (reference_rig() if rig is None else rig).with_(effects=effect_values(hidden, catalogue("rig")),
                                                         settle_s=settle_s)
    cond = {k: conditions[k].to_numpy(float) for k in CONDITION_COLUMNS}
    record = simulate(rig, cond, duration_s, progress=progress)
    frames = []
    for r in range(repeats):  # a handful of sensor passes; each is vectorised over the conditions
        meas = measure(sensors, record.time_s, record.force_N, record.disp_m, record.velocity_m_per_s,
                       cond["frequency_Hz"], rng)
        ident = identify(meas.force_N, meas.disp_m, record.sample_rate_Hz, cond["frequency_Hz"], rig.support.mass,
                         meas.phase_lag_rad)
        frame = conditions[list(CONDITION_COLUMNS)].copy()
        frame["repeat"] = r + 1
        frame[OUTPUT_COLUMNS[0]] = ident.stiffness_N_per_m[:, 0]
        frame[OUTPUT_COLUMNS[1]] = ident.damping_Ns_per_m[:, 0]
        frames.append(frame)
    return pd.concat(frames, ignore_index=True).sort_values(list(CONDITION_COLUMNS) + ["repeat"],
                                                            kind="stable").reset_index(drop=True)


def drivetrain_measurements(hidden=None, torques=None, n_modes: int = 6, noise: float = 0.002,
                            repeats: int = 3, seed=0, model=None) -> pd.DataFrame:
    """Synthetic modal data: the drivetrain with ``hidden`` effects (EffectValues or {name: {param: value}}),
    tracked frequencies of the first ``n_modes`` modes times (1 + noise N(0, 1)), ``repeats`` per point;
    ``model``: the DrivetrainModel that makes them (default the reference)."""
    rng = np.random.default_rng(seed)
    torques = np.geomspace(2.0, 100.0, 10) if torques is None else np.asarray(torques, float)
    hidden = effect_values(hidden or (), catalogue("drivetrain"))
    fw = DrivetrainForward(torques, n_modes, [h.effect for h in hidden], model=model)
    theta = np.r_[fw.mean[: len(fw.nuisances)],
                  [h.values.get(q.name, q.neutral) for h in hidden for q in h.effect.parameters]]
    f = fw.predict(theta)[0]  # (m, n_modes)
    T, mode, rep = np.meshgrid(fw.torques, np.arange(n_modes), np.arange(repeats), indexing="ij")
    y = f[:, :, None] * (1.0 + noise * rng.standard_normal(T.shape))
    return pd.DataFrame({"torque_Nm": T.ravel(), "mode": mode.ravel(), "repeat": rep.ravel(),
                         "frequency_Hz": y.ravel()})
