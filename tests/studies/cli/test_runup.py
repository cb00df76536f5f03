"""``twinrig study runup``: the quick run writes its figures and a summary whose numbers hold."""
import json

import pandas as pd
import pytest

from studies.cli.main import main


@pytest.fixture(scope="module")
def quick_study(tmp_path_factory):
    out = tmp_path_factory.mktemp("runup")
    assert main(["study", "runup", "-o", str(out), "--quick"]) == 0
    return out


def test_quick_study_writes_figures_and_tables(quick_study):
    for name in ("campbell", "order_spectrum", "steady_spectrum", "torsional_resonance", "bearing_force_spectrum"):
        assert (quick_study / f"{name}.png").stat().st_size > 10_000
    crossings = pd.read_csv(quick_study / "crossings.csv")
    assert {"order", "speed_rpm", "peak_rpm", "measured_rpm", "resolved", "signal", "torque_Nm"} <= set(
        crossings.columns
    )
    summary = json.loads((quick_study / "summary.json").read_text())
    low, high = summary["load_cases"]
    # the first torsional mode moves up with load (reference model: 30 Hz at 5 N m, 61 Hz at 80 N m)
    assert high["first_mode_Hz"] > 1.5 * low["first_mode_Hz"]
    assert summary["resolved_crossings_within_2_percent"]
    assert high["resolved_crossings"] >= 1


def test_bad_options_are_refused(tmp_path, capsys):
    assert main(["study", "runup", "--output", str(tmp_path), "--torques", "80", "5"]) == 2
    assert "LOW < HIGH" in capsys.readouterr().err
    assert main(["study", "runup", "-o", str(tmp_path), "--signal", "P9:w"]) == 2
    assert "--signal" in capsys.readouterr().err
    assert main(["study", "runup", "-o", str(tmp_path), "--torques", "5", "400", "--quick"]) == 2
    assert "torque_Nm" in capsys.readouterr().err  # above the model's curves (0.5 to 150 N m)
