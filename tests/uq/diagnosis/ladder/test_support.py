"""Diagnosis on data with hidden effects (tier 3): found, error falls to the noise; null data; outside the catalogue."""
import json

import numpy as np
import pytest

from physics.effects import BaseEffect, EffectValues, Parameter, catalogue
from uq.diagnosis import Diagnosis, diagnose
from uq.diagnosis.calibration.adequacy import where
from uq.diagnosis.measurements.support import validate_measurements
from uq.diagnosis.screening.signatures import identifiability
from uq.diagnosis.synthetic import DEMO_MAGNITUDES, DISTORTIONS, hidden_effect_matrix, hidden_effect_measurements

SUPPORT_CATALOGUE = [e.name for e in catalogue("support")]

CONTRACT = {"verdict", "selected", "ranking", "where", "ladder"}
VERDICTS = {"adequate", "explained", "incomplete", "unexplained", "ambiguous"}


def check_found(d, names):
    assert isinstance(d, Diagnosis)
    out = d.to_dict()
    assert set(out["selected"]) == set(names), out["selected"]
    assert out["verdict"] == "explained"
    # the final model is consistent with the noise: the band for chi2/nu
    assert 0.5 <= out["ladder"][-1]["chi2_per_dof"] <= 2.0
    assert out["ladder"][-1]["chi2_per_dof"] < out["ladder"][0]["chi2_per_dof"]
    return out


@pytest.fixture(scope="module")
def seals():
    return diagnose(hidden_effect_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]}, seed=21))


def test_hidden_end_seals_found_and_error_falls(seals):
    out = check_found(seals, ["end_seals"])
    assert out["ranking"][0]["effect"] == "end_seals"
    first, last = out["ladder"][0], out["ladder"][-1]
    # damping: 15 % baseline error falls to the 2 % noise (x1.5 for the spread of one data set)
    assert first["rmse_rel_damping"] > 0.1 and last["rmse_rel_damping"] < 0.03
    fitted = out["ranking"][0]["params"]["seal_fraction"]
    assert abs(fitted / 3e-3 - 1) < 0.1  # recovered to 10 % (Laplace sd is 1.6 %)


def test_json_contract(seals):
    out = json.loads(json.dumps(seals.to_dict()))  # serialisable
    assert set(out) >= CONTRACT and out["verdict"] in VERDICTS
    for row in out["ranking"]:
        assert {"effect", "params", "delta_cv", "delta_bic", "identifiability"} <= set(row)
        assert 0.0 <= row["identifiability"] <= 1.0
        assert (row["delta_cv"] is None) == (row["delta_bic"] <= out["null_threshold_delta_bic"])
    assert {r["effect"] for r in out["ranking"]} == set(SUPPORT_CATALOGUE)
    for w in out["where"]:
        assert w["output"] in ("stiffness", "damping") and 0 <= w["strength"] <= 1
    assert out["ladder"][0]["effects"] == [] and out["ladder"][1]["effects"] == ["end_seals"]
    assert {"rmse_rel_stiffness", "rmse_rel_damping", "chi2_per_dof"} <= set(out["ladder"][0])


def test_null_data_is_adequate():
    d = diagnose(hidden_effect_measurements({}, seed=1001))
    assert d.verdict == "adequate" and d.selected == ()
    assert 0.5 < d.ladder[0].chi2_per_dof < 2.0


def test_effect_outside_catalogue_is_named_by_where():
    d = diagnose(hidden_effect_measurements({}, seed=3, distortion=DISTORTIONS["rising_damping"]))
    assert d.verdict in ("incomplete", "unexplained")
    assert (d.where[0]["output"], d.where[0]["input"]) == ("damping", "frequency_Hz")


def test_where_finds_the_input():
    meas = validate_measurements(hidden_effect_measurements({}, seed=0))
    z = np.random.default_rng(0).standard_normal((meas.n, 2))
    z[:, 1] += np.log(meas.frame["force_N"].to_numpy() / 2000.0) * 3
    found = where(meas, z)
    assert (found[0]["output"], found[0]["input"]) == ("damping", "force_N")
    assert found[0]["strength"] > 0.5
    # pure noise: nothing at 1 % (the six tests make a false entry unlikely, ~6 %; seed fixed)
    assert where(meas, np.random.default_rng(1).standard_normal((meas.n, 2))) == []


def test_identifiability_index():
    rng = np.random.default_rng(0)
    J = rng.standard_normal((50, 3))
    assert identifiability((J @ [1.0, 2.0, 0.0])[:, None], J)[0] == pytest.approx(0.0, abs=1e-12)  # a nuisance shift
    s = rng.standard_normal(50)
    s -= J @ np.linalg.lstsq(J, s, rcond=None)[0]
    assert identifiability(s[:, None], J)[0] == pytest.approx(1.0)  # orthogonal to every nuisance


# -- slow: the acceptance sweep -------------------------------------------------------------------
@pytest.mark.slow
@pytest.mark.parametrize("name", SUPPORT_CATALOGUE)
def test_each_effect_found(name):
    d = diagnose(hidden_effect_measurements({name: DEMO_MAGNITUDES[name]}, seed=7))
    out = check_found(d, [name])
    assert out["ranking"][0]["effect"] == name


@pytest.mark.slow
@pytest.mark.parametrize("name", SUPPORT_CATALOGUE)
def test_each_effect_found_at_twice_smallest_detectable(name):
    probe = diagnose(hidden_effect_measurements({}, seed=8))
    # twice the smallest detectable size, but within the physical bound: the cage softening's smallest
    # detectable 2.1e-4/K (the 5 % chi2/nu gate counted) doubled passes its bound 3.5e-4/K and makes the
    # network invalid; it is hidden at 95 % of the bound instead (1.6x its smallest detectable)
    upper = {q.name: q.bounds[1] for q in next(e for e in catalogue("support") if e.name == name).parameters}
    size = {k: min(2 * v, 0.95 * upper[k]) for k, v in probe.smallest_detectable[name].items()}
    d = diagnose(hidden_effect_measurements({name: size}, seed=9))
    out = check_found(d, [name])
    assert out["ranking"][0]["effect"] == name


@pytest.mark.slow
@pytest.mark.parametrize("pair", [("end_seals", "fluid_inertia"), ("thermal_clearance", "interface_compliance"),
                                  ("oring_support", "full_film")])
def test_pairs_both_found(pair):
    a, b = pair
    d = diagnose(hidden_effect_measurements({a: DEMO_MAGNITUDES[a], b: DEMO_MAGNITUDES[b]}, seed=4))
    check_found(d, [a, b])


@pytest.mark.slow
def test_cage_softening_beside_end_seals_is_at_the_edge_of_the_data():
    """(cage_softening, end_seals), no longer "both found": the softening is bounded by steel's modulus drop
    (3.5e-4/K, ASME TM-1) and its demo 3e-4/K is 1.8 times its smallest detectable size alone (1.6e-4/K, seed 8).
    Its level goes into the cage-stiffness nuisance; what is left, a 2 % slope over 30-100 degC, is mostly
    taken by end_seals' own temperature dependence. After end_seals the model is consistent with the noise
    (chi2/nu 1.04, lack of fit p = 0.19), so no second step can lower chi2/nu by the 5 % a step needs. Seen on
    seeds 4, 5, 6 at 3e-4/K: the cage was taken once (seed 5); at 3.5e-4/K twice.
    """
    d = diagnose(hidden_effect_measurements({n: DEMO_MAGNITUDES[n] for n in ("cage_softening", "end_seals")},
                                            seed=4))
    out = d.to_dict()
    assert out["selected"] == ["end_seals"] and out["verdict"] == "explained"
    assert out["ladder"][1]["chi2_per_dof"] < 1.1 and out["ladder"][1]["lack_of_fit_p"] > 0.05  # the noise
    cage = {r["effect"]: r for r in out["steps"][1]["candidates"]}["cage_softening"]
    # the cage's second-step evidence is under the bar; its fit points the right way (softening > 0)
    assert cage["delta_bic"] < out["null_threshold_delta_bic"] and 0 < cage["params"]["softening"] < 3.5e-4


@pytest.mark.slow
def test_a_viscous_ring_with_a_full_film_is_left_to_the_discrepancy():
    """The known limit behind the former xfail of (oring_support, full_film), with the ring's viscous option.

    The hysteretic ring (the catalogue's default) adds C = K_q / omega, a 1/f signature no film effect has, so
    the pair is found (test_pairs_both_found). A viscous ring's constant C_o and a full film together are a
    film damping raised by a temperature-dependent factor: one free film_C(T) correction fits it better (delta
    BIC 204) than the ring (168) or the full film (61) alone, so the first step takes neither and the verdict
    names the film damping instead of a wrong single effect.
    """
    from physics.effects.support import ORingSupport

    ring = ORingSupport(form="viscous")
    pool = [ring if e.name == "oring_support" else e for e in catalogue("support")]
    full_film = next(e for e in pool if e.name == "full_film")
    hidden = [EffectValues(ring, {"K_o": 3e6, "C_o": 2e3}), EffectValues(full_film, {"film_blend": 0.3})]
    out = diagnose(hidden_effect_measurements(hidden, seed=4), candidates=pool).to_dict()
    assert out["selected"] == [] and out["verdict"] in ("incomplete", "unexplained")
    assert out["discrepancy"][0]["hook"] == "film_C"
    first = {r["effect"]: r for r in out["steps"][0]["candidates"]}["oring_support"]
    # the ring alone is strong evidence (delta BIC well above the bar) but a free correction is stronger by > 10
    assert first["delta_bic"] > 100 and "explains the data far better" in first["reason"]


@pytest.mark.slow
def test_false_alarm_rate_on_100_null_seeds():
    from benchmarks.null_study import clopper_pearson

    alarms = sum(bool(diagnose(hidden_effect_measurements({}, seed=1000 + s)).selected) for s in range(100))
    lo, hi = clopper_pearson(alarms, 100)
    print(f"false alarms {alarms}/100, 95 % CI [{lo:.3f}, {hi:.3f}]")
    assert alarms <= 5


def test_diagnose_refuses_bad_input():
    from uq.diagnosis.measurements.support import MeasurementError

    with pytest.raises(ValueError, match="model = 'gearbox'"):
        diagnose(hidden_effect_measurements({}, seed=0), model="gearbox")
    # support measurements handed to the drivetrain diagnosis: its reader names what is missing
    with pytest.raises(MeasurementError, match=r"missing column\(s\) \['torque_Nm', 'mode'\]"):
        diagnose(hidden_effect_measurements({}, seed=0), model="drivetrain")
    good = hidden_effect_measurements({}, conditions=hidden_effect_matrix().iloc[:3], repeats=2, seed=0).astype(object)
    for column in ["temperature_C", "force_N", "frequency_Hz", "stiffness_N_per_m", "damping_Ns_per_m"]:
        for value in ["x", "", "-1", "inf", "nan", "1e400"]:
            if column == "temperature_C" and value == "-1":
                continue  # -1 degC is inside the lubricant's range
            df = good.copy()
            df.loc[3, column] = value
            with pytest.raises(MeasurementError, match=f"row 3 .*column '{column}'"):
                diagnose(df)


@pytest.mark.slow
def test_oring_stiffness_alone_is_hard_to_tell_from_cage_softening():
    # a softening parallel spring (K_o only) and a softening cage give nearly the same K(T): honest limits
    d = diagnose(hidden_effect_measurements({"oring_support": {"K_o": 1.5e6}}, seed=2))
    assert d.selected[0] in ("oring_support", "cage_softening")
    assert d.verdict == "ambiguous" and set(d.tied) == {"oring_support", "cage_softening"}
    assert d.discriminating_point is not None and d.discriminating_point["separation_sigma"] > 0


@pytest.mark.slow
@pytest.mark.parametrize("name", SUPPORT_CATALOGUE)
def test_each_effect_found_with_nuisances_drawn_from_their_priors(name):
    from uq.diagnosis.calibration.forward_support import DEFAULT_NUISANCES

    rng = np.random.default_rng(sum(map(ord, name)))
    nu = {q.name: float(np.clip(q.neutral + q.prior_sd * rng.standard_normal(), *q.bounds)) for q in DEFAULT_NUISANCES}
    d = diagnose(hidden_effect_measurements({name: DEMO_MAGNITUDES[name]}, seed=12, nuisances=nu))
    check_found(d, [name])


def test_user_effect_is_diagnosed_like_a_builtin():
    from dataclasses import dataclass

    @dataclass(frozen=True)
    class WarmHousing(BaseEffect):
        """A compliance in series with the bearing that grows with the supply temperature."""

        name: str = "warm_housing_test"
        parameters: tuple = (Parameter("h0", neutral=0.0, bounds=(0.0, 2e-8), prior_sd=1e-8, unit="m/N",
                                       scale=2e-9),)

        def bearing_stiffness(self, p, K_b, T_s):
            return K_b / (1.0 + K_b * p["h0"] * (T_s / 50.0))

    warm = WarmHousing()
    df = hidden_effect_measurements((EffectValues(warm, {"h0": 4e-9}),), seed=5)
    d = diagnose(df, candidates=(warm, "end_seals", "interface_compliance"))
    assert d.selected == ("warm_housing_test",) and d.verdict == "explained"
    # composition leaves the catalogue as it was: nothing to clean up
    assert "warm_housing_test" not in [e.name for e in catalogue("support")]


def test_candidates_are_checked():
    df = hidden_effect_measurements({}, conditions=hidden_effect_matrix().iloc[:3], repeats=2, seed=0)
    with pytest.raises(ValueError, match="unknown effect 'nope'"):
        diagnose(df, candidates=["nope"])
    with pytest.raises(ValueError, match="given twice: \\['end_seals'\\]"):
        diagnose(df, candidates=["end_seals", "end_seals"])
    with pytest.raises(TypeError, match="Effect protocol"):
        diagnose(df, candidates=[object()])
    with pytest.raises(TypeError, match="effects"):  # the candidates are given as candidates= only
        diagnose(df, effects=["end_seals"])
