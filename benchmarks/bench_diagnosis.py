"""Wall time of a whole diagnosis with the hook-level discrepancy: 150 support rows, 120 drivetrain rows, 81 rig rows.

    OMP_NUM_THREADS=1 PYTHONPATH=$PWD python benchmarks/bench_diagnosis.py [support] [drivetrain] [rig]

Goals (issue 13): 150 support rows (30 conditions x 5 repeats, the whole catalogue) under 60 s, 120
drivetrain rows (10 torques x 6 modes x 2 repeats) under 120 s, on this machine's 2 cores. Measured in
the same run: the same diagnosis without the hook-level discrepancy (``discrepancy=False``, the
method as it was before it) and one MAP calibration of the baseline (the unit of work it repeats).
The rig: a null diagnosis of 81 rows (the 27 conditions of ``rig_test_matrix`` x 3 repeats, 1 % / 2 %
noise on the rig's harmonic balance at the nominal nuisances); the goal of issue 13's follow-up is 100
of them in under 30 min of one core (18 s each).
"""
import sys
import time

import numpy as np
import pandas as pd

from uq.diagnosis import diagnose
from uq.diagnosis.calibration import calibrate, calibrate_modal
from uq.diagnosis.forward_rig import RigForward
from uq.diagnosis.measurements import validate_measurements, validate_modal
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
          f"selected {list(d.selected)}, top hook {d.discrepancy[0]['hook'] if d.discrepancy else None}")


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


def main(parts=("support", "drivetrain", "rig")) -> None:
    for part in parts:
        {"support": support, "drivetrain": drivetrain, "rig": rig}[part]()


if __name__ == "__main__":
    main(sys.argv[1:] or ("support", "drivetrain", "rig"))
