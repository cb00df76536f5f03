"""Configurations a machine cannot have are refused at ``config check`` (one line naming the file, the key and the
fix), the ways a user writes a valid one are read (a byte-order mark, a file of one table), surrogates are held to
the resolved configuration of their machine, and measurements and ``twinrig report`` refuse what they cannot use.
Every case runs through ``main()``."""
import hashlib
import json
from pathlib import Path

import pytest

from studies.cli.configs import support_template
from studies.cli.main import main
from tests.helpers import fails_cleanly

IMPOSSIBLE = {  # label -> (file text, words the refusal names besides the file)
    "viscosity points 0.5 degC apart": ("[lubricant]\nviscosity_points = [[40.0, 68.0], [40.5, 60.0]]\n",
                                        ("viscosity_points", "0.5 degC", "40 and 100 degC")),
    "viscosity points 1e-6 degC apart": ("[lubricant]\nviscosity_points = [[40.0, 68.0], [40.000001, 60.0]]\n",
                                         ("viscosity_points", "40.000001")),
    "a viscosity beyond any oil's": ("[lubricant]\nviscosity_points = [[40.0, 3.2e5], [100.0, 5.4]]\n",
                                     ("viscosity_points", "cSt")),
    "the density negative below T_max": ("[lubricant]\nT_rho_ref_C = -60.0\nalpha_rho = 0.003\nT_max_C = 300.0\n",
                                         ("density", "-69.6", "300 degC", "alpha_rho")),
    "a 10 mm journal on a 160 mm bearing": ("[sfd]\nR = 0.010\nL = 0.004\n", ("sfd.R", "0.089525", "outer ring")),
    "J_p > 2 J_d": ("[rotor_stack]\nJ_polar = 2.0e-4\n", ("rotor_stack.J_polar", "J_diametral")),
    "housing inertias off the triangle": ("[housing]\nJ = [1.0e-3, 2.5e-3, 5.0e-3]\n", ("housing.J", "J[2]")),
    "meshing gears of two modules": ("[gears]\nmodule = [0.6e-3, 0.7e-3, 1.0e-3, 1.0e-3]\n",
                                     ("gears.module", "z1 and z2")),
    "[ranges] gap beyond the model": ("[ranges]\nbearing_gap_m = [0.0, 5e-4]\n", ("[ranges]", "bearing_gap_m")),
    "[ranges] force beyond the bearing's table": ("[ranges]\nforce_N = [1.0, 100000.0]\n", ("[ranges]", "force_N")),
    "grooves at the ball's curvature": ("[bearing]\nf_i = 0.5000000001\nf_o = 0.5000000001\n",
                                        ("f_i", "groove", "no room", "0.52")),
    "[tolerances] of 1e-300": ("[tolerances]\nclearance_rel = 1e-300\n", ("tolerances.clearance_rel", "1e-06")),
    "drivetrain [tolerances] of 1e-300": ("[tolerances]\nbearing_scale = 1e-300\n", ("tolerances.bearing_scale",)),
}


@pytest.mark.parametrize("label", IMPOSSIBLE)
def test_an_impossible_configuration_is_refused_at_the_check(label, tmp_path, capsys):
    text, words = IMPOSSIBLE[label]
    path = tmp_path / "machine.toml"
    path.write_text(text)
    fails_cleanly(capsys, ["config", "check", path], path, *words)


def test_the_reference_and_its_template_pass_the_check(tmp_path, capsys):
    """The checks refuse only what no machine has: the reference configuration, written out in full, passes."""
    path = tmp_path / "full.toml"
    path.write_text(support_template())
    assert main(["config", "check", str(path)]) == 0, capsys.readouterr().err


def test_the_simulated_rig_refuses_the_close_viscosity_points_too(tmp_path, capsys):
    config = tmp_path / "oil.toml"
    config.write_text(IMPOSSIBLE["viscosity points 0.5 degC apart"][0])
    (tmp_path / "c.csv").write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    fails_cleanly(capsys, ["rig", "simulate", tmp_path / "c.csv", "--config", config, "-o", tmp_path / "sim",
                           "--duration", "0.05", "--settle", "0.01", "--quiet"], config, "viscosity_points")
    assert not (tmp_path / "sim").exists()


@pytest.mark.parametrize("modes", ["-1", "0"])
def test_config_check_refuses_a_count_of_modes_below_one(modes, tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text("[tolerances]\nbearing_scale = 0.1\n")
    fails_cleanly(capsys, ["config", "check", "--modes", modes, path], f"--modes {modes}")


@pytest.mark.parametrize("text, kind", [
    ("\ufeff[sfd]\nc = 1.5e-4\n", "a support configuration"),
    ("\ufeff# my machine\n[rig]\nmass_kg = 300.0\n", "a support configuration"),
    ("[tolerances]\nbearing_scale = 0.1\n", "a drivetrain configuration"),
    ("[tolerances]\nclearance_rel = 0.1\n", "a support configuration"),
])
def test_a_valid_file_is_read_as_written(text, kind, tmp_path, capsys):
    path = tmp_path / "machine.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["config", "check", str(path)]) == 0
    assert kind in capsys.readouterr().out


# -- surrogates and their machine --------------------------------------------------------------------------
def test_training_on_another_machines_dataset_is_refused(trained, tmp_path, capsys):
    other = tmp_path / "b.toml"
    other.write_text("[sfd]\nc = 1.6e-4\n")
    fails_cleanly(capsys, ["surrogate", "train", trained / "ds.parquet", "--config", other, "-o", tmp_path / "gp"],
                  other, "another machine", "the reference")
    assert not (tmp_path / "gp").exists()


@pytest.mark.parametrize("label, text", [
    ("empty", ""), ("one comment", "# the rig in hall 3\n"), ("a reference value", "[sfd]\nc = 1.5e-4\n"),
    ("the full template", None),
])
def test_predicting_with_the_training_machine_written_another_way_is_accepted(label, text, trained, tmp_path,
                                                                               capsys):
    config = tmp_path / "a.toml"
    config.write_text(support_template() if text is None else text)
    (tmp_path / "p.csv").write_text("temperature_C,force_N\n50,1200\n")
    assert main(["surrogate", "predict", str(trained / "gp"), str(tmp_path / "p.csv"), "--config", str(config),
                 "-o", str(tmp_path / "pred.csv")]) == 0, capsys.readouterr().err
    other = tmp_path / "b.toml"
    other.write_text("[sfd]\nc = 1.6e-4\n")
    fails_cleanly(capsys, ["surrogate", "predict", trained / "gp", tmp_path / "p.csv", "--config", other, "-o",
                           tmp_path / "pred2.csv"], "another machine")


# -- measurements ------------------------------------------------------------------------------------------
HEAD = "temperature_C,force_N,frequency_Hz,stiffness_N_per_m,damping_Ns_per_m"
ROWS = ["30,1200,40,2e7,9000", "80,1200,40,1.5e7,7000", "30,2400,80,2.1e7,8000", "80,2400,80,1.6e7,6500"]


@pytest.mark.parametrize("label, text, words", [
    ("a tiny sigma", HEAD + ",stiffness_sigma,damping_sigma\n" + "\n".join(r + ",1e-300,1e-300" for r in ROWS),
     ("row 2", "stiffness_sigma", "1e-300")),
    ("a tiny frequency", HEAD + "\n" + "\n".join(r.replace(",40,", ",1e-300,") for r in ROWS),
     ("row 2", "frequency_Hz")),
    ("a header of semicolons and commas", HEAD.replace(",", ";") + ",x\n1;2", ("semicolons", "commas")),
])
def test_measurements_that_cannot_be_used_are_refused_naming_the_cell(label, text, words, tmp_path, capsys):
    path = tmp_path / "m.csv"
    path.write_text(text + "\n")
    fails_cleanly(capsys, ["diagnose", path, "--no-progress"], path, *words)


def test_a_semicolon_csv_with_decimal_commas_reads_as_its_comma_twin(tmp_path):
    from uq.diagnosis.measurements.support import read_measurements

    comma = tmp_path / "comma.csv"
    comma.write_text(HEAD + "\n" + "\n".join(ROWS) + "\n")
    excel = tmp_path / "excel.csv"
    excel.write_text("\ufeff" + HEAD.replace(",", ";") + "\n" + "\n".join(
        r.replace(",", ";").replace("1.5e7", "1,5e7").replace("2.1e7", "2,1e7").replace("1.6e7", "1,6e7")
        for r in ROWS) + "\n", encoding="utf-8")
    a, b = read_measurements(comma), read_measurements(excel)
    assert (a.y == b.y).all() and (a.sigma == b.sigma).all()  # the same numbers, exactly


def test_the_measurement_file_is_recorded_as_it_was_read(tmp_path, capsys, monkeypatch):
    path = tmp_path / "m.csv"
    path.write_text(HEAD + "\n" + "\n".join(ROWS) + "\n")
    read = hashlib.sha256(path.read_bytes()).hexdigest()
    from uq.diagnosis import selection

    real = selection.diagnose

    def replaced_meanwhile(*args, **kwargs):
        path.write_text("replaced during the run")
        return real(*args, **kwargs)

    monkeypatch.setattr(selection, "diagnose", replaced_meanwhile)
    monkeypatch.setattr("uq.diagnosis.diagnose", replaced_meanwhile)
    assert main(["diagnose", str(path), "--only", "interface_compliance", "--no-progress", "-o",
                 str(tmp_path / "out")]) == 0, capsys.readouterr().err
    meta = json.loads((tmp_path / "out" / "report.json").read_text())
    assert meta["input_files"][str(path)]["sha256"] == read != hashlib.sha256(path.read_bytes()).hexdigest()


# -- twinrig report: only the run's own files -------------------------------------------------------------
@pytest.fixture(scope="module")
def finished_run(assets, tmp_path_factory):
    folder = tmp_path_factory.mktemp("finished") / "diagnosis"
    assert main(["diagnose", str(assets / "m.csv"), "--only", "interface_compliance", "--no-progress", "-o",
                 str(folder)]) == 0
    return folder


def _edited(run: Path, tmp_path: Path, **fields) -> Path:
    import shutil

    copy = tmp_path / "run"
    shutil.copytree(run, copy)
    meta = json.loads((copy / "report.json").read_text())
    meta.update(fields)
    (copy / "report.json").write_text(json.dumps(meta))
    return copy


@pytest.mark.parametrize("value", [5, None, True, "x.png", {"a": 1}, [1], [None]])
def test_report_refuses_a_figures_field_that_is_not_a_list_of_names(value, finished_run, tmp_path, capsys):
    run = _edited(finished_run, tmp_path, figures=value)
    fails_cleanly(capsys, ["report", run, "-o", tmp_path / "index.html"], "report.json", "figures")


@pytest.mark.parametrize("field, value", [("title", 5), ("headline", None), ("status", 5), ("status", "great"),
                                          ("truth", 3), ("created", ["today"])])
def test_report_refuses_other_fields_of_the_wrong_type(field, value, finished_run, tmp_path, capsys):
    run = _edited(finished_run, tmp_path, **{field: value})
    fails_cleanly(capsys, ["report", run, "-o", tmp_path / "index.html"], "report.json")


@pytest.mark.parametrize("where", ["absolute", "parent", "link"])
def test_report_never_links_a_file_outside_the_run(where, finished_run, tmp_path, capsys):
    secret = tmp_path / "secret.txt"
    secret.write_text("secret")
    run = _edited(finished_run, tmp_path)
    (run / "link.png").symlink_to(secret)
    figure = {"absolute": str(secret), "parent": "../secret.txt", "link": "link.png"}[where]
    meta = json.loads((run / "report.json").read_text())
    (run / "report.json").write_text(json.dumps(meta | {"figures": [figure]}))
    fails_cleanly(capsys, ["report", run, "-o", tmp_path / "index.html"], "report.json", figure)
    assert not (tmp_path / "index.html").exists()


def test_report_refuses_a_figure_changed_since_the_run_and_a_run_without_its_page(finished_run, tmp_path, capsys):
    run = _edited(finished_run, tmp_path)
    figure = run / json.loads((run / "report.json").read_text())["figures"][0]
    figure.write_bytes(figure.read_bytes() + b"edited")
    fails_cleanly(capsys, ["report", run, "-o", tmp_path / "index.html"], figure.name, "SHA-256")
    (run / "report.html").unlink()
    fails_cleanly(capsys, ["report", run, "-o", tmp_path / "index.html"], "report.html", "did not finish")


def test_report_indexes_a_finished_run_with_its_first_figure(finished_run, tmp_path, capsys):
    assert main(["report", str(finished_run), "-o", str(tmp_path / "index.html")]) == 0
    assert "data:image/png;base64," in (tmp_path / "index.html").read_text()
