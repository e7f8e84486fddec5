"""Equivalent conicity from a rolling-radius-difference function (Klingel integration).

Implements the equivalent conicity of EN 15302 / UIC 519 by integrating the
inertia-free (kinematic, Klingel) equation of a wheelset rolling along the track.

Conventions
-----------
``y`` is the lateral displacement of the wheelset [m], positive to the right;
the right wheel is at ``+y``.  The rolling-radius difference is::

    delta_r(y) = r_R(y) - r_L(y)          [m]

so a wheelset displaced to the right (``y > 0``) rolls on a larger right radius
and ``delta_r > 0``; for a conical tread of conicity ``lambda``,
``delta_r = 2 lambda y``.  This is the convention of
:attr:`railsim.contact.geometry.ContactGeometry.delta_r`.

Method
------
With ``x`` the distance along the track [m] and ``' = d/dx``, the kinematic
equation is::

    y'' = -delta_r(y) / (2 e r0)

(``r0`` nominal rolling radius, ``e`` half the lateral distance of the contact
points).  It is conservative, with the "potential"
``V(y) = W(y) / (2 e r0)``, ``W(y) = integral of delta_r`` [m^2].  A periodic
orbit between the turning points ``y_min < y_max`` with ``W(y_min) = W(y_max)``
has the wavelength (period in ``x``)::

    L = 2 integral_{y_min}^{y_max} dy / |y'| = 2 sqrt(e r0) I,
    I = integral_{y_min}^{y_max} dy / sqrt(W(y_max) - W(y))      [-]

and Klingel's formula ``L = 2 pi sqrt(e r0 / tan(gamma_e))`` gives the
equivalent conicity::

    tan(gamma_e) = (2 pi / L)**2 e r0 = pi**2 / I**2.

Note that the conicity depends on ``delta_r`` only, not on ``e`` or ``r0``;
these two scale the wavelength alone.

The integral is evaluated as a quadrature, not by time stepping.  The
substitution ``y = c + a sin(theta)``, ``c = (y_min + y_max)/2``, ``a`` the
amplitude, removes the inverse-square-root singularities at both turning
points (the integrand ``a cos(theta) / sqrt(W(y_max) - W(y))`` is finite and
smooth there).  The ``theta`` range ``[-pi/2, pi/2]`` is split at the table
abscissae (inside each piece the interpolant is one polynomial, so the
integrand is analytic; table points within 0.01 rad of a turning point are
not split at, so that ``W(y_max) - W(y)`` stays well above rounding) and into
pieces no wider than ``pi/16``; each piece gets an 8-point Gauss-Legendre
rule.  ``W`` is the exact antiderivative of the piecewise-polynomial
interpolant, anchored next to the orbit to avoid cancellation.  The result is
therefore the period of the *interpolated* ``delta_r`` to about 1e-11
relative; the only approximation is the interpolation of the table.

Interpolation
-------------
``"pchip"`` (default): monotone piecewise-cubic Hermite interpolation
(:class:`scipy.interpolate.PchipInterpolator`), C1, reproduces linear data
exactly, never overshoots (steep, flange-like rises or contact-point jumps
stay monotone), third-order accurate on smooth data; at a kink of
piecewise-linear data it rounds the corner within the adjacent table cells.
``"linear"``: the piecewise-linear interpolant, consistent with
:func:`numpy.interp`, exact for piecewise-linear data with kinks at table
points, second-order on smooth data.

Amplitude and non-odd ``delta_r``
---------------------------------
The amplitude ``a`` is half the peak-to-peak lateral motion,
``a = (y_max - y_min)/2``.  For an odd ``delta_r`` the orbit is symmetric and
starts at ``y = a, y' = 0``: ``y_min = -a``, ``y_max = a``.  This is detected
(``|W(a) - W(-a)|`` below ``1e-13`` of the orbit's energy scale) and used
exactly.  For a non-odd ``delta_r`` (asymmetric profiles, an offset in
``delta_r``) the oscillation is not symmetric about ``y = 0``: the code finds
the periodic orbit with ``y_max - y_min = 2 a`` by solving
``W(y_min + 2 a) = W(y_min)`` for ``y_min`` (scan of the table abscissae for a
sign change, then Brent's method; if several orbits of the same amplitude
exist, the one closest to the centred ``y_min = -a`` is taken) and integrates
over it.  E.g. for ``delta_r = 2 lambda y + d0`` the orbit is centred on the
rolling line ``y = -d0/(2 lambda)`` and the conicity is exactly ``lambda``.

Only numpy, scipy and the standard library are used.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike
from scipy.interpolate import PchipInterpolator, PPoly
from scipy.optimize import brentq

from railsim.errors import InputError

__all__ = [
    "KlingelOscillation",
    "conicity_curve",
    "equivalent_conicity",
    "klingel_oscillation",
    "klingel_wavelength",
    "linearised_conicity",
]

Interpolation = Literal["pchip", "linear"]

#: Gauss-Legendre rule applied on every theta piece.
_GAUSS_X, _GAUSS_W = np.polynomial.legendre.leggauss(8)
#: Largest theta piece of the composite rule [rad].
_MAX_PIECE = math.pi / 16.0
#: Table points whose theta lies this close to a turning point are not split at [rad]
#: (keeps the end pieces wide enough that W(y_max) - W(y) is well above rounding).
_END_MERGE = 0.01
#: Relative tolerance on W(a) - W(-a) below which delta_r is treated as odd.
_SYMMETRY_TOL = 1e-13


@dataclass(frozen=True)
class KlingelOscillation:
    """Periodic kinematic (Klingel) oscillation of a wheelset.

    Attributes
    ----------
    amplitude : float
        Half the peak-to-peak lateral motion, ``(y_max - y_min)/2`` [m].
    y_min, y_max : float
        Turning points of the lateral motion [m].
    wavelength : float
        Distance along the track of one period [m].
    conicity : float
        Equivalent conicity ``tan(gamma_e) = (2 pi / wavelength)**2 e r0`` [-].
    """

    amplitude: float
    y_min: float
    y_max: float
    wavelength: float
    conicity: float


class _DeltaR:
    """Validated delta_r table with its piecewise-polynomial interpolant."""

    def __init__(self, y: ArrayLike, delta_r: ArrayLike, interpolation: str) -> None:
        yy = np.asarray(y, dtype=float)
        dd = np.asarray(delta_r, dtype=float)
        if yy.ndim != 1 or dd.shape != yy.shape:
            raise InputError(
                f"y and delta_r must be 1-D arrays of the same length, got shapes {yy.shape} and {dd.shape}"
            )
        if yy.size < 2:
            raise InputError(f"y and delta_r need at least 2 points, got {yy.size}")
        if not (np.all(np.isfinite(yy)) and np.all(np.isfinite(dd))):
            raise InputError("y and delta_r must be finite (found nan or inf)")
        if not np.all(np.diff(yy) > 0.0):
            raise InputError("y must be strictly increasing")
        if interpolation == "pchip":
            p = PchipInterpolator(yy, dd)
            self.pp = PPoly(p.c, p.x)
        elif interpolation == "linear":
            self.pp = PPoly(np.vstack([np.diff(dd) / np.diff(yy), dd[:-1]]), yy)
        else:
            raise InputError(f"interpolation must be 'pchip' or 'linear', got {interpolation!r}")
        self.y = yy
        self._w_global: PPoly | None = None

    @property
    def w_global(self) -> PPoly:
        """Antiderivative of delta_r from y[0] (for scanning only) [m^2]."""
        if self._w_global is None:
            self._w_global = self.pp.antiderivative()
        return self._w_global

    def local_antiderivative(self, lo: float, hi: float) -> PPoly:
        """Antiderivative of delta_r over the segments covering [lo, hi], zero at their left end."""
        x = self.pp.x
        m = x.size - 1
        i0 = int(np.clip(np.searchsorted(x, lo, side="right") - 1, 0, m - 1))
        i1 = int(np.clip(np.searchsorted(x, hi, side="left") - 1, i0, m - 1))
        return PPoly(self.pp.c[:, i0 : i1 + 1], x[i0 : i1 + 2]).antiderivative()

    def orbit(self, a: float) -> tuple[float, float, PPoly]:
        """Turning points (y_min, y_max = y_min + 2a) and a local antiderivative covering them."""
        y0, yn = float(self.y[0]), float(self.y[-1])
        span = 2.0 * a
        if span > yn - y0:
            raise InputError(f"amplitude {a:.6g} m exceeds the y table: half its range is {(yn - y0) / 2:.6g} m")
        pp = self.pp
        # Odd (symmetric) case: start at y = a, y' = 0; the orbit is [-a, a].
        if y0 <= -a and a <= yn:
            w = self.local_antiderivative(-a, a)
            g = float(w(a) - w(-a))
            scale = a * max(abs(float(pp(-a))), abs(float(pp(a))))
            if abs(g) <= _SYMMETRY_TOL * scale:
                return -a, a, w
        # General case: solve W(y_min + 2a) = W(y_min).
        hi_lim = yn - span
        extra = [hi_lim] + ([-a] if y0 <= -a <= hi_lim else [])
        cand = np.union1d(self.y[self.y <= hi_lim], extra)
        wg = self.w_global
        g = wg(cand + span) - wg(cand)
        exact = np.flatnonzero(g == 0.0)
        change = np.flatnonzero(np.sign(g[:-1]) * np.sign(g[1:]) < 0.0)
        if exact.size == 0 and change.size == 0:
            raise InputError(
                f"amplitude {a:.6g} m: no periodic orbit with (y_max - y_min)/2 = amplitude inside the y table "
                f"[{y0:.6g}, {yn:.6g}] m (amplitude beyond the table, or delta_r not restoring)"
            )
        # Nearest root to the centred start y_min = -a.
        best: tuple[float, float, float] | None = None  # (distance, lo, hi)
        for k in exact:
            d = abs(cand[k] + a)
            if best is None or d < best[0]:
                best = (d, float(cand[k]), float(cand[k]))
        for k in change:
            lo, hi = float(cand[k]), float(cand[k + 1])
            d = 0.0 if lo <= -a <= hi else min(abs(lo + a), abs(hi + a))
            if best is None or d < best[0]:
                best = (d, lo, hi)
        assert best is not None
        _, lo, hi = best
        if lo == hi:
            w = self.local_antiderivative(lo, lo + span)
            return lo, lo + span, w
        # Refine on an antiderivative anchored next to the orbit (no cancellation);
        # widen by one table interval if rounding of the global scan misplaced the sign change.
        k = int(np.searchsorted(cand, lo))
        for klo, khi in ((k, k + 1), (max(k - 1, 0), min(k + 2, cand.size - 1))):
            blo, bhi = float(cand[klo]), float(cand[khi])
            w = self.local_antiderivative(blo, bhi + span)

            def h(t: float, w: PPoly = w) -> float:
                return float(w(t + span) - w(t))

            hlo, hhi = h(blo), h(bhi)
            if hlo == 0.0:
                return blo, blo + span, w
            if hhi == 0.0:
                return bhi, bhi + span, w
            if hlo * hhi < 0.0:
                ymin = brentq(h, blo, bhi, xtol=1e-15 * a, rtol=4.0 * np.finfo(float).eps, maxiter=200)
                return ymin, ymin + span, w
        raise InputError(f"amplitude {a:.6g} m: could not bracket the periodic orbit (delta_r too irregular)")

    def integral(self, a: float) -> tuple[float, float, float]:
        """Return (y_min, y_max, I) with I = integral dy / sqrt(W(y_max) - W(y)) over the orbit [-]."""
        ymin, ymax, w = self.orbit(a)
        d_lo, d_hi = float(self.pp(ymin)), float(self.pp(ymax))
        if not (d_hi > 0.0 and d_lo < 0.0):
            raise InputError(
                f"delta_r does not restore at amplitude {a:.6g} m (need delta_r(y_max) > 0 > delta_r(y_min), "
                f"got {d_hi:.3g} m at y_max = {ymax:.6g} m, {d_lo:.3g} m at y_min = {ymin:.6g} m): no oscillation"
            )
        c = 0.5 * (ymin + ymax)
        x = self.pp.x
        knots = x[(x > ymin) & (x < ymax)]
        theta_k = np.arcsin(np.clip((knots - c) / a, -1.0, 1.0))
        theta_k = theta_k[np.abs(theta_k) < 0.5 * math.pi - _END_MERGE]
        edges = np.unique(np.concatenate(([-0.5 * math.pi], theta_k, [0.5 * math.pi])))
        lengths = np.diff(edges)
        keep = lengths > 0.0
        edges0, lengths = edges[:-1][keep], lengths[keep]
        nsub = np.maximum(1, np.ceil(lengths / _MAX_PIECE)).astype(int)
        piece = np.repeat(lengths / nsub, nsub)
        j = np.arange(piece.size) - np.repeat(np.cumsum(nsub) - nsub, nsub)
        half = 0.5 * piece
        mid = np.repeat(edges0, nsub) + j * piece + half
        theta = mid[:, None] + half[:, None] * _GAUSS_X[None, :]
        weights = half[:, None] * _GAUSS_W[None, :]
        dw = float(w(ymax)) - w(c + a * np.sin(theta))
        if not np.all(dw > 0.0):
            raise InputError(
                f"amplitude {a:.6g} m: a potential barrier inside [{ymin:.6g}, {ymax:.6g}] m traps the motion "
                "(delta_r changes sign inside the orbit); no oscillation of this amplitude"
            )
        integral = float(np.sum(weights * (a * np.cos(theta)) / np.sqrt(dw)))
        return ymin, ymax, integral


def _positive(name: str, value: float, unit: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{name} must be finite and positive [{unit}], got {value!r}")
    return v


def _oscillation(table: _DeltaR, amplitude: float, r0: float, e: float) -> KlingelOscillation:
    a = _positive("amplitude", amplitude, "m")
    r0 = _positive("r0", r0, "m")
    e = _positive("e", e, "m")
    ymin, ymax, integral = table.integral(a)
    return KlingelOscillation(
        amplitude=a,
        y_min=ymin,
        y_max=ymax,
        wavelength=2.0 * math.sqrt(e * r0) * integral,
        conicity=math.pi**2 / integral**2,
    )


def klingel_oscillation(
    y: ArrayLike,
    delta_r: ArrayLike,
    amplitude: float,
    r0: float,
    e: float,
    *,
    interpolation: Interpolation = "pchip",
) -> KlingelOscillation:
    """Periodic kinematic oscillation of given amplitude, with wavelength and conicity.

    Parameters
    ----------
    y : array_like, shape (n,)
        Strictly increasing wheelset lateral displacements (any spacing) [m].
    delta_r : array_like, shape (n,)
        Rolling-radius difference ``r_R - r_L`` at ``y`` (right wheel at ``+y``) [m].
    amplitude : float
        Amplitude ``(y_max - y_min)/2`` of the lateral oscillation [m], e.g. 0.003.
    r0 : float
        Nominal rolling radius [m].
    e : float
        Half the lateral distance between the contact points [m], e.g. 0.75.
    interpolation : {"pchip", "linear"}
        Interpolant of the table between samples (see the module docstring).

    Returns
    -------
    KlingelOscillation
        Turning points [m], wavelength [m] and equivalent conicity [-].

    Raises
    ------
    ValueError
        Non-finite or mismatched inputs, ``y`` not strictly increasing, a
        non-positive amplitude, ``r0`` or ``e``, an orbit that does not fit in
        the table, a non-restoring ``delta_r`` or a potential barrier inside
        the orbit.
    """
    return _oscillation(_DeltaR(y, delta_r, interpolation), amplitude, r0, e)


def klingel_wavelength(
    y: ArrayLike,
    delta_r: ArrayLike,
    amplitude: float,
    r0: float,
    e: float,
    *,
    interpolation: Interpolation = "pchip",
) -> float:
    """Wavelength of the kinematic (Klingel) oscillation of given amplitude.

    Parameters are those of :func:`klingel_oscillation`.

    Returns
    -------
    float
        Distance along the track of one period of ``y'' = -delta_r(y)/(2 e r0)`` [m];
        ``2 pi sqrt(e r0 / lambda)`` for a conical tread.
    """
    return _oscillation(_DeltaR(y, delta_r, interpolation), amplitude, r0, e).wavelength


def equivalent_conicity(
    y: ArrayLike,
    delta_r: ArrayLike,
    amplitude: float,
    r0: float,
    e: float,
    *,
    interpolation: Interpolation = "pchip",
) -> float:
    """Equivalent conicity by Klingel integration (EN 15302 / UIC 519).

    Parameters
    ----------
    y : array_like, shape (n,)
        Strictly increasing wheelset lateral displacements (any spacing) [m].
    delta_r : array_like, shape (n,)
        Rolling-radius difference ``r_R - r_L`` at ``y`` (right wheel at ``+y``;
        ``2 lambda y`` for a conical tread) [m].
    amplitude : float
        Amplitude of the lateral oscillation, half its peak-to-peak value [m]
        (0.003 for the standard 3 mm value).
    r0 : float
        Nominal rolling radius [m].
    e : float
        Half the lateral distance between the contact points [m] (0.75 nominal).
    interpolation : {"pchip", "linear"}
        Interpolant of the table between samples (see the module docstring).

    Returns
    -------
    float
        ``tan(gamma_e) = (2 pi / L)**2 e r0`` [-], ``L`` the wavelength of the
        periodic solution of ``y'' = -delta_r(y)/(2 e r0)`` with amplitude
        ``amplitude``.  Independent of ``r0`` and ``e`` (they scale ``L`` only).

    Raises
    ------
    ValueError
        See :func:`klingel_oscillation`.
    """
    return _oscillation(_DeltaR(y, delta_r, interpolation), amplitude, r0, e).conicity


def conicity_curve(
    y: ArrayLike,
    delta_r: ArrayLike,
    amplitudes: ArrayLike,
    r0: float,
    e: float,
    *,
    interpolation: Interpolation = "pchip",
) -> np.ndarray:
    """Equivalent conicity for several amplitudes (interpolant built once).

    Parameters
    ----------
    y, delta_r, r0, e, interpolation
        As in :func:`equivalent_conicity` ([m], [m], [m], [m]).
    amplitudes : array_like
        Oscillation amplitudes [m], any shape.

    Returns
    -------
    numpy.ndarray
        Equivalent conicities [-], same shape as ``amplitudes``.

    Raises
    ------
    ValueError
        As :func:`equivalent_conicity`, for the first failing amplitude.
    """
    table = _DeltaR(y, delta_r, interpolation)
    amps = np.asarray(amplitudes, dtype=float)
    out = np.empty(amps.shape)
    for idx, a in np.ndenumerate(amps):
        out[idx] = _oscillation(table, float(a), r0, e).conicity
    return out


def linearised_conicity(y: ArrayLike, delta_r: ArrayLike, step: float | None = None) -> float:
    """Slope of ``delta_r / 2`` at ``y = 0`` by a central difference (reference value).

    Parameters
    ----------
    y : array_like, shape (n,)
        Strictly increasing lateral displacements with ``y[0] < 0 < y[-1]`` [m].
    delta_r : array_like, shape (n,)
        Rolling-radius difference ``r_R - r_L`` at ``y`` [m].
    step : float, optional
        Half-width ``h`` of the difference [m].  Default: the distance from 0 to
        the nearer of the table points adjacent to 0 (for a grid containing 0
        this is the usual ``(delta_r[i+1] - delta_r[i-1]) / (2 h)`` over the
        neighbours).

    Returns
    -------
    float
        ``(delta_r(h) - delta_r(-h)) / (4 h)`` with linear interpolation [-];
        ``lambda`` for a conical tread.
    """
    table = _DeltaR(y, delta_r, "linear")
    yy = table.y
    if not (yy[0] < 0.0 < yy[-1]):
        raise InputError(f"y must straddle 0 for the linearised conicity, got [{yy[0]:.6g}, {yy[-1]:.6g}] m")
    if step is None:
        h = min(-float(yy[yy < 0.0][-1]), float(yy[yy > 0.0][0]))
    else:
        h = _positive("step", step, "m")
        if h > min(-yy[0], yy[-1]):
            raise InputError(f"step {h:.6g} m reaches beyond the y table [{yy[0]:.6g}, {yy[-1]:.6g}] m")
    return float(table.pp(h) - table.pp(-h)) / (4.0 * h)


#: Amplitudes of a reported equivalent-conicity curve [m] (1 to 8 mm).
CONICITY_AMPLITUDES = tuple(k * 1e-3 for k in range(1, 9))


def conicity_by_amplitude(
    y: ArrayLike, delta_r: ArrayLike, r0: float, e: float, amplitudes=CONICITY_AMPLITUDES
) -> dict[float, float]:
    """Equivalent conicity [-] by amplitude [m], for the ``amplitudes`` whose orbit fits the table.

    An amplitude counts when it is below 0.95 of the table's shorter half range (the orbit, about the
    rolling line, must stay on the table); see :func:`conicity_curve` for ``y``, ``delta_r``, ``r0``, ``e``
    and the errors.
    """
    y = np.asarray(y, dtype=float)
    reach = 0.95 * min(-float(y[0]), float(y[-1]))
    fitting = [float(a) for a in amplitudes if a < reach]
    curve = conicity_curve(y, delta_r, np.array(fitting), r0, e)
    return dict(zip(fitting, map(float, curve), strict=True))
