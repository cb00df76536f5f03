"""Sensor chain of the rig ([Flexible supports, Sec. 3.1]): force transducers, eddy-current probes, DAQ.

Each channel reads  gain * signal(t - delay) + noise,  optionally quantised:

- white Gaussian noise of settable standard deviation (force [N], displacement [m]);
- sensitivity (gain) errors 1 + u, u uniform in +-``*_sensitivity_error`` per channel and test
  (the paper's calibration: linearity error below 1 %);
- a time lag of the displacement channels behind the force channels (``disp_delay_s``, e.g. the
  probe driver's group delay), read as the phase lag phi = w * delay at the test frequency; the
  pre-calibration knows phi up to a residual error (normal, ``lag_residual_rad``), which is what a
  raw file's ``phase_lag_rad`` carries. The lag is applied by cubic Hermite interpolation of the
  rig's displacement with its velocity (error ~ (w dt)^4 / 384, 1e-7 at 40 Hz and 5120 Hz);
- optional quantisation of an ADC with ``adc_bits`` over +-``force_range_N`` / +-``disp_range_m``
  (the paper's transducers: +-5 kN, +-5 mm).

Everything stochastic draws from the ``seed`` argument (an int, a numpy Generator or None).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from physics.numerics.checks import InputError, require_in_range


@dataclass(frozen=True)
class Sensors:
    """Imperfections of the measurement chain (defaults: an ideal chain).

    Attributes
    ----------
    force_noise_N, disp_noise_m : float
        Standard deviation of the white noise per sample [N], [m].
    force_sensitivity_error, disp_sensitivity_error : float
        Bound of the uniform relative gain error per channel [-].
    disp_delay_s : float
        True lag of the displacement channels behind the force channels [s].
    lag_residual_rad : float
        Standard deviation of the calibration's error on the phase lag [rad].
    adc_bits : int or None
        Resolution of the ADC; None for no quantisation.
    force_range_N, disp_range_m : float
        Full scale (+-) of the channels [N], [m].
    """

    force_noise_N: float = 0.0
    disp_noise_m: float = 0.0
    force_sensitivity_error: float = 0.0
    disp_sensitivity_error: float = 0.0
    disp_delay_s: float = 0.0
    lag_residual_rad: float = 0.0
    adc_bits: int | None = None
    force_range_N: float = 5000.0
    disp_range_m: float = 5e-3

    def __post_init__(self) -> None:
        for name in ("force_noise_N", "disp_noise_m", "disp_delay_s", "lag_residual_rad"):
            require_in_range(name, getattr(self, name), 0.0, np.inf)
        for name in ("force_sensitivity_error", "disp_sensitivity_error"):
            require_in_range(name, getattr(self, name), 0.0, 0.5)
        if self.adc_bits is not None and not 4 <= int(self.adc_bits) <= 32:
            raise InputError(f"adc_bits = {self.adc_bits} is outside the valid range [4, 32] (or None)")

    @classmethod
    def seed_rig(cls) -> Sensors:
        """A chain like the paper's rig: 1 % linearity, 24-bit DAQ, small noise and a calibrated lag."""
        return cls(force_noise_N=2.0, disp_noise_m=0.2e-6, force_sensitivity_error=0.01,
                   disp_sensitivity_error=0.01, disp_delay_s=50e-6, lag_residual_rad=1e-3, adc_bits=24)


@dataclass(frozen=True)
class Measurement:
    """What the DAQ recorded: (batch, n, 2) channels, and the calibrated lag (batch,) [rad]."""

    force_N: np.ndarray
    disp_m: np.ndarray
    phase_lag_rad: np.ndarray
    force_gain: np.ndarray
    disp_gain: np.ndarray


def measure(
    sensors: Sensors,
    time_s: np.ndarray,
    force_N: np.ndarray,
    disp_m: np.ndarray,
    velocity_m_per_s: np.ndarray,
    frequency_Hz: np.ndarray,
    seed: int | np.random.Generator | None = None,
) -> Measurement:
    """Pass true signals (batch, n, 2) through the sensor chain; see the module docstring.

    ``frequency_Hz`` (batch,) turns the delay into the phase lag reported for calibration; ``seed``
    (int, Generator or None) draws the gains, the noise and the lag's calibration error.
    """
    rng = np.random.default_rng(seed)
    force_N = np.asarray(force_N, dtype=float)
    disp_m = np.asarray(disp_m, dtype=float)
    n_batch = force_N.shape[0]
    if sensors.disp_delay_s > 0.0:
        spline = CubicHermiteSpline(time_s, disp_m, velocity_m_per_s, axis=1)
        t_lag = np.maximum(time_s - sensors.disp_delay_s, time_s[0])  # first samples held (start-up)
        disp_m = spline(t_lag)
    shape = (n_batch, 1, force_N.shape[2])
    g_f = 1.0 + rng.uniform(-1.0, 1.0, shape) * sensors.force_sensitivity_error
    g_z = 1.0 + rng.uniform(-1.0, 1.0, shape) * sensors.disp_sensitivity_error
    force = g_f * force_N + sensors.force_noise_N * rng.standard_normal(force_N.shape)
    disp = g_z * disp_m + sensors.disp_noise_m * rng.standard_normal(disp_m.shape)
    if sensors.adc_bits is not None:
        force = _quantise(force, sensors.force_range_N, sensors.adc_bits)
        disp = _quantise(disp, sensors.disp_range_m, sensors.adc_bits)
    omega = 2.0 * np.pi * np.broadcast_to(np.asarray(frequency_Hz, dtype=float), (n_batch,))
    lag = omega * sensors.disp_delay_s + sensors.lag_residual_rad * rng.standard_normal(n_batch)
    return Measurement(force_N=force, disp_m=disp, phase_lag_rad=lag, force_gain=g_f[:, 0], disp_gain=g_z[:, 0])


def _quantise(x: np.ndarray, full_scale: float, bits: int) -> np.ndarray:
    """Round to the ADC's step 2 full_scale / 2^bits; values beyond full scale are refused."""
    if np.any(np.abs(x) > full_scale):
        raise InputError(f"a channel exceeds its full scale +-{full_scale:g}: largest |value| {np.abs(x).max():g}")
    step = 2.0 * full_scale / 2**bits
    return np.round(x / step) * step
