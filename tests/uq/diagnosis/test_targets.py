"""The diagnosis on a model object: one target per kind, nuisance priors centred on the configuration."""
from dataclasses import replace

import numpy as np
import pytest

from physics.drivetrain import DrivetrainModel
from physics.numerics.checks import InputError
from physics.rig import Rig
from physics.support import SupportModel
from physics.support.bearing_kinds import NoBearing
from physics.support.tolerances import NuisanceTolerances
from tests.uq.diagnosis.machines import user_drivetrain, user_support
from uq.diagnosis import diagnose
from uq.diagnosis.calibration.forward_drivetrain import NUISANCES, drivetrain_nuisances
from uq.diagnosis.calibration.forward_support import DEFAULT_NUISANCES, support_nuisances
from uq.diagnosis.synthetic import hidden_effect_matrix, hidden_effect_measurements
from uq.diagnosis.targets import DrivetrainTarget, RigTarget, SupportTarget, as_target


def test_the_reference_priors_come_out_exactly():
    # exact (==, not approx): the reference diagnosis must not move by a rounding
    assert support_nuisances(SupportModel.reference()) == DEFAULT_NUISANCES
    assert as_target("rig").nuisances == DEFAULT_NUISANCES
    assert drivetrain_nuisances(DrivetrainModel.reference()) == NUISANCES


def test_priors_centre_on_the_machine_with_its_tolerances():
    model = user_support().with_(tolerances=NuisanceTolerances(clearance_rel=0.06, cage_stiffness_rel=0.05,
                                                               bearing_gap_m=1e-6, mass_kg=0.5))
    q = {p.name: p for p in support_nuisances(model)}
    ref = {p.name: p for p in DEFAULT_NUISANCES}
    assert q["clearance_m"].neutral == 0.25e-3 and q["clearance_m"].prior_sd == pytest.approx(0.06 * 0.25e-3)
    assert q["cage_stiffness_N_per_m"].neutral == 5e6 and q["cage_stiffness_N_per_m"].prior_sd == pytest.approx(2.5e5)
    assert (q["bearing_gap_m"].neutral, q["bearing_gap_m"].prior_sd) == (10e-6, 1e-6)
    assert (q["mass_kg"].neutral, q["mass_kg"].prior_sd) == (45.0, 0.5)
    for name in ref:  # the box sits as many prior sds from the mean as the reference's (to rounding, 1e-9)
        for b, b0 in zip(q[name].bounds, ref[name].bounds):
            assert (b - q[name].neutral) / q[name].prior_sd == pytest.approx(
                (b0 - ref[name].neutral) / ref[name].prior_sd, rel=1e-9), name


def test_a_bearing_without_a_fit_gap_has_no_gap_nuisance():
    names = [q.name for q in support_nuisances(user_support().with_(bearing=NoBearing()))]
    assert names == ["clearance_m", "cage_stiffness_N_per_m", "mass_kg"]


def test_drivetrain_scales_centre_on_the_model():
    q = drivetrain_nuisances(DrivetrainModel.reference().with_(mesh_scale=1.2))[1]
    assert (q.name, q.neutral, q.prior_sd) == ("mesh_scale", 1.2, pytest.approx(0.06))
    assert q.bounds == pytest.approx((0.6, 2.4))  # 0.5-2 times its scale: a scale on its bound is a finding


def test_models_and_names_make_targets():
    assert isinstance(as_target(SupportModel.reference()), SupportTarget)
    assert isinstance(as_target(Rig()), RigTarget) and isinstance(as_target("rig"), RigTarget)
    assert isinstance(as_target(user_drivetrain()), DrivetrainTarget)
    with pytest.raises(InputError, match="SupportModel, Rig or DrivetrainModel"):
        as_target(3.0)
    with pytest.raises(InputError, match="takes"):
        as_target("engine")
    seals = (as_target("support").catalogue()[0], {"seal_fraction": 1e-3})
    with pytest.raises(InputError, match="carries effects"):
        as_target(SupportModel.reference().with_(effects=(seals,)))


def test_a_reference_model_object_gives_the_reference_diagnosis():
    cond = hidden_effect_matrix().iloc[::4]
    df = hidden_effect_measurements({"end_seals": {"seal_fraction": 3e-3}}, conditions=cond, repeats=3, seed=2)
    a = diagnose(df, candidates=["end_seals", "full_film"]).to_dict()
    b = diagnose(df, model=replace(SupportModel.reference()), candidates=["end_seals", "full_film"]).to_dict()
    # the same objects in the same order: equal to rounding (1e-12)
    assert a["selected"] == b["selected"] and a["verdict"] == b["verdict"]
    np.testing.assert_allclose([r["chi2_per_dof"] for r in a["ladder"]], [r["chi2_per_dof"] for r in b["ladder"]],
                               rtol=1e-12)
    assert a["configuration"] is None and a["configuration_check"]["status"] == "consistent"


def test_a_drivetrain_candidate_breaking_the_contract_is_refused_before_any_work():
    """The drivetrain's candidates get the contract check the support's get (name, parameters, hooks):
    the measurements are never read, so a file that does not exist is not what fails."""
    from physics.effects import DrivetrainEffect, catalogue

    class Nameless(DrivetrainEffect):
        parameters = catalogue("drivetrain")[0].parameters

    with pytest.raises(InputError, match="name = 'base'"):
        diagnose("no-such-file.csv", model="drivetrain", candidates=catalogue("drivetrain") + (Nameless(),))
