"""The judgement "another machine, or a missing effect?" on its own records: plausibility, the verdict rule,
false leads and the slips engineers make (the whole diagnosis on the matrix: tests/uq/diagnosis/ladder/
test_foreign.py)."""
import numpy as np
import pytest
from scipy import stats

from physics.effects import Parameter
from tests.uq.diagnosis.records import check_record
from uq.diagnosis.calibration import judgement, leads, slips
from uq.diagnosis.calibration.mismatch import NuisanceMove
from uq.diagnosis.calibration.plausibility import TAIL_P, plausibility

PRIORS = (Parameter("clearance_m", 1.5e-4, (1.0e-4, 2.0e-4), 4.5e-6, "m"),
          Parameter("mass_kg", 311.6, (305.0, 318.0), 0.3, "kg"),
          Parameter("bearing_gap_m", 0.0, (0.0, 2e-5), 2e-6, "m"))


def test_plausibility_is_the_chi_square_tail_of_the_mahalanobis_distance():
    p = plausibility(PRIORS, [1.5e-4 + 2 * 4.5e-6, 311.6 - 0.3, 0.0])
    assert p.z == pytest.approx({"clearance_m": 2.0, "mass_kg": -1.0, "bearing_gap_m": 0.0})
    assert p.mahalanobis == pytest.approx(np.sqrt(5.0))
    assert p.tail_p == pytest.approx(stats.chi2.sf(5.0, 3), rel=1e-12) and p.plausible
    # a gap whose prior mean is its lower bound is not "pushed onto" it
    assert p.on_bound == ()
    check_record(p, ["plausible", "tail_p", "mahalanobis", "dof", "threshold", "z", "on_bound"])


def test_far_off_or_on_its_bound_is_implausible():
    far = plausibility(PRIORS, [1.5e-4 + 4.2 * 4.5e-6, 311.6, 0.0])  # 4.2 sigma of three: tail 6e-4 < 1e-3
    assert far.tail_p == pytest.approx(stats.chi2.sf(4.2**2, 3)) and far.tail_p < TAIL_P and not far.plausible
    near = plausibility(PRIORS, [1.5e-4 + 3.8 * 4.5e-6, 311.6, 0.0])  # 3.8 sigma of three: tail 2e-3
    assert near.tail_p > TAIL_P and near.plausible
    edge = plausibility(PRIORS, [1.5e-4, 305.0, 0.0])  # the mass on its lower bound
    assert edge.on_bound == ("mass_kg",) and not edge.plausible
    assert "on its bound" in edge.words()


def weighed(effects, chi2, consistent, z):
    theta = [1.5e-4 + z * 4.5e-6, 311.6, 0.0]
    return judgement.Weighed(effects=tuple(effects), chi2_per_dof=chi2, consistent=consistent,
                             plausibility=plausibility(PRIORS, theta))


def reach(chi2):
    move = NuisanceMove(name="clearance_m", unit="m", nominal=1.5e-4, value=2.2e-4, shift_sigma=15.0, factor=1.47,
                        on_bound=False)
    return lambda: judgement.ReachFit(chi2_per_dof=chi2, moves=(move,))


def never(): raise AssertionError("the reach fit is made only when the judgement needs it")


def test_a_plausible_fitting_explanation_keeps_its_verdict_without_a_reach_fit():
    v, check = judgement.judge("explained", [weighed([], 900.0, False, 8.0), weighed(["seals"], 1.1, True, 0.5)],
                               1000.0, never)
    assert v == "explained" and check.status == "consistent" and check.plausibility["plausible"]


def test_implausible_nuisances_and_a_far_better_reach_fit_are_a_mismatch():
    v, check = judgement.judge("adequate", [weighed([], 1.05, True, 7.0)], 270.0, reach(1.04))
    assert v == "mismatch" and check.status == "another configuration" and not check.consistent
    assert "--config" in check.statement and "clearance_m" in check.statement and check.reach_chi2_per_dof == 1.04
    # the reach fit only 5 times better than the nominal: missing physics, not another machine
    v, check = judgement.judge("unexplained", [weighed([], 40.0, False, 7.0)], 200.0, reach(40.0))
    assert v == "unexplained" and check.status == "implausible nuisances" and check.consistent


def test_effects_with_implausible_nuisances_are_never_named():
    # the effect fits far better than the reach fit: both stay in play
    v, check = judgement.judge("explained", [weighed([], 300.0, False, 9.0), weighed(["fluid_inertia"], 1.2, True,
                                                                                       9.0)], 1800.0, reach(30.0))
    assert v == "ambiguous" and check.in_play == ("fluid_inertia", "another configuration")
    # the effect fits no better than the reach fit: another configuration
    v, check = judgement.judge("incomplete", [weighed([], 300.0, False, 9.0), weighed(["full_film"], 20.0, False,
                                                                                        9.0)], 1800.0, reach(15.0))
    assert v == "mismatch" and check.in_play == ()


def test_a_plausible_effect_that_misfits_beside_a_far_better_reach_fit_is_ambiguous():
    v, check = judgement.judge("incomplete", [weighed([], 500.0, False, 9.0), weighed(["end_seals"], 40.0, False,
                                                                                        1.0)], 900.0, reach(2.0))
    assert v == "ambiguous" and "another configuration" in check.in_play and "end_seals" in check.statement
    v, _ = judgement.judge("incomplete", [weighed([], 500.0, False, 9.0), weighed(["end_seals"], 8.0, False, 1.0)],
                           900.0, reach(2.0))
    assert v == "incomplete"  # the reach fit only 4 times better: the effect stands


def test_effects_that_leave_a_large_misfit_keep_another_configuration_in_play():
    """Plausible nuisances throughout, but the effect leaves chi2/nu 40 of a nominal 900: ambiguous; the same
    remainder of a nominal model only 50 off is missing physics of another form (the verdict stands)."""
    rungs = [weighed([], 500.0, False, 1.0), weighed(["rotor_inertia"], 40.0, False, 1.0)]
    v, check = judgement.judge("incomplete", rungs, 900.0, reach(400.0))
    assert v == "ambiguous" and check.in_play == ("rotor_inertia", "another configuration")
    v, check = judgement.judge("incomplete", rungs, 50.0, never)
    assert v == "incomplete" and check.status == "consistent"


def test_a_nuisance_that_spoils_a_good_output_is_a_false_lead():
    base = plausibility(PRIORS, [1.5e-4, 311.6 + 3.4 * 0.3, 0.0])
    lead = leads.find({"stiffness": 1.0, "damping": 60.0}, {"stiffness": 3.8, "damping": 40.0}, base)
    assert lead.nuisances == ("mass_kg",) and lead.spoiled == "stiffness" and lead.misfits == "damping"
    assert lead.shift_sigma == pytest.approx((3.4,))
    assert "damping is what misfits" in lead.statement
    held = leads.held(PRIORS, lead.nuisances)
    assert held[1].bounds[1] - held[1].bounds[0] == pytest.approx(2e-6 * 0.3) and held[0] == PRIORS[0]
    # the wrong answers: the stiffness not spoiled, or nothing else misfitting, is no lead
    assert leads.find({"stiffness": 1.0, "damping": 60.0}, {"stiffness": 1.2, "damping": 40.0}, base) is None
    assert leads.find({"stiffness": 1.0, "damping": 1.5}, {"stiffness": 1.6, "damping": 1.0}, base) is None


def test_every_slip_has_its_fix():
    """The fixes undo the slips exactly: degF, K, rad/s, kHz, 175.1, swapped columns, a relative sigma."""
    import pandas as pd

    true = pd.DataFrame({"temperature_C": [30.0, 80.0], "force_N": [1200.0, 1200.0], "frequency_Hz": [40.0, 160.0],
                         "stiffness_N_per_m": [2e7, 3e7], "damping_Ns_per_m": [2e3, 3e3],
                         "stiffness_sigma": [2e5, 3e5], "damping_sigma": [40.0, 60.0]})
    slipped = {
        "rad/s": true.assign(frequency_Hz=true.frequency_Hz * 2 * np.pi),
        "kHz": true.assign(frequency_Hz=true.frequency_Hz / 1000),
        "degF": true.assign(temperature_C=true.temperature_C * 1.8 + 32),
        "K": true.assign(temperature_C=true.temperature_C + 273.15),
        "damping looks like lbf s/in": true.assign(damping_Ns_per_m=true.damping_Ns_per_m / 175.127),
        "swapped": true.assign(temperature_C=true.frequency_Hz, frequency_Hz=true.temperature_C),
        "relative": true.assign(stiffness_sigma=0.01, damping_sigma=0.02),
    }
    found = {}
    for slip in slips.candidates(true, "support"):
        for name, frame in slipped.items():
            fixed = slip.apply(frame)
            if np.allclose(fixed[true.columns].to_numpy(float), true.to_numpy(float), rtol=1e-4):
                found[name] = slip.fix
    assert set(found) == set(slipped)
    assert pytest.approx(175.127, rel=1e-5) == slips.LBF_S_PER_IN
    assert pytest.approx(0.112985, rel=1e-5) == slips.LBF_IN
    modal = pd.DataFrame({"torque_Nm": [2.0, 10.0], "mode": [0, 0], "frequency_Hz": [300.0, 320.0]})
    assert [s.column for s in slips.candidates(modal, "drivetrain")] == ["frequency_Hz", "torque_Nm"]
    assert [s.column for s in slips.candidates(modal.assign(frequency_sigma=0.6), "drivetrain")][-1] == \
        "frequency_sigma"
    assert "torque_Nm" not in [s.column for s in slips.candidates(true, "drivetrain")]  # only its own columns


def test_an_effect_fitted_from_the_priors_rescues_a_would_be_mismatch():
    """The ladder climbed from a baseline whose nuisances absorbed the effect (seals: the clearance far off);
    the effect calibrated from the priors fits with plausible nuisances: it stays in play, no mismatch."""
    rungs = [weighed([], 18.0, False, 6.0)]
    fits = [weighed(["end_seals"], 1.3, True, 0.7), weighed(["full_film"], 9.0, False, 7.0)]
    v, check = judgement.judge("unexplained", rungs, 290.0, reach(18.0), lambda: fits)
    assert v == "ambiguous" and check.in_play == ("end_seals", "another configuration")
    assert check.plausibility["plausible"]  # the rescued explanation's
    # an implausible rescue, or one that fits no better than 3 times the reach fit, rescues nothing
    v, _ = judgement.judge("unexplained", rungs, 290.0, reach(18.0),
                           lambda: [weighed(["full_film"], 9.0, False, 7.0), weighed(["end_seals"], 60.0, False, 0.5)])
    assert v == "mismatch"


def test_a_mismatch_is_decided_before_the_ladder_only_without_a_rescue():
    base = weighed([], 1.05, True, 7.0)
    check = judgement.early(base, 270.0, reach(1.04), list)
    assert check.status == "another configuration" and "--config" in check.statement
    assert judgement.early(base, 270.0, reach(1.04), lambda: [weighed(["oring_support"], 1.1, True, 0.3)]) is None
    assert judgement.early(weighed([], 1.05, True, 1.0), 270.0, never, never) is None  # a plausible baseline
    assert judgement.early(base, 5.0, reach(1.04), never) is None  # the reach fit not far better than nominal
