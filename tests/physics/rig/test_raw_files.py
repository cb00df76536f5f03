"""Raw rig files and the CLI: simulate -> files -> identify, and clear errors for bad files."""
import json

import numpy as np
import pandas as pd
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.rig import Rig
from physics.rig.raw_files import CHANNELS, RawFileError, identify_directory, read_test, write_test
from physics.rig.sensors import Sensors
from studies.cli.main import main
from studies.cli.rig import simulate_to_directory

FS = 5120.0


@pytest.fixture(scope="module")
def raw_dir(tmp_path_factory):
    """Two conditions of the linear rig through a noisy sensor chain, two repeats (fast: linear laws)."""
    directory = tmp_path_factory.mktemp("raw")
    conditions = pd.DataFrame({"temperature_C": [30.0, 60.0], "force_N": [300.0, 300.0], "frequency_Hz": [80.0, 120.0]})
    rig = Rig(bearing_law="linear", film_law="linear", thermal=False, settle_s=0.05)
    sensors = Sensors(force_noise_N=1.0, disp_noise_m=1e-8, disp_delay_s=1e-4)
    simulate_to_directory(conditions, directory, rig, sensors, 0.3, repeats=2, seed=5, progress=False)
    return directory


def test_files_follow_the_format(raw_dir):
    csvs = sorted(raw_dir.glob("*.csv"))
    assert len(csvs) == 4
    assert pd.read_csv(csvs[0], nrows=1).columns.tolist() == list(CHANNELS)
    meta = json.loads(csvs[0].with_suffix(".json").read_text())
    for key in ("temperature_C", "force_N", "frequency_Hz", "sample_rate_Hz", "mass_kg", "phase_lag_rad", "repeat"):
        assert key in meta


def test_cli_identify_writes_the_identified_csv(raw_dir, tmp_path):
    out = tmp_path / "identified.csv"
    assert main(["identify", str(raw_dir), "-o", str(out)]) == 0
    table = pd.read_csv(out)
    for column in ("temperature_C", "force_N", "frequency_Hz", "stiffness_N_per_m", "damping_Ns_per_m",
                   "stiffness_y_N_per_m", "damping_y_Ns_per_m", "repeat"):
        assert column in table.columns
    assert sorted(table.repeat.unique()) == [1, 2]
    # repeats differ only by the sensor noise (1e-4 on F/z per test); above resonance K = Re(F/z) + m w^2
    # is a small difference of large terms (x15 at 120 Hz), so the repeats agree to ~2e-3, bounded at 1e-2
    for _, group in table.groupby("frequency_Hz"):
        assert 0 < group.stiffness_N_per_m.std() / group.stiffness_N_per_m.mean() < 1e-2


def simulate_one_test(tmp_path):
    """``twinrig rig simulate`` of one 0.1 s test (30 degC, 1200 N, 40 Hz, paper-like sensors) into tmp/raw."""
    conditions = tmp_path / "conditions.csv"
    pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0], "frequency_Hz": [40.0]}).to_csv(conditions, index=False)
    out = tmp_path / "raw"
    assert main(["rig", "simulate", str(conditions), "-o", str(out), "--duration", "0.1", "--settle", "0.02",
                 "--preset", "seed", "--seed", "3", "--quiet"]) == 0
    return out


def test_cli_rig_simulate_end_to_end(tmp_path):
    frame = identify_directory(simulate_one_test(tmp_path))
    # a 0.1 s record through the paper-like chain (1 % gains): K within a few % of the rig's 2.75e7 N/m
    assert frame.stiffness_N_per_m.iloc[0] == pytest.approx(2.75e7, rel=0.05)


def test_cli_identify_twice_into_the_raw_folder(tmp_path):
    out = simulate_one_test(tmp_path)
    table = out / "identified.csv"
    for _ in range(2):  # the second run must not read the first run's table as a raw test
        assert main(["identify", str(out), "-o", str(table), "--overwrite"]) == 0
    frame = pd.read_csv(table)
    # one raw test in, one identified row out; same chain as above: K within 5 % of the rig's 2.75e7 N/m
    assert len(frame) == 1
    assert frame.stiffness_N_per_m.iloc[0] == pytest.approx(2.75e7, rel=0.05)


def _copy(raw_dir, tmp_path):
    src = sorted(raw_dir.glob("*.csv"))[0]
    dst = tmp_path / src.name
    dst.write_text(src.read_text())
    dst.with_suffix(".json").write_text(src.with_suffix(".json").read_text())
    return dst


def test_missing_channel(raw_dir, tmp_path):
    csv = _copy(raw_dir, tmp_path)
    pd.read_csv(csv).drop(columns=["disp_y_m"]).to_csv(csv, index=False)
    with pytest.raises(RawFileError, match=r"test_000_r1\.csv.*disp_y_m"):
        read_test(csv)
    assert main(["identify", str(tmp_path), "-o", str(tmp_path / "o.csv")]) == 2


def test_nan_sample_names_file_column_and_row(raw_dir, tmp_path):
    csv = _copy(raw_dir, tmp_path)
    frame = pd.read_csv(csv)
    frame.loc[17, "force_y_N"] = np.nan
    frame.to_csv(csv, index=False)
    with pytest.raises(RawFileError, match=r"test_000_r1\.csv.*'force_y_N'.*row 18"):
        read_test(csv)


def test_wrong_sample_rate(raw_dir, tmp_path):
    csv = _copy(raw_dir, tmp_path)
    meta = json.loads(csv.with_suffix(".json").read_text())
    meta["sample_rate_Hz"] = 10240.0
    csv.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(RawFileError, match=r"test_000_r1\.csv.*time_s.*5120.*10240"):
        read_test(csv)
    meta["sample_rate_Hz"] = FS
    csv.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(RawFileError, match="expected 2560"):
        read_test(csv, expected_sample_rate_Hz=2560.0)


def test_too_short_for_the_window(raw_dir, tmp_path):
    csv = _copy(raw_dir, tmp_path)
    pd.read_csv(csv).iloc[:100].to_csv(csv, index=False)
    with pytest.raises(RawFileError, match=r"test_000_r1\.csv.*too short"):
        identify_directory(tmp_path)


def test_missing_sidecar_and_key(raw_dir, tmp_path):
    csv = _copy(raw_dir, tmp_path)
    meta = json.loads(csv.with_suffix(".json").read_text())
    del meta["mass_kg"]
    csv.with_suffix(".json").write_text(json.dumps(meta))
    with pytest.raises(RawFileError, match="'mass_kg' is missing"):
        read_test(csv)
    csv.with_suffix(".json").unlink()
    with pytest.raises(RawFileError, match="sidecar"):
        read_test(csv)


@settings(max_examples=25, deadline=None)
@given(key=st.sampled_from(["temperature_C", "force_N", "frequency_Hz", "sample_rate_Hz", "mass_kg"]),
       value=st.one_of(st.just("x"), st.just(None), st.just(-1.0), st.just(float("nan")), st.booleans()))
def test_bad_sidecar_values_are_refused(tmp_path_factory, key, value):
    directory = tmp_path_factory.mktemp("bad")
    t = np.arange(2000) / FS
    sig = np.stack([np.cos(2 * np.pi * 40 * t), np.sin(2 * np.pi * 40 * t)], -1)
    meta = {"temperature_C": 30.0, "force_N": 1.0, "frequency_Hz": 40.0, "sample_rate_Hz": FS, "mass_kg": 1.0}
    meta[key] = value
    if key == "temperature_C" and value == -1.0:
        return  # a negative supply temperature is a valid number here
    csv = write_test(directory, "t", t, sig, 1e-6 * sig, meta)
    with pytest.raises(RawFileError, match=key):
        read_test(csv)


def test_conditions_csv_errors(tmp_path):
    bad = tmp_path / "c.csv"
    pd.DataFrame({"temperature_C": [30.0], "force_N": [1200.0]}).to_csv(bad, index=False)
    assert main(["rig", "simulate", str(bad), "-o", str(tmp_path / "o")]) == 2
    pd.DataFrame({"temperature_C": ["hot"], "force_N": [1.0], "frequency_Hz": [40.0]}).to_csv(bad, index=False)
    assert main(["rig", "simulate", str(bad), "-o", str(tmp_path / "o")]) == 2
