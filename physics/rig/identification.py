"""Impedance identification of [Flexible supports, Sec. 3.3]: K and C from force and displacement records.

For each test and axis:

1. drop the start-up (``discard_s``) and keep the longest run of consecutive segments whose
   displacement amplitude at the excitation frequency stays within ``stability_tol`` of the
   run's median (stable-segment selection);
2. Hann-window that run and take its FFT; the force peak within +-``search_half_width_Hz``
   of the nominal excitation frequency gives a first frequency estimate (the paper's search;
   :func:`physics.numerics.spectra.peak_frequency`);
3. refine the frequency off the FFT bins: maximise the weighted least-squares power of a
   sinusoid (cos, sin and a constant, Hann weights) fitted to the force channels, by a
   vectorised golden-section search over +-1 bin around the peak;
4. at that exact frequency fit both channels by Hann-weighted least squares on
   {cos k w t, sin k w t, k = 1..n_harmonics} and a constant: the fundamental's complex
   amplitudes F and z. A least-squares fit at the exact frequency has neither picket-fence
   error nor leakage from the negative-frequency image, which a ratio of two windowed DTFTs
   at the same frequency still carries (the image of each channel leaks with its own phase);
   the harmonic terms keep the nonlinear rig's harmonics out of the fundamental;
5. correct the displacement for the calibrated lag of its channel, z <- z exp(i phi), and
   identify K = Re(F/z) + m w^2, C = Im(F/z) / w ([Flexible supports, Eqs. 18-22]), on both axes.

Window amplitude correction: the least-squares amplitudes need none. For the FFT spectra
(:func:`physics.numerics.spectra.amplitude_spectrum`, the peak search and the sweep's waterfall) the coherent
(amplitude) correction 2 / sum(w) is used, which gives a sinusoid's amplitude on its bin; the
energy correction sqrt(N / sum(w^2)) that the paper names is the right one for the RMS of
broadband signals (noise, power spectra), not for a line's amplitude. For the ratio F/z
either correction cancels, since both channels share the window.

Phasor convention: x(t) = Re(X exp(i w t)); a channel lagging by phi reads X exp(-i phi).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, require_finite, require_in_range, require_positive
from physics.numerics.spectra import peak_frequency

GOLDEN = 0.5 * (np.sqrt(5.0) - 1.0)
# a channel's fundamental below this fraction of its RMS x sqrt(2) (a sinusoid's amplitude) is no excitation:
# a clean sinusoid gives 1, one at 1e-3 of the channel's RMS is buried under anything else in the record
MIN_FUNDAMENTAL_SHARE = 1e-3


@dataclass(frozen=True)
class Identification:
    """Identified dynamic stiffness of a batch of tests, both axes.

    Attributes (batch,) unless noted; axis 0 is x, 1 is y.
    """

    frequency_Hz: np.ndarray
    force_phasor_N: np.ndarray  # (batch, 2) complex
    disp_phasor_m: np.ndarray  # (batch, 2) complex, lag-corrected
    dynamic_stiffness_N_per_m: np.ndarray  # (batch, 2) complex F/z
    stiffness_N_per_m: np.ndarray  # (batch, 2)
    damping_Ns_per_m: np.ndarray  # (batch, 2)
    window_start_s: np.ndarray
    window_end_s: np.ndarray
    stable_segments: np.ndarray

    def to_frame(self) -> pd.DataFrame:
        """The identified CSV columns of ``docs/measurements.md`` (x axis) plus the y axis and details."""
        return pd.DataFrame(
            {
                "stiffness_N_per_m": self.stiffness_N_per_m[:, 0],
                "damping_Ns_per_m": self.damping_Ns_per_m[:, 0],
                "stiffness_y_N_per_m": self.stiffness_N_per_m[:, 1],
                "damping_y_Ns_per_m": self.damping_Ns_per_m[:, 1],
                "identified_frequency_Hz": self.frequency_Hz,
                "force_amplitude_N": np.abs(self.force_phasor_N[:, 0]),
                "disp_amplitude_m": np.abs(self.disp_phasor_m[:, 0]),
                "disp_y_amplitude_m": np.abs(self.disp_phasor_m[:, 1]),
                "window_start_s": self.window_start_s,
                "window_end_s": self.window_end_s,
                "stable_segments": self.stable_segments,
            }
        )


def _hann_weights(n: int, start: np.ndarray, stop: np.ndarray) -> np.ndarray:
    """Hann window over samples [start, stop) of each row, zero elsewhere: (batch, n)."""
    k = np.arange(n)[None, :]
    length = (stop - start)[:, None]
    u = (k - start[:, None] + 0.5) / length
    return np.where((u > 0) & (u < 1), np.sin(np.pi * u) ** 2, 0.0)


def _fit(y: np.ndarray, t: np.ndarray, w: np.ndarray, omega: np.ndarray,
         n_harmonics: int) -> tuple[np.ndarray, np.ndarray]:
    """Weighted least-squares sinusoid fit per row.

    y (batch, n, c) channels, t (n,), w (batch, n) weights, omega (batch,).
    Returns the fundamental's phasors (batch, c) and the explained weighted power (batch,).
    """
    wt = omega[:, None] * t[None, :]
    basis = [np.ones_like(wt)]
    for k in range(1, n_harmonics + 1):
        basis += [np.cos(k * wt), np.sin(k * wt)]
    A = np.stack(basis, axis=-1)  # (batch, n, p)
    Aw = A * w[..., None]
    normal = np.einsum("bnp,bnq->bpq", Aw, A)
    rhs = np.einsum("bnp,bnc->bpc", Aw, y)
    coef = np.linalg.solve(normal, rhs)  # (batch, p, c)
    phasor = coef[:, 1, :] - 1j * coef[:, 2, :]
    power = np.einsum("bpc,bpc->b", coef, rhs)
    return phasor, power


def _refine_frequency(y, t, w, lo, hi, iterations: int) -> np.ndarray:
    """Vectorised golden-section maximum of the fitted sinusoid power over [lo, hi] [rad/s]."""
    a, b = lo.copy(), hi.copy()
    c, d = b - GOLDEN * (b - a), a + GOLDEN * (b - a)
    fc, fd = _fit(y, t, w, c, 1)[1], _fit(y, t, w, d, 1)[1]
    for _ in range(iterations):
        left = fc > fd  # the maximum lies in [a, d]
        a, b = np.where(left, a, c), np.where(left, d, b)
        x_new = np.where(left, b - GOLDEN * (b - a), a + GOLDEN * (b - a))
        f_new = _fit(y, t, w, x_new, 1)[1]
        c, d, fc, fd = (np.where(left, x_new, d), np.where(left, c, x_new),
                        np.where(left, f_new, fd), np.where(left, fc, f_new))
    return 0.5 * (a + b)


@dataclass(frozen=True, kw_only=True)
class IdentificationSettings:
    """Options of :func:`identify` (the numbered steps of the module docstring).

    Attributes
    ----------
    discard_s : float
        Start-up dropped before the segment selection [s], >= 0.
    segment_s : float, optional
        Segment length of the stability check [s], > 0; default 10 periods, at least 0.1 s.
    stability_tol : float
        Relative deviation of a segment's amplitude from the median allowed for "stable", > 0.
    search_half_width_Hz : float
        Half width of the peak search around the nominal frequency [Hz], > 0.
    n_harmonics : int
        Harmonics of the excitation in the least-squares model, >= 1 (1 = the fundamental only).
    refine_frequency : bool
        Refine the frequency off the bins (True), or fit at the nominal frequency.
    min_cycles : float
        Fewest excitation periods the identification window may hold, > 0.
    """

    discard_s: float = 0.0
    segment_s: float | None = None
    stability_tol: float = 0.02
    search_half_width_Hz: float = 0.5
    n_harmonics: int = 3
    refine_frequency: bool = True
    min_cycles: float = 4.0

    def __post_init__(self) -> None:
        require_in_range("discard_s", self.discard_s, 0.0, unit="s")
        if self.segment_s is not None:
            require_positive("segment_s", self.segment_s, "s")
        require_positive("stability_tol", self.stability_tol)
        require_positive("search_half_width_Hz", self.search_half_width_Hz, "Hz")
        if isinstance(self.n_harmonics, bool) or not isinstance(self.n_harmonics, (int, np.integer)) \
                or self.n_harmonics < 1:
            raise InputError(f"n_harmonics = {self.n_harmonics!r} must be an integer >= 1")
        if not isinstance(self.refine_frequency, (bool, np.bool_)):
            raise InputError(f"refine_frequency = {self.refine_frequency!r} must be True or False")
        require_positive("min_cycles", self.min_cycles)


def identify(
    force: np.ndarray,
    disp: np.ndarray,
    sample_rate_Hz: float,
    frequency_Hz: np.ndarray | float,
    mass_kg: np.ndarray | float,
    phase_lag_rad: np.ndarray | float = 0.0,
    *,
    settings: IdentificationSettings = IdentificationSettings(),
) -> Identification:
    """Identify K and C on both axes of a batch of tests (see the module docstring).

    Parameters
    ----------
    force, disp : ndarray (batch, n, 2) or (n, 2)
        Force [N] and displacement [m] channels (x, y), sampled at ``sample_rate_Hz``.
    frequency_Hz : float or (batch,)
        Nominal excitation frequency [Hz].
    mass_kg : float or (batch,)
        Moving mass m in K = Re(F/z) + m w^2 [kg].
    phase_lag_rad : float or (batch,)
        Calibrated lag of the displacement channels behind the force channels [rad].
    settings : IdentificationSettings
        Start-up, segments, peak search, harmonics and window (default: the paper's procedure).

    Raises
    ------
    ValueError
        Non-finite samples, bad shapes, or a record too short for the window.
    """
    discard_s, segment_s, stability_tol = settings.discard_s, settings.segment_s, settings.stability_tol
    search_half_width_Hz, n_harmonics = settings.search_half_width_Hz, settings.n_harmonics
    refine_frequency, min_cycles = settings.refine_frequency, settings.min_cycles
    force = np.asarray(force, dtype=float)
    disp = np.asarray(disp, dtype=float)
    if force.ndim == 2:
        force, disp = force[None], disp[None]
    if force.ndim != 3 or force.shape != disp.shape or force.shape[-1] not in (1, 2):
        raise InputError(f"force and disp must both have shape (batch, n, 1 or 2), got {force.shape} and {disp.shape}")
    require_finite(force=force, disp=disp)
    fs = float(require_positive("sample_rate_Hz", sample_rate_Hz, "Hz"))
    n_batch, n, n_axes = force.shape
    f0 = np.broadcast_to(require_positive("frequency_Hz", frequency_Hz, "Hz"), (n_batch,)).astype(float)
    m = np.broadcast_to(require_positive("mass_kg", mass_kg, "kg"), (n_batch,)).astype(float)
    lag = np.broadcast_to(require_in_range("phase_lag_rad", phase_lag_rad, -np.pi, np.pi, unit="rad"), (n_batch,))
    if np.any(f0 >= 0.5 * fs):
        raise InputError(f"frequency_Hz = {f0.max():g} Hz is at or above the Nyquist frequency {0.5 * fs:g} Hz")
    n_harm = int(max(1, min(n_harmonics, np.floor(0.5 * fs / f0.max() - 1e-9))))
    t = np.arange(n) / fs
    first = int(round(discard_s * fs))
    need = int(np.ceil(min_cycles * fs / f0.min()))
    if n - first < need:
        raise InputError(
            f"the record is too short for the window: {n} samples ({n / fs:.4g} s) leave {n - first} after the "
            f"discarded start-up {discard_s:g} s; the window needs {min_cycles:g} periods = {need} samples"
        )
    # -- stable segments (displacement amplitude at the nominal frequency) --
    seg = int(round(fs * (segment_s if segment_s is not None else max(0.1, 10.0 / f0.min()))))
    seg = max(min(seg, n - first), need)
    n_seg = max((n - first) // seg, 1)
    starts = first + seg * np.arange(n_seg)
    amp = np.empty((n_batch, n_seg))
    for j, s0 in enumerate(starts):  # a loop over a handful of segments, the batch is vectorised
        w = _hann_weights(n, np.full(n_batch, s0), np.full(n_batch, s0 + seg))
        z, _ = _fit(disp[:, s0:s0 + seg], t[s0:s0 + seg], w[:, s0:s0 + seg], 2 * np.pi * f0, 1)
        amp[:, j] = np.sqrt(np.sum(np.abs(z) ** 2, axis=1))
    median = np.median(amp, axis=1, keepdims=True)
    stable = np.abs(amp - median) <= stability_tol * median
    run_start, run_len = _longest_run(stable)
    if np.any(run_len == 0):
        k = int(np.argmax(run_len == 0))
        raise InputError(f"test {k}: no segment has a steady amplitude within {stability_tol:g} of the median")
    start = starts[run_start]
    stop = start + seg * run_len
    stop = np.where(run_start + run_len == n_seg, n, stop)  # the last run takes the remainder
    w = _hann_weights(n, start, stop)
    # -- frequency: FFT peak within the search band, then off-bin refinement --
    omega = 2 * np.pi * f0
    _require_excited(_fit(force, t, w, omega, 1)[0], force, w, "force")  # before the frequency is searched
    if refine_frequency:
        width = (stop - start) / fs
        omega = 2 * np.pi * peak_frequency(force, fs, f0, search_half_width_Hz, weights=w)
        bin_w = 2 * np.pi / width
        omega = _refine_frequency(force, t, w, omega - bin_w, omega + bin_w, 48)
    off = np.abs(omega / (2 * np.pi) - f0) > search_half_width_Hz
    if refine_frequency and off.any():
        k = int(np.argmax(off))
        raise InputError(f"test {k}: the force oscillates at {omega[k] / (2 * np.pi):.6g} Hz, more than "
                         f"+-{search_half_width_Hz:g} Hz off the nominal frequency_Hz = {f0[k]:g} Hz; "
                         "check the sidecar")
    F, _ = _fit(force, t, w, omega, n_harm)
    z, _ = _fit(disp, t, w, omega, n_harm)
    _require_excited(z, disp, w, "displacement")
    z = z * np.exp(1j * lag)[:, None]
    Z = F / z
    K = Z.real + m[:, None] * omega[:, None] ** 2
    C = Z.imag / omega[:, None]
    return Identification(
        frequency_Hz=omega / (2 * np.pi),
        force_phasor_N=_pad_axes(F, n_axes),
        disp_phasor_m=_pad_axes(z, n_axes),
        dynamic_stiffness_N_per_m=_pad_axes(Z, n_axes),
        stiffness_N_per_m=_pad_axes(K, n_axes),
        damping_Ns_per_m=_pad_axes(C, n_axes),
        window_start_s=start / fs,
        window_end_s=stop / fs,
        stable_segments=run_len,
    )


def _require_excited(phasor: np.ndarray, channels: np.ndarray, w: np.ndarray, name: str) -> None:
    """Refuse a channel whose fundamental is (next to) zero: K = Re(F/z) would be m w^2 or infinite."""
    weight = w / w.sum(axis=1, keepdims=True)
    mean = np.einsum("bn,bnc->bc", weight, channels)
    rms = np.sqrt(np.einsum("bn,bnc->bc", weight, (channels - mean[:, None, :]) ** 2))
    constant = rms <= 1e-9 * np.abs(mean)  # flat up to round-off of the mean (zero included)
    dead = ~(np.abs(phasor) > MIN_FUNDAMENTAL_SHARE * np.sqrt(2.0) * rms) | constant
    if dead.any():
        k, axis = (int(i) for i in np.argwhere(dead)[0])
        raise InputError(f"test {k}: the {name} channel {'xy'[axis]} has no component at the excitation frequency "
                         f"(amplitude {abs(phasor[k, axis]):.3g}, RMS {rms[k, axis]:.3g}): zero, constant or not "
                         "excited; K and C cannot be identified from it")


def _pad_axes(a: np.ndarray, n_axes: int) -> np.ndarray:
    """(batch, 2) as given; a single axis (batch, 1) gets a NaN y column."""
    return a if n_axes == 2 else np.concatenate([a, np.full_like(a, np.nan)], axis=1)


def _longest_run(mask: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Start and length of the longest run of True along axis 1 (the latest of equal runs)."""
    n_batch, n_seg = mask.shape
    length = np.zeros(n_batch, dtype=int)
    best_len = np.zeros(n_batch, dtype=int)
    best_end = np.zeros(n_batch, dtype=int)
    for j in range(n_seg):  # over segments, not tests
        length = np.where(mask[:, j], length + 1, 0)
        better = length >= best_len
        best_len = np.where(better, length, best_len)
        best_end = np.where(better, j, best_end)
    return best_end - best_len + 1, best_len


__all__ = ["Identification", "IdentificationSettings", "identify"]
