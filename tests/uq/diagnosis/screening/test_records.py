"""A step's candidates as the JSON's ``ranking`` and ``steps`` list them, and the rejected candidates."""
import numpy as np
import pytest

from tests.uq.diagnosis.records import check_record
from uq.diagnosis.screening.candidates import (
    Candidate,
    CandidateRow,
    LimitCheck,
    Rejected,
    Step,
    first_selected_bic,
    judge_step,
    rejected_candidates,
)
from uq.diagnosis.screening.gates import Gate, refuse

ROW = ["effect", "params", "delta_cv", "delta_bic", "delta_bic_noise", "chi2_per_dof", "identifiability"]
LIMITS = ["plausible", "beyond_plausible", "at_physical_limit"]


class FakeCalibration:
    def effect_params(self, effect: str) -> dict:
        return {"seal_fraction": 3e-3} if effect == "end_seals" else {}


def candidate(**kw) -> Candidate:
    return Candidate(**{"effects": ("end_seals",), "cal": FakeCalibration(), "delta_bic": 40.0, "cv": 1.0,
                        "delta_cv": 0.2, "chi2_nu": np.float64(1.1), "delta_bic_noise": 45.0, **kw})


def test_a_candidate_is_frozen_and_keyword_only():
    c = candidate()
    assert c.effect == "end_seals" and c.plausible and c.beyond == {} and c.at_limit == ()
    with pytest.raises(TypeError):
        Candidate(("end_seals",), FakeCalibration(), 40.0)
    with pytest.raises(AttributeError):
        c.delta_bic = 1.0


def test_a_support_row_carries_its_limit_check():
    c = candidate(plausible=False, beyond={"end_seals.seal_fraction": 0.3}, at_limit=("end_seals.seal_fraction",))
    row = CandidateRow.judged(c, {"end_seals": {"seal_fraction": 0.8}}, None, limits=True)
    out = check_record(row, ROW + LIMITS + ["taken", "reason"])
    assert out["params"] == {"seal_fraction": 3e-3} and out["identifiability"] == 0.8 and out["taken"]
    assert out["beyond_plausible"] == {"end_seals.seal_fraction": 0.3}
    assert out["at_physical_limit"] == ["end_seals.seal_fraction"]
    check_record(row.limits, LIMITS)
    assert isinstance(row.limits, LimitCheck)


def test_a_drivetrain_row_has_no_limit_check_and_a_missing_cv_is_none():
    row = CandidateRow.judged(candidate(delta_cv=np.nan), {"end_seals": {"seal_fraction": 0.5}}, "below", limits=False)
    out = check_record(row, ROW + ["taken", "reason"])
    assert out["delta_cv"] is None and not out["taken"] and out["reason"] == "below"
    assert type(out["chi2_per_dof"]) is float


def test_a_step_and_what_it_rejected():
    a, b = candidate(), candidate(effects=("full_film",), delta_bic=10.0, delta_bic_noise=30.0)
    iota = {"end_seals": {"seal_fraction": 0.9}, "full_film": {"x": 0.5}}
    material = refuse(Gate.NOT_MATERIAL, ref=1.2, chi2_nu=1.19)
    assert material.reason == "chi2/nu does not fall materially (1.2 -> 1.19)"  # the gate carries its words
    step = judge_step([], [a, b], {"end_seals": None, "full_film": material}, iota, True, misfit_scale=2.0)
    out = check_record(step, ["base", "candidates", "misfit_scale"])
    assert [r["effect"] for r in out["candidates"]] == ["end_seals", "full_film"]
    assert list(Step(base=("end_seals",), candidates=()).to_dict()) == ["base", "candidates"]  # no scale: no key
    (rejected,) = rejected_candidates([step], threshold=20.0)
    assert check_record(rejected, ["effect", "step", "delta_bic", "reason"]) == {
        "effect": "full_film", "step": 1, "delta_bic": 10.0, "reason": material.reason}
    assert rejected_candidates([step], threshold=30.0) == []  # its evidence against the noise is 30: not above
    assert isinstance(rejected, Rejected)
    assert first_selected_bic(step.candidates, ["end_seals"]) == 40.0 and first_selected_bic(step.candidates, []) == 0
