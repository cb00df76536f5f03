"""Spectral tools: the periodic Hann window, line amplitudes, the band-limited peak, the STFT."""
import numpy as np
import pytest

from physics.numerics.spectra import amplitude_spectrum, frame_starts, hann, peak_frequency, stft_amplitude

FS = 5120.0


def test_hann_is_the_periodic_window():
    n = 16
    assert np.allclose(hann(n), np.sin(np.pi * np.arange(n) / n) ** 2, rtol=0, atol=1e-15)
    assert hann(n)[0] == 0.0 and hann(n)[n // 2] == pytest.approx(1.0)


def test_coherent_amplitude_correction_reads_a_line_amplitude():
    n = 4096
    f = 40 * FS / n  # on a bin
    t = np.arange(n) / FS
    freqs, spec = amplitude_spectrum(3.0 * np.cos(2 * np.pi * f * t), FS)
    # coherent gain 2/sum(w): the periodic Hann leaks a line on a bin into its two neighbours only,
    # so the line reads its amplitude to rounding (the symmetric np.hanning was off by ~1/n)
    assert freqs[40] == pytest.approx(f)
    assert np.abs(spec[40]) == pytest.approx(3.0, rel=1e-12)


def test_peak_frequency_finds_the_line_inside_the_band_only():
    n = 3000
    t = np.arange(n) / FS
    x = np.cos(2 * np.pi * 40.3 * t) + 5.0 * np.cos(2 * np.pi * 90.0 * t)  # a louder line outside the band
    signal = np.stack([x, np.sin(2 * np.pi * 40.3 * t)], axis=-1)[None]  # (1, n, 2)
    n_fft = 4096
    found = peak_frequency(signal, FS, np.array([40.0]), 2.0, weights=hann(n)[None])
    assert found[0] == pytest.approx(40.3, abs=0.5 * FS / n_fft)
    # a band narrower than a bin still holds the nearest bin
    assert peak_frequency(signal, FS, np.array([90.1]), 0.0)[0] == pytest.approx(90.0, abs=FS / n_fft)


@pytest.mark.parametrize("frame, hop", [(1280, 640), (1001, 333), (256, 100)])
def test_stft_amplitude_is_the_framed_hann_spectrum(frame, hop):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((2, 5000))
    freqs, starts, amplitude = stft_amplitude(x, FS, frame, hop)
    assert np.array_equal(starts, frame_starts(5000, frame, hop))
    assert starts[-1] + frame <= 5000 < starts[-1] + hop + frame
    idx = starts[:, None] + np.arange(frame)
    w = hann(frame)
    expected = np.abs(np.fft.rfft(x[:, idx] * w, axis=-1)) * (2.0 / w.sum())
    np.testing.assert_allclose(amplitude, expected, rtol=0, atol=1e-12 * expected.max())
    np.testing.assert_allclose(freqs, np.fft.rfftfreq(frame, 1.0 / FS))


def test_a_record_shorter_than_a_frame_is_refused():
    with pytest.raises(ValueError, match="shorter than one frame"):
        stft_amplitude(np.zeros(100), FS, 256, 128)
