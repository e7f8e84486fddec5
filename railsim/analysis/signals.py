"""Signal analysis of simulated responses: spectra and harmonic components.

In: sampled time histories.
Out: single-sided amplitude spectra (``spectrum``), and the amplitude and
phase of given frequency components by least squares (``harmonics``) — the
"vibration form" representation of the paper (Figs. 16–20):
``signal ≈ Σ A_k cos(2π f_k t + α_k)``.
"""

from __future__ import annotations

import numpy as np

from railsim.errors import InputError


def spectrum(t: np.ndarray, signal: np.ndarray, *, window: str = "hann") -> tuple[np.ndarray, np.ndarray]:
    """Single-sided amplitude spectrum of a uniformly sampled signal.

    Parameters
    ----------
    t : numpy.ndarray
        Uniform sample times [s].
    signal : numpy.ndarray
        Samples (any unit); the mean is removed.
    window : {"hann", "none"}
        Taper; amplitudes are corrected for its coherent gain, so a sinusoid
        of amplitude A shows a peak of about A.

    Returns
    -------
    freqs : numpy.ndarray
        Frequencies [Hz].
    amplitude : numpy.ndarray
        Amplitude per frequency (unit of ``signal``).
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    if t.size < 4 or t.shape != y.shape:
        raise InputError("spectrum: t and signal must be 1-D arrays of the same length >= 4")
    if window not in ("hann", "none"):
        raise InputError(f"spectrum: window must be 'hann' or 'none', got {window!r}")
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not np.allclose(np.diff(t), dt, rtol=1e-6, atol=0.0):
        raise InputError("spectrum: the samples must be uniformly spaced in time")
    y = y - y.mean()
    w = np.hanning(y.size) if window == "hann" else np.ones(y.size)
    amp = 2.0 * np.abs(np.fft.rfft(y * w)) / w.sum()
    return np.fft.rfftfreq(y.size, d=dt), amp


def hann_coefficients(t: np.ndarray, X: np.ndarray, f: float) -> np.ndarray:
    """A·e^{iα} of the component at ``f`` [Hz] of every column of X (or of a 1-D signal).

    The Hann-weighted discrete-time Fourier transform with the mean removed,
    normalised by the window's coherent gain so that A cos(2π f t + α) gives
    A·e^{iα}; the phase is referred to t = 0 (as :func:`harmonics`).  Used by
    the combination peaks and the vibration forms alike.
    """
    t = np.asarray(t, dtype=float)
    X = np.asarray(X, dtype=float)
    w = np.hanning(t.size)
    Y = (X - X.mean(axis=0)) * (w[:, None] if X.ndim == 2 else w)
    s = np.exp(-2j * np.pi * f * (t - t[0])) @ Y
    return s * np.exp(-2j * np.pi * f * t[0]) / (0.5 * w.sum())


def harmonics(t: np.ndarray, signal: np.ndarray, freqs) -> tuple[np.ndarray, np.ndarray]:
    """Amplitudes and phases of the components at ``freqs`` by linear least squares.

    Fits ``signal ≈ c + Σ_k A_k cos(2π f_k t + α_k)`` over the samples.

    Parameters
    ----------
    t : numpy.ndarray
        Sample times [s].
    signal : numpy.ndarray
        Samples.
    freqs : sequence of float
        Frequencies of the components [Hz] (distinct, > 0).

    Returns
    -------
    amplitudes : numpy.ndarray
        A_k (unit of ``signal``).
    phases : numpy.ndarray
        α_k [rad], in (−π, π].
    """
    t = np.asarray(t, dtype=float)
    f = np.atleast_1d(np.asarray(freqs, dtype=float))
    cols = [np.ones_like(t)]
    for fk in f:
        cols += [np.cos(2 * np.pi * fk * t), np.sin(2 * np.pi * fk * t)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), np.asarray(signal, dtype=float), rcond=None)
    a, b = coef[1::2], coef[2::2]
    return np.hypot(a, b), np.arctan2(-b, a)


def crossing_frequency(t: np.ndarray, signal: np.ndarray) -> float:
    """Mean frequency of an oscillation from its upward crossings of its mean [Hz].

    The crossing times are interpolated linearly between samples, so the
    resolution is not an FFT bin (1 / window length) but a small fraction of
    the sample spacing divided by the window.  NaN when there are fewer than
    two upward crossings.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float) - np.mean(signal)
    k = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    if k.size < 2:
        return float("nan")
    tc = t[k] - y[k] * (t[k + 1] - t[k]) / (y[k + 1] - y[k])
    return float((k.size - 1) / (tc[-1] - tc[0]))


def dominant_frequency(
    t: np.ndarray, signal: np.ndarray, *, f_min: float | None = None, f_max: float | None = None
) -> float:
    """Frequency of the largest peak of the Hann-windowed spectrum, refined between FFT bins [Hz].

    The largest bin of :func:`spectrum` (mean removed, Hann window) in
    [``f_min``, ``f_max``] (the DC bin excluded) is refined by maximising the
    amplitude of the Hann-weighted discrete-time Fourier transform,
    ``|Σ_i (x_i − x̄) w_i e^{−2πi f t_i}|``, over f within ±1 bin of it
    (bounded Brent search to 1e-6 of a bin; the Hann main lobe spans ±2 bins,
    so the amplitude is unimodal there). For a clean sinusoid the result is
    exact up to the leakage of its negative-frequency image, which falls as
    the cube of the distance in bins: about 1e-6 Hz for 20.8 Hz on a 5 s
    record, against 1/(2T) = 0.1 Hz for the nearest bin. Peaks within about
    two bins of DC or of ``f_min``/``f_max`` are biased (the search is kept
    inside the band).

    Parameters
    ----------
    t : numpy.ndarray
        Uniform sample times [s], at least 4.
    signal : numpy.ndarray
        Samples (any unit), same length as ``t``.
    f_min, f_max : float, optional
        Band searched [Hz]; default from the first bin above DC to Nyquist.

    Returns
    -------
    float
        The frequency [Hz]; NaN when the band holds no bin or the signal is
        constant (no peak).

    Raises
    ------
    ValueError
        If the samples are not uniform, the arrays differ in shape, or
        ``f_min`` > ``f_max``.
    """
    from scipy.optimize import minimize_scalar

    freqs, amp = spectrum(t, signal)
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    df = freqs[1] - freqs[0]
    lo = freqs[1] if f_min is None else max(float(f_min), 0.0)
    hi = freqs[-1] if f_max is None else min(float(f_max), freqs[-1])
    if f_min is not None and f_max is not None and f_min > f_max:
        raise InputError(f"dominant_frequency: f_min = {f_min:g} Hz is above f_max = {f_max:g} Hz")
    band = np.nonzero((freqs >= lo - 1e-9 * df) & (freqs <= hi + 1e-9 * df))[0]
    band = band[band > 0]
    if band.size == 0 or not np.max(amp[band]) > 0:
        return float("nan")
    k = int(band[np.argmax(amp[band])])

    def minus_amplitude(f: float) -> float:
        return -float(np.abs(hann_coefficients(t, y, f)))

    a, b = max(freqs[k] - df, lo), min(freqs[k] + df, hi)
    if not b > a:
        return float(freqs[k])
    res = minimize_scalar(minus_amplitude, bounds=(a, b), method="bounded", options={"xatol": 1e-6 * df})
    f = float(res.x)
    return f if minus_amplitude(f) <= minus_amplitude(float(freqs[k])) else float(freqs[k])
