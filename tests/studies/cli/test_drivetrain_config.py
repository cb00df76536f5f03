"""``--config FILE`` on the drivetrain commands (``modal drivetrain``, ``study veering``, ``study runup``): the
user's drive unit reaches the model, its provenance reaches the outputs, and a malformed file is one line and
exit code 2. The example ``docs/examples/drive-unit-variant.toml`` runs end to end."""
import json

import numpy as np
import pandas as pd
import pytest

from physics.drivetrain import DrivetrainModel
from studies.cli.main import main
from tests.helpers import MALFORMED_DRIVETRAIN
from tests.paths import REPOSITORY

VARIANT = REPOSITORY / "docs" / "examples" / "drive-unit-variant.toml"


def test_the_example_is_a_valid_configuration_that_differs_from_the_reference():
    model = DrivetrainModel.from_toml(VARIANT)
    reference = DrivetrainModel.reference()
    assert model != reference
    given = {"chainring.radius", "chainring.mass", "chainring.J_polar", "chainring.J_diametral",
             "housing.k_translation", "housing.k_rotation", "rotor_stack.mass", "rotor_stack.J_polar",
             "rotor_stack.J_diametral"}
    assert not given & set(model.configuration.from_reference)
    assert model.config["chainring"]["radius"] > reference.config["chainring"]["radius"]  # a larger chainring
    assert max(model.config["housing"]["k_rotation"]) < min(reference.config["housing"]["k_rotation"])  # softer


@pytest.mark.parametrize("torque", [2.0, 20.0, 120.0])
def test_modal_with_config_gives_the_python_models_modes(torque, tmp_path, capsys):
    csv = tmp_path / "modes.csv"
    assert main(["modal", "drivetrain", "--config", str(VARIANT), "--torque", str(torque), "-o", str(csv)]) == 0
    assert f"configuration: {VARIANT}" in capsys.readouterr().out
    table = pd.read_csv(csv)
    direct = DrivetrainModel.from_toml(VARIANT).modal(torque).to_frame()
    # the same model, the same arithmetic: only the CSV's decimal text stands between them (17 digits)
    for column in ("frequency_Hz", "damping_ratio"):
        np.testing.assert_allclose(table[column], direct[column], rtol=1e-9, atol=1e-12)
    reference = DrivetrainModel.reference().modal(torque).to_frame()
    # a larger chainring, a softer housing and a heavier rotor move the first torsional mode by over 1 %
    assert abs(table["frequency_Hz"].iloc[0] / reference["frequency_Hz"].iloc[0] - 1) > 0.01
    # the softer housing mount lowers the second mode (below 1 kHz) by 5 % at 2 N m, 20 % at 20 N m
    assert table["frequency_Hz"].iloc[1] < 0.97 * reference["frequency_Hz"].iloc[1]


def test_modal_help_gives_the_models_torque_range(capsys):
    with pytest.raises(SystemExit):
        main(["modal", "drivetrain", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "0.5 to 150 for the reference drive unit" in text and "2 to 100" not in text
    assert "--config FILE" in text


@pytest.mark.parametrize("case", list(MALFORMED_DRIVETRAIN))
def test_malformed_config_is_one_line_and_exit_2(case, tmp_path, capsys):
    text, pattern = MALFORMED_DRIVETRAIN[case]
    path = tmp_path / "my.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["modal", "drivetrain", "--config", str(path), "--torque", "20"]) == 2
    captured = capsys.readouterr()
    err = captured.err.strip()
    assert "\n" not in err and err.startswith(f"twinrig: error: {path}: "), err
    assert __import__("re").search(pattern, err), err
    assert not captured.out


def test_a_missing_config_file_is_refused_by_every_drivetrain_command(tmp_path, capsys):
    missing = tmp_path / "nope.toml"
    for argv in (["modal", "drivetrain", "--torque", "20"], ["study", "veering", "-o", str(tmp_path / "v")],
                 ["study", "runup", "-o", str(tmp_path / "r"), "--quick"]):
        assert main(argv + ["--config", str(missing)]) == 2
        assert "no such configuration file" in capsys.readouterr().err
        assert not (tmp_path / "v").exists() and not (tmp_path / "r").exists()  # no trace left


def test_veering_study_runs_on_the_example(tmp_path, capsys):
    out = tmp_path / "veering"
    assert main(["study", "veering", "--config", str(VARIANT), "-o", str(out),
                 "--n-train", "8", "--n-test", "5", "--n-sobol", "8"]) == 0
    printed = capsys.readouterr().out
    assert f"configuration: {VARIANT}" in printed and "(the reference design's)" in printed
    summary = json.loads((out / "summary.json").read_text())
    assert summary["configuration"]["source"] == str(VARIANT)
    assert summary["configuration"]["text"] == VARIANT.read_text(encoding="utf-8")
    assert "chainring.radius" not in summary["configuration"]["from_reference"]
    assert summary["targets_met"] is None  # the targets are the reference design's: shown, not required
    report = json.loads((out / "report.json").read_text())
    assert str(VARIANT) in report["inputs"]["configuration"]
    # the variant's own veering list: the reference veers at 18.9 N m between modes 5/6, the variant does not
    targets = pd.read_csv(out / "targets.csv")
    first = float(targets["value"].iloc[0].split()[0])
    assert abs(first - 24.31) > 0.5  # the reference's first torsional mode at 2 N m is 24.31 Hz


def test_runup_study_runs_on_the_example(tmp_path, capsys):
    out = tmp_path / "runup"
    assert main(["study", "runup", "--config", str(VARIANT), "-o", str(out), "--quick"]) == 0
    assert f"configuration: {VARIANT}" in capsys.readouterr().out
    summary = json.loads((out / "summary.json").read_text())
    assert summary["configuration"]["source"] == str(VARIANT)
    variant, reference = DrivetrainModel.from_toml(VARIANT), DrivetrainModel.reference()
    for case in summary["load_cases"]:
        T = case["torque_Nm"]
        # the run-up's modes are the variant's (to the table's rounding), not the reference's
        assert case["first_mode_Hz"] == pytest.approx(variant.modal(T).frequency_Hz[0], rel=1e-6)
        assert abs(case["first_mode_Hz"] / reference.modal(T).frequency_Hz[0] - 1) > 0.01
    report = json.loads((out / "report.json").read_text())
    assert str(VARIANT) in report["inputs"]["configuration"]
