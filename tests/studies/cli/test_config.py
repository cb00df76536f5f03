"""`twinrig config init|check` and `--config` on the support's and the rig's commands: the user's machine
reaches the model, and a malformed file is one line naming the file, the key and the fix (exit 2)."""
import json

import numpy as np
import pandas as pd
import pytest

from physics.numerics.configuration import text_hash
from physics.support.bearing_kinds import RadialBallBearing
from physics.support.cage import SquirrelCage
from physics.support.lubricant import Lubricant
from physics.support.model import SupportModel
from physics.support.sfd import SqueezeFilmDamper
from studies.cli.main import main
from tests.helpers import MALFORMED_SUPPORT

# a machine that differs from the reference in every component: oil, damper, bearing kind, cage, mass, oil flow
EVERY_COMPONENT = """
[rig]
mass_kg = 45.0
oil_flow_L_per_min = 1.2
[lubricant]
viscosity_points = [[40.0, 46.0], [100.0, 6.8]]
rho_ref = 860.0
c_p = 2000.0
[sfd]
R = 0.0635
L = 0.0254
c = 0.25e-3
[bearing]
type = "radial"
Z = 10
D_w = 12.7e-3
d_m = 0.1
gap = 4e-6
[cage]
K_sc = 5.0e6
"""
POINTS = pd.DataFrame({"temperature_C": [30.0, 45.0, 70.0], "force_N": [150.0, 400.0, 700.0],
                       "frequency_Hz": [40.0, 90.0, 160.0]})


def python_model_of_every_component() -> SupportModel:
    """The same machine built in Python from the same values, without the file."""
    oil = Lubricant.from_two_points(40.0, 46.0, 100.0, 6.8, rho_ref=860.0, c_p=2000.0)
    return SupportModel(lubricant=oil, sfd=SqueezeFilmDamper(R=0.0635, L=0.0254, c=0.25e-3),
                        bearing=RadialBallBearing(Z=10, D_w=12.7e-3, d_m=0.1, gap=4e-6),
                        cage=SquirrelCage(K_sc=5.0e6), mass=45.0, oil_flow=1.2e-3 / 60.0)


@pytest.fixture()
def machine(tmp_path):
    path = tmp_path / "machine.toml"
    path.write_text(EVERY_COMPONENT, encoding="utf-8")
    return path


def test_predict_support_on_a_configuration_is_the_python_model_of_the_same_values(tmp_path, machine, capsys):
    POINTS.to_csv(tmp_path / "points.csv", index=False)
    assert main(["predict", "support", str(tmp_path / "points.csv"), "--config", str(machine),
                 "-o", str(tmp_path / "out.csv")]) == 0
    assert f"configuration {machine}" in capsys.readouterr().err  # says which file and how many reference keys
    got = pd.read_csv(tmp_path / "out.csv")
    want = python_model_of_every_component().evaluate(POINTS)
    # the same arithmetic on the same values; the CSV's 17 significant digits round-trip exactly
    for name in ("stiffness_N_per_m", "damping_Ns_per_m"):
        np.testing.assert_allclose(got[name], want[name], rtol=1e-9)
    reference = SupportModel.reference().evaluate(POINTS.assign(force_N=[1200.0, 2200.0, 3200.0]))
    assert not np.allclose(got.damping_Ns_per_m, reference.damping_Ns_per_m, rtol=0.5)


def test_config_init_writes_a_template_that_loads_as_the_reference(tmp_path, capsys):
    template = tmp_path / "support.toml"
    assert main(["config", "init", "support", "-o", str(template)]) == 0
    text = template.read_text()
    assert "range [0.001, 0.5] m" in text and 'type = "radial"' in text  # units, ranges, the alternatives
    assert SupportModel.from_toml(template) == SupportModel.reference()
    assert main(["config", "check", str(template)]) == 0
    out = capsys.readouterr().out
    assert "Walther A = 9.53082" in out and "K_n = 1.26167e+10" in out and "natural frequency" in out
    assert main(["config", "init", "support", "-o", str(template)]) == 2  # an existing file: --overwrite only


def test_config_check_of_a_drivetrain_file_prints_its_first_modes(tmp_path, capsys):
    template = tmp_path / "drive.toml"
    assert main(["config", "init", "drivetrain", "-o", str(template)]) == 0
    capsys.readouterr()
    assert main(["config", "check", str(template), "--modes", "3"]) == 0
    out = capsys.readouterr().out
    assert "a drivetrain configuration" in out and "frequency_Hz" in out


@pytest.mark.parametrize("text, words", MALFORMED_SUPPORT)
def test_a_malformed_configuration_exits_2_with_one_line(tmp_path, capsys, text, words):
    path = tmp_path / "my.toml"
    path.write_text(text, encoding="utf-8")
    assert main(["predict", "support", "--config", str(path), "--temperature", "30", "--force", "1200",
                 "--frequency", "40"]) == 2
    err = [line for line in capsys.readouterr().err.splitlines() if line.startswith("twinrig: error")]
    assert len(err) == 1 and str(path) in err[0]
    for word in words:
        assert word in err[0]


def test_dataset_and_surrogate_carry_the_configuration_and_refuse_another_machine(tmp_path, machine, capsys):
    ds = tmp_path / "ds.parquet"
    assert main(["dataset", "generate", "--config", str(machine), "--n", "24", "-o", str(ds), "--no-progress"]) == 0
    from uq.datasets import load

    dataset = load(ds)
    record = dataset.metadata["model"]["config"]["configuration"]
    assert record["sha256"] == text_hash(machine.read_text()) and "sfd.flavour" in record["from_reference"]
    # the sampled box is the configuration's own: clearance 0.85 .. 1.15 times its 0.25 mm
    assert dataset.inputs.clearance_m.between(0.85 * 0.25e-3, 1.15 * 0.25e-3).all()
    reference = SupportModel.reference().evaluate(dataset.inputs.assign(bearing_gap_m=dataset.inputs.bearing_gap_m))
    assert not np.allclose(dataset.outputs.stiffness_N_per_m, reference.stiffness_N_per_m, rtol=0.1)
    gp = tmp_path / "gp"
    assert main(["surrogate", "train", str(ds), "-o", str(gp), "--no-progress"]) == 0
    meta = json.loads((gp / "metadata.json").read_text())
    assert meta["configuration"]["sha256"] == record["sha256"]
    # predict fills a missing input from the surrogate's own box, never the reference's
    pd.DataFrame({"temperature_C": [50.0], "force_N": [300.0], "frequency_Hz": [80.0],
                  "cage_stiffness_N_per_m": [5e6], "bearing_gap_m": [4e-6]}).to_csv(tmp_path / "p.csv", index=False)
    capsys.readouterr()
    assert main(["surrogate", "predict", str(gp), str(tmp_path / "p.csv"), "-o", str(tmp_path / "o.csv"),
                 "--config", str(machine)]) == 0
    err = capsys.readouterr().err
    assert "centre of the surrogate's training box: clearance_m = 0.00025" in err
    assert pd.read_csv(tmp_path / "o.csv").clearance_m.iloc[0] == pytest.approx(0.25e-3, rel=1e-12)
    other = tmp_path / "other.toml"
    other.write_text("[cage]\nK_sc = 2.5e7\n")
    assert main(["surrogate", "predict", str(gp), str(tmp_path / "p.csv"), "-o", str(tmp_path / "o2.csv"),
                 "--config", str(other)]) == 2
    assert "is not the one the surrogate" in capsys.readouterr().err
    ref_ds = tmp_path / "ref.parquet"
    assert main(["dataset", "generate", "--n", "8", "-o", str(ref_ds), "--no-progress"]) == 0
    assert main(["surrogate", "validate", str(gp), str(ref_ds), "--no-progress"]) == 2  # data of another machine
    assert "is not the one the surrogate" in capsys.readouterr().err


def test_rig_simulate_and_identify_run_the_configured_rig(tmp_path, capsys):
    config = tmp_path / "cage.toml"
    config.write_text("[cage]\nK_sc = 2.6e7\n[rig]\nmass_kg = 250.0\n")
    (tmp_path / "c.csv").write_text("temperature_C,force_N,frequency_Hz\n30,1200,40\n")
    identified = {}
    for name, extra in (("ref", []), ("mine", ["--config", str(config)])):
        assert main(["rig", "simulate", str(tmp_path / "c.csv"), "-o", str(tmp_path / name), "--duration", "0.1",
                     "--settle", "0.05", "--quiet", *extra]) == 0
        meta = json.loads(next((tmp_path / name).glob("*.json")).read_text())
        assert meta["mass_kg"] == (250.0 if name == "mine" else 311.6)
        assert meta.get("configuration_sha256") == (text_hash(config.read_text()) if name == "mine" else None)
        assert main(["identify", str(tmp_path / name), "-o", str(tmp_path / f"{name}.csv")]) == 0
        identified[name] = pd.read_csv(tmp_path / f"{name}.csv").stiffness_N_per_m.iloc[0]
    # the identified K is the configured rig's own first-harmonic K (the rig's 0.5 % acceptance), not the reference's
    from physics.rig import Rig, harmonic_balance

    cond = dict(temperature_C=[30.0], force_N=[1200.0], frequency_Hz=[40.0])
    for name, rig in (("mine", Rig.from_toml(config)), ("ref", Rig())):
        z = harmonic_balance(rig, cond).shaft_phasor[0]
        K = (1200.0 / z).real + rig.support.mass * (2 * np.pi * 40.0) ** 2
        assert identified[name] == pytest.approx(K, rel=5e-3)
    assert abs(identified["mine"] / identified["ref"] - 1.0) > 0.02


def test_sobol_support_runs_on_the_configuration(tmp_path):
    import warnings
    from pathlib import Path

    example = Path(__file__).resolve().parents[3] / "docs" / "examples" / "damper-test-article.toml"
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", message=".*ASTM D341")  # its ISO VG 2 oil
        assert main(["study", "sobol-support", "-o", str(tmp_path / "s"), "--n", "128", "--n-gp", "16", "--no-nn",
                     "--config", str(example)]) == 0
    report = json.loads((tmp_path / "s" / "report.json").read_text())
    assert report["configuration"]["sha256"] == text_hash(example.read_text())  # the run block's configuration
    indices = pd.read_csv(tmp_path / "s" / "indices.csv")
    direct = indices[(indices.method == "direct") & (indices.output == "stiffness_N_per_m")].set_index("input").ST
    # the damper on its centring spring: the spring decides K (ST 0.97 at this n; the reference support's
    # cage has ST 0.09, its bearing and force decide), and there is no bearing gap to sample
    assert direct["cage_stiffness_N_per_m"] > 0.8 and "bearing_gap_m" not in direct.index


class Captured(BaseException):
    """Raised by a stand-in study: carries the rig the command built (the studies themselves take minutes).
    Not an ``Exception``, which the command line would report as a bug: it passes through ``main``."""


@pytest.mark.parametrize("module, argv, conditions", [
    ("studies.scatter", ["study", "scatter"], True),
    ("studies.rig_vs_model", ["study", "rig-vs-model"], False),
    ("studies.multifidelity", ["study", "multifidelity"], True),
])
def test_the_rig_studies_get_the_configured_rig(tmp_path, monkeypatch, module, argv, conditions):
    import importlib

    def stand_in(output, *args, rig=None, **kwargs):
        raise Captured(rig, kwargs.get("conditions"))

    monkeypatch.setattr(importlib.import_module(module), "run", stand_in)
    config = tmp_path / "cage.toml"
    config.write_text("[cage]\nK_sc = 2.6e7\n[rig]\njournal_mass_kg = 3.0\n")
    (tmp_path / "c.csv").write_text("temperature_C,force_N,frequency_Hz\n40,300,60\n50,600,60\n")
    extra = ["--conditions", str(tmp_path / "c.csv")] if conditions else []
    with pytest.raises(Captured) as got:
        main([*argv, "-o", str(tmp_path / "out"), "--config", str(config), *extra])
    rig, given = got.value.args
    assert rig.support.cage.K_sc == 2.6e7 and rig.journal_mass == 3.0
    assert rig.support.configuration.sha256 == text_hash(config.read_text())
    if conditions:  # the user's test conditions, not the paper's
        assert given.force_N.tolist() == [300.0, 600.0] and given.frequency_Hz.tolist() == [60.0, 60.0]


def test_the_multifidelity_box_follows_a_configurations_own_ranges(tmp_path):
    from physics.rig import Rig
    from studies.multifidelity_runs import rig_space

    (tmp_path / "empty.toml").write_text("")
    (tmp_path / "mine.toml").write_text("[ranges]\nforce_N = [100.0, 800.0]\n")
    paper = {p.name: (p.low, p.high) for p in rig_space(Rig()).parameters}
    assert {p.name: (p.low, p.high) for p in rig_space(Rig.from_toml(tmp_path / "empty.toml")).parameters} == paper
    mine = {p.name: (p.low, p.high) for p in rig_space(Rig.from_toml(tmp_path / "mine.toml")).parameters}
    assert mine["force_N"] == (100.0, 800.0) and mine["temperature_C"] == paper["temperature_C"]


def test_the_multifidelity_low_fidelity_runs_the_configured_rig(tmp_path):
    from physics.rig import Rig, harmonic_balance
    from surrogates.multifidelity import MultiFidelitySurrogate

    text = "[cage]\nK_sc = 2.6e7\n"
    (tmp_path / "cage.toml").write_text(text)
    X = pd.DataFrame({"temperature_C": [30.0, 60.0], "force_N": [1200.0, 2000.0]})
    mine = MultiFidelitySurrogate(rig_config=text)
    mine.output_names_ = ["stiffness_N_per_m", "damping_Ns_per_m"]
    got = mine.low_fidelity_values(X)
    rig = Rig.from_toml(tmp_path / "cage.toml")
    cond = dict(temperature_C=X.temperature_C.to_numpy(), force_N=X.force_N.to_numpy(), frequency_Hz=[40.0, 40.0])
    z = harmonic_balance(rig, cond, n_grid=40).shaft_phasor
    K = (X.force_N.to_numpy() / z).real + rig.support.mass * (2 * np.pi * 40.0) ** 2
    np.testing.assert_allclose(got.stiffness_N_per_m, K, rtol=1e-12)  # the same balance on the same rig
    assert mine.get_params()["rig_config"] == text  # saved with the surrogate's hyper-parameters
