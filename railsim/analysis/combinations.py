"""Combination frequencies of a quasi-periodic response.

In: a uniformly sampled time history, the forcing frequency f_a [Hz] and
optionally the self-excited (hunting) frequency f_u [Hz].
Out: its spectral peaks, each refined below the FFT bin and labelled as a
combination ``f = p·f_u + q·f_a`` (paper, Figs. 11 and 23):
:func:`peak_frequency` (one component) and :func:`combination_peaks` (all
of them, as :class:`CombinationPeak` rows).

The amplitude and phase follow :func:`railsim.analysis.signals.harmonics`:
``signal ≈ mean + Σ_k A_k cos(2π f_k t + α_k)``, with the phase referred to
t = 0 (not to the first sample).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar
from scipy.signal import find_peaks

from railsim.analysis.signals import hann_coefficients, spectrum
from railsim.errors import InputError

#: Peaks closer than this many FFT bins to a larger one are taken as part of it: the Hann main lobe spans
#: ±2 bins and its first two side lobes (at 2.5 and 3.5 bins, −32 and −42 dB) would pass a 1 % threshold.
PEAK_SEPARATION_BINS = 4

#: A peak is leakage of a larger one at d bins if it is below this factor times the Hann side-lobe
#: envelope 1 / (π d (d² − 1)) of the larger one (matters only for thresholds below about 0.5 %).
LEAKAGE_FACTOR = 2.0

#: A peak matches a combination p·f_u + q·f_a within this fraction of the frequency resolution 1/T.
LABEL_TOLERANCE_BINS = 0.25


@dataclass(frozen=True)
class CombinationPeak:
    """One spectral peak of a quasi-periodic response.

    Attributes
    ----------
    frequency : float
        Refined frequency [Hz], > 0.
    amplitude : float
        Amplitude A of ``A cos(2π f t + α)`` (unit of the signal).
    phase : float
        α [rad] in (−π, π], referred to t = 0 as in
        :func:`railsim.analysis.signals.harmonics`.
    p, q : int or None
        The combination ``frequency ≈ p·f_u + q·f_a``; the signs are chosen so
        that ``p·f_u + q·f_a > 0`` (so p may be negative, e.g. 3f_a − f_u).
        Both None when no combination with |p|, |q| ≤ max_order matches.
    """

    frequency: float
    amplitude: float
    phase: float
    p: int | None
    q: int | None

    @property
    def label(self) -> str:
        """The combination as text, e.g. "f_u − 2f_a", "2f_u + f_a", "3f_a − f_u", "f_u"; "?" if unmatched."""
        if self.p is None or self.q is None:
            return "?"
        terms = [(self.p, "f_u"), (self.q, "f_a")]
        if self.p < 0:  # then q > 0: write the positive term first
            terms.reverse()
        text = ""
        for c, name in terms:
            if c == 0:
                continue
            mag = "" if abs(c) == 1 else str(abs(c))
            if not text:
                text = ("−" if c < 0 else "") + mag + name
            else:
                text += (" − " if c < 0 else " + ") + mag + name
        return text

    def as_dict(self) -> dict:
        """The row as plain Python values: frequency, amplitude, phase, p, q and label."""
        return {
            "frequency": float(self.frequency),
            "amplitude": float(self.amplitude),
            "phase": float(self.phase),
            "p": None if self.p is None else int(self.p),
            "q": None if self.q is None else int(self.q),
            "label": self.label,
        }


class CombinationPeakList(list):
    """The rows of :func:`combination_peaks` (a list, largest amplitude first) with the frequencies used.

    Attributes
    ----------
    f_self : float or None
        The self-excited frequency f_u used for the labels [Hz] (given or
        found); None when no peak qualified (then only q·f_a labels).
    f_a : float
        The forcing frequency [Hz].
    tolerance : float
        The labelling tolerance [Hz].
    resolution : float
        The FFT bin width 1/T [Hz], T = N·dt.
    """

    def __init__(self, rows, *, f_self: float | None, f_a: float, tolerance: float, resolution: float):
        super().__init__(rows)
        self.f_self = f_self
        self.f_a = f_a
        self.tolerance = tolerance
        self.resolution = resolution


class _Dtft:
    """The Hann-weighted discrete-time Fourier transform of one signal at any frequency."""

    def __init__(self, t: np.ndarray, signal: np.ndarray):
        self.t, self.y = _uniform(t, signal)
        self.dt = (self.t[-1] - self.t[0]) / (self.t.size - 1)
        self.df = 1.0 / (self.t.size * self.dt)  # the rfft bin width
        self.freqs, self.amp = spectrum(self.t, self.y)

    def coefficient(self, f: float) -> complex:
        """A·e^{iα} of the component at f [Hz], phase referred to t = 0."""
        return complex(hann_coefficients(self.t, self.y, f))

    def refine(self, k: int) -> tuple[float, float, float]:
        """Maximise the amplitude over ±1 bin around bin k: (frequency [Hz], amplitude, phase [rad])."""
        fk = self.freqs[k]
        lo, hi = max(fk - self.df, 0.0), min(fk + self.df, self.freqs[-1])
        res = minimize_scalar(
            lambda f: -abs(self.coefficient(f)),
            bounds=(lo, hi),
            method="bounded",
            options={"xatol": 1e-7 * self.df},
        )
        f = float(res.x)
        c = self.coefficient(f)
        if abs(c) < self.amp[k]:  # never worse than the bin itself
            f, c = float(fk), self.coefficient(fk)
        return f, abs(c), float(np.angle(c))


def _uniform(t, signal) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    y = np.asarray(signal, dtype=float)
    if t.ndim != 1 or t.shape != y.shape or t.size < 8:
        raise InputError("t and signal must be 1-D arrays of the same length >= 8")
    steps = np.diff(t)
    dt = (t[-1] - t[0]) / (t.size - 1)
    if not dt > 0 or np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise InputError(
            "t must be uniformly sampled and increasing (steps equal within 1e-6 relative); resample first"
        )
    return t, y


def peak_frequency(t, signal, f_guess: float, *, width: float | None = None) -> tuple[float, float, float]:
    """Frequency, amplitude and phase of the harmonic component nearest ``f_guess``, below the FFT bin.

    The largest bin of the Hann spectrum (:func:`railsim.analysis.signals.spectrum`)
    within ``width`` of ``f_guess`` is refined by maximising the amplitude
    ``2 |Σ w_i x_i e^{−2πi f t_i}| / Σ w_i`` (w the Hann window, mean removed)
    over f within ±1 bin of that bin (bounded Brent search). A pure
    ``A cos(2π f t + α)`` gives A and α, with the phase convention of
    :func:`railsim.analysis.signals.harmonics` (referred to t = 0, so for a
    record far from t = 0 a frequency error δf shifts it by about 2π·δf·t).

    Parameters
    ----------
    t : array_like
        Uniform sample times [s].
    signal : array_like
        Samples (any unit).
    f_guess : float
        Approximate frequency [Hz], within (0, Nyquist].
    width : float, optional
        Half-width of the bin search around ``f_guess`` [Hz]; one bin 1/T
        (T = N·dt) by default. If the largest bin lies at the edge of this
        range, the result is not a peak but the slope of a larger one.

    Returns
    -------
    frequency : float
        [Hz].
    amplitude : float
        Unit of ``signal``.
    phase : float
        [rad], in (−π, π].

    Raises
    ------
    ValueError
        If the sampling is not uniform, or ``f_guess`` or ``width`` is out of range.
    """
    d = _Dtft(t, signal)
    if not 0.0 < f_guess <= d.freqs[-1]:
        raise InputError(f"f_guess {f_guess} Hz outside (0, {d.freqs[-1]:g}] Hz")
    width = d.df if width is None else float(width)
    if not width > 0:
        raise InputError("width must be > 0")
    near = np.nonzero(np.abs(d.freqs - f_guess) <= max(width, 0.5 * d.df))[0]
    near = near[near > 0]
    if near.size == 0:
        near = np.array([1])
    k = int(near[np.argmax(d.amp[near])])
    return d.refine(k)


def combination_peaks(t, signal, f_a, *, f_self=None, max_order=4, threshold=0.01) -> CombinationPeakList:
    """Spectral peaks of a quasi-periodic response, labelled as combinations p·f_u + q·f_a.

    Peak picking: local maxima of the Hann amplitude spectrum, from bin 2
    to the bin below Nyquist, that are the largest within
    ±``PEAK_SEPARATION_BINS`` (4) bins (so the Hann main lobe and its first
    side lobes give one peak) and that exceed ``LEAKAGE_FACTOR`` times the
    Hann side-lobe envelope of every larger peak. Each is refined with
    :func:`peak_frequency` (amplitude and phase from the Hann-weighted
    transform at the refined frequency); those below ``threshold`` times the
    largest refined amplitude are dropped. Pass the settled part of a
    response: a transient or a switch inside the record leaks like a
    rectangular window (side lobes falling as 1/distance) and gives spurious rows.

    Labelling: among (p, q) with |p|, |q| ≤ ``max_order``, not both zero,
    the combination whose frequency ``p·f_u + q·f_a`` lies within
    ``tolerance = 0.25/T`` (a quarter of the bin width, T = N·dt) of the
    peak, with the smallest |p| + |q|, then the smallest |p|, then the
    smallest mismatch. Folding: a combination with p·f_u + q·f_a < 0 shows
    at |p·f_u + q·f_a| and is reported as (−p, −q), so the returned p, q
    always give the positive frequency (e.g. 3f_a − f_u rather than
    f_u − 3f_a). Peaks that match none get p = q = None.

    When ``f_self`` is None, f_u is the largest peak that is not within the
    tolerance of a multiple q·f_a (any integer q ≥ 1). When every peak is such
    a multiple, there is no f_u: peaks are labelled by q·f_a alone (p = 0,
    1 ≤ q ≤ max_order) and the rest get None; ``result.f_self`` is None.

    Parameters
    ----------
    t : array_like
        Uniform sample times [s].
    signal : array_like
        Samples (any unit).
    f_a : float
        Forcing frequency [Hz], > 0.
    f_self : float, optional
        Self-excited frequency f_u [Hz]; used as given (its error is
        multiplied by |p| in the matching), found from the spectrum when None.
    max_order : int
        Largest |p| and |q|.
    threshold : float
        Smallest amplitude kept, relative to the largest peak.

    Returns
    -------
    CombinationPeakList
        A list of :class:`CombinationPeak`, largest amplitude first, with
        attributes ``f_self`` (the f_u used [Hz] or None), ``f_a``,
        ``tolerance`` [Hz] and ``resolution`` (1/T [Hz]).

    Raises
    ------
    ValueError
        If the sampling is not uniform or an argument is out of range.
    """
    if not f_a > 0:
        raise InputError("f_a must be > 0")
    if f_self is not None and not f_self > 0:
        raise InputError("f_self must be > 0 or None")
    if int(max_order) != max_order or max_order < 1:
        raise InputError("max_order must be an integer >= 1")
    if not 0 < threshold < 1:
        raise InputError("threshold must be in (0, 1)")
    max_order = int(max_order)
    d = _Dtft(t, signal)
    tol = LABEL_TOLERANCE_BINS * d.df

    amp = d.amp.copy()
    amp[:2] = 0.0  # the lowest bins hold the leakage of the mean and of drift
    amp[-1] = 0.0
    top = amp.max()
    if not top > 0:
        return CombinationPeakList([], f_self=f_self, f_a=f_a, tolerance=tol, resolution=d.df)
    # candidates a little below the threshold: the bins underestimate a peak by up to 15 % (Hann scalloping)
    ks, _ = find_peaks(amp, height=0.7 * threshold * top, distance=PEAK_SEPARATION_BINS + 1)
    ks = sorted(ks, key=lambda k: -amp[k])
    kept: list[int] = []
    for k in ks:
        if all(amp[k] >= LEAKAGE_FACTOR * amp[j] * _hann_envelope(abs(k - j)) for j in kept):
            kept.append(k)

    refined = sorted((d.refine(k) for k in kept), key=lambda r: -r[1])
    rows: list[tuple[float, float, float]] = []
    for r in refined:  # two bins refined onto one component: keep the larger
        if all(abs(r[0] - s[0]) > PEAK_SEPARATION_BINS * d.df for s in rows):
            rows.append(r)
    if not rows:
        return CombinationPeakList([], f_self=f_self, f_a=f_a, tolerance=tol, resolution=d.df)
    rows = [r for r in rows if r[1] >= threshold * rows[0][1]]

    if f_self is None:
        f_self = next((f for f, _, _ in rows if not _is_multiple(f, f_a, tol)), None)
    combos = _combinations(f_self, f_a, max_order)
    out = []
    for f, a, ph in rows:
        p, q = _label(f, combos, tol)
        out.append(CombinationPeak(frequency=f, amplitude=a, phase=ph, p=p, q=q))
    f_self = None if f_self is None else float(f_self)
    return CombinationPeakList(out, f_self=f_self, f_a=float(f_a), tolerance=tol, resolution=d.df)


def _hann_envelope(d: int) -> float:
    """Upper bound of the Hann window's transform d bins from its centre, relative to the centre."""
    return 1.0 if d < 2 else 1.0 / (np.pi * d * (d * d - 1))


def _is_multiple(f: float, f_a: float, tol: float) -> bool:
    q = round(f / f_a)
    return q >= 1 and abs(f - q * f_a) <= tol


def _combinations(f_self: float | None, f_a: float, max_order: int) -> list[tuple[int, int, float]]:
    """(p, q, p·f_u + q·f_a) with a positive frequency, in the order of preference (|p| + |q|, |p|)."""
    ps = range(-max_order, max_order + 1) if f_self is not None else [0]
    out = []
    for p in ps:
        for q in range(-max_order, max_order + 1):
            v = q * f_a + (p * f_self if p else 0.0)
            if (p, q) != (0, 0) and v > 0:
                out.append((p, q, v))
    return sorted(out, key=lambda c: (abs(c[0]) + abs(c[1]), abs(c[0])))


def _label(f: float, combos, tol: float) -> tuple[int | None, int | None]:
    best = None
    for p, q, v in combos:
        miss = abs(f - v)
        if miss <= tol:
            key = (abs(p) + abs(q), abs(p), miss)
            if best is None or key < best[0]:
                best = (key, p, q)
    return (None, None) if best is None else (best[1], best[2])
