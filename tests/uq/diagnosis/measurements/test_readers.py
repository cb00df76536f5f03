"""Measurement reader: clear errors naming file, row and column; noise from repeats."""
import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from uq.diagnosis.calibration.forward_support import check_network
from uq.diagnosis.measurements.support import (
    MeasurementError,
    check_validity,
    pure_error_sigma,
    read_measurements,
    validate_measurements,
)
from uq.diagnosis.synthetic import hidden_effect_matrix, synthetic_measurements

HEADER = "temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m"
GOOD = ["30,1200,40,1.9e7,9700", "30,1200,40,1.91e7,9800", "50,1200,40,1.83e7,4250"]


def write(tmp_path, lines, name="m.csv"):
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n")
    return path


def test_good_file_reads_and_uses_repeats(tmp_path):
    meas = read_measurements(write(tmp_path, [HEADER + ",note"] + [g + ",x" for g in GOOD]))
    assert meas.n == 3 and len(meas.conditions) == 2
    assert meas.noise_source == "repeats"
    assert "note" in meas.frame.columns  # extra columns are kept


@pytest.mark.parametrize("lines, pattern", [
    ([], r"m\.csv: the file is empty"),
    (["temperature_C,force_N,frequency_Hz,stiffness_N_per_m"] + ["30,1200,40,1e7"],
     r"m\.csv: missing column\(s\) \['damping_Ns_per_m'\]"),
    ([HEADER, GOOD[0], "30,abc,40,1e7,9000"], r"m\.csv: row 3, column 'force_N': 'abc' is not a number"),
    ([HEADER, GOOD[0], "30,1200,40,1e7,"], r"row 3, column 'damping_Ns_per_m': '' is not a number"),
    ([HEADER, GOOD[0], GOOD[1], "30,1200,40,1e7,-5"], r"row 4, column 'damping_Ns_per_m': -5 is outside"),
    ([HEADER, "30,1200,40,-1e7,9000"], r"row 2, column 'stiffness_N_per_m': -1e\+07 is outside"),
    ([HEADER, "30,1200,40,inf,9000"], r"row 2, column 'stiffness_N_per_m': 'inf' is not finite"),
    ([HEADER, "30,1200,nan,1e7,9000"], r"row 2, column 'frequency_Hz': 'nan' is not finite"),
    ([HEADER + ",force_N", GOOD[0] + ",1"], r"line 1 \(header\): column 'force_N' appears twice"),
    ([HEADER, "300,1200,40,1e7,9000"], r"row 2, column 'temperature_C': 300 is outside the valid range"),
    ([HEADER], r"no data rows"),
])
def test_malformed_files_name_row_and_column(tmp_path, lines, pattern):
    path = write(tmp_path, lines)
    with pytest.raises(MeasurementError, match=pattern):
        read_measurements(path)


def test_condition_outside_model_validity_names_the_row(tmp_path):
    # 140 degC, 3500 N, 2 Hz: the orbit reaches eccentricity 0.959
    meas = read_measurements(write(tmp_path, [HEADER, GOOD[0], "140,3500,2,2e7,9000"]))
    with pytest.raises(MeasurementError, match=r"m\.csv: row 3, columns .*outside the model's validity.*eccentricity"):
        check_validity(meas, check_network)


def test_sigmas_and_fallback(tmp_path):
    meas = read_measurements(write(tmp_path, [HEADER + ",stiffness_sigma,damping_sigma", GOOD[0] + ",1e5,100"]))
    assert meas.noise_source == "sigmas" and meas.sigma[0, 1] == 100.0
    meas = read_measurements(write(tmp_path, [HEADER, GOOD[0], GOOD[2]]))
    assert meas.noise_source == "fallback" and "assuming 1% noise" in meas.note


def test_pure_error_recovers_the_noise():
    cond = hidden_effect_matrix()
    df = synthetic_measurements(np.tile([[2e7, 5e3]], (len(cond), 1)), cond, repeats=5, seed=3)
    meas = validate_measurements(df)
    rel = np.median(meas.sigma / meas.y, axis=0)
    # pooled over 96 dof: the standard error of a sigma estimate is sigma/sqrt(2*96) = 7 %; allow 25 %
    np.testing.assert_allclose(rel, [0.01, 0.02], rtol=0.25)
    assert np.allclose(pure_error_sigma(meas.y, meas.condition)[:, 0] / meas.y[:, 0], rel[0], rtol=0.1)


@settings(max_examples=40, deadline=None)
@given(st.text(alphabet="abc-.,e%$ ", min_size=1, max_size=6))
def test_garbage_in_a_number_is_refused_with_its_row(value):
    frame = pd.DataFrame({"temperature_C": ["30"], "force_N": [value], "frequency_Hz": ["40"],
                          "stiffness_N_per_m": ["1e7"], "damping_Ns_per_m": ["9000"]})
    try:
        v = float(value)
    except ValueError:
        v = None
    if v is not None and np.isfinite(v) and v > 0:
        return
    with pytest.raises(MeasurementError, match=r"row 0 .*column 'force_N'"):
        validate_measurements(frame)


def test_a_condition_that_scatters_more_is_judged_by_its_own_repeats():
    # nine conditions whose damping repeats agree to about 1 %, and one at a small loss angle where the phase
    # calibration scatters C by 20-40 % (as the rig does at 80 degC, 500 N, 15 Hz): its widest repeat, +41 %, is
    # about 34 pooled robust sigmas off but about 3 of its own condition's: kept. A 3x slip at a quiet condition is
    # still refused (over 100 of either scale).
    rng = np.random.default_rng(3)
    rows = []
    for T in np.linspace(30.0, 100.0, 9):
        for _ in range(5):
            rows.append([T, 1200.0, 40.0, 2e7 * (1 + 0.01 * rng.standard_normal()),
                         5e3 * (1 + 0.01 * rng.standard_normal())])
    for dev in (0.41, -0.25, -0.10, 0.0, 0.05):
        rows.append([80.0, 500.0, 15.0, 1.6e7, 1031.0 * (1 + dev)])
    frame = pd.DataFrame(rows, columns=HEADER.split(","))
    assert validate_measurements(frame).n == 50
    slipped = frame.copy()
    slipped.loc[0, "damping_Ns_per_m"] *= 3.0
    with pytest.raises(MeasurementError, match="robust sigmas"):
        validate_measurements(slipped)
