"""Signal analyses of run-ups [E-bike drive units, Sec. 2.4], physics free, with scipy.signal.

* :func:`campbell`: spectrogram (Hann window, resolution fs / nperseg, 25 Hz in [E-bike drive units])
  against time and speed;
* :func:`order_spectrum`: the averaged order spectrum: the signal resampled to constant
  increments of the shaft angle (rotor = order 1; oversampled so that no time sample is skipped,
  then decimated with an anti-alias filter), Welch-averaged in the angle domain with segments of
  1 / order_resolution revolutions, as RMS amplitude;
* :func:`spectrum`: the steady-state spectrum, Welch with a Kaiser window whose length gives the
  resolution bandwidth RBW = ENBW fs / N (MATLAB pspectrum's definition; beta 20 is its default leakage 0.5);
* :func:`minmax_normalise`: A_norm = (A - min A) / (max A - min A);
* :func:`predicted_crossings`: where an order line meets a mode, n = 60 f / order;
* :func:`order_track` and :func:`measured_crossings`: the order's amplitude along the run-up
  (demodulation by exp(-i order phi) and a zero-phase low-pass) and the speed of its maximum near each
  predicted crossing; :func:`sweep_shift` is how far past the mode a finite sweep rate moves that maximum.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd
import scipy.signal as ss
from scipy.interpolate import make_interp_spline
from scipy.optimize import brentq
from scipy.special import fresnel

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive

SLOW_SWEEP_KAPPA = 20.0


def _signal(x, name="signal") -> np.ndarray:
    x = np.asarray(x, float)
    if x.ndim != 1 or x.size < 16:
        raise InputError(f"{name} must be a 1-D array of at least 16 samples; got shape {x.shape}")
    require_finite(**{name: x})
    return x


@dataclass(frozen=True)
class Campbell:
    """Spectrogram of a run-up: power (n_f, n_t) [unit^2] at frequency_Hz (n_f,) and at the segment
    centres time_s, speed_rpm (n_t,)."""

    frequency_Hz: np.ndarray
    time_s: np.ndarray
    speed_rpm: np.ndarray
    power: np.ndarray
    resolution_Hz: float

    @property
    def power_dB(self) -> np.ndarray:
        return 10 * np.log10(np.maximum(self.power, np.finfo(float).tiny))

    def to_frame(self) -> pd.DataFrame:
        f, t = np.meshgrid(self.frequency_Hz, self.time_s, indexing="ij")
        s = np.broadcast_to(self.speed_rpm, f.shape)
        return pd.DataFrame(
            {"time_s": t.ravel(), "speed_rpm": s.ravel(), "frequency_Hz": f.ravel(), "power": self.power.ravel()}
        )


def campbell(x, fs_Hz: float, speed_rpm, resolution_Hz: float = 25.0, overlap: float = 0.75) -> Campbell:
    """Campbell diagram: spectrogram with a Hann window of fs / resolution samples.

    Parameters
    ----------
    x : array (n,)
        Signal sampled at fs_Hz.
    speed_rpm : array (n,)
        Rotor speed at each sample [1/min] (read at the segment centres).
    resolution_Hz : float
        Frequency resolution fs / nperseg [Hz].
    overlap : float
        Segment overlap in [0, 1).
    """
    x = _signal(x)
    require_positive("fs_Hz", fs_Hz, "Hz")
    require_in_range("resolution_Hz", resolution_Hz, fs_Hz / x.size, fs_Hz / 2, unit="Hz (fs / n .. fs / 2)")
    require_in_range("overlap", overlap, 0.0, 1.0, high_open=True)
    nper = int(round(fs_Hz / resolution_Hz))
    f, t, S = ss.spectrogram(
        x, fs_Hz, window="hann", nperseg=nper, noverlap=int(overlap * nper), scaling="spectrum", mode="psd"
    )
    speed = np.interp(t, np.arange(x.size) / fs_Hz, np.asarray(speed_rpm, float))
    return Campbell(f, t, speed, S, fs_Hz / nper)


@dataclass(frozen=True)
class Spectrum:
    """Amplitude spectrum: RMS amplitude (n,) [unit] at frequency (n,) [Hz or order]."""

    frequency: np.ndarray
    rms: np.ndarray
    resolution: float

    def to_frame(self) -> pd.DataFrame:
        return pd.DataFrame({"frequency": self.frequency, "rms": self.rms, "rms_norm": minmax_normalise(self.rms)})


def spectrum(x, fs_Hz: float, resolution_Hz: float = 25.0, beta: float = 20.0) -> Spectrum:
    """Steady-state spectrum (Welch, Kaiser window, 50 % overlap) with resolution bandwidth RBW [Hz].

    The window length is N = ENBW fs / RBW; the bin spacing fs / N is RBW / ENBW.
    """
    x = _signal(x)
    require_positive("fs_Hz", fs_Hz, "Hz")
    require_in_range("beta", beta, 0.0, 50.0)
    w = ss.get_window(("kaiser", beta), 4096)
    enbw = w.size * np.sum(w**2) / np.sum(w) ** 2
    nper = int(round(enbw * fs_Hz / resolution_Hz))
    require_in_range(
        "resolution_Hz", resolution_Hz, enbw * fs_Hz / x.size, fs_Hz / 2, unit="Hz (from the signal length .. fs / 2)"
    )
    f, P = ss.welch(x, fs_Hz, window=("kaiser", beta), nperseg=nper, scaling="spectrum")
    return Spectrum(f, np.sqrt(P), fs_Hz / nper)


def order_spectrum(
    x,
    fs_Hz: float,
    angle_rad,
    order_resolution: float = 0.005,
    max_order: float = 50.0,
    min_speed_rpm: float | None = None,
) -> Spectrum:
    """Averaged order spectrum (rotor = order 1) as RMS amplitude.

    Parameters
    ----------
    x : array (n,)
        Signal sampled at fs_Hz.
    angle_rad : array (n,)
        Rotor angle [rad], non-decreasing.
    order_resolution : float
        Order resolution 1 / (revolutions per segment) ([E-bike drive units]: 0.005, segments of 200 revolutions).
    max_order : float
        Highest order kept (the angle-domain rate is above 2.5 max_order samples per revolution).
    min_speed_rpm : float, optional
        Samples below this speed are left out (default: 10 % of the top speed); it sets the
        oversampling that keeps every time sample.
    """
    x = _signal(x)
    phi = np.asarray(angle_rad, float)
    if phi.shape != x.shape or np.any(np.diff(phi) < 0):
        raise InputError(f"angle_rad must be a non-decreasing array of the signal's shape {x.shape}")
    require_positive("order_resolution", order_resolution)
    require_positive("max_order", max_order)
    speed = np.gradient(phi) * fs_Hz * 60 / (2 * np.pi)
    n_min = 0.1 * speed.max() if min_speed_rpm is None else float(min_speed_rpm)
    require_in_range("min_speed_rpm", n_min, 0.0, speed.max(), low_open=True, unit="1/min (up to the top speed)")
    keep = speed >= n_min
    x, phi = x[keep], phi[keep]
    per_rev = int(np.ceil(2.5 * max_order))
    factor = int(np.ceil(fs_Hz / (n_min / 60) / per_rev))
    revs = (phi[-1] - phi[0]) / (2 * np.pi)
    if revs < 1 / order_resolution:
        raise InputError(
            f"order_resolution {order_resolution} needs {1 / order_resolution:.0f} revolutions; "
            f"the signal has {revs:.1f} above {n_min:.0f} 1/min"
        )
    grid = phi[0] + np.arange(int(revs * per_rev * factor)) * 2 * np.pi / (per_rev * factor)
    fine = make_interp_spline(phi, x, k=3)(grid)
    y = ss.resample_poly(fine, 1, factor) if factor > 1 else fine
    nper = int(round(per_rev / order_resolution))
    o, P = ss.welch(y, per_rev, window="hann", nperseg=nper, scaling="spectrum")
    sel = o <= max_order
    return Spectrum(o[sel], np.sqrt(P[sel]), per_rev / nper)


def spectrum_peaks(spec: Spectrum, prominence_dB: float = 6.0, max_frequency: float | None = None) -> pd.DataFrame:
    """Peaks of a spectrum with at least ``prominence_dB`` prominence: columns frequency, rms, prominence_dB.

    Each peak's frequency is refined by a least-squares parabola through the level (dB) of the
    contiguous bins within 3 dB of its top (at least its two neighbours): a broad resonance's
    top is flat, and the fit averages the estimate's scatter over those bins instead of taking
    the single highest one.
    """
    require_positive("prominence_dB", prominence_dB, "dB")
    level = 20 * np.log10(np.maximum(spec.rms, np.finfo(float).tiny))
    j, props = ss.find_peaks(level, prominence=prominence_dB)
    freq = spec.frequency[j].astype(float)
    for i, k in enumerate(j):
        lo, hi = k - 1, k + 1
        while lo > 0 and level[lo - 1] >= level[k] - 3.0 and level[lo - 1] <= level[lo] + 1e-12:
            lo -= 1
        while hi < level.size - 1 and level[hi + 1] >= level[k] - 3.0 and level[hi + 1] <= level[hi] + 1e-12:
            hi += 1
        if lo >= 0 and hi < level.size:
            c2, c1, _ = np.polyfit(spec.frequency[lo : hi + 1], level[lo : hi + 1], 2)
            if c2 < 0 and spec.frequency[lo] <= -c1 / (2 * c2) <= spec.frequency[hi]:
                freq[i] = -c1 / (2 * c2)
    out = pd.DataFrame({"frequency": freq, "rms": spec.rms[j], "prominence_dB": props["prominences"]})
    return out if max_frequency is None else out[out.frequency <= max_frequency].reset_index(drop=True)


def minmax_normalise(a) -> np.ndarray:
    """A_norm = (A - min A) / (max A - min A) [E-bike drive units, Sec. 3.1]."""
    a = np.asarray(a, float)
    require_finite(amplitude=a)
    span = a.max() - a.min()
    if span <= 0:
        raise InputError("amplitude is constant: min-max normalisation is undefined")
    return (a - a.min()) / span


def predicted_crossings(
    mode_frequency_Hz,
    orders,
    speed_range_rpm: tuple[float, float],
    damping_ratio=None,
    alpha_rad_s2: float | None = None,
) -> pd.DataFrame:
    """Crossings of order lines with modes, f_mode = order n / 60, inside the speed range.

    Parameters
    ----------
    mode_frequency_Hz : array (m,)
        Undamped natural frequencies [Hz].
    orders : array (k,)
        Excited rotor orders [-].
    speed_range_rpm : (low, high)
        Rotor speeds covered [1/min].
    damping_ratio : array (m,), optional
        Modal damping ratios; with ``alpha_rad_s2`` (the rotor's angular acceleration) the speed
        where a run-up's order amplitude peaks is added as ``peak_rpm`` (see :func:`sweep_shift`).

    Returns
    -------
    DataFrame
        mode (index into mode_frequency_Hz), frequency_Hz, order, speed_rpm [, damping_ratio, kappa, peak_rpm],
        sorted by speed.
    """
    f = np.asarray(mode_frequency_Hz, float).ravel()
    o = np.asarray(orders, float).ravel()
    require_positive("mode_frequency_Hz", f, "Hz")
    require_positive("orders", o)
    n = 60 * f[:, None] / o[None, :]
    mode, k = np.nonzero((n >= speed_range_rpm[0]) & (n <= speed_range_rpm[1]))
    out = pd.DataFrame({"mode": mode, "frequency_Hz": f[mode], "order": o[k], "speed_rpm": n[mode, k]})
    if damping_ratio is not None and alpha_rad_s2 is not None:
        zeta = np.broadcast_to(np.asarray(damping_ratio, float).ravel(), f.shape)[mode]
        require_in_range("damping_ratio", zeta, 0.0, 1.0, high_open=True)
        require_positive("alpha_rad_s2", alpha_rad_s2, "rad/s^2")
        w = 2 * np.pi * f[mode]
        r = o[k] * alpha_rad_s2
        kappa = zeta * w / np.sqrt(r)
        out["damping_ratio"], out["kappa"] = zeta, kappa
        out["peak_rpm"] = 60 / (2 * np.pi * o[k]) * (w * np.sqrt(1 - zeta**2) + np.sqrt(r) * sweep_shift(kappa))
    return out.sort_values("speed_rpm", ignore_index=True)


def sweep_shift(kappa) -> np.ndarray:
    """Where a mode swept through at a constant rate peaks, in units of sqrt(r): sigma*(kappa).

    A mode (omega_n, zeta) driven by a tone whose frequency passes omega_d at the rate r [rad/s^2]
    has the complex envelope dB/ds = -(zeta omega_n + i r s) B + 1 (s the time from the
    crossing); with sigma = s sqrt(r) and kappa = zeta omega_n / sqrt(r) it peaks at sigma*(kappa),
    i.e. at the excitation frequency omega_d + sqrt(r) sigma*. kappa = 0 gives the Fresnel
    (Cornu-spiral) value u* sqrt(pi) = 2.157 (:func:`sweep_shift_undamped`); kappa >> 1 the
    quasi-static resonance, sigma* = 2 / kappa (used from kappa = 20 on, where the ODE's peak is
    too flat to locate). Vectorised over kappa (one ODE system).
    """
    from scipy.integrate import solve_ivp

    kap_all = np.atleast_1d(np.asarray(kappa, float))
    require_in_range("kappa", kap_all, 0.0, np.inf)
    slow = kap_all >= SLOW_SWEEP_KAPPA
    out = np.where(slow, 2.0 / np.maximum(kap_all, 1.0), 0.0)  # slow sweeps: sigma* = 2 / kappa + O(kappa^-3)
    kap = kap_all[~slow]
    if kap.size == 0:
        return out
    s0 = -40.0
    B0 = 1.0 / (kap + 1j * s0)  # quasi-static start, far before the crossing

    def rhs(s, y):
        B = y[: kap.size] + 1j * y[kap.size :]
        d = -(kap + 1j * s) * B + 1.0
        return np.concatenate([d.real, d.imag])

    grid = np.linspace(-3.0, 6.0, 9001)
    sol = solve_ivp(
        rhs, (s0, grid[-1]), np.concatenate([B0.real, B0.imag]), t_eval=grid, method="DOP853", rtol=1e-9, atol=1e-12
    )
    amp = np.hypot(sol.y[: kap.size], sol.y[kap.size :])  # (k, grid)
    j = np.clip(np.argmax(amp, axis=1), 1, grid.size - 2)
    a0, a1, a2 = (np.take_along_axis(amp, (j + d)[:, None], 1)[:, 0] for d in (-1, 0, 1))
    step = grid[1] - grid[0]
    out[~slow] = grid[j] + step * 0.5 * (a0 - a2) / (a0 - 2 * a1 + a2)
    return out


def sweep_shift_undamped() -> float:
    """sigma*(0) = u* sqrt(pi): u* the first maximum of the distance along the Cornu spiral from its start."""
    def distance_slope(u):
        S, C = fresnel(u)  # scipy returns (S, C)
        return (C + 0.5) * np.cos(np.pi * u**2 / 2) + (S + 0.5) * np.sin(np.pi * u**2 / 2)

    return float(brentq(distance_slope, 0.5, 1.5) * np.sqrt(np.pi))


def order_track(x, fs_Hz: float, angle_rad, order: float, bandwidth_Hz: float) -> np.ndarray:
    """Amplitude (n,) of the order component: 2 |lowpass(x exp(-i order phi))| (zero-phase Butterworth)."""
    x = _signal(x)
    require_positive("bandwidth_Hz", bandwidth_Hz, "Hz")
    require_in_range("bandwidth_Hz", bandwidth_Hz, 0.0, fs_Hz / 4, unit="Hz (below fs / 4)")
    z = x * np.exp(-1j * order * np.asarray(angle_rad, float))
    sos = ss.butter(8, bandwidth_Hz, fs=fs_Hz, output="sos")
    return 2 * np.abs(ss.sosfiltfilt(sos, z.real) + 1j * ss.sosfiltfilt(sos, z.imag))


def measured_crossings(
    x, fs_Hz: float, angle_rad, speed_rpm, crossings: pd.DataFrame, all_orders, window: float = 0.05
) -> pd.DataFrame:
    """Speed of the order-amplitude maximum near each predicted crossing, and whether it is resolved.

    For each row (order, speed_rpm) the order is tracked (:func:`order_track`) with a bandwidth wide
    enough for the envelope of a swept resonance, b = 6 sqrt(r) / 2 pi with r = order dOmega/dt, but
    at least half and at most 0.9 times the distance g to the nearest other excited order (at the
    crossing speed); its maximum is searched from speed_rpm (1 - window) to peak_rpm (1 + window)
    (peak_rpm from :func:`predicted_crossings` with damping, else speed_rpm).

    Adds columns measured_rpm, peak (amplitude), deviation (relative to peak_rpm if given, else
    speed_rpm), quasi_static_deviation (relative to speed_rpm) and resolved: the order is separable
    (b <= 0.9 g), no other crossing of the same order
    lies within +- window, and the maximum is interior and at least twice the track's level at the
    low-speed end of the window (otherwise the mode is not excited or not seen by this signal; the
    high-speed end may still ring).
    """
    x = _signal(x)
    speed = np.asarray(speed_rpm, float)
    if speed.shape != x.shape:
        raise InputError(f"speed_rpm must have the signal's shape {x.shape}; got {speed.shape}")
    require_in_range("window", window, 0.0, 0.5, low_open=True)
    others = np.unique(np.asarray(all_orders, float))
    accel = np.gradient(speed) * fs_Hz * 2 * np.pi / 60  # rad/s^2
    target = (crossings["peak_rpm"] if "peak_rpm" in crossings else crossings["speed_rpm"]).to_numpy()
    order = crossings["order"].to_numpy()
    rows = []
    for i, c in enumerate(crossings.itertuples()):
        rest = others[others != c.order]
        gap = (np.min(np.abs(rest - c.order)) if rest.size else c.order) * c.speed_rpm / 60
        r = c.order * abs(np.interp(c.speed_rpm, speed, accel))
        need = 6 * np.sqrt(r) / (2 * np.pi)
        bw = min(max(0.5 * gap, need), 0.9 * gap, fs_Hz / 8)
        low, high = c.speed_rpm * (1 - window), target[i] * (1 + window)
        sel = np.flatnonzero((speed >= low) & (speed <= high))
        if sel.size < 3:
            raise InputError(f"the run-up does not cover {low:.0f} to {high:.0f} 1/min")
        amp = order_track(x, fs_Hz, angle_rad, c.order, bw)[sel]
        j = int(np.argmax(amp))
        same = (
            (order == c.order)
            & (crossings["speed_rpm"].to_numpy() * (1 - window) <= high)
            & (target * (1 + window) >= low)
        )
        interior = 0 < j < sel.size - 1 and amp[j] >= 2 * amp[0] and amp[j] >= 1.1 * amp[-1]
        rows.append((speed[sel[j]], amp[j], bool(need <= 0.9 * gap and same.sum() == 1 and interior)))
    out = crossings.copy()
    out["measured_rpm"] = [row[0] for row in rows]
    out["peak"] = [row[1] for row in rows]
    out["deviation"] = out["measured_rpm"] / target - 1
    out["quasi_static_deviation"] = out["measured_rpm"] / out["speed_rpm"] - 1
    out["resolved"] = [row[2] for row in rows]
    return out
