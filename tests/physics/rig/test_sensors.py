"""Sensor chain: gains, noise, calibrated lag, quantisation, all drawn from rng."""
import numpy as np
import pytest

from physics.rig.identification import IdentificationSettings, identify
from physics.rig.sensors import Sensors, measure

FS = 5120.0


def signals(n_batch=4, n=5120, f=40.0, z_amp=1e-4):
    t = np.arange(n) / FS
    w = 2 * np.pi * f
    e = np.exp(1j * w * t)[None, :] * np.ones((n_batch, 1))
    z = z_amp * np.exp(-0.3j) * e
    force = np.stack([1200 * e.real, 1200 * e.imag], -1)
    disp = np.stack([z.real, z.imag], -1)
    vel = np.stack([(1j * w * z).real, (1j * w * z).imag], -1)
    return t, force, disp, vel


def test_ideal_chain_is_the_identity():
    t, force, disp, vel = signals()
    m = measure(Sensors(), t, force, disp, vel, np.full(4, 40.0), seed=0)
    assert np.array_equal(m.force_N, force) and np.array_equal(m.disp_m, disp)


def test_gains_within_their_bound_and_reproducible():
    t, force, disp, vel = signals()
    s = Sensors(force_sensitivity_error=0.01, disp_sensitivity_error=0.01)
    a = measure(s, t, force, disp, vel, np.full(4, 40.0), seed=3)
    b = measure(s, t, force, disp, vel, np.full(4, 40.0), seed=3)
    assert np.array_equal(a.force_N, b.force_N)  # same seed, same draw
    assert np.all(np.abs(a.force_gain - 1) <= 0.01) and np.all(np.abs(a.disp_gain - 1) <= 0.01)
    assert np.allclose(a.force_N, a.force_gain[:, None, :] * force)


def test_noise_has_the_set_standard_deviation():
    t, force, disp, vel = signals(n_batch=2, n=20000)
    m = measure(Sensors(force_noise_N=5.0, disp_noise_m=1e-6), t, force, disp, vel, np.full(2, 40.0), seed=1)
    # sample std of 80000 normal draws is within ~1 % of the true value
    assert np.std(m.force_N - force) == pytest.approx(5.0, rel=0.02)
    assert np.std(m.disp_m - disp) == pytest.approx(1e-6, rel=0.02)


def test_lag_is_applied_and_calibrated_with_its_residual():
    t, force, disp, vel = signals(n_batch=3)
    delay = 2e-4
    s = Sensors(disp_delay_s=delay)
    m = measure(s, t, force, disp, vel, np.full(3, 40.0), seed=0)
    omega = 2 * np.pi * 40.0
    assert np.allclose(m.phase_lag_rad, omega * delay)  # no residual set: the calibration is exact
    # identification with the calibrated lag gives the unlagged ratio; Hermite interpolation error ~ (w dt)^4
    start_up = IdentificationSettings(discard_s=0.01)
    ref = identify(force, disp, FS, 40.0, 311.6, settings=start_up)
    got = identify(m.force_N, m.disp_m, FS, 40.0, 311.6, m.phase_lag_rad, settings=start_up)
    assert np.allclose(got.dynamic_stiffness_N_per_m / ref.dynamic_stiffness_N_per_m, 1.0, atol=1e-6)
    r = measure(Sensors(disp_delay_s=delay, lag_residual_rad=1e-3), t, force, disp, vel, np.full(3, 40.0), seed=0)
    assert np.all(r.phase_lag_rad != m.phase_lag_rad)
    assert np.all(np.abs(r.phase_lag_rad - omega * delay) < 5e-3)  # 5 sigma


def test_quantisation_step_and_full_scale():
    t, force, disp, vel = signals(n_batch=1)
    m = measure(Sensors(adc_bits=12), t, force, disp, vel, np.array([40.0]), seed=0)
    step = 2 * 5000.0 / 2**12
    assert np.allclose(np.round(m.force_N / step) * step, m.force_N)
    assert np.max(np.abs(m.force_N - force)) <= 0.5 * step + 1e-9
    with pytest.raises(ValueError, match="full scale"):
        measure(Sensors(adc_bits=12, force_range_N=1000.0), t, force, disp, vel, np.array([40.0]), seed=0)


@pytest.mark.parametrize("field,value", [("force_noise_N", -1.0), ("force_sensitivity_error", 0.9),
                                         ("disp_delay_s", np.nan), ("adc_bits", 2)])
def test_bad_settings_are_refused(field, value):
    with pytest.raises(ValueError, match=field if field != "adc_bits" else "adc_bits"):
        Sensors(**{field: value})
