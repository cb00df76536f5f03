"""The diagnosis on a machine that is not the paper's: its effect found, its null adequate; data from another
machine and measurements with a unit slip get the warning, and no effect is named."""
import numpy as np
import pandas as pd
import pytest

from physics.effects import catalogue, find_effect
from physics.rig import Rig
from physics.support import SupportModel
from tests.paths import REPOSITORY
from tests.uq.diagnosis.machines import user_drivetrain, user_support
from uq.diagnosis import diagnose
from uq.diagnosis.calibration.forward_rig import RigForward
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.synthetic import (
    DEMO_MAGNITUDES,
    drivetrain_measurements,
    hidden_effect_measurements,
    rig_test_matrix,
    synthetic_measurements,
)
from uq.diagnosis.targets import as_target

USER = user_support()
NAMES = [e.name for e in catalogue("support")] + [e.name for e in catalogue("drivetrain")]
TORQUES = np.geomspace(2.0, 100.0, 6)


def claims_nothing(d, status: str) -> None:
    out = d.to_dict()
    assert out["verdict"] == Verdict.MISMATCH and out["selected"] == [] and out["ranking"] == []
    assert out["configuration_check"]["status"] == status and out["explanation"]["best"] == status
    assert out["discrepancy"] == [] and out["steps"] == []
    text = d.summary()
    assert text.index("no effect is named") < text.index("Calibrated nuisances")  # said first
    assert "explained" not in text.replace("unexplained", "") and not [n for n in NAMES if n in text]


@pytest.mark.parametrize("name", ["end_seals", "oring_support", "fluid_inertia"])
def test_a_user_support_finds_its_effect(name):
    df = hidden_effect_measurements({name: DEMO_MAGNITUDES[name]}, seed=0, model=USER)
    d = diagnose(df, model=USER)
    assert d.selected == (name,) and d.verdict == Verdict.EXPLAINED
    assert 0.5 <= d.ladder[-1].chi2_per_dof <= 2.0  # consistent with the noise: the band of the hit table
    assert d.configuration_check.status == "consistent" and d.nuisances[0].prior == USER.sfd.c


def test_a_user_support_null_stays_adequate():
    d = diagnose(hidden_effect_measurements({}, seed=100, model=USER), model=USER)
    assert d.verdict == Verdict.ADEQUATE and d.selected == ()
    assert 0.5 < d.ladder[0].chi2_per_dof < 2.0


def test_data_from_another_machine_get_the_warning():
    """The user's support measured, the paper's diagnosed: nominal chi2/nu about 1e4, K and C about half off."""
    d = diagnose(hidden_effect_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]}, seed=0, model=USER))
    claims_nothing(d, "another configuration")
    moved = {m.name: m for m in d.configuration_check.moves}
    # the reach fit moves the clearance up and the cage down, both far beyond 5 prior sigmas
    assert moved["clearance_m"].shift_sigma > 5 and moved["cage_stiffness_N_per_m"].shift_sigma < -5
    assert "clearance_m" in d.configuration_check.statement


def test_a_user_rig_finds_its_effect_and_the_paper_rig_warns():
    rig, cond = Rig(support=USER), rig_test_matrix()
    fw = RigForward(cond, [find_effect("end_seals", catalogue("rig"))], model=rig)
    truth = fw.predict(np.r_[fw.mean[: len(fw.nuisances)], 3e-3])
    df = synthetic_measurements(truth, cond, repeats=3, seed=4)
    d = diagnose(df, model=rig)
    assert d.model == "rig" and d.selected == ("end_seals",) and d.verdict == Verdict.EXPLAINED
    claims_nothing(diagnose(df, model="rig"), "another configuration")


@pytest.mark.parametrize("column, unit", [("damping_Ns_per_m", "kN s/m"), ("stiffness_N_per_m", "N/mm")])
def test_a_unit_slip_gets_the_warning(column, unit):
    df = hidden_effect_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]}, seed=3)
    df[column] /= 1000.0
    d = diagnose(df)
    claims_nothing(d, "unit slip")
    (slip,) = d.configuration_check.unit_slips
    assert slip.output == column and slip.factor == 1e-3 and unit in slip.statement


def test_a_user_drivetrain_null_stays_adequate_and_khz_are_a_slip():
    model = user_drivetrain()
    df = drivetrain_measurements({}, torques=TORQUES, n_modes=5, repeats=2, seed=1, model=model)
    d = diagnose(df, model=model)
    assert d.verdict == Verdict.ADEQUATE and d.selected == ()
    df["frequency_Hz"] /= 1000.0
    d = diagnose(df, model=model)
    claims_nothing(d, "unit slip")
    assert "kHz" in d.configuration_check.statement


def test_a_damper_test_article_without_a_bearing():
    """docs/examples/damper-test-article.toml: a 127 mm damper on a centring spring, no series bearing."""
    model = SupportModel.from_toml(REPOSITORY / "docs" / "examples" / "damper-test-article.toml")
    assert [q.name for q in as_target(model).nuisances] == ["clearance_m", "cage_stiffness_N_per_m", "mass_kg"]
    T, F, f = np.meshgrid([25.0, 40.0, 60.0], [100.0, 400.0, 800.0], [20.0, 50.0, 100.0, 200.0], indexing="ij")
    cond = pd.DataFrame({"temperature_C": T.ravel(), "force_N": F.ravel(), "frequency_Hz": f.ravel()})  # eps < 0.65
    df = hidden_effect_measurements({"oring_support": DEMO_MAGNITUDES["oring_support"]}, conditions=cond, repeats=3,
                                    seed=0, model=model)
    d = diagnose(df, model=model)
    assert d.selected == ("oring_support",) and d.verdict == Verdict.EXPLAINED
    # with no bearing an interface compliance sits in series with the parallel branch itself (the network's
    # Z_p / (1 + h Z_p)), so every catalogue candidate can act on this machine and none is left out
    assert d.to_dict()["not_applicable"] == [] and "cannot act" not in d.summary()
    null = diagnose(hidden_effect_measurements({}, conditions=cond, repeats=3, seed=1, model=model), model=model)
    assert null.verdict == Verdict.ADEQUATE and null.selected == ()

