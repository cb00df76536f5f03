"""Drivetrain diagnosis: modal CSV reader, effects inside the physics, hidden effects found, null adequate."""
import json

import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel, effect_modes
from physics.effects import catalogue, find_effect
from uq.diagnosis import DrivetrainDiagnosis, diagnose
from uq.diagnosis.calibration.forward_drivetrain import DrivetrainForward
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.measurements.modal import read_modal_measurements
from uq.diagnosis.measurements.support import MeasurementError
from uq.diagnosis.synthetic import drivetrain_measurements

TORQUES = np.geomspace(2.0, 100.0, 8)  # the 2-100 N m grid, kept short for the default suite
HIDDEN = {"clutch_lash": {"lash_torque_Nm": 20.0}, "housing_fixation": {"factor": 0.7},
          "mesh_load_stiffening": {"knee_torque_Nm": 30.0}}


@pytest.fixture(scope="module")
def model():
    return DrivetrainModel.reference()


def _data(hidden, seed):
    return drivetrain_measurements(hidden, torques=TORQUES, n_modes=6, noise=0.002, repeats=2, seed=seed)


def test_neutral_effects_give_the_baseline_exactly(model):
    lam0, _ = effect_modes(model, TORQUES)
    lam, _ = effect_modes(model, TORQUES, catalogue("drivetrain"))
    assert np.array_equal(lam, lam0)  # neutral values multiply by exactly 1: bit-identical


def test_effects_act_where_their_physics_says(model):
    """Clutch lash softens the first (torsional) mode at low torque and vanishes at high torque;
    the mesh's load stiffening matters most at low torque."""
    fw0 = DrivetrainForward(TORQUES, 6)
    base = fw0.predict(fw0.mean)[0]
    lash = DrivetrainForward(TORQUES, 6, [find_effect("clutch_lash", catalogue("drivetrain"))])
    f = lash.predict(np.r_[lash.mean[:-1], 20.0])[0]
    drop = 1 - f[:, 0] / base[:, 0]
    assert drop[0] > 0.2  # T = 2 N m << T_l: k_clutch x 1 %, comparable to the freewheel: 32 %
    assert drop[-1] < 0.01  # T = 100 N m: factor 0.96 on a clutch 50x stiffer than the freewheel
    mesh = DrivetrainForward(TORQUES, 6, [find_effect("mesh_load_stiffening", catalogue("drivetrain"))])
    g = mesh.predict(np.r_[mesh.mean[:-1], 30.0])[0]
    rel = np.abs(1 - g / base).max(axis=1)
    assert rel[0] > 2 * rel[-1]  # (T / (T + T_k))^0.25: 0.50 at 2 N m, 0.93 at 100 N m (4x in frequency)


def test_hidden_clutch_lash_found_and_cli(tmp_path, capsys):
    from studies.cli.main import main

    path = tmp_path / "modal.csv"
    _data({"clutch_lash": HIDDEN["clutch_lash"]}, 3).to_csv(path, index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(path), "--model", "drivetrain", "--json", str(out)]) == 0
    d = json.loads(out.read_text())
    assert d["ranking"][0]["effect"] == "clutch_lash"
    assert d["selected"][0] == "clutch_lash"
    assert 0.5 <= d["ladder"][-1]["chi2_per_dof"] <= 2.0  # consistent with the 0.2 % noise
    assert d["ladder"][-1]["rmse_rel_frequency"] < 0.1 * d["ladder"][0]["rmse_rel_frequency"]
    lash = d["ranking"][0]["params"]["lash_torque_Nm"]
    assert lash == pytest.approx(20.0, rel=0.1)  # recovered within 10 % (0.2 % noise, 96 rows)
    assert "clutch_lash" in capsys.readouterr().out


def test_null_data_adequate():
    d = diagnose(_data(None, 4), model="drivetrain", n_boot=200, max_effects=1)
    assert isinstance(d, DrivetrainDiagnosis) and d.model == "drivetrain"
    assert d.verdict == Verdict.ADEQUATE and d.selected == ()
    assert 0.5 <= d.ladder[0].chi2_per_dof <= 2.0
    out = json.loads(json.dumps(d.to_dict()))  # the JSON contract's keys, serialisable
    assert {"verdict", "selected", "ranking", "where", "ladder", "null_threshold_delta_bic"} <= set(out)
    assert out["model"] == "drivetrain" and out["selected"] == []
    # at par with the support: smallest detectable sizes, grouped CV on the ladder, the hook-level discrepancy
    assert set(out["smallest_detectable"]) == {e.name for e in catalogue("drivetrain")}
    assert 0.5 <= out["ladder"][0]["cv_error"] <= 2.5  # a correct model's out-of-block error: about 1
    assert all(set(e) == {"hook", "explains", "delta_bic", "input", "shape", "statement"} for e in out["discrepancy"])
    assert out["explanation"]["best"] == "none"  # an adequate baseline: nothing to explain


@pytest.mark.slow
@pytest.mark.parametrize("name", ["housing_fixation", "mesh_load_stiffening"])
def test_hidden_effect_found_slow(name):
    d = diagnose(_data({name: HIDDEN[name]}, 5), model="drivetrain", n_boot=200).to_dict()
    assert d["ranking"][0]["effect"] == name and d["selected"][0] == name
    assert 0.5 <= d["ladder"][-1]["chi2_per_dof"] <= 2.0


@pytest.mark.parametrize("text, needle", [
    ("", "empty"),
    ("torque_Nm,frequency_Hz\n2,24.3\n", "missing column(s) ['mode']"),
    ("torque_Nm,mode,frequency_Hz\n2,0,24.3\n5,0,abc\n", "row 3, column 'frequency_Hz'"),
    ("torque_Nm,mode,frequency_Hz\n2,0,-24.3\n", "row 2, column 'frequency_Hz'"),
    ("torque_Nm,mode,frequency_Hz\n2,1.5,24.3\n", "row 2, column 'mode'"),
    ("torque_Nm,mode,frequency_Hz\n500,0,24.3\n", "row 2, column 'torque_Nm'"),
    ("torque_Nm,mode,mode,frequency_Hz\n2,0,0,24.3\n", "appears twice"),
])
def test_malformed_csv_clear_error(tmp_path, text, needle):
    path = tmp_path / "bad.csv"
    path.write_text(text)
    with pytest.raises(MeasurementError) as err:
        read_modal_measurements(path)
    assert needle in str(err.value)


def test_reader_keeps_every_row(tmp_path):
    df = _data(None, 6)
    path = tmp_path / "ok.csv"
    df.to_csv(path, index=False)
    meas = read_modal_measurements(path)
    assert meas.n == len(df) and meas.noise_source == "repeats"
    assert np.median(meas.sigma / meas.y) == pytest.approx(0.002, rel=0.35)  # pooled pure error, 48 dof


from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


@settings(max_examples=25, deadline=None)
@given(row=st.integers(0, 4), word=st.sampled_from(["abc", "1..2", "inf", "-5", "", "x1"]))
def test_any_bad_frequency_cell_named(tmp_path_factory, row, word):
    """A bad cell anywhere in frequency_Hz: MeasurementError naming its line and the column."""
    lines = ["torque_Nm,mode,frequency_Hz"] + [f"{2 + r},0,{24 + r}" for r in range(5)]
    lines[row + 1] = f"{2 + row},0,{word}"
    path = tmp_path_factory.mktemp("h") / "bad.csv"
    path.write_text("\n".join(lines) + "\n")
    with pytest.raises(MeasurementError, match=f"row {row + 2}, column 'frequency_Hz'"):
        read_modal_measurements(path)
