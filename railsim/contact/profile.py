"""Wheel and rail profile classes: validated points, interpolation, the rail's inclination.

In: the points of one transverse profile in the package conventions (SI:
metres, radians), from a generator (:mod:`railsim.contact.standard_profiles`),
a file reader (:mod:`railsim.contact.profile_io`) or the caller.
Out: an immutable :class:`WheelProfile` or :class:`RailProfile` with
``height_at``, ``slope_at`` and ``curvature_at``; :func:`cant` (the points of
a rail rotated by its inclination) and :func:`head_inclination` (the
inclination a rail head already has in its own coordinates).

Conventions
-----------
Both profile classes describe the **right-hand** wheel / rail; the left-hand
ones are their mirror images.

:class:`WheelProfile`
    ``s`` [m] is the lateral coordinate on the wheel measured from the tape
    circle (nominal rolling circle), strictly increasing and **positive towards
    the field side** (outward, away from the flange): the flange lies at
    negative ``s``.  ``height`` [m] is the radius increment over
    ``nominal_radius``, so the rolling radius is
    ``r(s) = nominal_radius + height(s)`` and ``height(0) = 0``.
    ``flange_back`` [m] is the distance from the flange back (the innermost
    point of the flange) to the tape circle (0.070 m for S1002).

:class:`RailProfile`
    ``u`` [m] is the lateral coordinate from the rail-head centre line,
    strictly increasing and **positive towards the field side**; ``height``
    [m] is vertical, z **up**, 0 at the top of the *uncanted* rail head and
    negative below.  Canting (rail inclination) is left to the caller, see
    :func:`cant`.  A rail file that is already inclined in its own
    coordinates says so in a comment line (``# cant 1/40`` or
    ``# inclination = 1/40``; SIMPACK files also a header key
    ``inclination = 1/40``), kept as :attr:`RailProfile.inclination`, or is
    measured so by :func:`head_inclination`; :func:`railsim.contact.pair.profile_pair`
    then never cants it twice.

Interpolation: :meth:`height_at` uses a monotone cubic (PCHIP) interpolant;
:meth:`slope_at` and :meth:`curvature_at` use a ``not-a-knot`` cubic spline
through the same points (C2, so the curvature is continuous).  Both are built
lazily and cached on the (immutable) profile.  Outside the tabulated range the
interpolants extrapolate their end polynomials; callers should stay inside
``[s[0], s[-1]]`` (``[u[0], u[-1]]``).

Errors: every bad profile raises :class:`ProfileError` (an
:class:`~railsim.errors.InputError`, hence a ``ValueError``) with one line
naming the profile and what to do: arrays that are not 1-D, finite, of
:data:`MIN_PROFILE_POINTS` to :data:`MAX_PROFILE_POINTS` points within
:data:`MAX_COORDINATE` of the origin, or a lateral coordinate that is not
strictly increasing.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Literal

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.optimize import brentq

from railsim.errors import InputError

__all__ = [
    "ProfileError",
    "WheelProfile",
    "RailProfile",
    "cant",
    "head_inclination",
    "HEAD_DEPTHS",
    "MIN_PROFILE_POINTS",
    "MAX_PROFILE_POINTS",
    "MAX_COORDINATE",
    "MAX_INCLINATION",
]

ArrayLike = float | np.ndarray
Kind = Literal["wheel", "rail"]

#: Fewest points of one profile.
MIN_PROFILE_POINTS = 10
#: Largest |coordinate| [m] of a profile point: profiles are measured from the tape circle or the
#: rail-head centre line and span well under a metre.
MAX_COORDINATE = 1.0
#: Most points of one profile (a measured profile has a few thousand; 0.05 mm spacing over 130 mm
#: is 2600).  Bounds the memory and time of reading and interpolating a file.
MAX_PROFILE_POINTS = 100_000
#: Largest rail inclination [-] (in magnitude) a profile declares or is measured to have: a small
#: slope such as 1/40 (rails are inclined 1:20 to 1:40).
MAX_INCLINATION = 0.2


class ProfileError(InputError):
    """A bad wheel or rail profile: the one-line message names the file (and line) and what to do."""


def _checked_array(owner: str, field: str, value: object) -> np.ndarray:
    """Return ``value`` as a read-only 1-D float64 array or raise a one-line :class:`ProfileError`."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProfileError(f"{owner}: {field} is not a numeric array ({exc})") from None
    if arr.ndim != 1:
        raise ProfileError(f"{owner}: {field} must be 1-D, got shape {arr.shape}")
    if arr.size < MIN_PROFILE_POINTS:
        raise ProfileError(f"{owner}: {field} needs at least {MIN_PROFILE_POINTS} points, got {arr.size}")
    if arr.size > MAX_PROFILE_POINTS:
        raise ProfileError(
            f"{owner}: {field} has {arr.size} points, more than the limit of {MAX_PROFILE_POINTS}:"
            " use a coarser spacing"
        )
    if not np.all(np.isfinite(arr)):
        raise ProfileError(f"{owner}: {field} contains non-finite values")
    big = float(np.max(np.abs(arr)))
    if big > MAX_COORDINATE:
        raise ProfileError(
            f"{owner}: {field} reaches {big:.6g} m, but profile coordinates are metres within"
            f" {MAX_COORDINATE:g} m of the tape circle or rail centre line (millimetres given as metres?)"
        )
    arr.setflags(write=False)
    return arr


def as_output(x: ArrayLike, y: np.ndarray) -> ArrayLike:
    """Return a Python float for scalar input, an array otherwise."""
    return float(y) if np.ndim(x) == 0 else y


class _ProfileCurve:
    """Interpolation shared by wheel and rail profiles (abscissa ``_x``, ordinate ``height``)."""

    height: np.ndarray

    @property
    def _x(self) -> np.ndarray:  # pragma: no cover - overridden
        raise NotImplementedError

    @cached_property
    def _pchip(self) -> PchipInterpolator:
        return PchipInterpolator(self._x, self.height, extrapolate=True)

    @cached_property
    def _spline(self) -> CubicSpline:
        return CubicSpline(self._x, self.height, bc_type="not-a-knot", extrapolate=True)

    def height_at(self, x: ArrayLike) -> ArrayLike:
        """Profile height at lateral position(s) ``x``.

        Parameters
        ----------
        x : float or array_like
            Lateral coordinate [m] (``s`` for wheels, ``u`` for rails).

        Returns
        -------
        float or numpy.ndarray
            Height [m] from the monotone cubic (PCHIP) interpolant.
        """
        return as_output(x, self._pchip(np.asarray(x, dtype=float)))

    def slope_at(self, x: ArrayLike) -> ArrayLike:
        """Slope ``d height / d x`` [-] of the cubic-spline interpolant at ``x`` [m]."""
        return as_output(x, self._spline(np.asarray(x, dtype=float), 1))

    def curvature_at(self, x: ArrayLike) -> ArrayLike:
        """Signed curvature [1/m] of the profile graph at ``x`` [m].

        ``kappa = h'' / (1 + h'**2)**1.5`` from the cubic spline; positive where
        the graph is convex from below (height curving upwards), e.g. negative on
        a rail crown, positive in a wheel's flange root.
        """
        xa = np.asarray(x, dtype=float)
        d1 = self._spline(xa, 1)
        d2 = self._spline(xa, 2)
        return as_output(x, d2 / (1.0 + d1 * d1) ** 1.5)


def _validate_pair(owner: str, xname: str, x: np.ndarray, h: np.ndarray) -> None:
    if x.size != h.size:
        raise ProfileError(f"{owner}: {xname} and height differ in length ({x.size} vs {h.size})")
    if np.any(np.diff(x) <= 0.0):
        i = int(np.argmax(np.diff(x) <= 0.0))
        raise ProfileError(f"{owner}: {xname} must be strictly increasing (index {i + 1}: {x[i + 1]!r} <= {x[i]!r})")


@dataclass(frozen=True, eq=False)
class WheelProfile(_ProfileCurve):
    """Transverse profile of the right-hand wheel.

    Attributes
    ----------
    name : str
        Label used in messages and plots.
    s : numpy.ndarray
        Lateral coordinate [m] from the tape circle, strictly increasing,
        positive towards the field side (flange at negative ``s``).
    height : numpy.ndarray
        Radius increment [m] over ``nominal_radius``; ``height(0) = 0``.
    nominal_radius : float
        Nominal (tape-circle) rolling radius ``r0`` [m].
    flange_back : float
        Distance [m] from the flange back (innermost point) to the tape circle.

    Notes
    -----
    Equality is identity (``eq=False``): the fields are arrays.  The arrays are
    stored as read-only float64 copies.
    """

    name: str
    s: np.ndarray
    height: np.ndarray
    nominal_radius: float = 0.46
    flange_back: float = 0.070

    def __post_init__(self) -> None:
        owner = f"WheelProfile {self.name!r}"
        s = _checked_array(owner, "s", self.s)
        h = _checked_array(owner, "height", self.height)
        _validate_pair(owner, "s", s, h)
        r0 = float(self.nominal_radius)
        if not (math.isfinite(r0) and r0 > 0.0):
            raise ProfileError(f"{owner}: nominal_radius must be finite and > 0, got {self.nominal_radius!r}")
        fb = float(self.flange_back)
        if not math.isfinite(fb):
            raise ProfileError(f"{owner}: flange_back must be finite, got {self.flange_back!r}")
        object.__setattr__(self, "s", s)
        object.__setattr__(self, "height", h)
        object.__setattr__(self, "nominal_radius", r0)
        object.__setattr__(self, "flange_back", fb)

    @property
    def _x(self) -> np.ndarray:
        return self.s

    def radius_at(self, s: ArrayLike) -> ArrayLike:
        """Rolling radius ``nominal_radius + height(s)`` [m] at lateral position(s) ``s`` [m]."""
        h = self.height_at(s)
        return self.nominal_radius + h


@dataclass(frozen=True, eq=False)
class RailProfile(_ProfileCurve):
    """Transverse profile of the right-hand rail head.

    Attributes
    ----------
    name : str
        Label used in messages and plots.
    u : numpy.ndarray
        Lateral coordinate [m] from the rail-head centre line, strictly
        increasing, positive towards the field side.
    height : numpy.ndarray
        Vertical coordinate [m], z up, 0 at the top of the uncanted head.
    inclination : float or None
        The inclination the profile already has in its own coordinates, as
        declared by its file (a header line ``# cant 1/40``, ``# inclination
        = 1/40`` or, in a SIMPACK file, ``inclination = 1/40``); None when
        not declared (then :func:`head_inclination` measures it).

    Notes
    -----
    Equality is identity (``eq=False``); arrays are stored read-only.
    """

    name: str
    u: np.ndarray
    height: np.ndarray
    inclination: float | None = None

    def __post_init__(self) -> None:
        owner = f"RailProfile {self.name!r}"
        u = _checked_array(owner, "u", self.u)
        h = _checked_array(owner, "height", self.height)
        _validate_pair(owner, "u", u, h)
        object.__setattr__(self, "u", u)
        object.__setattr__(self, "height", h)
        if self.inclination is not None:
            value = float(self.inclination)
            if not (math.isfinite(value) and abs(value) < MAX_INCLINATION):
                raise ProfileError(f"{owner}: inclination must be a small slope such as 1/40, got {self.inclination!r}")
            object.__setattr__(self, "inclination", value)

    @property
    def _x(self) -> np.ndarray:
        return self.u


# ---------------------------------------------------------------------------
# Rail inclination
# ---------------------------------------------------------------------------


def cant(
    rail: RailProfile,
    inclination: float,
    *,
    origin: Literal["centre", "top"] = "centre",
) -> tuple[np.ndarray, np.ndarray]:
    """Rail profile points rotated by the rail inclination (cant).

    The right rail (field side at +u) is rotated counter-clockwise in the
    (u, z-up) plane by ``atan(inclination)`` about the uncanted crown point
    ``(0, 0)``: the head tilts towards the track centre and its field side goes
    up.  The result is re-referenced so that the highest point of the canted
    head is at height 0.

    Parameters
    ----------
    rail : RailProfile
        Uncanted rail.
    inclination : float
        Rail inclination [-], e.g. ``1/40``.
    origin : {"centre", "top"}, optional
        ``"centre"`` (default): only the height is shifted; ``u`` stays measured
        from the rotation centre (the uncanted crown point), so the highest
        point lies at ``u = +r_crown * sin(atan(inclination))`` (+7.50 mm for
        60E1 at 1:40).  ``"top"``: ``u`` is shifted too, so that the highest
        point is at ``(0, 0)`` (the convention of the benchmark's canted rail
        file); the original crown point then lies at u = -7.50 mm, towards the
        track centre.

    Returns
    -------
    u, height : numpy.ndarray
        Transformed points [m], in the input order.  ``u`` remains increasing as
        long as no profile segment is steeper than the rotation allows
        (true for the 60E1 head with 1:20 flanks).

    Notes
    -----
    The highest point is located on the cubic spline of the uncanted profile
    (where its slope equals ``-inclination``), so its height is not limited by
    the sample spacing.
    """
    a = math.atan(float(inclination))
    ca, sa = math.cos(a), math.sin(a)
    u0, h0 = rail.u, rail.height
    uc = ca * u0 - sa * h0
    zc = sa * u0 + ca * h0
    i = int(np.argmax(zc))
    u_top, z_top = float(uc[i]), float(zc[i])
    lo, hi = max(i - 1, 0), min(i + 1, u0.size - 1)
    g = lambda x: float(rail.slope_at(x)) + math.tan(a)  # zero where d(zc)/du0 = 0
    if lo < hi and g(u0[lo]) * g(u0[hi]) < 0.0:
        us = brentq(g, float(u0[lo]), float(u0[hi]), xtol=1e-15)
        hs = float(rail._spline(us))
        z_star = sa * us + ca * hs
        if z_star >= z_top:
            u_top, z_top = ca * us - sa * hs, z_star
    if origin == "top":
        return uc - u_top, zc - z_top
    if origin == "centre":
        return uc, zc - z_top
    raise ProfileError(f"cant: origin must be 'centre' or 'top', got {origin!r}")


#: Depths below the top of the head at which :func:`head_inclination` compares its two sides [m].
HEAD_DEPTHS = tuple(k * 0.5e-3 for k in range(2, 29))  # 1 to 14 mm


def _midpoint_slope(u: np.ndarray, h: np.ndarray, a: float) -> float:
    """Slope d(mid-width)/d(depth) of the head rotated back by ``atan(a)``; NaN below three depths."""
    t = math.atan(a)
    c, sn = math.cos(t), math.sin(t)
    ur, hr = c * u + sn * h, -sn * u + c * h
    i = int(np.argmax(hr))
    top = float(hr[i])
    depths, mids = [], []
    for d in HEAD_DEPTHS:
        level = top - d
        left = np.flatnonzero(hr[:i] < level)
        right = np.flatnonzero(hr[i + 1 :] < level)
        if left.size == 0 or right.size == 0:
            break
        jl, jr = int(left[-1]), i + 1 + int(right[0])
        ul = ur[jl] + (level - hr[jl]) * (ur[jl + 1] - ur[jl]) / (hr[jl + 1] - hr[jl])
        uq = ur[jr - 1] + (level - hr[jr - 1]) * (ur[jr] - ur[jr - 1]) / (hr[jr] - hr[jr - 1])
        depths.append(d)
        mids.append(0.5 * (ul + uq))
    if len(depths) < 3:
        return math.nan
    return float(np.polyfit(depths, mids, 1)[0])


def head_inclination(rail: RailProfile) -> float:
    """The inclination the rail head has in its own coordinates, measured from its symmetry [-].

    A new rail head (60E1, UIC60, ...) is symmetric about its centre line.
    Rotated by a cant δ (as :func:`cant` does), the mid-points of its
    horizontal chords at the depths :data:`HEAD_DEPTHS` (1 to 14 mm below
    the top) move by δ·(d + u·du/dd), which changes with the depth d from
    the R300 crown to the R80 and R13 arcs and the flanks; rotated back by
    the right angle they line up vertically again.  The angle is found by
    the secant method on the slope of mid-point against depth.

    Parameters
    ----------
    rail : RailProfile
        The rail, in its own coordinates (u + towards the field side, z up).

    Returns
    -------
    float
        Positive for a head inclined towards the track centre like a canted
        rail (1/40 = 0.025 for a 1:40 file: the benchmark ``MBench_UIC60_v3.prr``
        gives 0.02500, the generated 60E1 0); NaN when the profile does not
        reach 2 mm below its top on both sides, or the sides do not line up
        (not a symmetric head).
    """
    u, h = rail.u, rail.height
    a0, a1 = 0.0, 0.01
    f0 = _midpoint_slope(u, h, a0)
    if not math.isfinite(f0):
        return math.nan
    if f0 == 0.0:
        return 0.0
    f1 = _midpoint_slope(u, h, a1)
    for _ in range(20):
        if not math.isfinite(f1) or f1 == f0:
            return math.nan
        a2 = a1 - f1 * (a1 - a0) / (f1 - f0)
        if not abs(a2) < MAX_INCLINATION:
            return math.nan
        a0, f0, a1 = a1, f1, a2
        f1 = _midpoint_slope(u, h, a1)
        if abs(a1 - a0) < 1e-9:
            return float(a1)
    return math.nan
