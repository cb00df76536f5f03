"""Impedance identification: exact on clean off-bin sinusoids, unbiased under noise, clear errors."""
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.rig.identification import IdentificationSettings, identify

FS = 5120.0
M = 311.6


def rotating(F, Z, f, n, lag=0.0, t0=0.0):
    """Force F(cos, sin) and the displacement of dynamic stiffness Z (batch,) complex, optionally lagged."""
    t = t0 + np.arange(n) / FS
    f = np.asarray(f, dtype=float)
    w = 2 * np.pi * f[:, None]
    lag = np.broadcast_to(np.asarray(lag, dtype=float), f.shape)
    z = (F / Z)[:, None] * np.exp(1j * (w * t - lag[:, None]))
    e = np.exp(1j * w * t)
    force = np.stack([(F[:, None] * e).real, (F[:, None] * e).imag], axis=-1)
    disp = np.stack([z.real, z.imag], axis=-1)
    return force, disp


def test_clean_sinusoids_off_bin_recover_the_ratio_to_1e_6():
    # frequencies and a record length that put the lines between FFT bins, random phases and ratios
    rng = np.random.default_rng(1)
    f = np.array([20.37, 39.25, 40.0, 57.1234, 123.456, 311.9])
    K = rng.uniform(1e7, 4e7, f.size)
    C = rng.uniform(1e3, 5e4, f.size)
    w = 2 * np.pi * f
    Z = K - M * w**2 + 1j * w * C
    F = rng.uniform(500, 3200, f.size)
    force, disp = rotating(F, Z, f, int(0.7391 * FS), t0=rng.uniform(0, 1))
    result = identify(force, disp, FS, np.round(f), M)  # nominal frequency off by up to 0.5 Hz
    # tolerance 1e-6: the acceptance bound; least squares at the fitted frequency is exact up to the
    # golden-section tolerance (~1e-9 of a bin)
    assert np.allclose(result.dynamic_stiffness_N_per_m / Z[:, None], 1.0, rtol=0, atol=1e-6)
    assert np.allclose(result.stiffness_N_per_m / K[:, None], 1.0, atol=1e-6)
    assert np.allclose(result.damping_Ns_per_m / C[:, None], 1.0, atol=1e-6)
    assert np.allclose(result.frequency_Hz, f, rtol=1e-8)


def test_phase_lag_correction():
    f = np.array([40.0, 90.0])
    w = 2 * np.pi * f
    Z = 2e7 - M * w**2 + 1j * w * 1e4
    lag = np.array([0.05, 0.11])
    force, disp = rotating(np.array([1200.0, 1200.0]), Z, f, 5120, lag=lag)
    wrong = identify(force, disp, FS, f, M)
    right = identify(force, disp, FS, f, M, phase_lag_rad=lag)
    assert np.allclose(right.dynamic_stiffness_N_per_m / Z[:, None], 1.0, atol=1e-6)  # exact after correction
    # uncorrected, the ratio is off by |exp(i lag) - 1| ~ lag
    assert np.allclose(np.abs(wrong.dynamic_stiffness_N_per_m[:, 0] / Z - 1), lag, rtol=0.01)


def test_noise_bias_below_0p1_percent_over_100_seeds():
    # 100 independent noise draws of one test (the batch axis): 1 % noise per sample on both channels
    f, K, C, F = 40.0, 1.9e7, 9.7e3, 1200.0
    w = 2 * np.pi * f
    Z = K - M * w**2 + 1j * w * C
    force, disp = rotating(np.full(100, F), np.full(100, Z), np.full(100, f), int(1.0 * FS))
    rng = np.random.default_rng(7)
    force = force + 0.01 * F * rng.standard_normal(force.shape)
    disp = disp + 0.01 * abs(F / Z) * rng.standard_normal(disp.shape)
    result = identify(force, disp, FS, f, M)
    bias_K = result.stiffness_N_per_m.mean(axis=0) / K - 1
    bias_C = result.damping_Ns_per_m.mean(axis=0) / C - 1
    # bound of the acceptance; the scatter of the mean of 100 is ~3e-5 (K) and ~1e-4 (C)
    assert np.all(np.abs(bias_K) < 1e-3) and np.all(np.abs(bias_C) < 1e-3)
    assert result.stiffness_N_per_m.std(axis=0).max() > 0  # the noise did reach the estimates


def test_stable_segment_selection_skips_a_start_up():
    f = np.array([40.0])
    w = 2 * np.pi * f
    Z = 2e7 - M * w**2 + 1j * w * 1e4
    force, disp = rotating(np.array([1200.0]), Z, f, int(2.0 * FS))
    t = np.arange(disp.shape[1]) / FS
    disp *= (1.0 - np.exp(-t / 0.05))[None, :, None]  # the response builds up over the start-up
    result = identify(force, disp, FS, f, M, settings=IdentificationSettings(segment_s=0.25))
    assert result.window_start_s[0] >= 0.25  # the growing first segment is dropped
    # with the start-up left out, what remains of it is below exp(-0.25 / 0.05) = 7e-3 and decays
    assert abs(result.dynamic_stiffness_N_per_m[0, 0] / Z[0] - 1) < 1e-4


def test_bad_records_get_clear_errors():
    force, disp = rotating(np.array([1200.0]), np.array([2e7 + 0j]), np.array([40.0]), 2000)
    bad = disp.copy()
    bad[0, 10, 1] = np.nan
    with pytest.raises(ValueError, match="disp"):
        identify(force, bad, FS, 40.0, M)
    with pytest.raises(ValueError, match="too short"):
        identify(force[:, :300], disp[:, :300], FS, 40.0, M)
    with pytest.raises(ValueError, match="Nyquist"):
        identify(force, disp, FS, 3000.0, M)
    with pytest.raises(ValueError, match="shape"):
        identify(force[0, :, 0], disp[0, :, 0], FS, 40.0, M)


@settings(max_examples=30, deadline=None)
@given(
    n=st.integers(0, 3000),
    value=st.sampled_from([np.nan, np.inf, -np.inf, 1.0]),
    fs=st.one_of(st.floats(-10, 1e4), st.just(np.nan)),
    f=st.one_of(st.floats(-10, 3e3), st.just(np.nan)),
)
def test_garbage_is_refused_with_a_value_error(n, value, fs, f):
    force = np.full((1, n, 2), value)
    disp = np.ones((1, n, 2))
    try:
        result = identify(force, disp, fs, f, M)
    except ValueError:
        return
    # only a finite, long enough record with a valid rate and frequency may pass, with finite output
    assert np.isfinite(value) and fs > 0 and 0 < f < fs / 2
    assert np.all(np.isfinite(result.frequency_Hz))


@pytest.mark.parametrize("field, value", [("discard_s", -0.1), ("segment_s", 0.0), ("stability_tol", np.nan),
                                          ("search_half_width_Hz", -1.0), ("n_harmonics", 0),
                                          ("refine_frequency", "no"), ("min_cycles", 0.0)])
def test_settings_refuse_values_outside_their_range(field, value):
    from physics.numerics.checks import InputError

    with pytest.raises(InputError, match=field):
        IdentificationSettings(**{field: value})
