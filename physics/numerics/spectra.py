"""Spectral tools: the periodic Hann window, line-amplitude spectra, a band-limited peak search, the STFT.

- :func:`hann`: the periodic (DFT-even) Hann window of ``scipy.signal.get_window("hann", n)``;
  unlike the symmetric ``np.hanning`` it is exactly the two-bin cosine of the DFT, so a line on a
  bin leaks into its two neighbours only and reads its amplitude exactly;
- :func:`amplitude_spectrum`: Hann-windowed one-sided spectrum with the coherent (amplitude)
  correction 2 / sum(w), which gives a sinusoid's amplitude on its bin (the energy correction
  sqrt(N / sum(w^2)) is the one for the RMS of broadband signals, not for a line);
- :func:`peak_frequency`: the largest bin of a zero-padded spectrum inside a frequency band;
- :func:`stft_amplitude`: line amplitudes of Hann frames along a record, by
  ``scipy.signal.ShortTimeFFT`` with the same coherent correction.

Batch axes come first; frequencies in Hz, amplitudes in the signal's units.
"""
from __future__ import annotations

import numpy as np
from scipy.signal import ShortTimeFFT, get_window

from physics.numerics.checks import InputError, require_positive


def hann(n: int) -> np.ndarray:
    """The periodic Hann window of ``n`` samples, w[k] = sin^2(pi k / n) (scipy's ``"hann"``)."""
    return get_window("hann", int(n))


def amplitude_spectrum(signal: np.ndarray, sample_rate_Hz: float, axis: int = -1) -> tuple[np.ndarray, np.ndarray]:
    """Hann-windowed one-sided complex spectrum with the coherent correction 2 / sum(w).

    Returns (frequencies [Hz] (n//2+1,), spectrum of the signal's units along ``axis``): a
    sinusoid of amplitude A on a bin reads A there.
    """
    signal = np.asarray(signal, dtype=float)
    n = signal.shape[axis]
    w = hann(n)
    shape = [1] * signal.ndim
    shape[axis] = n
    spectrum = np.fft.rfft(signal * w.reshape(shape), axis=axis) * (2.0 / w.sum())
    return np.fft.rfftfreq(n, 1.0 / sample_rate_Hz), spectrum


def peak_frequency(signal: np.ndarray, sample_rate_Hz: float, centre_Hz: np.ndarray, half_width_Hz: float,
                   weights: np.ndarray | None = None) -> np.ndarray:
    """Frequency [Hz] of the largest bin within centre_Hz +- half_width_Hz, per row.

    ``signal`` (batch, n, channels) is multiplied by ``weights`` (batch, n) (a window; default
    none), zero-padded to the next power of two and transformed along the samples; the power is
    summed over the channels. The band holds at least the bin nearest to ``centre_Hz`` (batch,).
    """
    signal = np.asarray(signal, dtype=float)
    if weights is not None:
        signal = signal * weights[..., None]
    n = signal.shape[1]
    n_fft = int(2 ** np.ceil(np.log2(n)))
    power = np.sum(np.abs(np.fft.rfft(signal, n=n_fft, axis=1)) ** 2, axis=2)
    freqs = np.fft.rfftfreq(n_fft, 1.0 / sample_rate_Hz)
    band = np.abs(freqs[None, :] - np.asarray(centre_Hz)[:, None]) <= max(half_width_Hz, 0.5 * sample_rate_Hz / n_fft)
    return freqs[np.argmax(np.where(band, power, -np.inf), axis=1)]


def frame_starts(n: int, frame: int, hop: int) -> np.ndarray:
    """First samples of the frames of ``frame`` samples every ``hop`` that lie wholly inside ``n`` samples."""
    starts = np.arange(0, n - frame + 1, hop)
    if starts.size == 0:
        raise InputError(f"the record ({n} samples) is shorter than one frame ({frame} samples)")
    return starts


def stft_amplitude(signal: np.ndarray, sample_rate_Hz: float, frame: int,
                   hop: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Line amplitudes of periodic-Hann frames along the last axis (coherent correction 2 / sum(w)).

    Frames of ``frame`` samples start at 0, hop, 2 hop, ... and lie wholly inside the record
    (:func:`frame_starts`). Returns (frequencies [Hz] (frame//2+1,), frame starts (n_frames,),
    amplitudes (batch..., n_frames, n_bins)), by ``scipy.signal.ShortTimeFFT``.
    """
    require_positive("sample_rate_Hz", sample_rate_Hz, "Hz")
    signal = np.asarray(signal, dtype=float)
    starts = frame_starts(signal.shape[-1], frame, hop)
    stft = ShortTimeFFT(hann(frame), hop, sample_rate_Hz, fft_mode="onesided", scale_to="magnitude")
    # slice p starts at p hop - m_num_mid + k_offset: k_offset = m_num_mid puts slice p at p hop
    S = stft.stft(signal, p0=0, p1=starts.size, k_offset=stft.m_num_mid, axis=-1)  # (batch..., bins, frames)
    return stft.f, starts, np.swapaxes(2.0 * np.abs(S), -1, -2)


__all__ = ["amplitude_spectrum", "frame_starts", "hann", "peak_frequency", "stft_amplitude"]
