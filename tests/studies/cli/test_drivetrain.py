"""``twinrig modal drivetrain`` and ``twinrig study veering`` argument handling."""
import pytest

from studies.cli.main import main


def test_modal_table(capsys, tmp_path):
    csv = tmp_path / "modes.csv"
    assert main(["modal", "drivetrain", "--torque", "2", "-o", str(csv)]) == 0
    out = capsys.readouterr().out
    assert "rotor" in out and "torsion" in out and "frequency_Hz" in out
    lines = [line for line in out.splitlines()[2:] if line.strip()]
    assert 21 <= len(lines) <= 36  # modes up to 10 kHz: 1 below 500 Hz plus 20-35 in the band
    assert csv.exists()
    old = tmp_path / "old.csv"  # the old spelling --csv stays as a hidden alias of -o/--output
    assert main(["modal", "drivetrain", "--torque", "2", "--csv", str(old)]) == 0
    assert old.read_text() == csv.read_text()


@pytest.mark.parametrize("torque", ["200", "-1", "nan"])
def test_modal_bad_torque_is_a_clean_error(torque, capsys):
    assert main(["modal", "drivetrain", "--torque", torque]) == 2
    assert "torque_Nm" in capsys.readouterr().err


def test_study_rejects_tiny_samples(capsys, tmp_path):
    assert main(["study", "veering", "-o", str(tmp_path), "--n-train", "2"]) == 2
    assert "--n-train" in capsys.readouterr().err
