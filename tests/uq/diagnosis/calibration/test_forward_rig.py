"""Diagnosis of data made by the virtual rig (time domain + sensors + identification) with hidden effects.

The baseline is the rig's first-harmonic model (``diagnose(model="rig")``, uq.diagnosis.calibration.forward_rig): the
rig's shaker force is not the support's force (the shaft mass amplifies the orbit), so the
force-controlled network would see a "missing effect" that is only the rig's dynamics.
"""
import numpy as np
import pandas as pd
import pytest

from uq.diagnosis import diagnose
from uq.diagnosis.calibration.forward_rig import RigForward
from uq.diagnosis.calibration.verdicts import Verdict
from uq.diagnosis.measurements.support import validate_measurements
from uq.diagnosis.synthetic import DEMO_MAGNITUDES, rig_measurements, rig_test_matrix

SMALL = pd.DataFrame([(T, F, f) for T in (30.0, 80.0) for F in (500.0, 2200.0) for f in (15.0, 30.0)],
                     columns=["temperature_C", "force_N", "frequency_Hz"])


def check_found(d, names, verdict=True, extra_ok=False, min_gain=1.5):
    """Hidden effect ranked first and selected first, chi2/nu within the issue's band [0.5, 2].

    ``extra_ok``: a second effect may follow if it is marginal (chi2/nu falls by under 5 %); on
    the whole catalogue thermal_clearance follows end_seals and cage_softening at seed 11
    (chi2/nu 1.08 -> 1.06 after end_seals): the rig's first-harmonic residue (C up to +1.3e-3
    at 80 degC, 500 N, 15 Hz) with the rig sensors' correlated gain noise reaches the floor bar 2.
    """
    out = d.to_dict()
    assert out["ranking"][0]["effect"] == names[0], out["ranking"][:3]  # ranked first
    if extra_ok:
        assert out["selected"][0] == names[0] and len(out["selected"]) <= 2, out["selected"]
        first = out["ladder"][1]
        assert first["effects"] == [names[0]] and 0.5 <= first["chi2_per_dof"] <= 2.0
        assert out["ladder"][-1]["chi2_per_dof"] > 0.95 * first["chi2_per_dof"]  # the extra is marginal
    else:
        assert set(out["selected"]) == set(names), (out["selected"], out["ranking"][:3])
    if verdict:  # (8 conditions x 4 repeats: the lack-of-fit test sees the uneven gain noise, p ~ 0.004)
        assert out["verdict"] == Verdict.EXPLAINED
    # the band for the final chi2/nu: the effect explains the rig data down to its noise
    assert 0.5 <= out["ladder"][-1]["chi2_per_dof"] <= 2.0
    assert out["ladder"][0]["chi2_per_dof"] > min_gain * out["ladder"][-1]["chi2_per_dof"]
    return out


def test_rig_forward_is_the_identified_rig():
    """The forward model at the nominal nuisances gives the rig's identified K, C (sensor noise aside)."""
    df = rig_measurements({}, SMALL, repeats=1, sensors=_ideal(), seed=0)
    meas = validate_measurements(df.drop(columns="repeat"))
    fw = RigForward(meas.conditions)
    pred = fw.predict(fw.start())[meas.condition]
    # harmonics and ripple are what the first harmonic leaves: ~1e-4 (K), ~1.5e-3 (C at 500 N, 15 Hz)
    assert np.allclose(meas.y[:, 0] / pred[:, 0], 1, atol=1e-3)
    assert np.allclose(meas.y[:, 1] / pred[:, 1], 1, atol=3e-3)


def _ideal():
    from physics.rig.sensors import Sensors

    return Sensors()


def test_hidden_end_seals_in_rig_data_found_on_a_small_matrix():
    df = rig_measurements({"end_seals": DEMO_MAGNITUDES["end_seals"]}, SMALL, repeats=4, seed=3)
    # the rig's hook-level discrepancy is checked by the slow hit table
    # (tests/uq/diagnosis/discrepancy/test_outside_catalogue.py)
    d = diagnose(df, model="rig", candidates=["end_seals", "full_film", "oring_support", "cage_softening"],
                 n_boot=300, discrepancy=False)
    out = check_found(d, ["end_seals"], verdict=False)
    # the seal fraction comes back within 10 % of the hidden 3e-3 (the noise's share on 8 conditions)
    assert out["ranking"][0]["params"]["seal_fraction"] == pytest.approx(3e-3, rel=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["end_seals", "full_film", "cage_softening", "interface_compliance"])
def test_hidden_effect_in_rig_data_found_with_the_whole_catalogue(name):
    df = rig_measurements({name: DEMO_MAGNITUDES[name]}, rig_test_matrix(), repeats=5, seed=11)
    # the cage softening's demo size, 3e-4/K, sits just under its physical bound (3.5e-4/K) and moves the
    # baseline only to chi2/nu 1.37 against 1.10 with it at seed 11: the gain asked of it is 1.2, not 1.5
    check_found(diagnose(df, model="rig"), [name], extra_ok=True, min_gain=1.2 if name == "cage_softening" else 1.5)


@pytest.mark.slow
@pytest.mark.parametrize("pair", [("end_seals", "cage_softening"), ("full_film", "interface_compliance")])
def test_hidden_pair_in_rig_data_both_found(pair):
    df = rig_measurements({n: DEMO_MAGNITUDES[n] for n in pair}, rig_test_matrix(), repeats=5, seed=11)
    out = diagnose(df, model="rig").to_dict()
    assert set(out["selected"][:2]) == set(pair) and len(out["selected"]) <= 3, out["selected"]
    two = out["ladder"][2]
    assert 0.5 <= two["chi2_per_dof"] <= 2.0  # measured 1.09 and 1.11
    # a third effect (seen: thermal_clearance after end_seals + cage_softening, 1.09 -> 1.05) only if marginal
    assert out["ladder"][-1]["chi2_per_dof"] > 0.95 * two["chi2_per_dof"]
    assert out["verdict"] == Verdict.EXPLAINED


@pytest.mark.slow
def test_null_rig_data_is_adequate():
    df = rig_measurements({}, rig_test_matrix(), repeats=5, seed=12)
    d = diagnose(df, model="rig")
    assert d.verdict == Verdict.ADEQUATE and not d.selected, d.to_dict()["ranking"][:2]


@pytest.mark.slow
def test_the_network_model_misreads_rig_data():
    """Why the rig baseline: the force-controlled network calls the rig's own dynamics an effect."""
    df = rig_measurements({}, rig_test_matrix(), repeats=5, seed=12)
    assert diagnose(df, model="support").verdict != Verdict.ADEQUATE


def test_unknown_model_refused():
    with pytest.raises(ValueError, match="rig"):
        diagnose(pd.DataFrame({"temperature_C": [30.0], "force_N": [1e3], "frequency_Hz": [20.0],
                               "stiffness_N_per_m": [2e7], "damping_Ns_per_m": [1e4]}), model="drive")


def test_rig_film_temperature_is_the_thermal_fixed_point():
    """The harmonic balance's film temperature against the fixed point T = T_s + C(T) (omega e)^2 / (rho c_p Q)
    solved here by 100 bisections at its orbit, where the film heats most (cold oil, 60 Hz, 2.8-3.2 kN,
    journal orbit eps 0.8-0.86, about 10 K of heating): within 1e-10 K.

    The plain iteration that stopped at a 1e-9 K change was up to 6.4e-8 K off here (its contraction rate is
    near 1 at these orbits); the secant-accelerated one is 5e-12 K off (measured).
    """
    from physics.rig import Rig, harmonic_balance
    from physics.support import sfd

    T, F = np.meshgrid([20.0, 23.5, 27.0], [2800.0, 3000.0, 3200.0], indexing="ij")
    T_s = T.ravel()
    rig = Rig()
    out = harmonic_balance(rig, {"temperature_C": T_s, "force_N": F.ravel(), "frequency_Hz": np.full(T.size, 60.0)})
    s, lub, omega, e = rig.support, rig.support.lubricant, 2 * np.pi * 60.0, np.abs(out.journal_phasor)

    def excess(T_f):  # g(T_f) - T_f: positive below the fixed point (the damping falls as the film heats)
        rho = lub.rho_unchecked(T_f)
        _, C = sfd.coefficients(rho * lub.nu_unchecked(T_f), omega, e / s.sfd.c, s.sfd.R, s.sfd.L, s.sfd.c,
                                rig.film_law)
        return T_s + C * (omega * e) ** 2 / (rho * lub.c_p * s.oil_flow) - T_f

    lo, hi = T_s.copy(), T_s + 100.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        up = excess(mid) > 0
        lo, hi = np.where(up, mid, lo), np.where(up, hi, mid)
    assert np.all(out.film_temperature_C - T_s > 9.0)  # the film does heat here (9.9-10.8 K)
    assert np.max(np.abs(out.film_temperature_C - 0.5 * (lo + hi))) < 1e-10
