"""Swept-sine test of [Flexible supports, Secs. 3.2, 4.1]: the rig driven by a linear sweep, its waterfall and f_n.

The shakers sweep linearly from f0 to f1 (the paper: 20-320 Hz at 1200 N). Three read-outs:

- :func:`waterfall`: the amplitude-frequency-time map of the displacement ([Flexible supports,
  Fig. 10]), periodic-Hann frames with the coherent correction 2 / sum(w), so a line reads its
  amplitude (:func:`physics.numerics.spectra.stft_amplitude`, ``scipy.signal.ShortTimeFFT``);
- :func:`tracked_response`: the quasi-steady dynamic stiffness F/z along the sweep, one
  Hann-weighted least-squares fit per frame on the sweep's own phase (cos phi(t), sin phi(t)),
  valid when the sweep is slow against the decay time of the resonance;
- :func:`natural_frequency`: where Re(F/z) = K - m w^2 crosses zero (phase quadrature), the
  rig's first natural frequency; the amplitude peak is reported beside it. A finite sweep rate
  delays the read-out by the resonance's group delay (~1 / (zeta w_n)); for a linear rig an up
  and a down sweep (``both_directions``) and :func:`mean_of_directions` cancel that to first
  order. The nonlinear rig hardens and jumps (the first-harmonic balance has two stable
  orbits just above resonance): the up sweep rides the large orbit to its crossing, the down
  sweep comes in on the small one and jumps; so its f_n is the up sweep's (the paper's protocol)
  and the down sweep shows the hysteresis.

:func:`model_natural_frequency` is the network model's: the fixed point f = sqrt(K(f)/m) / 2 pi.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from physics.numerics.checks import InputError, require_positive
from physics.numerics.spectra import frame_starts, hann, stft_amplitude
from physics.rig.model import LinearSweep, Rig
from physics.rig.simulation import simulate
from physics.support import network
from physics.support.model import SupportModel


@dataclass(frozen=True)
class SweepRecord:
    """A swept-sine run: ``time_s`` (n,), ``phase_rad`` (batch, n), channels (batch, n, 2)."""

    time_s: np.ndarray
    frequency_Hz: np.ndarray  # (batch, n) instantaneous excitation frequency
    phase_rad: np.ndarray
    force_N: np.ndarray
    disp_m: np.ndarray
    sample_rate_Hz: float
    mass_kg: float


@dataclass(frozen=True)
class Waterfall:
    """Amplitude [m] of the x displacement over time (frames) and frequency: (batch, n_frames, n_bins)."""

    time_s: np.ndarray
    frequency_Hz: np.ndarray
    amplitude_m: np.ndarray
    excitation_Hz: np.ndarray  # (batch, n_frames)


@dataclass(frozen=True)
class TrackedResponse:
    """Quasi-steady response along the sweep, arrays (batch, n_frames)."""

    frequency_Hz: np.ndarray
    dynamic_stiffness_N_per_m: np.ndarray
    amplitude_m: np.ndarray
    mass_kg: float

    def to_frame(self) -> pd.DataFrame:
        b, _ = np.indices(self.frequency_Hz.shape)
        Z = self.dynamic_stiffness_N_per_m
        omega = 2 * np.pi * self.frequency_Hz
        return pd.DataFrame({
            "condition": b.ravel(), "frequency_Hz": self.frequency_Hz.ravel(), "amplitude_m": self.amplitude_m.ravel(),
            "stiffness_N_per_m": (Z.real + np.reshape(self.mass_kg, (-1, 1)) * omega**2).ravel(),
            "damping_Ns_per_m": (Z.imag / omega).ravel(),
        })


def sweep_test(rig: Rig, conditions, f0: float = 20.0, f1: float = 320.0, duration_s: float = 15.0,
               both_directions: bool = False, progress: bool = False) -> SweepRecord:
    """Run the linear sweep f0 -> f1 over ``duration_s`` for a batch of (temperature_C, force_N).

    The start-up (``rig.settle_s``) runs at the start frequency from its harmonic-balance orbit and
    is discarded. ``conditions`` may carry ``mass_kg``, the shaft mass per row (default the support's).
    ``both_directions`` adds the down sweep f1 -> f0 of every condition (rows n..2n-1):
    the quasi-steady read-out lags the sweep by about the resonance's group delay, which shifts the
    crossing up on the way up and down on the way down; the mean of the two cancels that to first order.
    """
    require_positive("duration_s", duration_s, "s")
    if not 0 < f0 < f1 < 0.5 * rig.sample_rate_Hz:
        raise InputError(f"sweep f0 = {f0} Hz, f1 = {f1} Hz: need 0 < f0 < f1 < {0.5 * rig.sample_rate_Hz:g} Hz")
    T = np.atleast_1d(np.asarray(conditions["temperature_C"], dtype=float))
    F = np.broadcast_to(np.asarray(conditions["force_N"], dtype=float), T.shape)
    m = np.broadcast_to(np.asarray(conditions.get("mass_kg", rig.support.mass), dtype=float), T.shape)
    n = T.size
    start, end = np.full(n, f0), np.full(n, f1)
    if both_directions:
        T, F, m = np.concatenate([T, T]), np.concatenate([F, F]), np.concatenate([m, m])
        start, end = np.concatenate([start, end]), np.concatenate([end, start])
    excitation = LinearSweep(start, end, duration_s)
    record = simulate(rig, dict(temperature_C=T, force_N=F, frequency_Hz=start, mass_kg=m), duration_s,
                      excitation=excitation, progress=progress)
    t = record.time_s
    phase = np.stack([excitation.phase(tk) for tk in t], axis=1)
    freq = np.stack([excitation.frequency(tk) for tk in t], axis=1)
    return SweepRecord(time_s=t, frequency_Hz=freq, phase_rad=phase, force_N=record.force_N, disp_m=record.disp_m,
                       sample_rate_Hz=record.sample_rate_Hz, mass_kg=record.mass_kg)


def _framing(record: SweepRecord, frame_s: float, overlap: float) -> tuple[int, int]:
    """Samples per frame and per hop for frames of ``frame_s`` seconds overlapping by ``overlap``."""
    frame = int(round(frame_s * record.sample_rate_Hz))
    return frame, max(1, int(round(frame * (1.0 - overlap))))


def waterfall(record: SweepRecord, frame_s: float = 0.25, overlap: float = 0.5, f_max: float = 400.0) -> Waterfall:
    """Hann-framed amplitude spectra of the x displacement (coherent correction 2 / sum(w)), by the STFT."""
    frame, hop = _framing(record, frame_s, overlap)
    freqs, starts, spectrum = stft_amplitude(record.disp_m[:, :, 0], record.sample_rate_Hz, frame, hop)
    keep = freqs <= f_max
    centre = starts + frame // 2
    return Waterfall(time_s=record.time_s[centre], frequency_Hz=freqs[keep], amplitude_m=spectrum[..., keep],
                     excitation_Hz=record.frequency_Hz[:, centre])


def tracked_response(record: SweepRecord, frame_s: float = 0.2, overlap: float = 0.5) -> TrackedResponse:
    """Dynamic stiffness F/z per frame from Hann-weighted least squares on the sweep's phase."""
    frame, hop = _framing(record, frame_s, overlap)
    starts = frame_starts(record.time_s.size, frame, hop)
    idx = starts[:, None] + np.arange(frame)[None, :]
    w = hann(frame)
    ph = record.phase_rad[:, idx]  # (batch, frames, frame)
    A = np.stack([np.ones_like(ph), np.cos(ph), np.sin(ph)], axis=-1)  # (b, f, n, 3)
    Aw = A * w[:, None]
    normal = np.einsum("bfnp,bfnq->bfpq", Aw, A)

    def phasor(signal):
        coef = np.linalg.solve(normal, np.einsum("bfnp,bfn->bfp", Aw, signal[:, idx])[..., None])[..., 0]
        return coef[..., 1] - 1j * coef[..., 2]

    # the rotating excitation: combine the axes, r = x + i y = R e^{i phi}; x = Re(X e^{i phi}), y phasor -i X
    Fx, Fy = phasor(record.force_N[:, :, 0]), phasor(record.force_N[:, :, 1])
    zx, zy = phasor(record.disp_m[:, :, 0]), phasor(record.disp_m[:, :, 1])
    F = 0.5 * (Fx + 1j * Fy)
    z = 0.5 * (zx + 1j * zy)
    f_centre = record.frequency_Hz[:, starts + frame // 2]
    return TrackedResponse(frequency_Hz=f_centre, dynamic_stiffness_N_per_m=F / z, amplitude_m=np.abs(z),
                           mass_kg=record.mass_kg)


def natural_frequency(response: TrackedResponse) -> pd.DataFrame:
    """First natural frequency per row: the first sign change of Re(F/z) along the sweep, and the amplitude peak.

    Works for up and down sweeps (rows of :func:`sweep_test` with ``both_directions``; average the
    pairs with :func:`mean_of_directions`). Raises ValueError for a row whose sweep has no crossing.
    """
    re = response.dynamic_stiffness_N_per_m.real
    f = response.frequency_Hz
    up = f[:, -1] > f[:, 0]
    # walking up in frequency Re(F/z) = K - m w^2 falls through zero; walking down it rises
    crossing = np.where(up[:, None], (re[:, :-1] > 0) & (re[:, 1:] <= 0), (re[:, :-1] < 0) & (re[:, 1:] >= 0))
    if not crossing.any(axis=1).all():
        k = int(np.argmin(crossing.any(axis=1)))
        raise InputError(f"sweep row {k}: Re(F/z) does not cross zero within the sweep; no natural frequency found")
    j = np.argmax(crossing, axis=1)
    rows = np.arange(f.shape[0])
    a, b = re[rows, j], re[rows, j + 1]
    f_n = f[rows, j] + (f[rows, j + 1] - f[rows, j]) * a / (a - b)
    peak = f[rows, np.argmax(response.amplitude_m, axis=1)]
    return pd.DataFrame({"natural_frequency_Hz": f_n, "peak_frequency_Hz": peak,
                         "peak_amplitude_m": response.amplitude_m.max(axis=1), "direction": np.where(up, "up", "down")})


def mean_of_directions(table: pd.DataFrame) -> pd.DataFrame:
    """Average the up rows 0..n-1 with the down rows n..2n-1 of :func:`natural_frequency`."""
    n = len(table) // 2
    up, down = table.iloc[:n].reset_index(drop=True), table.iloc[n:].reset_index(drop=True)
    if len(table) != 2 * n or not ((up.direction == "up").all() and (down.direction == "down").all()):
        raise InputError("mean_of_directions needs the up rows followed by as many down rows")
    numeric = ["natural_frequency_Hz", "peak_frequency_Hz"]
    out = 0.5 * (up[numeric] + down[numeric])
    out["up_Hz"], out["down_Hz"] = up.natural_frequency_Hz, down.natural_frequency_Hz
    return out


def model_natural_frequency(model: SupportModel, temperature_C, force_N, iterations: int = 60,
                            tol: float = 1e-10) -> np.ndarray:
    """The network model's first natural frequency [Hz]: the fixed point f = sqrt(K(T, F, f) / m) / 2 pi.

    K(f) grows slowly with f (the film's K_sfd is proportional to omega), so the iteration contracts.
    """
    T = np.atleast_1d(np.asarray(temperature_C, dtype=float))
    F = np.broadcast_to(np.asarray(force_N, dtype=float), T.shape)
    f = np.full(T.shape, 40.0)
    for _ in range(iterations):
        K = network.solve(model, T, F, f).stiffness_N_per_m
        f_new = np.sqrt(K / model.mass) / (2 * np.pi)
        if np.all(np.abs(f_new - f) <= tol * f_new):
            return f_new
        f = f_new
    return f
