"""Identifiability iota of each catalogue effect on the test matrix of [Flexible supports, Sec. 3] and on the
hidden-effect matrix.

    python benchmarks/identifiability_table.py
"""
import pandas as pd

from physics.effects import catalogue
from uq.diagnosis.calibration.fit import calibrate
from uq.diagnosis.calibration.forward_support import SupportForward
from uq.diagnosis.measurements.support import CONDITION_COLUMNS, validate_measurements
from uq.diagnosis.screening.signatures import identifiability, nuisance_jacobian, signature
from uq.diagnosis.synthetic import PAPER_CONDITIONS, hidden_effect_matrix, hidden_effect_measurements


def main() -> None:
    paper = pd.DataFrame(PAPER_CONDITIONS, columns=list(CONDITION_COLUMNS))
    for label, cond in [("paper matrix (7 conditions)", paper), ("paper matrix + sweeps (24)", hidden_effect_matrix())]:
        meas = validate_measurements(hidden_effect_measurements({}, conditions=cond, seed=0))
        fw = SupportForward(meas.conditions)
        base = calibrate(meas, forward=fw)
        J = nuisance_jacobian(meas, base, fw)
        print(label, {e.name: [round(float(v), 3) for v in identifiability(signature(meas, base, e), J)]
                      for e in catalogue("support")})


if __name__ == "__main__":
    main()
