"""Responses of periodically forced systems: forced-periodic or quasi-periodic (paper, Sect. 3.2–3.4).

In: a record (times, states or one signal) of a system forced with period
P = 1/f_a, sampled uniformly with a whole number of samples per period.
Out: its split into the forced-periodic part (the synchronous average: the
mean over the record's periods at each forcing phase) and the rest, the
self-excited part, and the verdict of :func:`classify_response`.

The criterion.  A forced-periodic response repeats with the forcing:
x(t + P) = x(t), so its stroboscopic samples x(t0 + kP) are one point and
its spectrum holds only multiples q·f_a.  Its synchronous average is then
the whole response and the residual vanishes (after the transient).  In a
quasi-periodic response a self-excited component at f_u (incommensurate with
f_a) survives: the stroboscopic samples lie on a closed curve of the size of
that component, and the residual holds it.  The measure of the self-excited
component is the residual's amplitude √2·RMS (for a sine of amplitude A it is
A·√(1 − |c_K|²) on average over the sine's phase, within O(1/K) for one
phase, with c_K the mean of e^{2πi f_u kP} over the K periods — close to A
unless f_u is within about f_a/K of a multiple of f_a, the near-lock-in case
the paper excludes).  The response is quasi-periodic when that component
exceeds ``threshold`` times the whole motion's amplitude (and ``floor`` in
absolute terms), forced-periodic otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railsim.analysis.signals import crossing_frequency
from railsim.errors import InputError


def _whole_periods(t: np.ndarray, period: float) -> tuple[int, int]:
    """(samples per period M, whole periods K) of a uniform record of ``period``."""
    t = np.asarray(t, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise InputError("the record needs at least three samples")
    h = (t[-1] - t[0]) / (t.size - 1)
    if not np.allclose(np.diff(t), h, rtol=1e-6, atol=0.0):
        raise InputError("the record must be sampled uniformly")
    M = round(period / h)
    if M < 2 or abs(M * h - period) > 1e-6 * period:
        raise InputError(f"the sample spacing {h:.6g} s does not divide the forcing period {period:.6g} s")
    K = (t.size - 1) // M
    if K < 2:
        raise InputError(f"the record ({t[-1] - t[0]:.6g} s) holds fewer than two forcing periods of {period:.6g} s")
    return M, K


def synchronous_split(t, X, period: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The record over its whole forcing periods, split into the forced-periodic and the self-excited part.

    Parameters
    ----------
    t : array_like
        Uniform times [s], a whole number of samples per period.
    X : array_like
        Values, shape (len(t),) or (len(t), n).
    period : float
        Forcing period [s].

    Returns
    -------
    (t, forced, rest)
        The times of the first K·M samples (K whole periods), the
        synchronous average repeated over them, and the residual.
    """
    M, K = _whole_periods(t, period)
    X = np.asarray(X, dtype=float)
    Xw = X[: K * M]
    shaped = Xw.reshape(K, M, *X.shape[1:])
    mean = shaped.mean(axis=0)
    forced = np.tile(mean, (K,) + (1,) * (X.ndim - 1))
    return np.asarray(t, dtype=float)[: K * M], forced, Xw - forced


def self_excited_amplitude(t, X, period: float) -> np.ndarray:
    """√2·RMS of the residual of the synchronous average per column (the self-excited component's amplitude)."""
    _, _, rest = synchronous_split(t, X, period)
    return np.sqrt(2.0) * np.sqrt(np.mean(rest**2, axis=0))


def stroboscopic_samples(t, X, period: float) -> np.ndarray:
    """x(t0 + kP) for the whole periods of the record, shape (K + 1, ...)."""
    M, K = _whole_periods(t, period)
    return np.asarray(X, dtype=float)[: K * M + 1 : M]


@dataclass
class ResponseClass:
    """The verdict of :func:`classify_response`.

    Attributes
    ----------
    verdict : str
        ``forced-periodic`` or ``quasi-periodic``.
    self_excited : numpy.ndarray
        Amplitude of the self-excited component per column (signal units).
    total : numpy.ndarray
        Amplitude of the whole motion about its mean, √2·RMS, per column.
    ratio : float
        The largest self_excited / total over the columns.
    strobe_spread : numpy.ndarray
        Half the peak-to-peak of the stroboscopic samples per column (the
        size of the closed curve; 0 for a fixed point).
    self_frequency : float
        Mean crossing frequency of the residual of the column with the
        largest self-excited share among those that make the verdict [Hz]
        (NaN when forced-periodic).
    periods : int
        Whole forcing periods used.
    """

    verdict: str
    self_excited: np.ndarray
    total: np.ndarray
    ratio: float
    strobe_spread: np.ndarray
    self_frequency: float
    periods: int

    @property
    def quasi_periodic(self) -> bool:
        return self.verdict == "quasi-periodic"


def classify_response(t, X, period: float, *, threshold: float = 0.05, floor: float = 0.0) -> ResponseClass:
    """Forced-periodic or quasi-periodic: is there a self-excited component beside the forced response?

    Parameters
    ----------
    t : array_like
        Uniform times [s] of the settled response, a whole number of samples
        per forcing period and at least two periods (more periods resolve
        the self-excited part better: use ten or more).
    X : array_like
        The response, shape (len(t),) or (len(t), n): e.g. the lateral
        displacements of the bodies.
    period : float
        Forcing period 1/f_a [s].
    threshold : float
        Quasi-periodic when some column's self-excited amplitude exceeds this
        fraction of its whole amplitude ...
    floor : float
        ... and this absolute value (signal units).

    Returns
    -------
    ResponseClass
    """
    X = np.asarray(X, dtype=float)
    X2 = X[:, None] if X.ndim == 1 else X
    tw, _, rest = synchronous_split(t, X2, period)
    Xw = X2[: tw.size]
    self_amp = np.sqrt(2.0) * np.sqrt(np.mean(rest**2, axis=0))
    total = np.sqrt(2.0) * np.std(Xw, axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratios = np.where(total > 0, self_amp / np.where(total > 0, total, 1.0), 0.0)
    deciding = (ratios > threshold) & (self_amp > floor)
    quasi = bool(np.any(deciding))
    j = int(np.argmax(np.where(deciding, ratios, -1.0)))  # the column that makes the verdict
    strobes = stroboscopic_samples(t, X2, period)
    return ResponseClass(
        verdict="quasi-periodic" if quasi else "forced-periodic",
        self_excited=self_amp,
        total=total,
        ratio=float(np.max(ratios)),
        strobe_spread=0.5 * np.ptp(strobes, axis=0),
        self_frequency=crossing_frequency(tw, rest[:, j]) if quasi else float("nan"),
        periods=int(strobes.shape[0] - 1),
    )
