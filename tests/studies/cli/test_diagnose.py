"""`twinrig diagnose` and `twinrig study hidden-effect` end to end."""
import json

import pandas as pd
import pytest

from studies.cli.main import main
from uq.diagnosis.synthetic import hidden_effect_measurements


def test_study_hidden_effect_writes_report(tmp_path, capsys):
    assert main(["study", "hidden-effect", "-o", str(tmp_path), "--effect", "full_film", "--seed", "1"]) == 0
    for name in ("measurements.csv", "diagnosis.json", "summary.md", "parity.png", "residuals_baseline.png",
                 "residuals_final.png", "candidates.png", "ladder.png"):
        assert (tmp_path / name).stat().st_size > 0, name
    out = json.loads((tmp_path / "diagnosis.json").read_text())
    assert out["selected"] == ["full_film"] and out["verdict"] == "explained"
    summary = (tmp_path / "summary.md").read_text()
    assert "full_film** explains it" in summary and "consistent with the noise" in summary
    assert "expected full_film selected: as expected" in capsys.readouterr().out


def test_diagnose_json_on_a_small_file(tmp_path):
    cond = pd.DataFrame({"temperature_C": [30, 30, 80, 80, 50, 65.0], "force_N": [1200, 3200, 1200, 3200, 2200, 1200.0],
                         "frequency_Hz": [40, 160, 40, 160, 80, 320.0]})
    df = hidden_effect_measurements({}, conditions=cond, repeats=3, seed=0)
    csv = tmp_path / "m.csv"
    df.to_csv(csv, index=False)
    assert main(["diagnose", str(csv), "--json", str(tmp_path / "d.json")]) == 0
    out = json.loads((tmp_path / "d.json").read_text())
    assert {"verdict", "selected", "ranking", "where", "ladder"} <= set(out)
    assert out["verdict"] == "adequate"  # null data


def test_diagnose_bad_file_is_a_clean_error(tmp_path, capsys):
    csv = tmp_path / "bad.csv"
    csv.write_text("temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m\n30,1200,40,1e7,-3\n")
    assert main(["diagnose", str(csv)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv: row 2, column 'damping_Ns_per_m'" in err and "Traceback" not in err
    assert main(["study", "hidden-effect", "-o", str(tmp_path), "--effect", "nope"]) == 2


@pytest.mark.slow
def test_study_hidden_effect_from_the_virtual_rig(tmp_path, capsys):
    """--source rig: time-domain rig data with the effect inside, diagnosed with the rig baseline (~3 min)."""
    assert main(["study", "hidden-effect", "-o", str(tmp_path), "--effect", "end_seals", "--source", "rig"]) == 0
    out = json.loads((tmp_path / "diagnosis.json").read_text())
    assert out["source_data"] == "rig" and out["selected"][0] == "end_seals"  # seed 0
    assert 0.5 <= out["ladder"][-1]["chi2_per_dof"] <= 2.0
    assert "hidden: end_seals" in capsys.readouterr().out
