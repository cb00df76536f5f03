"""Identifiability iota of each catalogue effect on the seed matrix and on the hidden-effect matrix.

    python benchmarks/identifiability_table.py
"""
import numpy as np, pandas as pd
from physics.effects import base as fx
from uq.diagnosis.calibration import hidden_effect_measurements, calibrate, SupportForward
from uq.diagnosis.measurements import validate_measurements, SEED_CONDITIONS, hidden_effect_matrix
from uq.diagnosis.screening import nuisance_jacobian, signature, identifiability
for label, cond in [("seed matrix (7 conditions)", pd.DataFrame(SEED_CONDITIONS, columns=["temperature_C","force_N","frequency_Hz"])),
                    ("seed + sweeps (24)", hidden_effect_matrix())]:
    meas = validate_measurements(hidden_effect_measurements({}, conditions=cond, rng=0))
    fw = SupportForward(meas.conditions); base = calibrate(meas, forward=fw)
    J = nuisance_jacobian(meas, base, fw)
    print(label, {e.name: [round(float(v), 3) for v in identifiability(signature(meas, base, e), J)] for e in fx.catalogue()})
