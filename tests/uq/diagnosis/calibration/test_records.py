"""The rungs of the error ladder, the nominal fit and the configuration check as the JSON contract has them."""
import numpy as np
import pytest

from tests.uq.diagnosis.records import check_record
from uq.diagnosis.calibration import mismatch
from uq.diagnosis.calibration.adequacy import ALPHA
from uq.diagnosis.calibration.mismatch import ConfigurationCheck, NuisanceMove, UnitSlip
from uq.diagnosis.calibration.rungs import NominalFit, Rung

SUPPORT_RUNG = ["effects", "rmse_rel_stiffness", "rmse_rel_damping", "chi2_per_dof", "lack_of_fit_p", "cv_error"]


def test_a_support_rung_has_the_ladder_keys():
    rung = Rung(effects=("end_seals",), rmse_rel={"stiffness": 0.01, "damping": 0.02}, chi2_per_dof=1.1,
                lack_of_fit_p=0.3, cv_error=1.2)
    out = check_record(rung, SUPPORT_RUNG)
    assert out["effects"] == ["end_seals"] and out["rmse_rel_damping"] == 0.02
    assert rung.consistent and not Rung(**{**rung.__dict__, "lack_of_fit_p": ALPHA / 2}).consistent


def test_a_drivetrain_rung_has_the_frequency_error():
    rung = Rung(effects=(), rmse_rel={"frequency": 0.003}, chi2_per_dof=0.9, lack_of_fit_p=0.6, cv_error=1.0)
    check_record(rung, ["effects", "rmse_rel_frequency", "chi2_per_dof", "lack_of_fit_p", "cv_error"])


def test_the_nominal_fit_is_a_rung_without_a_lack_of_fit_test():
    out = check_record(NominalFit(rmse_rel={"stiffness": 0.1, "damping": 0.2}, chi2_per_dof=30.0),
                       SUPPORT_RUNG[:-1])
    assert out["effects"] == [] and out["lack_of_fit_p"] is None


def test_a_consistent_check_says_nothing():
    check = mismatch.consistent(np.float64(1.3))
    out = check_record(check, ["status", "nominal_chi2_per_dof", "statement", "unit_slips", "moves", "plausibility",
                               "reach_chi2_per_dof", "in_play"])
    assert out == {"status": "consistent", "nominal_chi2_per_dof": 1.3, "statement": None, "unit_slips": [],
                   "moves": [], "plausibility": None, "reach_chi2_per_dof": None, "in_play": []}
    assert check.consistent


def test_a_unit_slip_is_named_with_its_column():
    y = np.array([[2e7, 2.0], [3e7, 3.1]])
    slips = mismatch.unit_slips(y, np.array([[2e7, 2e3], [3e7, 3e3]]), ("stiffness_N_per_m", "damping_Ns_per_m"))
    (slip,) = slips
    assert isinstance(slip, UnitSlip) and slip.output == "damping_Ns_per_m" and slip.factor == 1e-3
    check_record(slip, ["output", "ratio", "factor", "statement", "fix", "chi2_per_dof_fixed"])
    check = mismatch.check(1e6, slips, [], {"stiffness": 0.0, "damping": 1.0})
    assert check.status == "unit slip" and not check.consistent and "kN s/m" in check.statement
    assert check.to_dict()["unit_slips"] == [slip.to_dict()]


def test_the_moves_of_another_machine_are_sorted_largest_first():
    move = NuisanceMove(name="clearance_m", unit="m", nominal=1e-4, value=2e-4, shift_sigma=8.0, factor=2.0,
                        on_bound=False)
    check_record(move, ["name", "unit", "nominal", "value", "shift_sigma", "factor", "on_bound"])
    small = NuisanceMove(**{**move.__dict__, "name": "mass_kg", "shift_sigma": -1.0})
    check = mismatch.check(500.0, [], [move, small], {"stiffness": 0.5, "damping": 0.5})
    assert isinstance(check, ConfigurationCheck) and check.status == "another configuration"
    assert [m["name"] for m in check.to_dict()["moves"]] == ["clearance_m", "mass_kg"]


def test_records_are_frozen_and_keyword_only():
    with pytest.raises(TypeError):
        NominalFit({"frequency": 0.1}, 1.0)
