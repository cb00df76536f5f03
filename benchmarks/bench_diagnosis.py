"""Wall time of a whole diagnosis with the hook-level discrepancy: 150 support rows, 120 drivetrain rows, 81 rig rows.

    OMP_NUM_THREADS=1 PYTHONPATH=$PWD python benchmarks/bench_diagnosis.py [support] [drivetrain] [rig] [user]

Goals: 150 support rows (30 conditions x 5 repeats, the whole catalogue) under 60 s, 120
drivetrain rows (10 torques x 6 modes x 2 repeats) under 120 s, on this machine's 2 cores. Measured in
the same run: the same diagnosis without the hook-level discrepancy (``discrepancy=False``, the
method as it was before it) and one MAP calibration of the baseline (the unit of work it repeats).
The rig: a null diagnosis of 81 rows (the 27 conditions of ``rig_test_matrix`` x 3 repeats, 1 % / 2 %
noise on the rig's harmonic balance at the nominal nuisances); a further goal is 100
of them in under 30 min of one core (18 s each).

``user``: the same diagnosis on a user's machine (``tests/uq/diagnosis/machines.py``: a support that
differs from the reference in every component, a drive unit with a larger chainring and a softer
housing) beside the reference's, measured side by side (alternated, best of ``REPEATS``); the goal is
a ratio within 1.5.
"""
import sys
import time

import numpy as np
import pandas as pd

from uq.diagnosis import diagnose
from uq.diagnosis.calibration.fit import calibrate, calibrate_modal
from uq.diagnosis.calibration.forward_rig import RigForward
from uq.diagnosis.measurements.modal import validate_modal
from uq.diagnosis.measurements.support import validate_measurements
from uq.diagnosis.synthetic import (
    DEMO_MAGNITUDES,
    drivetrain_measurements,
    hidden_effect_matrix,
    hidden_effect_measurements,
    rig_test_matrix,
)


def conditions_150() -> pd.DataFrame:
    extra = [(100.0, 2200.0, f) for f in (20.0, 40.0, 80.0, 160.0, 320.0)] + [(50.0, 2200.0, 40.0)]
    extra = pd.DataFrame(extra, columns=["temperature_C", "force_N", "frequency_Hz"])
    return pd.concat([hidden_effect_matrix(), extra], ignore_index=True)


def rig_null_81(seed: int = 0) -> pd.DataFrame:
    """The rig's first harmonic at the nominal nuisances, 3 repeats, 1 % (K) and 2 % (C) relative noise."""
    cond = rig_test_matrix()
    fw = RigForward(cond)
    truth = fw.predict(fw.mean)
    idx = np.repeat(np.arange(len(cond)), 3)
    y = truth[idx] * (1.0 + np.array([0.01, 0.02]) * np.random.default_rng(seed).standard_normal((idx.size, 2)))
    out = cond.iloc[idx].reset_index(drop=True)
    out["stiffness_N_per_m"], out["damping_Ns_per_m"] = y[:, 0], y[:, 1]
    return out


def timed(fn):
    t = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t


def support() -> None:
    meas = validate_measurements(hidden_effect_measurements(
        {"end_seals": DEMO_MAGNITUDES["end_seals"]}, conditions=conditions_150(), seed=0))
    calibrate(meas)  # build the bearing tables once (not part of any timing)
    _, t_cal = timed(lambda: calibrate(meas))
    _, t_old = timed(lambda: diagnose(meas, discrepancy=False))
    d, t_new = timed(lambda: diagnose(meas))
    print(f"support: {meas.n} rows; baseline calibration {t_cal:.2f} s; diagnosis without the discrepancy "
          f"{t_old:.1f} s; with it {t_new:.1f} s (goal < 60 s), ratio {t_new / t_old:.2f}; verdict {d.verdict}, "
          f"selected {list(d.selected)}, top hook {d.discrepancy[0].hook if d.discrepancy else None}")


def drivetrain() -> None:
    modal = validate_modal(drivetrain_measurements({"clutch_lash": {"lash_torque_Nm": 20.0}},
                                                   torques=np.geomspace(2.0, 100.0, 10), repeats=2, seed=0))
    _, t_cal = timed(lambda: calibrate_modal(modal))
    _, t_old = timed(lambda: diagnose(modal, model="drivetrain", discrepancy=False))
    d, t_new = timed(lambda: diagnose(modal, model="drivetrain"))
    print(f"drivetrain: {modal.n} rows; baseline calibration {t_cal:.2f} s; diagnosis without the discrepancy "
          f"{t_old:.1f} s; with it {t_new:.1f} s (goal < 120 s), ratio {t_new / t_old:.2f}; verdict {d.verdict}, "
          f"selected {list(d.selected)}")


def rig() -> None:
    meas = validate_measurements(rig_null_81())
    calibrate(meas, forward=RigForward(meas.conditions))  # the bearing's gap table, built once
    _, t_cal = timed(lambda: calibrate(meas, forward=RigForward(meas.conditions)))
    d, t_new = timed(lambda: diagnose(meas, model="rig"))
    print(f"rig: {meas.n} rows (null); baseline calibration {t_cal:.2f} s; diagnosis {t_new:.1f} s (goal < 18 s), "
          f"ratio {t_new / t_cal:.1f} calibrations; verdict {d.verdict}, selected {list(d.selected)}")


REPEATS = 2


def side_by_side(cases: dict) -> dict:
    """name -> (data, model): the best wall time of each diagnosis over REPEATS alternated runs, and its verdict."""
    best = {name: (np.inf, None) for name in cases}
    for _ in range(REPEATS):
        for name, (data, model) in cases.items():
            d, t = timed(lambda data=data, model=model: diagnose(data, model=model))
            best[name] = (min(best[name][0], t), f"{d.verdict} {list(d.selected)}")
    return best


def user() -> None:
    from tests.uq.diagnosis.machines import user_drivetrain, user_support

    machine, drive = user_support(), user_drivetrain()
    seals = {"end_seals": DEMO_MAGNITUDES["end_seals"]}
    cases = {name: (validate_measurements(hidden_effect_measurements(seals, conditions=conditions_150(), seed=0,
                                                                     model=model)), model or "support")
             for name, model in (("reference", None), ("user", machine))}
    for data, model in cases.values():
        diagnose(data, model=model, discrepancy=False)  # bearing tables built once (not part of any timing)
    best = side_by_side(cases)
    print(f"support, {cases['user'][0].n} rows: reference {best['reference'][0]:.1f} s ({best['reference'][1]}), "
          f"user {best['user'][0]:.1f} s ({best['user'][1]}): ratio {best['user'][0] / best['reference'][0]:.2f} "
          "(goal <= 1.5)")
    lash = {"clutch_lash": {"lash_torque_Nm": 20.0}}
    cases = {name: (validate_modal(drivetrain_measurements(lash, torques=np.geomspace(2.0, 100.0, 10), repeats=2,
                                                           seed=0, model=model), model=model), model or "drivetrain")
             for name, model in (("reference", None), ("user", drive))}
    best = side_by_side(cases)
    print(f"drivetrain, {cases['user'][0].n} rows: reference {best['reference'][0]:.1f} s ({best['reference'][1]}), "
          f"user {best['user'][0]:.1f} s ({best['user'][1]}): ratio {best['user'][0] / best['reference'][0]:.2f} "
          "(goal <= 1.5)")


def main(parts=("support", "drivetrain", "rig", "user")) -> None:
    for part in parts:
        {"support": support, "drivetrain": drivetrain, "rig": rig, "user": user}[part]()


if __name__ == "__main__":
    main(sys.argv[1:] or ("support", "drivetrain", "rig", "user"))
