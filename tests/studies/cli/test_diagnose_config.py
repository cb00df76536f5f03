"""`twinrig diagnose --config` and `twinrig study hidden-effect --config`: the user's machine is the baseline,
and the outputs carry its configuration."""
import json

import numpy as np
import pytest

from physics.rig import Rig
from studies.cli.main import main
from tests.uq.diagnosis.machines import USER_DRIVETRAIN_TOML, USER_SUPPORT_TOML, user_drivetrain, user_support
from uq.diagnosis.calibration.forward_rig import RigForward
from uq.diagnosis.synthetic import (
    DEMO_MAGNITUDES,
    drivetrain_measurements,
    hidden_effect_measurements,
    rig_test_matrix,
    synthetic_measurements,
)


@pytest.fixture()
def machine(tmp_path):
    path = tmp_path / "machine.toml"
    path.write_text(USER_SUPPORT_TOML)
    return path


def test_diagnose_config_finds_the_effect_of_the_users_support(tmp_path, machine):
    df = hidden_effect_measurements({"oring_support": DEMO_MAGNITUDES["oring_support"]}, seed=0, model=user_support())
    df.to_csv(tmp_path / "m.csv", index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(tmp_path / "m.csv"), "--config", str(machine), "--json", str(out),
                 "--no-progress"]) == 0
    d = json.loads(out.read_text())
    assert d["selected"] == ["oring_support"] and d["verdict"] == "explained"
    assert d["configuration"]["text"] == USER_SUPPORT_TOML and d["configuration"]["source"] == str(machine)
    assert "sfd.flavour" in d["configuration"]["from_reference"] and len(d["configuration"]["sha256"]) == 64
    prior = {n["name"]: n["prior"] for n in d["nuisances"]}
    assert prior["clearance_m"] == 0.25e-3 and prior["mass_kg"] == 45.0  # centred on the file's values
    # without --config the same file is data from another machine: the warning, no effect
    assert main(["diagnose", str(tmp_path / "m.csv"), "--json", str(out), "--no-progress", "--overwrite"]) == 0
    d = json.loads(out.read_text())
    assert d["verdict"] == "mismatch" and d["selected"] == [] and d["configuration"] is None


def test_diagnose_config_on_the_rig_and_bad_files(tmp_path, machine, capsys):
    cond = rig_test_matrix().iloc[::3]
    fw = RigForward(cond, model=Rig(support=user_support()))
    synthetic_measurements(fw.predict(fw.mean), cond, repeats=2, seed=0).to_csv(tmp_path / "m.csv", index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(tmp_path / "m.csv"), "--model", "rig", "--config", str(machine), "--json", str(out),
                 "--no-progress"]) == 0
    d = json.loads(out.read_text())
    assert d["verdict"] == "adequate" and d["configuration"]["text"] == USER_SUPPORT_TOML
    assert {n["name"]: n["prior"] for n in d["nuisances"]}["cage_stiffness_N_per_m"] == 5e6
    capsys.readouterr()
    bad = tmp_path / "bad.toml"
    bad.write_text("[sfd]\nradius = 0.06\n")
    assert main(["diagnose", str(tmp_path / "m.csv"), "--config", str(bad)]) == 2
    assert "bad.toml" in capsys.readouterr().err
    # a support file given for the drivetrain: refused by the drivetrain's loader, naming the file
    assert main(["diagnose", str(tmp_path / "m.csv"), "--model", "drivetrain", "--config", str(machine)]) == 2
    assert "machine.toml" in capsys.readouterr().err


def test_diagnose_model_drivetrain_config_finds_the_effect(tmp_path):
    config = tmp_path / "drive.toml"
    config.write_text(USER_DRIVETRAIN_TOML)
    df = drivetrain_measurements({"clutch_lash": {"lash_torque_Nm": 20.0}}, torques=np.geomspace(2.0, 100.0, 6),
                                 n_modes=5, repeats=2, seed=1, model=user_drivetrain())
    df.to_csv(tmp_path / "modes.csv", index=False)
    out = tmp_path / "d.json"
    assert main(["diagnose", str(tmp_path / "modes.csv"), "--model", "drivetrain", "--config", str(config),
                 "--json", str(out), "--no-progress"]) == 0
    d = json.loads(out.read_text())
    assert d["selected"] == ["clutch_lash"] and d["verdict"] == "explained" and d["model"] == "drivetrain"
    assert d["configuration"]["text"] == USER_DRIVETRAIN_TOML


def test_study_hidden_effect_config(tmp_path, machine, capsys):
    out = tmp_path / "study"
    assert main(["study", "hidden-effect", "-o", str(out), "--effect", "fluid_inertia", "--config", str(machine)]) == 0
    d = json.loads((out / "diagnosis.json").read_text())
    assert d["selected"] == ["fluid_inertia"] and d["verdict"] == "explained"
    assert d["configuration"]["sha256"] and d["configuration"]["text"] == USER_SUPPORT_TOML
    assert "as expected" in capsys.readouterr().out
    null = tmp_path / "null"
    assert main(["study", "hidden-effect", "-o", str(null), "--effect", "none", "--config", str(machine)]) == 0
    d = json.loads((null / "diagnosis.json").read_text())
    assert d["verdict"] == "adequate" and d["configuration"]["source"] == str(machine)
