"""physics.drivetrain.signals: Campbell diagram, order and steady-state spectra, crossings
(closed-form signals and a swept chain)."""

import numpy as np
import pytest
import scipy.signal as ss
from hypothesis import given, settings
from hypothesis import strategies as st

from physics.drivetrain.runup import Excitation, Ramp, simulate_runup
from physics.drivetrain.signals import (
    campbell,
    measured_crossings,
    minmax_normalise,
    order_spectrum,
    order_track,
    predicted_crossings,
    spectrum,
    spectrum_peaks,
    sweep_shift,
    sweep_shift_undamped,
)
from tests.synthetic_drive import chain_drive

FS = 10_000.0


def test_campbell_follows_a_chirp():
    t = np.arange(int(4 * FS)) / FS
    f_inst = 200 + 300 * t  # Hz
    x = np.cos(2 * np.pi * (200 * t + 150 * t**2))
    cb = campbell(x, FS, speed_rpm=60 * f_inst / 5)
    assert cb.resolution_Hz == pytest.approx(25.0)  # the resolution of [E-bike drive units]
    ridge = cb.frequency_Hz[np.argmax(cb.power, axis=0)]
    expected = 200 + 300 * cb.time_s
    assert np.max(np.abs(ridge - expected)) <= cb.resolution_Hz  # within one bin
    # the speed read at the segment centres is the rotor speed there
    assert np.allclose(cb.speed_rpm, 60 * expected / 5, rtol=1e-3)


def test_order_spectrum_finds_orders_and_rms():
    ramp = Ramp(0.0, 3000.0, 0.0, 12.0)
    t = np.arange(int(12 * FS) + 1) / FS
    phi = ramp.angle(t)
    x = 2.0 * np.cos(3.0 * phi) + 0.5 * np.sin(7.5 * phi)
    spec = order_spectrum(x, FS, phi, order_resolution=0.005, max_order=20)
    assert spec.resolution == pytest.approx(0.005)
    peaks = spectrum_peaks(spec, prominence_dB=20).sort_values("rms", ascending=False).head(2)
    assert np.sort(peaks.frequency.to_numpy()) == pytest.approx([3.0, 7.5], abs=0.005)  # one order bin
    rms = peaks.sort_values("frequency").rms.to_numpy()
    # Hann window, orders on the bin grid: RMS = amplitude / sqrt 2 (1 %: spline resampling and leakage)
    assert rms == pytest.approx([2.0 / np.sqrt(2), 0.5 / np.sqrt(2)], rel=0.01)


def test_order_spectrum_rejects_too_short_runs():
    t = np.arange(int(2 * FS)) / FS
    phi = Ramp(0, 600, 0, 2).angle(t)
    with pytest.raises(ValueError, match="revolutions"):
        order_spectrum(np.cos(3 * phi), FS, phi, order_resolution=0.005)


def test_steady_spectrum_resolution_and_amplitude():
    t = np.arange(int(3 * FS)) / FS
    x = 3.0 * np.sin(2 * np.pi * 1234.5 * t) + 0.01 * np.random.default_rng(0).normal(size=t.size)
    spec = spectrum(x, FS, resolution_Hz=25.0)
    w = ss.get_window(("kaiser", 20.0), int(round(FS / spec.resolution)))
    enbw = w.size * np.sum(w**2) / np.sum(w) ** 2
    assert enbw * spec.resolution == pytest.approx(25.0, rel=1e-3)  # RBW = ENBW fs / N
    j = np.argmax(spec.rms)
    assert abs(spec.frequency[j] - 1234.5) <= spec.resolution  # one bin
    assert spec.rms[j] == pytest.approx(3.0 / np.sqrt(2), rel=0.03)  # Kaiser 20 off-bin: scalloping <= 0.25 dB


def test_minmax():
    a = minmax_normalise([3.0, 5.0, 4.0])
    assert a == pytest.approx([0.0, 1.0, 0.5])
    with pytest.raises(ValueError, match="constant"):
        minmax_normalise([1.0, 1.0])


def test_predicted_crossings_are_order_lines():
    pc = predicted_crossings([30.0, 900.0], [1.0, 12.0], (100.0, 5000.0))
    # 60 f / order inside the range: 30 Hz x order 1 -> 1800, order 12 -> 150, 900 Hz x 12 -> 4500
    assert pc.speed_rpm.to_numpy() == pytest.approx([150.0, 1800.0, 4500.0])
    assert list(pc.order) == [12.0, 1.0, 12.0]


def test_sweep_shift_limits():
    # undamped: the Cornu-spiral maximum u* sqrt(pi) = 2.157 (the ODE against the Fresnel integrals)
    assert sweep_shift(0.0)[0] == pytest.approx(sweep_shift_undamped(), abs=2e-4)
    assert sweep_shift_undamped() == pytest.approx(2.157, abs=1e-3)
    s = sweep_shift([0.1, 1.0, 5.0, 19.9, 20.0, 50.0])
    assert np.all(np.diff(s[:4]) < 0) and s[5] < s[4]  # damping pulls the maximum back towards the resonance
    # slow sweep: B = 1/(kappa + i sigma) + i/(kappa + i sigma)^3 + ..., whose modulus peaks at
    # sigma* = 2/kappa; the ODE meets that asymptote where the code switches to it (1 %: O(kappa^-3))
    assert s[3] == pytest.approx(2 / 19.9, rel=1e-2)


def test_order_track_amplitude():
    t = np.arange(int(2 * FS)) / FS
    phi = Ramp(600, 1200, 0, 2).angle(t)
    x = 1.5 * np.cos(6 * phi + 0.3) + 1.0 * np.cos(8 * phi)
    amp = order_track(x, FS, phi, 6.0, bandwidth_Hz=8.0)
    mid = slice(t.size // 4, 3 * t.size // 4)
    assert amp[mid] == pytest.approx(1.5, rel=0.01)  # the neighbour order (>= 20 Hz away) filtered out


@pytest.fixture(scope="module")
def swept_chain():
    drive, f = chain_drive()
    ramp = Ramp(0.0, 6000.0, 0.0, 4.0)
    run = simulate_runup(
        drive,
        ramp,
        Excitation(motor_orders=(1.0, 2.0, 6.0), motor_ripple_Nm=(1.0,), transmission_error_m=1e-6, mesh_harmonics=1),
        fs_Hz=FS,
        substeps=8,
    )
    return drive, f, ramp, run


def test_crossings_of_a_swept_chain(swept_chain):
    _drive, f, ramp, run = swept_chain
    pc = predicted_crossings(f, run.orders.order.unique(), (500.0, 6000.0), damping_ratio=0.02, alpha_rad_s2=ramp.alpha)
    assert len(pc) == 5
    for name in ("a3", "f1"):
        mc = measured_crossings(run.signal(name), run.fs_Hz, run.angle_rad, run.speed_rpm, pc, run.orders.order)
        assert mc.resolved.all()
        # the acceptance: the run-up's order maxima at the predicted speeds within 2 %
        assert np.abs(mc.deviation).max() < 0.02
    # the quasi-static crossing (f = order n / 60) alone misses the fast sweeps by far more
    assert np.abs(mc.measured_rpm / mc.speed_rpm - 1).max() > 0.05


@settings(max_examples=20, deadline=None)
@given(bad=st.sampled_from([np.nan, np.inf]), where=st.integers(0, 99))
def test_non_finite_signals_rejected(bad, where):
    x = np.zeros(100)
    x[where] = bad
    with pytest.raises(ValueError, match="signal"):
        campbell(x, 1000.0, np.ones(100), resolution_Hz=100.0)
    with pytest.raises(ValueError, match="signal"):
        spectrum(x, 1000.0, resolution_Hz=200.0)


def test_bad_arguments_rejected():
    x = np.random.default_rng(1).normal(size=4000)
    with pytest.raises(ValueError, match="resolution_Hz"):
        campbell(x, 1000.0, np.ones(4000), resolution_Hz=0.01)
    with pytest.raises(ValueError, match="angle_rad"):
        order_spectrum(x, 1000.0, -np.arange(4000.0))
    with pytest.raises(ValueError, match="1-D"):
        spectrum(np.ones((10, 10)), 1000.0)
    with pytest.raises(ValueError, match="damping_ratio"):
        predicted_crossings([100.0], [1.0], (0, 1e4), damping_ratio=1.5, alpha_rad_s2=10.0)
