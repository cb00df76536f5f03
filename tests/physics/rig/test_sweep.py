"""Swept-sine test: waterfall, tracked response and the first natural frequency."""
import numpy as np
import pytest
from scipy.optimize import brentq

from physics.rig import Rig, harmonic_balance, linear_coefficients, linear_impedance
from physics.rig.sweep import (
    mean_of_directions,
    model_natural_frequency,
    natural_frequency,
    sweep_test,
    tracked_response,
    waterfall,
)
from physics.support.model import SupportModel


def test_model_natural_frequency_is_the_reference_39p25_Hz():
    # docs/support-model.md: m chosen so that f_n = 39.25 Hz at 1200 N, 30 degC (K evaluated at 40 Hz);
    # the self-consistent fixed point sits a few hundredths of a hertz lower (K_sfd grows with omega)
    f = model_natural_frequency(SupportModel.reference(), 30.0, 1200.0)
    assert f[0] == pytest.approx(39.25, rel=2e-3)


def test_linear_rig_sweep_finds_the_analytic_natural_frequency():
    # linear laws are not stiff: classical RK4, one step per sample (the stability estimate's choice)
    rig = Rig(bearing_law="linear", film_law="linear", thermal=False, settle_s=0.1, integrator="rk4", min_substeps=1)
    cond = dict(temperature_C=[30.0], force_N=[200.0])
    record = sweep_test(rig, cond, 25.0, 60.0, 3.5, both_directions=True)  # 10 Hz/s up and down
    K_b, K_sfd, C_sfd = linear_coefficients(rig, dict(cond, frequency_Hz=25.0))  # linear laws: constants of f0

    def re(f):
        w = 2 * np.pi * f
        return linear_impedance(w, rig.support.mass, rig.journal_mass, K_b[0], rig.support.cage.K_sc, K_sfd[0],
                                C_sfd[0])[0].real

    exact = brentq(re, 25.0, 60.0)
    table = natural_frequency(tracked_response(record))
    found = mean_of_directions(table).natural_frequency_Hz.iloc[0]
    # one direction lags by ~rate x group delay (~2 %); the mean of up and down cancels it to first order
    assert abs(table.natural_frequency_Hz.iloc[0] / exact - 1) > 5e-3
    assert found == pytest.approx(exact, rel=5e-3)
    wf = waterfall(record)
    k = np.argmax(wf.amplitude_m[0].max(axis=1))  # the loudest frame: the resonance passage
    # the line of the loudest frame sits on the excitation (one 4 Hz bin of the 0.25 s frame)
    assert wf.frequency_Hz[np.argmax(wf.amplitude_m[0, k])] == pytest.approx(wf.excitation_Hz[0, k], abs=4.0)
    # and that passage lies just above the resonance, late by the sweep's lag (~1 Hz up)
    assert wf.excitation_Hz[0, k] == pytest.approx(exact, rel=0.1)


@pytest.mark.slow
def test_nonlinear_sweep_natural_frequency_within_2_percent_of_the_model_at_the_same_amplitude():
    rig = Rig(settle_s=0.1)
    # 5 Hz/s up across the rig's resonance (~53 Hz: the amplified orbit stiffens the film); the up
    # sweep is the paper's protocol: the nonlinear rig jumps, so a down sweep meets another branch
    record = sweep_test(rig, dict(temperature_C=[30.0], force_N=[1200.0]), 45.0, 62.0, 3.4)
    found = natural_frequency(tracked_response(record)).natural_frequency_Hz.iloc[0]
    hb = harmonic_balance(rig, dict(temperature_C=30.0, force_N=1200.0, frequency_Hz=found))
    support_force = np.abs(hb.K_b * (hb.shaft_phasor - hb.journal_phasor))
    model = model_natural_frequency(rig.support, 30.0, support_force)[0]
    # the acceptance: within 2 % of the network model evaluated at the support force of the resonance
    assert found == pytest.approx(model, rel=0.02)


def test_sweep_input_errors():
    with pytest.raises(ValueError, match="f0"):
        sweep_test(Rig(), dict(temperature_C=[30.0], force_N=[1200.0]), 100.0, 50.0, 1.0)
    with pytest.raises(ValueError, match="duration_s"):
        sweep_test(Rig(), dict(temperature_C=[30.0], force_N=[1200.0]), 20.0, 50.0, -1.0)


@pytest.mark.slow
def test_rig_sweep_mass_puts_the_simulated_sweep_at_the_papers_39p25_Hz():
    # the mass is chosen on the rig's own sweep (the protocol of reference.toml:
    # up, 32 -> 46 Hz at 5 Hz/s, 1200 N, 30 degC); acceptance within 0.5 Hz of the paper's 39.25 Hz
    from physics.support.reference import RIG_SWEEP_MASS_KG

    rig = Rig(settle_s=0.1)
    cond = dict(temperature_C=[30.0], force_N=[1200.0], mass_kg=[RIG_SWEEP_MASS_KG])
    found = natural_frequency(tracked_response(sweep_test(rig, cond, 32.0, 46.0, 2.8))).natural_frequency_Hz.iloc[0]
    assert found == pytest.approx(39.25, abs=0.5)  # measured 39.26 Hz (585 kg: 39.32, 595 kg: 39.02)
    # the reference mass 311.6 kg was chosen on the network's K: the rig's sweep puts it near 52 Hz
    hb = harmonic_balance(rig, dict(temperature_C=30.0, force_N=1200.0, frequency_Hz=[50.0, 54.0]))
    assert (1200.0 / hb.shaft_phasor).real[0] > 0 > (1200.0 / hb.shaft_phasor).real[1]
