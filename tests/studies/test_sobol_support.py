import pandas as pd

from studies.cli.main import main


def test_sobol_support_study_on_a_small_budget(tmp_path, capsys):
    assert main(["study", "sobol-support", "-o", str(tmp_path), "--n", "512", "--n-gp", "96", "--no-nn"]) == 0
    indices = pd.read_csv(tmp_path / "indices.csv")
    assert set(indices.method) == {"direct", "GP (96 runs)"}
    stiffness = indices[(indices.method == "direct") & (indices.output == "stiffness_N_per_m")].set_index("input")
    # the force drives the stiffness (Hertz hardening): ST about 0.55 against at most 0.14 for the rest
    assert stiffness.ST.idxmax() == "force_N"
    damping = pd.read_csv(tmp_path / "damping_by_temperature.csv")
    assert set(damping.temperature_C) == {30.0, 65.0, 100.0}
    assert len(list(tmp_path.glob("*.png"))) == 4
    assert "model evaluations per method" in capsys.readouterr().out
