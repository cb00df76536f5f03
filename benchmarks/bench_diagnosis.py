"""Wall time of a diagnosis: 150 rows (30 conditions x 5 repeats), the whole support catalogue.

    python benchmarks/bench_diagnosis.py

Goal: under 60 s on 2 cores. Baseline measured in the same run: one MAP calibration of the
baseline model on the same data (the unit of work the diagnosis repeats).
"""
import time

import pandas as pd

from physics.effects import catalogue
from uq.diagnosis import diagnose
from uq.diagnosis.calibration import calibrate
from uq.diagnosis.measurements import validate_measurements
from uq.diagnosis.synthetic import DEMO_MAGNITUDES, hidden_effect_matrix, hidden_effect_measurements


def conditions_150() -> pd.DataFrame:
    extra = [(100.0, 2200.0, f) for f in (20.0, 40.0, 80.0, 160.0, 320.0)] + [(50.0, 2200.0, 40.0)]
    extra = pd.DataFrame(extra, columns=["temperature_C", "force_N", "frequency_Hz"])
    return pd.concat([hidden_effect_matrix(), extra], ignore_index=True)


def main() -> None:
    df = hidden_effect_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]}, conditions=conditions_150(),
                                    seed=0)
    meas = validate_measurements(df)
    calibrate(meas)  # build the bearing tables once (not part of either timing)
    t = time.perf_counter()
    calibrate(meas)
    t_cal = time.perf_counter() - t
    t = time.perf_counter()
    d = diagnose(meas)
    t_diag = time.perf_counter() - t
    print(f"rows {meas.n}, conditions {len(meas.conditions)}, catalogue {len(catalogue())} effects")
    print(f"baseline calibration: {t_cal:.3f} s")
    print(f"diagnosis: {t_diag:.1f} s (goal < 60 s), {t_diag / t_cal:.0f} x one calibration; "
          f"verdict {d.verdict}, selected {list(d.selected)}")


if __name__ == "__main__":
    main()
