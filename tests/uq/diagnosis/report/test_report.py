"""The result of a diagnosis: the JSON contract's keys (docs/measurements.md), its records and its words."""
import json
from dataclasses import FrozenInstanceError
from types import SimpleNamespace

import pytest

from tests.uq.diagnosis.records import check_record
from uq.diagnosis import Diagnosis, SupportDiagnosis, diagnose
from uq.diagnosis.calibration import mismatch
from uq.diagnosis.calibration.mismatch import ConfigurationCheck, NuisanceMove
from uq.diagnosis.calibration.rungs import NominalFit, Rung
from uq.diagnosis.report.explain import Explanation, NuisanceShift, mismatch_explanation
from uq.diagnosis.report.words import change_words
from uq.diagnosis.screening.candidates import CandidateRow, Step
from uq.diagnosis.synthetic import DEMO_MAGNITUDES, hidden_effect_matrix, hidden_effect_measurements

SUPPORT_KEYS = ["verdict", "selected", "ranking", "where", "ladder", "null_threshold_delta_bic", "identifiability",
                "smallest_detectable", "tied", "discriminating_point", "where_after", "noise", "steps", "source",
                "rows", "nominal", "nuisances", "discrepancy", "discrepancy_final", "discrepancy_details", "rejected",
                "explanation", "configuration_check", "configuration", "not_applicable"]


@pytest.fixture(scope="module")
def seals():
    df = hidden_effect_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]},
                                    conditions=hidden_effect_matrix().iloc[::2], repeats=3, seed=21)
    return diagnose(df, n_boot=200)


def test_the_json_has_the_contract_keys(seals):
    out = seals.to_dict()
    assert list(out) == SUPPORT_KEYS
    assert json.loads(json.dumps(out)) == out
    assert list(out["ladder"][0]) == ["effects", "rmse_rel_stiffness", "rmse_rel_damping", "chi2_per_dof",
                                      "lack_of_fit_p", "cv_error", "plausibility"]
    assert {"plausible", "tail_p", "mahalanobis", "z", "on_bound", "chi2_per_output", "false_lead"} <= set(
        out["ladder"][0]["plausibility"])
    assert list(out["ranking"][0]) == ["effect", "params", "delta_cv", "delta_bic", "delta_bic_noise", "chi2_per_dof",
                                       "identifiability", "plausible", "beyond_plausible", "at_physical_limit",
                                       "taken", "reason"]
    assert list(out["steps"][0]) == ["base", "candidates", "misfit_scale"]
    assert out["ranking"] == out["steps"][0]["candidates"]
    assert list(out["nominal"]) == ["effects", "rmse_rel_stiffness", "rmse_rel_damping", "chi2_per_dof",
                                    "lack_of_fit_p"]
    assert {"hook", "explains", "delta_bic", "input", "shape", "statement"} == set(out["discrepancy"][0])
    assert list(out["configuration_check"]) == ["status", "nominal_chi2_per_dof", "statement", "unit_slips", "moves",
                                                "plausibility", "reach_chi2_per_dof", "in_play"]
    assert out["configuration_check"]["plausibility"]["plausible"]


def test_the_result_holds_typed_records(seals):
    assert isinstance(seals, Diagnosis) and isinstance(seals, SupportDiagnosis)
    assert all(isinstance(r, Rung) for r in seals.ladder) and all(isinstance(s, Step) for s in seals.steps)
    assert all(isinstance(r, CandidateRow) for r in seals.ranking)
    assert isinstance(seals.nominal, NominalFit) and isinstance(seals.configuration_check, ConfigurationCheck)
    assert all(isinstance(n, NuisanceShift) for n in seals.nuisances) and isinstance(seals.explanation, Explanation)
    assert isinstance(seals.ladder, tuple) and isinstance(seals.steps, tuple)
    with pytest.raises(FrozenInstanceError):
        seals.verdict = "adequate"
    with pytest.raises(TypeError):
        SupportDiagnosis("support", "adequate")  # keyword-only


def test_selected_effect_quotes_the_step_where_it_was_selected():
    """The report's second effect quotes its own step's figures, not the first step's."""
    def row(effect, delta_bic, taken):
        return CandidateRow(effect=effect, params={}, delta_cv=None, delta_bic=delta_bic, delta_bic_noise=delta_bic,
                            chi2_per_dof=1.0, identifiability=1.0, reason=None if taken else "not taken")

    first, second = row("b", 50.0, False), row("b", 7.0, True)
    fake = SimpleNamespace(steps=(Step(base=(), candidates=(row("a", 60.0, True), first)),
                                  Step(base=("a",), candidates=(second,))), ranking=(first,), selected=("a", "b"))
    found, step = SupportDiagnosis._step_row(fake, "b")
    assert found is second and step == 2
    assert change_words(0.035, 0.041) == "rises from 3.5 % to 4.1 %"  # an error that rises is said to rise
    assert change_words(0.2, 0.02) == "falls from 20 % to 2.0 %"


def test_the_nuisances_and_the_explanation_are_records(seals):
    check_record(seals.nuisances[0], ["name", "unit", "prior", "prior_sd", "value", "shift_sigma", "baseline_value",
                                      "baseline_shift_sigma", "absorbing", "resembles_effect",
                                      "resembles_hook"])
    out = check_record(seals.explanation, ["best", "statement", "shifted_nuisances"])
    assert out["best"] == "effect" and "end_seals" in out["statement"]


def test_a_mismatch_is_explained_by_the_configuration():
    move = NuisanceMove(name="clearance_m", unit="m", nominal=1e-4, value=3e-4, shift_sigma=9.0, factor=3.0,
                        on_bound=True)
    check = mismatch.check(800.0, [], [move], {"stiffness": 0.4, "damping": 0.5})
    e = mismatch_explanation(check)
    assert isinstance(e, Explanation) and e.to_dict() == {
        "best": "another configuration", "statement": check.statement, "shifted_nuisances": ["clearance_m"]}
