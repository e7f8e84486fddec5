"""Dominant frequency below the FFT bin: known sinusoids, noise, offsets, bands, and the result method."""

from __future__ import annotations

import numpy as np
import pytest

from railsim.analysis import dominant_frequency, spectrum
from railsim.running.simulate import SimulationResult

#: 5 s at 1 kHz: FFT bins every 0.2 Hz, so the nearest bin can be 0.1 Hz off.
T = np.arange(5000) * 1e-3

#: Frequencies [Hz] well off the bins (the nearest bin is 0.014 to 0.087 Hz away).
OFF_BIN = (0.913, 2.337, 7.1234, 20.814, 133.33)


def _nearest_bin(f: float) -> float:
    freqs, _ = spectrum(T, np.cos(2 * np.pi * f * T))
    return float(freqs[np.argmin(np.abs(freqs - f))])


@pytest.mark.parametrize("f0", OFF_BIN)
def test_clean_sinusoid_off_the_bins_to_1e_4_hz(f0):
    assert abs(_nearest_bin(f0) - f0) > 0.01  # a bin would miss the bar
    y = 2e-3 * np.cos(2 * np.pi * f0 * T + 0.7)
    assert dominant_frequency(T, y) == pytest.approx(f0, abs=1e-4)


@pytest.mark.parametrize("f0", OFF_BIN[1:])
def test_noise_and_dc_offset_to_0_01_hz(f0):
    # a 30 mm offset and white noise of half the amplitude (the estimate's spread is ~1e-3 Hz)
    rng = np.random.default_rng(12)
    amplitude = 2e-3
    y = 0.03 + amplitude * np.cos(2 * np.pi * f0 * T + 1.9) + 0.5 * amplitude * rng.standard_normal(T.size)
    assert dominant_frequency(T, y) == pytest.approx(f0, abs=0.01)


def test_two_frequencies_in_one_bin_are_told_apart():
    # 20.814 and 20.864 Hz share the 20.8 Hz bin; the refined estimates differ by their 0.05 Hz
    a = dominant_frequency(T, np.sin(2 * np.pi * 20.814 * T))
    b = dominant_frequency(T, np.sin(2 * np.pi * 20.864 * T))
    assert b - a == pytest.approx(0.05, abs=1e-4)


def test_band_picks_the_weaker_tone():
    y = np.cos(2 * np.pi * 3.31 * T) + 0.2 * np.cos(2 * np.pi * 20.814 * T + 0.3)
    assert dominant_frequency(T, y) == pytest.approx(3.31, abs=1e-3)
    assert dominant_frequency(T, y, f_min=10.0) == pytest.approx(20.814, abs=1e-3)
    assert dominant_frequency(T, y, f_max=10.0) == pytest.approx(3.31, abs=1e-3)
    assert dominant_frequency(T, y, f_min=15.0, f_max=25.0) == pytest.approx(20.814, abs=1e-3)


def test_time_origin_does_not_matter():
    t = 37.25 + T
    assert dominant_frequency(t, np.cos(2 * np.pi * 2.337 * t)) == pytest.approx(2.337, abs=1e-4)


def test_no_peak_and_bad_input():
    assert np.isnan(dominant_frequency(T, np.full(T.size, 0.3)))  # constant: no peak
    assert np.isnan(dominant_frequency(T, np.cos(T), f_min=600.0))  # above Nyquist: no bin
    with pytest.raises(ValueError, match="f_min"):
        dominant_frequency(T, np.cos(T), f_min=5.0, f_max=2.0)
    with pytest.raises(ValueError, match="uniformly"):
        dominant_frequency(T**2, np.cos(T))


def test_result_method_refines_over_its_window():
    # 3.1 Hz for 5 s, then 2.337 Hz: the final 5 s window sees only the second
    t = np.arange(10001) * 1e-3
    y = np.where(t < 5.0, np.sin(2 * np.pi * 3.1 * t), 1e-3 * np.sin(2 * np.pi * 2.337 * t))
    res = SimulationResult(t, np.column_stack([y, np.gradient(y, t)]), ["y_w1", "dy_w1"], "ok", "")
    assert res.dominant_frequency("y_w1", 4.9) == pytest.approx(2.337, abs=1e-3)
    assert res.dominant_frequency("y_w1") == pytest.approx(3.1, abs=0.01)
