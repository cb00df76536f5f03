import json
from pathlib import Path

import pandas as pd
import pytest

from studies.cli.main import main


def test_predict_one_point_to_json(tmp_path):
    out = tmp_path / "one.json"
    argv = ["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40", "-o", str(out)]
    assert main(argv) == 0
    row = json.loads(out.read_text())[0]
    assert row["stiffness_N_per_m"] == pytest.approx(1.8952e7, rel=5e-3)  # support-reference.csv, first row


def test_predict_points_csv_keeps_the_inputs(tmp_path):
    points = tmp_path / "points.csv"
    frame = pd.DataFrame({"temperature_C": [30, 100], "force_N": [1200, 3200], "frequency_Hz": [40, 40]})
    frame.to_csv(points, index=False)
    out = tmp_path / "out.csv"
    assert main(["predict", "support", str(points), "-o", str(out)]) == 0
    result = pd.read_csv(out)
    assert list(result.temperature_C) == [30, 100]
    assert result.damping_Ns_per_m.iloc[1] == pytest.approx(5447.64, rel=5e-3)


def test_predict_refuses_bad_input_with_a_message(tmp_path, capsys):
    assert main(["predict", "support", "--temperature", "30", "--force", "-1", "--frequency", "40"]) == 2
    assert "force_N = -1.0 at point 0" in capsys.readouterr().err
    bad = tmp_path / "bad.csv"
    bad.write_text("temperature_C,force_N\n30,1200\n")
    assert main(["predict", "support", str(bad)]) == 2
    assert "frequency_Hz" in capsys.readouterr().err
    assert main(["predict", "support", str(tmp_path / "missing.csv")]) == 2


def test_paper_support_study_writes_figures_and_the_claims_table(tmp_path):
    assert main(["study", "paper-support", "-o", str(tmp_path)]) == 0
    assert len(list(tmp_path.glob("fig1*.png"))) == 7
    table = pd.read_csv(tmp_path / "claims.csv")
    by_name = table.set_index("quantity")
    assert by_name.loc["first natural frequency (1200 N, 30 degC)", "verdict"] == "agrees"
    # the paper's +240 % is out of reach of this physics: the table must say so, not hide it
    assert by_name.loc["bearing stiffness change 1200 -> 3200 N (secant)", "verdict"] == "DISAGREES"
    assert by_name.loc["SFD stiffness change 30 -> 100 degC", "model"] == pytest.approx(-88.6, abs=0.2)
    # level (c): on the paper's two damping numbers the diagnosis (its evidence bar, weighed against
    # the remaining misfit) takes no effect: full_film's delta BIC 8.6 and end_seals' 7.4 stay under it, so
    # level (c) is level (b) with the calibrated nuisances, and the table says that it still disagrees
    assert by_name.loc["damping at 100 degC (test)", "verdict_c"] == "DISAGREES"
    steps = pd.read_csv(tmp_path / "ladder.csv")
    assert steps.error_30C_pct.iloc[2] == pytest.approx(-40.2, abs=1.0)  # the measured ladder, 1 point
    claims = (tmp_path / "claims.md").read_text()
    assert "selects no effect" in claims and "Two numbers support no effect" in claims
    assert (tmp_path / "error_ladder.png").stat().st_size > 10_000


def test_paper_support_output_option_has_one_spelling(capsys):
    from studies.cli.main import build_parser

    parser = build_parser()
    for option in ("-o", "--output"):
        assert parser.parse_args(["study", "paper-support", option, "somewhere"]).output == Path("somewhere")
    with pytest.raises(SystemExit):
        parser.parse_args(["study", "paper-support", "--out", "somewhere"])
    assert "unrecognized arguments: --out" in capsys.readouterr().err


def test_predict_one_point_prints_one_quantity_per_line(capsys):
    assert main(["predict", "support", "--temperature", "30", "--force", "1200", "--frequency", "40"]) == 0
    lines = capsys.readouterr().out.splitlines()
    rows = dict(line.split() for line in lines[1:])
    # 3 inputs + the model's outputs, one per line (not one row 20 columns wide); K of support-reference.csv
    assert len(rows) >= 15 and float(rows["stiffness_N_per_m"]) == pytest.approx(1.8952e7, rel=5e-3)
