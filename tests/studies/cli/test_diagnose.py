"""`twinrig diagnose` and `twinrig study hidden-effect` end to end."""
import importlib.metadata
import json

import pandas as pd
import pytest

from physics.effects import EffectValues, catalogue, plugins
from physics.numerics.checks import InputError
from studies.cli import diagnose as diagnose_cli
from studies.cli.main import main
from tests.paths import REPOSITORY
from uq.diagnosis.synthetic import hidden_effect_matrix, hidden_effect_measurements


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
    assert main(["study", "hidden-effect", "-o", str(tmp_path / "he"), "--effect", "nope"]) == 2
    err = capsys.readouterr().err  # refused for the effect (a new folder: not for the output)
    assert "effect 'nope': choose one of" in err and "end_seals" in err


def test_hidden_effect_errors_keep_their_own_label_and_the_default_comes_from_the_target(tmp_path, capsys):
    """A failure that is not the effect's is not labelled --effect; each model kind hides its own default."""
    assert main(["study", "hidden-effect", "-o", str(tmp_path / "he"), "--effects", str(tmp_path / "no.py")]) == 2
    err = capsys.readouterr().err
    assert "no.py: no such file" in err and "--effect:" not in err
    from uq.diagnosis.targets import as_target

    for kind, default in (("support", "end_seals"), ("rig", "end_seals"), ("drivetrain", "clutch_lash")):
        target = as_target(kind)
        assert target.default_effect == default and default in [e.name for e in target.catalogue()]


@pytest.mark.slow
def test_study_hidden_effect_from_the_virtual_rig(tmp_path, capsys):
    """--source rig: time-domain rig data with the effect inside, diagnosed with the rig baseline (~3 min)."""
    assert main(["study", "hidden-effect", "-o", str(tmp_path), "--effect", "end_seals", "--source", "rig"]) == 0
    out = json.loads((tmp_path / "diagnosis.json").read_text())
    assert out["source_data"] == "rig" and out["selected"][0] == "end_seals"  # seed 0
    assert 0.5 <= out["ladder"][-1]["chi2_per_dof"] <= 2.0
    assert "hidden: end_seals" in capsys.readouterr().out


# -- user effects: a file, a module, the entry-point group -------------------------------------------------
EXAMPLE = REPOSITORY / "docs" / "examples" / "my_effects.py"


def test_diagnose_finds_the_documented_user_effect(tmp_path, capsys):
    """docs/examples/my_effects.py hidden in the data is found by `twinrig diagnose --effects`."""
    warm = plugins.effects_of(plugins.load_source(str(EXAMPLE)), "example")[0]
    df = hidden_effect_measurements((EffectValues(warm, {"h0": 4e-9}),), seed=5)
    csv = tmp_path / "m.csv"
    df.to_csv(csv, index=False)
    argv = ["diagnose", str(csv), "--effects", str(EXAMPLE), "--only", "warm_housing,end_seals",
            "--only", "interface_compliance", "--json", str(tmp_path / "d.json"), "-o", str(tmp_path / "report")]
    assert main(argv) == 0
    out = json.loads((tmp_path / "d.json").read_text())
    assert out["selected"] == ["warm_housing"] and out["verdict"] == "explained"
    assert {r["effect"] for r in out["ranking"]} == {"warm_housing", "end_seals", "interface_compliance"}
    assert (tmp_path / "report" / "summary.md").exists() and (tmp_path / "report" / "ladder.png").exists()
    assert "warm_housing** explains it" in capsys.readouterr().out


def test_effects_from_a_module_and_the_entry_point_group(tmp_path, monkeypatch):
    (tmp_path / "plugin_fx.py").write_text(EXAMPLE.read_text().replace("EFFECTS = (WarmHousing(),)\n", ""))
    monkeypatch.syspath_prepend(str(tmp_path))
    # a module without EFFECTS: the effect classes defined in it (BaseEffect, imported, is not one)
    assert [e.name for e in plugins.effects_of(plugins.load_source("plugin_fx"), "m")] == ["warm_housing"]
    ep = importlib.metadata.EntryPoint(name="warm", value="plugin_fx:WarmHousing", group="twinrig.effects")
    monkeypatch.setattr(plugins.importlib.metadata, "entry_points",
                        lambda group: [ep] if group == "twinrig.effects" else [])
    pool = diagnose_cli.candidates_for("support")
    assert [e.name for e in pool] == [e.name for e in catalogue("support")] + ["warm_housing"]
    assert [e.name for e in diagnose_cli.candidates_for("drivetrain")] == [e.name for e in catalogue("drivetrain")]
    with pytest.raises(ValueError, match="given twice"):  # the entry point and the file offer the same name
        diagnose_cli.candidates_for("support", [str(EXAMPLE)])
    assert [e.name for e in diagnose_cli.select(pool, ["warm_housing"], [])] == ["warm_housing"]
    assert "end_seals" not in [e.name for e in diagnose_cli.select(pool, [], ["end_seals,full_film"])]
    with pytest.raises(InputError, match="unknown effect"):
        diagnose_cli.select(pool, ["nope"], [])


def test_bad_effect_sources_are_clean_errors(tmp_path, capsys):
    csv = tmp_path / "m.csv"
    hidden_effect_measurements({}, conditions=hidden_effect_matrix().iloc[:3], repeats=2, seed=0).to_csv(csv)
    empty = tmp_path / "empty.py"
    empty.write_text("X = 1\n")
    for source, needle in ((str(empty), "no effect for the support model"), ("no_such_module_x", "neither a Python"),
                           (str(tmp_path / "missing.py"), "no such file")):
        assert main(["diagnose", str(csv), "--effects", source]) == 2
        assert needle in capsys.readouterr().err
    assert main(["diagnose", str(csv), "--exclude", "nope"]) == 2
    assert "unknown effect(s) ['nope']" in capsys.readouterr().err
