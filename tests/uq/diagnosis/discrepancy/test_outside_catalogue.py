"""The diagnosis on data not made with the catalogue (tests/uq/diagnosis/generator.py): it must not mislead."""
import json

import numpy as np
import pytest

from physics.effects import catalogue
from physics.effects.support import ORingSupport
from tests.uq.diagnosis.generator import CASES, drivetrain_frequencies
from tests.uq.diagnosis.hits import judge, ladder_never_rises
from uq.diagnosis import diagnose
from uq.diagnosis.calibration.forward_drivetrain import modes, reference_drivetrain
from uq.diagnosis.calibration.forward_support import SupportForward
from uq.diagnosis.calibration.limits import PHYSICAL_LIMITS, limit_of
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.discrepancy.drivetrain import BodyCorrection
from uq.diagnosis.ladder.refit import cross_validate, refit
from uq.diagnosis.measurements.support import validate_measurements
from uq.diagnosis.targets import as_target

CONTRACT = {"hook", "explains", "delta_bic", "input", "shape", "statement"}


@pytest.fixture(scope="module")
def cage_by_force():
    return diagnose(CASES["support: cage stiffness falling with force"].make(0))


def test_outside_the_catalogue_names_the_hook_not_an_effect(cage_by_force):
    d = cage_by_force
    out = json.loads(json.dumps(d.to_dict()))  # serialisable
    # outside the catalogue: no catalogue effect claimed, neither adequate nor explained
    assert out["selected"] == [] and out["verdict"] == Verdict.UNEXPLAINED
    top = out["discrepancy"][0]
    assert set(top) == CONTRACT and set(top["shape"]) == {"x", "y", "y_std"}  # the schema of the issue, exactly
    assert top["hook"] == "cage_stiffness" and top["input"] == "force_N"
    # the correction removes the whole excess: the hidden 6 %/kN fall is linear in F, the basis has log F to P_2
    assert top["explains"] > 0.95
    y, x = np.array(top["shape"]["y"]), np.array(top["shape"]["x"])
    # the cage factor falls with force by the hidden amount: 1 - 0.06 F / kN, 12 % from 1.2 to 3.2 kN, within the
    # nuisance prior (5 %) that can shift the level but not the slope (3 % slack for the noise)
    assert (y[0] - y[-1]) / y[0] == pytest.approx(0.06 * (x[-1] - x[0]) / 1000 / (1 - 0.06 * x[0] / 1000), abs=0.03)
    assert "falling with force" in top["statement"]
    assert out["explanation"]["best"] == "discrepancy"
    assert "cage_stiffness" in d.summary()


def test_nuisances_are_reported_with_their_shift(cage_by_force):
    rows = {n["name"]: n for n in cage_by_force.to_dict()["nuisances"]}
    assert set(rows) == {"clearance_m", "cage_stiffness_N_per_m", "bearing_gap_m", "mass_kg"}
    cage = rows["cage_stiffness_N_per_m"]
    # the shift in sigma is (value - prior) / prior_sd, exactly
    assert cage["baseline_shift_sigma"] == pytest.approx((cage["baseline_value"] - cage["prior"]) / cage["prior_sd"])
    # the stiffness falls 7-19 % over the forces: the calibrated cage moves down by more than 2 sigma of its 5 %
    assert cage["baseline_shift_sigma"] < -2.0 and "absorbing" in cage["absorbing"]
    nominal = cage_by_force.to_dict()["nominal"]
    # the nominal model (priors' means) misfits more than the calibrated baseline: calibration can only lower chi2
    assert nominal["chi2_per_dof"] > cage_by_force.ladder[0].chi2_per_dof


def test_a_candidate_beyond_its_bound_is_refitted_within_its_physical_limit():
    meas = validate_measurements(CASES["support: O-ring damping 4e4 > bound"].make(0))
    oring = ORingSupport(form="viscous")  # the catalogue's default ring is hysteretic; its viscous option
    c = refit(as_target("support").case(meas), [oring], _baseline(meas), 1.0)
    # the hidden ring is C = 4e4 N s/m (1 - 5e-3 (T - 20)): the viscous form, twice its 2e4 plausible bound
    assert set(c.beyond) == {"oring_support.C_o"}
    assert c.beyond["oring_support.C_o"] == pytest.approx(4e4, rel=0.05)  # 2 % noise on C, 72 rows
    assert c.at_limit == ()  # within the physical limit, 1e5 N s/m
    assert c.chi2_nu < 1.5  # the refit explains the data (chi2/nu from about 400)


def _baseline(meas):
    from uq.diagnosis.calibration.fit import calibrate

    return calibrate(meas)


def test_physical_limits_hold_the_plausible_range():
    for e in catalogue("support") + catalogue("drivetrain"):
        for q in e.parameters:
            name = f"{e.name}.{q.name}"
            assert name in PHYSICAL_LIMITS  # every catalogue parameter has a documented physical limit
            lo, hi = limit_of(name, q)
            assert lo <= q.bounds[0] and hi >= q.bounds[1]


def test_grouped_cv_of_the_baseline_on_null_data_is_about_one():
    meas = validate_measurements(CASES["support: null"].make(1))
    fw = SupportForward(meas.conditions)
    from uq.diagnosis.calibration.fit import calibrate

    base = calibrate(meas, forward=fw)
    cv = cross_validate(as_target("support").case(meas), [], base, fw)
    # left-out standardised errors of a correct model: mean square 1, a little more out of sample (4 nuisances
    # refitted on the rest); 0.6-1.6 for 144 residuals per fold and the fold-to-fold spread
    assert 0.6 < cv < 1.6


def test_bodies_hook_matches_a_scaled_mass_matrix():
    """modes() with an inertia factor on the chainring equals the eigenproblem with M scaled there (closed form:
    the DOFs of the body scaled by sqrt(factor) in M, K unchanged)."""
    model = reference_drivetrain()
    T = np.array([5.0, 50.0])
    lam, _ = modes(model, T, [BodyCorrection("chainring", "inertia")], {"discrepancy:inertia:chainring":
                                                                        {"c0": np.log(1.3)}})
    f = np.sqrt(lam[:, :6]) / (2 * np.pi)
    ref = drivetrain_frequencies(T, 6, body="chainring", inertia_factor=1.3)
    # the same generalised eigenproblem, two ways: equal to the round-off of two factorisations (eigenvalues
    # spread over 1e4 in w^2 lose about 1e-9 on the lowest)
    assert np.allclose(f, ref, rtol=1e-8)
    lam0, _ = modes(model, T)
    assert not np.allclose(lam[:, :6], lam0[:, :6], rtol=1e-4)  # and it does change the modes


def test_generator_does_not_reuse_catalogue_classes():
    import ast
    import inspect

    from tests.uq.diagnosis import generator

    tree = ast.parse(inspect.getsource(generator))
    imported = {a.name for node in ast.walk(tree) if isinstance(node, ast.ImportFrom) for a in node.names}
    modules = {node.module for node in ast.walk(tree) if isinstance(node, ast.ImportFrom)}
    names = {type(e).__name__ for e in catalogue("support") + catalogue("drivetrain")}
    assert not (imported & (names | {"catalogue", "SUPPORT_EFFECTS", "DRIVETRAIN_EFFECTS", "CATALOGUES"}))
    assert not modules & {"physics.effects.support", "physics.effects.drivetrain", "uq.diagnosis.synthetic"}


def test_judge_rules():
    case = CASES["support: cage stiffness falling with force"]
    ladder = [{"chi2_per_dof": 9.0, "cv_error": 9.5}, {"chi2_per_dof": 8.0, "cv_error": 9.9}]
    assert not ladder_never_rises({"ladder": ladder})  # the CV error rose at the second rung
    out = {"selected": [], "verdict": "unexplained", "ladder": ladder[:1], "discrepancy": [{"hook": "cage_stiffness"}]}
    assert judge(case, out)[0]
    assert not judge(case, {**out, "selected": ["cage_softening"]})[0]  # a catalogue effect claimed: a miss


# -- slow: the whole hit table and the null false-alarm rates --------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in CASES if not n.startswith("rig")])
def test_hit_table(name):
    case = CASES[name]
    out = diagnose(case.make(0), model=case.model).to_dict()
    hit, why = judge(case, out)
    assert hit, why


@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in CASES if n.startswith("rig")])
def test_hit_table_rig(name):  # 10-40 s a case on 2 loaded cores (about 6 min before the faster harmonic balance)
    case = CASES[name]
    hit, why = judge(case, diagnose(case.make(0), model=case.model).to_dict())
    assert hit, why


@pytest.mark.slow
@pytest.mark.parametrize("model", ["support", "rig", "drivetrain"])
def test_false_alarm_rate_on_100_null_seeds(model):
    from benchmarks.null_study import clopper_pearson

    make = CASES[f"{model}: null"].make
    alarms = sum(bool(diagnose(make(1000 + s), model=model).selected) for s in range(100))
    lo, hi = clopper_pearson(alarms, 100)
    print(f"{model}: false alarms {alarms}/100, 95 % CI [{lo:.3f}, {hi:.3f}]")
    assert alarms <= 5  # the bar: at most 5 % on 100 seeds


@pytest.mark.slow
def test_study_hidden_effect_drivetrain(tmp_path, capsys):
    from studies.cli.main import main

    assert main(["study", "hidden-effect", "--model", "drivetrain", "--effect", "mesh_load_stiffening",
                 "-o", str(tmp_path)]) == 0
    out = json.loads((tmp_path / "diagnosis.json").read_text())
    assert out["selected"][0] == "mesh_load_stiffening" and out["hidden"] == {
        "mesh_load_stiffening": {"knee_torque_Nm": 30.0}}
    assert {"parity.png", "candidates.png", "ladder.png", "residuals_baseline.png"} <= {p.name for p in
                                                                                         tmp_path.iterdir()}
    assert "as expected" in capsys.readouterr().out
