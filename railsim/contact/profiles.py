"""Wheel and rail transverse profiles: generators, file readers and interpolation.

Conventions
-----------
All quantities are SI (metres, radians).  Both profile classes describe the
**right-hand** wheel / rail; the left-hand ones are their mirror images.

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

Errors
------
Every bad profile raises :class:`ProfileError` (an
:class:`~railsim.errors.InputError`, hence a ``ValueError``) with one line
naming the file (and line) and what to do.  The file readers check sizes
before allocating (:data:`MAX_FILE_BYTES`, :data:`MAX_PROFILE_POINTS`), the
magnitudes and extents of the points (a wrong length unit shows as a profile
spanning metres or fractions of a millimetre), that the profile is smooth,
and that its shape is that of the requested kind (a broad rail head pointing
up, a narrow wheel flange on the flange side pointing up), so that a wheel
file given as the rail is refused.

Reference-file mapping (verified by ``tests/test_profiles.py``)
----------------------------------------------------------------
SIMPACK profile files use a track-frame z axis pointing **down**.

``MBench_S1002_v3.prw`` (Manchester contact benchmark, S1002 wheel):
    raw rows are ``(y, z) = (-S, F(S))`` in mm, listed from the flange back
    (y = +69.6) to the field side (y = -60); the header sets ``mirror.y = 1``
    (y -> -y) and ``inversion = 1`` (reverse the order), so after processing
    ``y = S`` increases from -69.61 mm (flange back; the point at S = -70 is
    commented out in the file) to +60 mm.  The wheel touches the rail at its
    lowest point, so the downward z is the radius increment: ``s = y / 1000``
    and ``height = +z / 1000``.  The tape circle is already at y = 0 (no
    offset); the file agrees with the EN 13715 formulas of :func:`s1002` to
    the 1.6e-6 mm printing precision of the file.
``MBench_UIC60_v3.prr`` (UIC60 rail, canted 1:40):
    ``mirror.y = mirror.z = inversion = 0``; ``y`` is positive towards the
    field side (``u = y / 1000``) and ``height = -z / 1000``.  The rail is
    already canted 1:40 (top tilted towards the track centre) and the origin is
    the top of the canted head; rotating it back by ``-atan(1/40)`` about the
    origin gives a head symmetric about y = -7.4917 mm, i.e. the head centre
    line is 7.49 mm towards the track centre from the running top (the exact
    top of a 1:40-canted R300 crown is 300 sin(atan(1/40)) = 7.4977 mm from
    the centre line: the file's origin sits 0.006 mm off the true highest
    point, its height is 0 to 6e-5 mm).  A
    :class:`RailProfile` read from this file is therefore **canted**: do not
    cant it again.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator
from scipy.optimize import brentq

from railsim.errors import InputError

__all__ = [
    "ProfileError",
    "WheelProfile",
    "RailProfile",
    "S1002Section",
    "S1002_SECTIONS",
    "S1002_FLANGE_BACK",
    "s1002_radius_increment_mm",
    "s1002",
    "conical",
    "rail_60e1",
    "uic60",
    "cant",
    "head_inclination",
    "HEAD_DEPTHS",
    "read_yz",
    "read_simpack",
    "load_profile",
    "WHEEL_NAMES",
    "RAIL_NAMES",
]

ArrayLike = float | np.ndarray
Kind = Literal["wheel", "rail"]

_MIN_POINTS = 10

#: Largest |coordinate| [m] of a profile point: profiles are measured from the tape circle or the
#: rail-head centre line and span well under a metre.
MAX_COORDINATE = 1.0
#: Most points of one profile (a measured profile has a few thousand; 0.05 mm spacing over 130 mm
#: is 2600).  Bounds the memory and time of reading and interpolating a file.
MAX_PROFILE_POINTS = 100_000
#: Largest profile file read [bytes] (the benchmark files are 15 kB).
MAX_FILE_BYTES = 64 * 1024**2


class ProfileError(InputError):
    """A bad wheel or rail profile: the one-line message names the file (and line) and what to do."""


# ---------------------------------------------------------------------------
# Profile classes
# ---------------------------------------------------------------------------


def _checked_array(owner: str, field: str, value: object) -> np.ndarray:
    """Return ``value`` as a read-only 1-D float64 array or raise a one-line :class:`ProfileError`."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ProfileError(f"{owner}: {field} is not a numeric array ({exc})") from None
    if arr.ndim != 1:
        raise ProfileError(f"{owner}: {field} must be 1-D, got shape {arr.shape}")
    if arr.size < _MIN_POINTS:
        raise ProfileError(f"{owner}: {field} needs at least {_MIN_POINTS} points, got {arr.size}")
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


def _check_sample_count(owner: str, n: float, advice: str = "use fewer samples") -> None:
    """Refuse a generated profile of fewer than 10 or more than :data:`MAX_PROFILE_POINTS` samples."""
    if not _MIN_POINTS <= n <= MAX_PROFILE_POINTS:
        raise ProfileError(
            f"{owner}: {n:.6g} samples, expected {_MIN_POINTS} to {MAX_PROFILE_POINTS}"
            + (f": {advice}" if n > MAX_PROFILE_POINTS else "")
        )


def _as_output(x: ArrayLike, y: np.ndarray) -> ArrayLike:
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
        return _as_output(x, self._pchip(np.asarray(x, dtype=float)))

    def slope_at(self, x: ArrayLike) -> ArrayLike:
        """Slope ``d height / d x`` [-] of the cubic-spline interpolant at ``x`` [m]."""
        return _as_output(x, self._spline(np.asarray(x, dtype=float), 1))

    def curvature_at(self, x: ArrayLike) -> ArrayLike:
        """Signed curvature [1/m] of the profile graph at ``x`` [m].

        ``kappa = h'' / (1 + h'**2)**1.5`` from the cubic spline; positive where
        the graph is convex from below (height curving upwards), e.g. negative on
        a rail crown, positive in a wheel's flange root.
        """
        xa = np.asarray(x, dtype=float)
        d1 = self._spline(xa, 1)
        d2 = self._spline(xa, 2)
        return _as_output(x, d2 / (1.0 + d1 * d1) ** 1.5)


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
            if not (math.isfinite(value) and abs(value) < 0.2):
                raise ProfileError(f"{owner}: inclination must be a small slope such as 1/40, got {self.inclination!r}")
            object.__setattr__(self, "inclination", value)

    @property
    def _x(self) -> np.ndarray:
        return self.u


# ---------------------------------------------------------------------------
# S1002 (EN 13715) wheel
# ---------------------------------------------------------------------------

S1002_FLANGE_BACK = 0.070
"""Distance [m] from the S1002 flange back to the tape circle."""


class S1002Section(NamedTuple):
    """One analytic section of the S1002 definition (``S``, ``F`` in mm)."""

    name: str
    lower: float  # [mm] inclusive
    upper: float  # [mm] exclusive, except for section A (inclusive)
    f: Callable[[np.ndarray], np.ndarray]


def _circle_plus(a: float, b: float, c: float) -> Callable[[np.ndarray], np.ndarray]:
    # F = a + sqrt(b^2 - (S + c)^2); the argument is clipped at 0 where the arc is vertical.
    return lambda S: a + np.sqrt(np.clip(b * b - (S + c) ** 2, 0.0, None))


def _circle_minus(a: float, b: float, c: float) -> Callable[[np.ndarray], np.ndarray]:
    return lambda S: a - np.sqrt(np.clip(b * b - (S + c) ** 2, 0.0, None))


# Coefficients of EN 13715 S1002 (Netter/DLR form); S [mm] from the tape circle, flange at S < 0.
_S1002_B = (0.0, -3.358537058e-02, 1.565681624e-03, -2.810427944e-05, 5.844240864e-08)
_S1002_B += (-1.562379023e-08, 5.309217349e-15, -5.957839843e-12, 2.646656573e-13)
_S1002_C = (-4.320221063e03, -1.038384026e03, -1.065501873e02, -6.051367875, -2.054332446e-01)
_S1002_C += (-4.169739389e-03, -4.687195829e-05, -2.252755540e-07)


def _poly(coeffs: tuple[float, ...]) -> Callable[[np.ndarray], np.ndarray]:
    c = np.asarray(coeffs[::-1])  # highest power first for np.polyval
    return lambda S: np.polyval(c, S)


S1002_SECTIONS: tuple[S1002Section, ...] = (
    S1002Section("A", 32.15796, 60.0, lambda S: 1.364323640 - 0.066666667 * S),
    S1002Section("B", -26.0, 32.15796, _poly(_S1002_B)),
    S1002Section("C", -35.0, -26.0, _poly(_S1002_C)),
    S1002Section("D", -38.426669071, -35.0, _circle_minus(16.446, 13.0, 26.210665)),
    S1002Section("E", -39.764473993, -38.426669071, lambda S: -93.576667419 - 2.747477419 * S),
    S1002Section("F", -49.662510381, -39.764473993, _circle_plus(8.834924130, 20.0, 58.558326413)),
    S1002Section("G", -62.764705882, -49.662510381, _circle_plus(16.0, 12.0, 55.0)),
    S1002Section("H", -70.0, -62.764705882, _circle_plus(9.519259302, 20.5, 49.5)),
)
"""The eight analytic sections of S1002, field side (A) to flange back (H)."""


def s1002_radius_increment_mm(S: ArrayLike) -> ArrayLike:
    """Analytic S1002 radius increment ``F(S)`` [mm] (EN 13715).

    Parameters
    ----------
    S : float or array_like
        Lateral position [mm] from the tape circle, flange at negative S, valid
        on ``-70 <= S <= 60``.

    Returns
    -------
    float or numpy.ndarray
        Radius increment [mm] (28 mm at the flange tip S = -55, 0 at S = 0).

    Raises
    ------
    ValueError
        If any ``S`` lies outside ``[-70, 60]`` mm.
    """
    Sa = np.asarray(S, dtype=float)
    if np.any((Sa < -70.0) | (Sa > 60.0)) or not np.all(np.isfinite(Sa)):
        raise ProfileError("S1002: S must lie in [-70, 60] mm")
    out = np.empty_like(Sa)
    done = np.zeros(Sa.shape, dtype=bool)
    for sec in S1002_SECTIONS:  # A first: its upper bound 60 is inclusive
        sel = ~done & (Sa >= sec.lower)
        out[sel] = sec.f(Sa[sel])
        done |= sel
    return _as_output(S, out)


def s1002(nominal_radius: float = 0.46, n: int = 2601, name: str = "S1002") -> WheelProfile:
    """S1002 wheel profile (EN 13715) sampled from the analytic definition.

    Parameters
    ----------
    nominal_radius : float, optional
        Tape-circle radius ``r0`` [m] (0.46 for the Manchester benchmark).
    n : int, optional
        Number of equally spaced samples over ``-70 <= S <= 60`` mm; the default
        2601 gives 0.05 mm spacing.
    name : str, optional
        Profile label.

    Returns
    -------
    WheelProfile
        ``s = S / 1000`` [m], ``height = F(S) / 1000`` [m], ``flange_back = 0.070`` m.

    Notes
    -----
    The flange back (section H) becomes vertical at S = -70 mm, so the slope of
    the first interval is large (about 29); ``height`` remains a function of
    ``s``.  The published coefficients leave gaps of 3.7e-5 mm (B/C, S = -26)
    and 1.2e-4 mm (C/D, S = -35) between adjacent sections; all other bounds
    meet within 1e-7 mm.
    """
    _check_sample_count("s1002", n)
    S = np.linspace(-70.0, 60.0, int(n))
    F = s1002_radius_increment_mm(S)
    return WheelProfile(name, S * 1e-3, F * 1e-3, nominal_radius, S1002_FLANGE_BACK)


def conical(
    conicity: float,
    nominal_radius: float = 0.46,
    width: float = 0.12,
    flange_back: float = 0.070,
    n: int = 241,
) -> WheelProfile:
    """Flangeless conical wheel: ``height = -conicity * s``.

    Parameters
    ----------
    conicity : float
        Cone slope ``lambda`` [-]; the radius grows towards the flange side
        (negative ``s``) for positive values.
    nominal_radius : float, optional
        Tape-circle radius [m].
    width : float, optional
        Total profile width [m], from ``s = -flange_back`` to ``width - flange_back``.
    flange_back : float, optional
        Inner end of the profile [m] inside the tape circle.
    n : int, optional
        Number of samples (the profile is linear, so few are needed).

    Returns
    -------
    WheelProfile
    """
    lam = float(conicity)
    if not math.isfinite(lam):
        raise ProfileError(f"conical: conicity must be finite, got {conicity!r}")
    if not width > 0.0:
        raise ProfileError(f"conical: width must be > 0, got {width!r}")
    _check_sample_count("conical", n)
    s = np.linspace(-flange_back, width - flange_back, int(n))
    return WheelProfile(f"conical {lam:g}", s, -lam * s, nominal_radius, flange_back)


# ---------------------------------------------------------------------------
# 60E1 (UIC60) rail head, EN 13674-1
# ---------------------------------------------------------------------------

_R_CROWN_MM = 300.0
_R_SIDE_MM = 80.0
_R_CORNER_MM = 13.0
_FLANK_INCLINATION = 1.0 / 20.0  # head side inclined 1:20 to the vertical, widening downwards

# Fitted to the Manchester benchmark UIC60 (MBench_UIC60_v3.prr, un-canted by atan(1/40) about its
# origin) because the standard's drawing dimensions were not available here: least-squares orthogonal
# distance of the file's head points (depth < 19 mm, both sides folded) to the tangent-arc chain gave
# |u| = 10.50058 mm for the end of the R300 crown and |u| = 25.98791 mm for the end of the R80 arc
# (max residual 9e-5 mm).  The derived R13 / 1:20-flank tangency is at |u| = 35.99998 mm, depth
# 14.2596 mm, i.e. the 72 mm head width is reached exactly at the tangent point.
_U_CROWN_END_MM = 10.50058
_U_SIDE_END_MM = 25.98791


class _HeadGeometry(NamedTuple):
    c_side: tuple[float, float]  # centre of the R80 arc (right half) [mm]
    c_corner: tuple[float, float]  # centre of the R13 arc (right half) [mm]
    u_corner_end: float  # |u| where R13 meets the flank [mm]
    z_corner_end: float  # height there [mm]


def _head_geometry() -> _HeadGeometry:
    """Tangent-arc chain of the right half of the 60E1 head (mm, z up, top at 0)."""
    th1 = math.asin(_U_CROWN_END_MM / _R_CROWN_MM)
    c1 = (0.0, -_R_CROWN_MM)
    d12 = _R_CROWN_MM - _R_SIDE_MM
    c2 = (c1[0] + d12 * math.sin(th1), c1[1] + d12 * math.cos(th1))
    th2 = math.asin((_U_SIDE_END_MM - c2[0]) / _R_SIDE_MM)
    d23 = _R_SIDE_MM - _R_CORNER_MM
    c3 = (c2[0] + d23 * math.sin(th2), c2[1] + d23 * math.cos(th2))
    # The flank direction (inclination, -1) has outward normal (1, inclination): angle from vertical.
    th3 = math.atan2(1.0, _FLANK_INCLINATION)
    return _HeadGeometry(c2, c3, c3[0] + _R_CORNER_MM * math.sin(th3), c3[1] + _R_CORNER_MM * math.cos(th3))


def _head_height_mm(u_mm: np.ndarray, geo: _HeadGeometry) -> np.ndarray:
    a = np.abs(u_mm)
    (c2u, c2z), (c3u, c3z) = geo.c_side, geo.c_corner
    z = np.empty_like(a)
    crown = a <= _U_CROWN_END_MM
    side = ~crown & (a <= _U_SIDE_END_MM)
    corner = ~crown & ~side & (a <= geo.u_corner_end)
    flank = ~(crown | side | corner)
    z[crown] = -_R_CROWN_MM + np.sqrt(_R_CROWN_MM**2 - a[crown] ** 2)
    z[side] = c2z + np.sqrt(_R_SIDE_MM**2 - (a[side] - c2u) ** 2)
    z[corner] = c3z + np.sqrt(np.clip(_R_CORNER_MM**2 - (a[corner] - c3u) ** 2, 0.0, None))
    z[flank] = geo.z_corner_end - (a[flank] - geo.u_corner_end) / _FLANK_INCLINATION
    return z


def rail_60e1(spacing: float = 5e-5, depth: float = 0.020, name: str = "60E1") -> RailProfile:
    """60E1 (UIC60) rail head, EN 13674-1, uncanted.

    R300 crown, R80 arcs, R13 gauge/field corners and 1:20 head flanks,
    symmetric about ``u = 0``, every arc tangent to the next and the R13 arc
    tangent to the flank; the head is 72 mm wide where R13 meets the flank
    (|u| = 36.0 mm, 14.26 mm below the top).

    Parameters
    ----------
    spacing : float, optional
        Sample spacing along the profile (arc length) [m], default 0.05 mm;
        the lateral spacing is at most this and much finer on the steep
        corners and flanks.
    depth : float, optional
        Depth [m] below the top at which the flanks are cut (default 20 mm;
        wheel/rail contact never reaches below ~15 mm).  Must exceed the
        14.26 mm depth of the corner/flank tangency.
    name : str, optional
        Profile label.

    Returns
    -------
    RailProfile
        Samples from ``u = -u_end`` to ``+u_end`` (u_end = 36.29 mm for the
        default depth).

    Notes
    -----
    The 1:20 flank widens downwards, so the head stays a single-valued,
    strictly increasing-``u`` graph down to ``depth`` (flank slope
    ``d height / d u = -20`` on the field side, ``+20`` on the gauge side).
    Below the head (fillets to the under-head slopes, web) the profile would be
    multi-valued in ``u``; that part is not represented.  The extents of the
    R300 and R80 arcs are constants fitted to the Manchester benchmark
    UIC60 file (see ``_U_CROWN_END_MM``, ``_U_SIDE_END_MM``).
    """
    geo = _head_geometry()
    depth_mm = float(depth) * 1e3
    if not depth_mm > -geo.z_corner_end:
        raise ProfileError(f"rail_60e1: depth must exceed {-geo.z_corner_end / 1e3:.5f} m, got {depth!r}")
    if not spacing > 0.0:
        raise ProfileError(f"rail_60e1: spacing must be > 0, got {spacing!r}")
    if not depth_mm < 100.0:
        raise ProfileError(f"rail_60e1: depth must be below 0.1 m (the head only), got {depth!r}")
    # the arc length of a head cut at most 0.1 m deep is below 0.3 m
    _check_sample_count("rail_60e1", 0.3 / spacing, advice="use a larger spacing")
    u_end = geo.u_corner_end + (depth_mm + geo.z_corner_end) * _FLANK_INCLINATION
    # Equal arc-length steps (not equal u steps): the R13 corners and the flanks are steep, and equal
    # u steps would leave ~1 mm chords there.  u(arc length) comes from a 1 um auxiliary grid.
    fine_u = np.linspace(-u_end, u_end, int(math.ceil(2.0 * u_end / 1e-3)) + 1)
    fine_z = _head_height_mm(fine_u, geo)
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(fine_u), np.diff(fine_z)))))
    n = max(_MIN_POINTS, int(math.ceil(arc[-1] / (spacing * 1e3))) + 1)
    n += 1 - n % 2  # odd, so that the crown point u = 0 is a sample
    u_mm = np.interp(np.linspace(0.0, arc[-1], n), arc, fine_u)
    u_mm = 0.5 * (u_mm - u_mm[::-1])  # exactly symmetric, crown point u = 0 kept for odd n
    z_mm = _head_height_mm(u_mm, geo)
    return RailProfile(name, u_mm * 1e-3, z_mm * 1e-3)


def uic60(spacing: float = 5e-5, depth: float = 0.020, name: str = "UIC60") -> RailProfile:
    """UIC60 rail head: alias of :func:`rail_60e1` (same geometry, label ``'UIC60'``)."""
    return rail_60e1(spacing=spacing, depth=depth, name=name)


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
        if not abs(a2) < 0.2:
            return math.nan
        a0, f0, a1 = a1, f1, a2
        f1 = _midpoint_slope(u, h, a1)
        if abs(a1 - a0) < 1e-9:
            return float(a1)
    return math.nan


_DECLARED = re.compile(r"^\s*(?:cant|inclination)\s*[:=]?\s*([-+0-9./:]+|none)\s*$", re.IGNORECASE)


def _parse_declared(where: str, lineno: int | None, text: str) -> float:
    """A declared rail inclination (``1/40``, ``1:40``, ``0.025``, ``40``, ``0``, ``none``) [-]."""
    t = text.strip().lower().replace(":", "/")
    at = f"{where}: line {lineno}" if lineno else where
    try:
        if t == "none":
            value = 0.0
        elif "/" in t:
            num, den = t.split("/", 1)
            value = float(num) / float(den)
        else:
            value = float(t)
    except (ValueError, ZeroDivisionError):
        raise ProfileError(f"{at}: declared inclination {text!r}: expected e.g. 1/40, 0.025 or 0") from None
    if value > 1:  # "40" means 1:40
        value = 1.0 / value
    if not (math.isfinite(value) and 0 <= value < 0.2):
        raise ProfileError(f"{at}: declared inclination {text!r}: expected a small slope such as 1/40, or 0")
    return value


def _declared_in_comments(where: str, lines: list[str]) -> float | None:
    """The inclination declared on a comment line (``# cant 1/40``, ``! inclination = 1/40``), or None."""
    for lineno, raw in enumerate(lines, start=1):
        stripped = raw.strip()
        if stripped[:1] not in ("#", "!"):
            continue
        m = _DECLARED.match(stripped.lstrip("#!"))
        if m:
            return _parse_declared(where, lineno, m.group(1))
    return None


# ---------------------------------------------------------------------------
# File readers
# ---------------------------------------------------------------------------

_UNIT_FACTORS = {"mm": 1e-3, "m": 1.0}  # metres per file unit
_SPLIT = re.compile(r"[,\s]+")
_COMMENT = re.compile(r"[#!]")
_DECIMAL_COMMA = re.compile(r"\d,\d")
# Bytes that never occur in a text file (tab, line feed, vertical tab, form feed and return do).
_CONTROL_BYTES = bytes([*range(0, 9), *range(14, 32), 127])
# Suffixes that make a profile name a file path even when the file does not exist.
_PROFILE_SUFFIXES = (".prw", ".prr", ".txt", ".dat", ".csv", ".prf", ".whe", ".rai")

#: Plausible lateral extent of a profile [m]: a wheel tread profile spans about 0.1-0.2 m, a rail
#: head 0.07-0.1 m.  Outside these bounds the file's length unit is wrong (mm read as m, or m as mm).
MIN_LATERAL_EXTENT = 5e-3
MAX_LATERAL_EXTENT = 0.5
#: Largest height range of a profile [m] (a flange is about 30 mm high, a rail head some 40 mm deep).
MAX_HEIGHT_EXTENT = 0.2

# Shape: the width of the top of the graph 5 mm below its highest point is 63 mm for a rail head
# (60E1 and the benchmark UIC60, canted or not) and 20.5 mm for the S1002 flange (and every
# flanged cone), so 35 mm tells a head from a flange.
_SHAPE_DEPTH = 5e-3
_HEAD_MIN_WIDTH = 35e-3
# Smoothness: the total turning of the profile's direction along 1 mm chords is 3.0 rad for the
# rail files and generators and 3.6-4.0 rad for the S1002 wheels; noise of 0.05 mm (or steps of
# 0.1 mm and more) gives 10 rad and more.  A turn of more than 2 rad (115 degrees) between two
# chords is a spike, not a corner of a real profile.
_TURNING_STEP = 1e-3
_MAX_TURNING = 10.0
_MAX_CHORD_TURN = 2.0


def _unit_factor(where: str, units: str) -> float:
    try:
        return _UNIT_FACTORS[units]
    except KeyError:
        raise ProfileError(f"{where}: units must be 'mm' or 'm', got {units!r}") from None


def _show(text: str, limit: int = 40) -> str:
    """``repr`` of a (stripped) file line for a message, cut to ``limit`` characters."""
    text = text.strip()
    return repr(text if len(text) <= limit else text[:limit] + "...")


def _exists(path: Path) -> bool:
    """``path.exists()``, False for names the operating system cannot look up (NUL bytes, too long)."""
    try:
        return path.exists()
    except (OSError, ValueError):
        return False


def _read_lines(path: Path) -> list[str]:
    """The text lines of a profile file.

    Parameters
    ----------
    path : Path
        The profile file.

    Returns
    -------
    list of str
        The lines, without line ends (UTF-8; a byte-order mark is dropped and
        undecodable bytes are replaced).

    Raises
    ------
    ProfileError
        For a missing file, a directory or other non-regular file, an unreadable
        file, an empty file, a file larger than :data:`MAX_FILE_BYTES` or of
        more than twice :data:`MAX_PROFILE_POINTS` lines, or a binary
        (non-text) file.
    """
    where = str(path)
    try:
        is_dir, exists, is_file = path.is_dir(), path.exists(), path.is_file()
    except (OSError, ValueError) as exc:
        raise ProfileError(f"{where}: not a usable file name ({exc})") from None
    if is_dir:
        raise ProfileError(f"{where}: is a directory, not a profile file")
    if not exists:
        raise ProfileError(f"{where}: no such file")
    if not is_file:
        raise ProfileError(f"{where}: not a regular file (a device or pipe?); give a profile text file")
    try:
        size = path.stat().st_size
        if size <= MAX_FILE_BYTES:
            with path.open("rb") as fh:
                data = fh.read(size + 1)  # not read(MAX_FILE_BYTES): that would allocate the whole budget
    except OSError as exc:
        raise ProfileError(f"{where}: cannot read the profile file ({exc.strerror or exc})") from None
    if size > MAX_FILE_BYTES or len(data) > MAX_FILE_BYTES:
        raise ProfileError(
            f"{where}: larger than {MAX_FILE_BYTES // 1024**2} MiB, too large for a profile file"
            " (a measured profile has a few thousand points, some 100 kB): thin it out"
        )
    if not data.strip():
        raise ProfileError(f"{where}: the file is empty; a profile file lists one point 'y z' per line")
    n_control = len(data) - len(data.translate(None, _CONTROL_BYTES))
    text = data.decode("utf-8-sig", errors="replace")
    if b"\0" in data or n_control > 0.01 * len(data) or text.count("\ufffd") > 0.05 * len(text):
        raise ProfileError(
            f"{where}: not a text file (binary data, or UTF-16); a profile file is plain text with one point per line"
        )
    lines = text.splitlines()
    if len(lines) > 2 * MAX_PROFILE_POINTS:  # refused at once, however many of them are comments
        raise ProfileError(
            f"{where}: {len(lines)} lines, too long for a profile file of at most {MAX_PROFILE_POINTS} points"
            " (a profile needs a few thousand: 0.05 mm spacing over 130 mm is 2600): thin it out"
        )
    return lines


def _parse_numbers(where: str, lineno: int, text: str, allowed: tuple[int, ...]) -> list[float]:
    """The numbers of one data line, or a one-line :class:`ProfileError` naming the line."""
    tokens = [t for t in _SPLIT.split(text.strip()) if t]
    want = " or ".join(str(k) for k in allowed)
    expected = "expected " + ("two numbers" if allowed == (2,) else f"{want} numbers")
    try:
        values: list[float] | None = [float(t) for t in tokens]
    except ValueError:
        values = None
    if values is None or len(values) not in allowed:
        got = _show(text)
        if _DECIMAL_COMMA.search(text) and "." not in text:
            raise ProfileError(
                f"{where}: line {lineno}: {got} has decimal commas; write the numbers with a decimal point"
                " (12.5, not 12,5)"
            )
        extra = "; remove the extra columns" if values is not None and len(values) > max(allowed) else ""
        raise ProfileError(f"{where}: line {lineno}: {expected}, got {got}{extra}")
    if not all(math.isfinite(v) for v in values):
        raise ProfileError(f"{where}: line {lineno}: non-finite value in {_show(text)}")
    return values


def _too_many_points(where: str, lineno: int) -> ProfileError:
    return ProfileError(
        f"{where}: line {lineno}: more than {MAX_PROFILE_POINTS} points; a profile needs a few thousand"
        " (0.05 mm spacing over 130 mm is 2600): thin it out"
    )


def _check_magnitudes(where: str, x: np.ndarray, h: np.ndarray, lines: np.ndarray, units_note: str) -> None:
    """Refuse non-finite, stray or implausibly scaled points (coordinates in m, before any arithmetic).

    ``units_note`` says how the file's length unit was read and how to change it.
    """
    finite = np.isfinite(x) & np.isfinite(h)
    if not finite.all():
        j = int(np.argmin(finite))
        raise ProfileError(
            f"{where}: line {lines[j]}: the point is not finite after the header's shift and unit factor"
            f" ({units_note}); check shift.y, shift.z and units.len.f"
        )
    far = (np.abs(x) > MAX_COORDINATE) | (np.abs(h) > MAX_COORDINATE)
    if far.any() and far.mean() < 0.1:  # a few stray values among plausible ones
        j = int(np.argmax(far))
        raise ProfileError(
            f"{where}: line {lines[j]}: the point ({x[j]:.6g} m, {h[j]:.6g} m) lies more than {MAX_COORDINATE:g} m"
            " from the origin, far outside a wheel or rail profile: correct or remove it"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        width = float(np.max(x) - np.min(x))
        depth = float(np.max(h) - np.min(h))
    if width > MAX_LATERAL_EXTENT or depth > MAX_HEIGHT_EXTENT:
        raise ProfileError(
            f"{where}: the profile spans {width:.4g} m laterally and {depth:.4g} m in height, but a wheel profile"
            " spans about 0.1-0.2 m and a rail head 0.07-0.1 m: millimetres read as metres?"
            f" ({units_note})"
        )
    if width < MIN_LATERAL_EXTENT:
        raise ProfileError(
            f"{where}: the profile spans only {width * 1e3:.4g} mm laterally, but a wheel profile spans about"
            f" 100-200 mm and a rail head 70-100 mm: metres read as millimetres? ({units_note})"
        )
    if far.any():
        j = int(np.argmax(far))
        raise ProfileError(
            f"{where}: line {lines[j]}: the point ({x[j]:.6g} m, {h[j]:.6g} m) lies more than {MAX_COORDINATE:g} m"
            " from the origin: measure the profile from the tape circle (wheel) or the rail-head centre line (rail)"
        )


def _top_width(x: np.ndarray, h: np.ndarray, depth: float) -> tuple[float, float] | None:
    """Position of the highest point and width of the graph ``depth`` below it [m].

    The width is measured between the last point below ``max(h) - depth``
    before the highest point and the first one after it; None when the graph
    does not fall by ``depth`` on both sides of its highest point.
    """
    i = int(np.argmax(h))
    below = h < h[i] - depth
    left = np.flatnonzero(below[:i])
    right = np.flatnonzero(below[i + 1 :])
    if left.size == 0 or right.size == 0:
        return None
    return float(x[i]), float(x[i + 1 + right[0]] - x[left[-1]])


def _check_smooth(where: str, x: np.ndarray, h: np.ndarray, lines: np.ndarray) -> None:
    """Refuse a noisy, stepped or spiked profile (see ``_MAX_TURNING``)."""
    arc = np.concatenate(([0.0], np.cumsum(np.hypot(np.diff(x), np.diff(h)))))
    step = max(_TURNING_STEP, float(arc[-1]) / MAX_PROFILE_POINTS)  # bounded work for any file
    n = int(arc[-1] / step) + 1
    if n < 3:
        return
    at = np.linspace(0.0, float(arc[-1]), n)
    xc, hc = np.interp(at, arc, x), np.interp(at, arc, h)
    # x increases, so every chord direction lies in [-pi/2, pi/2] and the turns need no wrapping
    turn = np.abs(np.diff(np.arctan2(np.diff(hc), np.diff(xc))))
    total = float(turn.sum())
    spikes = np.flatnonzero(turn > _MAX_CHORD_TURN)
    if 0 < spikes.size <= 2 and total - float(turn[spikes].sum()) <= _MAX_TURNING:  # a smooth profile but for one spike
        k = int(spikes[0])
        j = min(int(np.searchsorted(arc, at[k + 1])), x.size - 1)
        raise ProfileError(
            f"{where}: line {lines[j]}: the profile turns back by {math.degrees(turn[k]):.0f} degrees at"
            f" {xc[k + 1] * 1e3:.6g} mm: a spike or a misplaced point; correct or remove it"
        )
    if total > _MAX_TURNING or spikes.size > 0:
        raise ProfileError(
            f"{where}: the profile is rough: its direction turns by {total:.3g} rad in total along 1 mm chords"
            + (f" with {spikes.size} reversals" if spikes.size else "")
            + ", where a smooth wheel or rail profile turns by 3-5 rad (noise or steps of 0.05 mm or more?);"
            " smooth the profile before use"
        )


def _check_shape(where: str, kind: str, x: np.ndarray, h: np.ndarray, lines: np.ndarray) -> None:
    """Refuse a rough profile, a wheel given as a rail (and the reverse), an upside-down or mirrored one.

    ``x`` increasing, ``h`` the package's height (rail: z up; wheel: radius
    increment, largest on the flange).  A rail head is broad: 5 mm below its
    top it is more than 35 mm wide; a flange is narrow (S1002: 20.5 mm).
    Shapes that are neither (a flangeless cone, a synthetic curve) pass.
    """
    _check_smooth(where, x, h, lines)
    up, down = _top_width(x, h, _SHAPE_DEPTH), _top_width(x, -h, _SHAPE_DEPTH)
    head_up = up is not None and up[1] >= _HEAD_MIN_WIDTH
    head_down = down is not None and down[1] >= _HEAD_MIN_WIDTH
    flange_up = up is not None and up[1] < _HEAD_MIN_WIDTH
    flange_down = down is not None and down[1] < _HEAD_MIN_WIDTH
    if kind == "rail":
        if head_up:
            return
        if head_down:
            raise ProfileError(
                f"{where}: the rail head points down (heights negated?): a rail's height is z up, highest on"
                " the crown (SIMPACK files: z down, mirror.z = 0); fix the sign of the heights"
            )
        if flange_up or flange_down:
            width = (up or down)[1] * 1e3  # type: ignore[index]
            raise ProfileError(
                f"{where}: this looks like a wheel profile, given as the rail (a flange {width:.0f} mm wide 5 mm"
                " below its tip, where a rail head is about 60 mm wide); give it as the wheel"
            )
        return
    if head_up or head_down:
        width = (up if head_up else down)[1] * 1e3  # type: ignore[index]
        raise ProfileError(
            f"{where}: this looks like a rail profile, given as the wheel (a head {width:.0f} mm wide 5 mm below"
            " its top, where a wheel flange is about 20 mm wide); give it as the rail"
        )
    if flange_down and not flange_up:
        raise ProfileError(
            f"{where}: the wheel's flange points the wrong way (heights negated?): a wheel's height is its radius"
            " increment, largest on the flange (SIMPACK files: z down, mirror.z = 0); fix the sign of the heights"
        )
    if flange_up and up[0] > 0.5 * (x[0] + x[-1]):  # type: ignore[index]
        raise ProfileError(
            f"{where}: the wheel's flange is on the field side (at the end of increasing lateral position):"
            " the lateral axis must point away from the flange; mirror it (mirror=True, SIMPACK mirror.y)"
        )


def _build_profile(
    where: str,
    kind: str,
    x: np.ndarray,
    h: np.ndarray,
    lines: np.ndarray,
    *,
    name: str,
    nominal_radius: float,
    flange_back: float | None,
    units_note: str,
    inclination: float | None = None,
) -> WheelProfile | RailProfile:
    """Check, order, de-duplicate, re-reference and wrap points already in the package conventions (m).

    ``units_note`` says how the file's length unit was read and how to change
    it (for the messages on implausible extents); ``inclination`` is a rail's
    declared own inclination.
    """
    _check_magnitudes(where, x, h, lines, units_note)
    if x[-1] < x[0]:
        x, h, lines = x[::-1], h[::-1], lines[::-1]
    same = np.diff(x) == 0.0
    step = same & (np.abs(np.diff(h)) > 1e-9)
    if np.any(step):
        j = int(np.argmax(step)) + 1
        (la, ha), (lb, hb) = sorted([(lines[j - 1], h[j - 1]), (lines[j], h[j])])
        raise ProfileError(
            f"{where}: lines {la} and {lb} give two heights ({ha * 1e3:.6g} and {hb * 1e3:.6g} mm) at the same"
            f" lateral position {x[j] * 1e3:.6g} mm; the profile must be a single-valued graph: remove one of them"
        )
    keep = np.concatenate(([True], ~same))  # drop exact duplicate points (keep the first)
    x, h, lines = x[keep], h[keep], lines[keep]
    if x.size < _MIN_POINTS:
        raise ProfileError(f"{where}: needs at least {_MIN_POINTS} distinct lateral positions, got {x.size}")
    dx = np.diff(x)
    if np.any(dx <= 0.0):
        j = int(np.argmax(dx <= 0.0)) + 1
        raise ProfileError(
            f"{where}: line {lines[j]}: lateral coordinate not monotonic ({x[j]:.9g} m after {x[j - 1]:.9g} m);"
            " the profile must be a single-valued graph"
        )
    _check_shape(where, kind, x, h, lines)
    if kind == "rail":
        return RailProfile(name, x, h, inclination)
    if flange_back is not None:
        fb = float(flange_back)
        if not (math.isfinite(fb) and 0.0 <= fb <= MAX_LATERAL_EXTENT):
            raise ProfileError(f"{where}: flange_back must lie in [0, {MAX_LATERAL_EXTENT:g}] m, got {flange_back!r}")
        x = x - x[0] - fb
    if not x[0] <= 0.0 <= x[-1]:
        raise ProfileError(
            f"{where}: tape circle s = 0 outside the wheel profile (s from {x[0]:.6g} to {x[-1]:.6g} m):"
            " measure the lateral coordinate from the tape circle (read_yz(flange_back=...) places it)"
        )
    h = h - float(PchipInterpolator(x, h)(0.0))
    fb = -float(x[0]) if flange_back is None else float(flange_back)
    return WheelProfile(name, x, h, nominal_radius, fb)


def _check_kind(where: str, kind: str) -> None:
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"{where}: kind must be 'wheel' or 'rail', got {kind!r}")


def read_yz(
    path: str | Path,
    *,
    kind: Kind = "wheel",
    units: Literal["mm", "m"] = "mm",
    z: Literal["up", "down"] = "up",
    name: str | None = None,
    mirror: bool = False,
    nominal_radius: float = 0.46,
    flange_back: float | None = None,
) -> WheelProfile | RailProfile:
    """Read a two-column ``lateral, height`` text profile.

    Parameters
    ----------
    path : str or Path
        Text file with two numbers per line, separated by whitespace and/or a
        comma; everything after ``#`` or ``!`` is a comment; blank lines are
        ignored.  A rail's comment line ``# cant 1/40`` (or ``# inclination =
        1/40``, ``# cant 0``) declares its own inclination.
    kind : {"wheel", "rail"}
        Profile type to return.
    units : {"mm", "m"}
        Length unit of both columns.
    z : {"up", "down"}
        Orientation of the second column relative to the package's ``height``:
        ``"up"`` means it already is ``height`` (rail: z up; wheel: radius
        increment, i.e. the profile drawn flange up), ``"down"`` means
        ``height = -column``.
    name : str, optional
        Profile label (default: the file stem).
    mirror : bool
        Negate the lateral column (for a left-hand profile, or a file whose
        lateral axis points towards the track centre).
    nominal_radius : float
        Wheels only: tape-circle radius [m].
    flange_back : float, optional
        Wheels only: if given [m], ``s`` is shifted so that the innermost point
        is at ``s = -flange_back`` (tape circle at ``s = 0``).  Otherwise the
        file's lateral origin is taken as the tape circle and ``flange_back``
        becomes ``-s[0]``.

    Returns
    -------
    WheelProfile or RailProfile
        Points ordered to increasing abscissa (reversed when decreasing), exact
        duplicate points dropped; wheels shifted so ``height(0) = 0``.
        Rail heights are taken as given.

    Raises
    ------
    ProfileError
        A :class:`~railsim.errors.InputError` (a ``ValueError``) with one line
        naming the file (and line number) and what to do, e.g.
        ``"prof.txt: line 12: expected two numbers, got 'abc'"``; see Notes.

    Notes
    -----
    The points are checked before they are used: finite, at most
    :data:`MAX_PROFILE_POINTS`, within :data:`MAX_COORDINATE` of the origin,
    spanning :data:`MIN_LATERAL_EXTENT` to :data:`MAX_LATERAL_EXTENT`
    laterally (else the length unit is wrong) and at most
    :data:`MAX_HEIGHT_EXTENT` in height, a single-valued graph, smooth (no
    noise, steps or spikes), and of the requested kind: a rail head is broad
    and points up, a wheel has a narrow flange at negative ``s`` pointing up
    (radius increment).
    """
    p = Path(path)
    where = str(p)
    _check_kind(where, kind)
    _unit_factor(where, units)
    if z not in ("up", "down"):
        raise ProfileError(f"{where}: z must be 'up' or 'down', got {z!r}")
    return _parse_yz(
        where,
        _read_lines(p),
        kind=kind,
        units=units,
        z=z,
        name=name or p.stem,
        mirror=mirror,
        nominal_radius=nominal_radius,
        flange_back=flange_back,
    )


def _parse_yz(
    where: str,
    lines: list[str],
    *,
    kind: str,
    units: str,
    z: str,
    name: str,
    mirror: bool,
    nominal_radius: float,
    flange_back: float | None,
) -> WheelProfile | RailProfile:
    """:func:`read_yz` on the lines of the file ``where``."""
    factor = _unit_factor(where, units)
    n_data = sum(1 for raw in lines if raw.strip()[:1] not in ("", "#", "!"))  # cheap: before parsing
    if n_data > MAX_PROFILE_POINTS:
        raise ProfileError(
            f"{where}: {n_data} data lines, more than the limit of {MAX_PROFILE_POINTS} points; a profile needs"
            " a few thousand (0.05 mm spacing over 130 mm is 2600): thin it out"
        )
    rows: list[list[float]] = []
    linenos: list[int] = []
    for lineno, raw in enumerate(lines, start=1):
        text = _COMMENT.split(raw, maxsplit=1)[0]
        if not text.strip():
            continue
        if text.strip().lower() in ("point.begin", "header.begin", "spline.begin"):
            raise ProfileError(
                f"{where}: line {lineno}: {_show(text)} is SIMPACK syntax; name a SIMPACK profile .prw (wheel)"
                " or .prr (rail)"
            )
        rows.append(_parse_numbers(where, lineno, text, (2,)))
        linenos.append(lineno)
        if len(rows) > MAX_PROFILE_POINTS:
            raise _too_many_points(where, lineno)
    if len(rows) < _MIN_POINTS:
        raise ProfileError(f"{where}: needs at least {_MIN_POINTS} data lines, found {len(rows)}")
    data = np.asarray(rows) * factor  # factor <= 1: no overflow
    x = -data[:, 0] if mirror else data[:, 0]
    h = data[:, 1] if z == "up" else -data[:, 1]
    return _build_profile(
        where,
        kind,
        x,
        h,
        np.asarray(linenos),
        name=name,
        nominal_radius=nominal_radius,
        flange_back=flange_back,
        units_note=f"read in {units}; read_yz(units=...) sets the unit, the command line reads mm",
        inclination=_declared_in_comments(where, lines) if kind == "rail" else None,
    )


_KEY_VALUE = re.compile(r"^\s*([A-Za-z][\w.]*)\s*=\s*(.*?)\s*$")
_BLOCK = re.compile(r"^[a-z][\w.]*\.(begin|end)$")
#: SIMPACK headers are some 40 lines; a ``point.begin`` this early marks a SIMPACK file of any name.
_SIMPACK_SNIFF_LINES = 500
#: Non-point lines allowed in a SIMPACK file (header keys, block lines) when counting its points.
_SIMPACK_HEADER_LINES = 200


def _has_point_list(lines: list[str]) -> bool:
    """Whether a ``point.begin`` line opens a SIMPACK point list within the first lines of a file."""
    return any(raw.split("!", 1)[0].strip().lower() == "point.begin" for raw in lines[:_SIMPACK_SNIFF_LINES])


def read_simpack(
    path: str | Path,
    *,
    kind: Kind | None = None,
    units: Literal["mm", "m"] | None = None,
    name: str | None = None,
    mirror: bool = False,
    nominal_radius: float = 0.46,
    flange_back: float | None = None,
) -> WheelProfile | RailProfile:
    """Read a SIMPACK ``.prw`` (wheel) / ``.prr`` (rail) profile file.

    Honoured header keys: ``header.begin`` block ``type`` (0 = rail,
    1 = wheel); ``spline.begin`` block ``units.len.f`` (file length units per
    metre, 1000 for mm; default 1), ``shift.y`` / ``shift.z`` (added to the raw
    points, in file units), ``mirror.y`` (y -> -y), ``mirror.z`` (z -> -z),
    ``inversion`` (reverse the point order).  ``approx.smooth`` and
    ``point.dist.min`` are ignored (no smoothing or thinning is applied); a
    non-zero ``rotate`` or an active ``bound.*`` window (min < max) raises,
    since their semantics are not reproduced here.  Points are the
    ``point.begin`` ... ``point.end`` rows ``y z [weight]`` (exactly one such
    list, closed by ``point.end``); ``!`` starts a comment (a commented-out
    point is skipped).

    SIMPACK's profile z axis points down.  For a rail ``height = -z``; a wheel
    touches the rail at its lowest point, so its radius increment is the
    downward coordinate: ``height = +z``.  ``y`` is used as the package's
    lateral coordinate (positive towards the field side after the header
    transforms, as verified for the Manchester benchmark files).

    Parameters
    ----------
    path : str or Path
        The SIMPACK profile file.
    kind : {"wheel", "rail"}, optional
        Expected type; default from the header ``type`` (or the extension).  A
        mismatch with the header, or with the shape of the points, raises.
    units : {"mm", "m"}, optional
        Override of ``units.len.f``.
    name, mirror, nominal_radius, flange_back
        As in :func:`read_yz` (``name`` defaults to the file stem; ``mirror``
        negates y after the header transforms).

    Returns
    -------
    WheelProfile or RailProfile

    Raises
    ------
    ProfileError
        One line naming the file and, for data errors, the line number; see
        Notes.

    Notes
    -----
    The points are checked before they are used: finite, at most
    :data:`MAX_PROFILE_POINTS`, within :data:`MAX_COORDINATE` of the origin,
    spanning :data:`MIN_LATERAL_EXTENT` to :data:`MAX_LATERAL_EXTENT`
    laterally (else the length unit is wrong) and at most
    :data:`MAX_HEIGHT_EXTENT` in height, a single-valued graph, smooth (no
    noise, steps or spikes), and of the requested kind: a rail head is broad
    and points up, a wheel has a narrow flange at negative ``s`` pointing up
    (radius increment).
    """
    p = Path(path)
    return _parse_simpack(
        str(p),
        _read_lines(p),
        suffix=p.suffix.lower(),
        kind=kind,
        units=units,
        name=name or p.stem,
        mirror=mirror,
        nominal_radius=nominal_radius,
        flange_back=flange_back,
    )


def _parse_simpack(
    where: str,
    lines: list[str],
    *,
    suffix: str,
    kind: str | None,
    units: str | None,
    name: str,
    mirror: bool,
    nominal_radius: float,
    flange_back: float | None,
) -> WheelProfile | RailProfile:
    """:func:`read_simpack` on the lines of the file ``where`` (``suffix`` its lower-case extension)."""
    n_data = sum(1 for raw in lines if raw.strip()[:1] not in ("", "!"))  # cheap: before parsing
    if n_data > MAX_PROFILE_POINTS + _SIMPACK_HEADER_LINES:
        raise ProfileError(
            f"{where}: {n_data} lines of data, more than the limit of {MAX_PROFILE_POINTS} points; a profile needs"
            " a few thousand (0.05 mm spacing over 130 mm is 2600): thin it out"
        )
    header: dict[str, str] = {}
    rows: list[list[float]] = []
    linenos: list[int] = []
    begin: int | None = None  # line of point.begin
    end: int | None = None  # line of point.end
    for lineno, raw in enumerate(lines, start=1):
        text = raw.split("!", 1)[0].strip()
        if not text:
            continue
        low = text.lower()
        if low == "point.begin":
            if begin is not None:
                raise ProfileError(
                    f"{where}: line {lineno}: a second point.begin (the first is on line {begin});"
                    " a profile file has one point list"
                )
            begin = lineno
            continue
        if low == "point.end":
            if begin is None or end is not None:
                raise ProfileError(f"{where}: line {lineno}: point.end without a point.begin before it")
            end = lineno
            continue
        if begin is not None and end is None:
            if _KEY_VALUE.match(text) or _BLOCK.match(low):
                last = linenos[-1] if linenos else begin
                raise ProfileError(
                    f"{where}: line {lineno}: {_show(text)} inside the point list: point.end is missing"
                    f" after the last point (line {last}); add a point.end line there"
                )
            rows.append(_parse_numbers(where, lineno, text, (2, 3))[:2])
            linenos.append(lineno)
            if len(rows) > MAX_PROFILE_POINTS:
                raise _too_many_points(where, lineno)
            continue
        m = _KEY_VALUE.match(text)
        if m:
            header.setdefault(m.group(1).lower(), m.group(2).strip().strip("'\""))
    if begin is None:
        raise ProfileError(
            f"{where}: no point.begin ... point.end block; a SIMPACK profile (.prw wheel, .prr rail) lists its"
            " points between point.begin and point.end lines"
        )
    if end is None:
        raise ProfileError(
            f"{where}: the point list of line {begin} has no point.end: the file ends inside it (truncated?);"
            " end the list with a point.end line"
        )
    if len(rows) < _MIN_POINTS:
        raise ProfileError(f"{where}: needs at least {_MIN_POINTS} points, found {len(rows)}")

    def num(key: str, default: float) -> float:
        if key not in header:
            return default
        try:
            value = float(header[key])
        except ValueError:
            value = math.nan
        if not math.isfinite(value):
            raise ProfileError(f"{where}: header {key} = {_show(header[key])} is not a finite number")
        return value

    ftype = header.get("type")
    file_kind = {"0": "rail", "1": "wheel"}.get(ftype or "")
    if file_kind is None:
        file_kind = {".prr": "rail", ".prw": "wheel"}.get(suffix)
    if kind is None:
        if file_kind is None:
            raise ProfileError(f"{where}: cannot tell wheel from rail (header type {ftype!r}); pass kind")
        kind = file_kind
    _check_kind(where, str(kind))
    if file_kind is not None and ftype in ("0", "1") and kind != file_kind:
        raise ProfileError(
            f"{where}: file is a {file_kind} profile (header type = {ftype}), given as the {kind}:"
            f" give it as the {file_kind}"
        )
    if num("rotate", 0.0) != 0.0:
        raise ProfileError(f"{where}: header rotate = {header['rotate']} is not supported")
    for ax in ("y", "z"):
        if num(f"bound.{ax}.min", 1.0) < num(f"bound.{ax}.max", 0.0):
            raise ProfileError(f"{where}: active bound.{ax}.min/max window is not supported")
    if units is not None:
        factor = _unit_factor(where, units)
        units_note = f"read in {units} (units={units!r})"
    else:
        f = num("units.len.f", 1.0)
        if not f > 0.0:
            raise ProfileError(f"{where}: header units.len.f = {header['units.len.f']!r} must be > 0")
        factor = 1.0 / f
        units_note = f"header units.len.f = {f:g} file units per metre; it is 1000 for mm, 1 for m"

    data = np.asarray(rows)
    ln = np.asarray(linenos)
    with np.errstate(over="ignore", invalid="ignore"):  # a huge shift or factor: refused just below
        y = data[:, 0] + num("shift.y", 0.0)
        zz = data[:, 1] + num("shift.z", 0.0)
        if num("mirror.y", 0.0) != 0.0:
            y = -y
        if num("mirror.z", 0.0) != 0.0:
            zz = -zz
        if num("inversion", 0.0) != 0.0:
            y, zz, ln = y[::-1], zz[::-1], ln[::-1]
        y = y * factor
        zz = zz * factor
    if mirror:
        y = -y
    h = zz if kind == "wheel" else -zz
    declared = None
    if kind == "rail":
        key = next((k for k in ("inclination", "cant") if k in header), None)
        declared = _parse_declared(where, None, header[key]) if key else _declared_in_comments(where, lines)
    return _build_profile(
        where,
        str(kind),
        y,
        h,
        ln,
        name=name,
        nominal_radius=nominal_radius,
        flange_back=flange_back,
        units_note=units_note,
        inclination=declared,
    )


# ---------------------------------------------------------------------------
# Command-line names
# ---------------------------------------------------------------------------

WHEEL_NAMES = ("S1002", "conical:<lambda>", "flanged-cone:<lambda>")
"""Built-in wheel profile names accepted by :func:`load_profile`."""
RAIL_NAMES = ("60E1", "UIC60")
"""Built-in rail profile names accepted by :func:`load_profile`."""


def load_profile(spec: str, kind: Kind) -> WheelProfile | RailProfile:
    """Resolve a command-line profile name or file path.

    Parameters
    ----------
    spec : str
        ``"S1002"``, ``"conical:<lambda>"`` or ``"flanged-cone:<lambda>"``
        (wheels; the last is :func:`railsim.contact.flanged_cone.flanged_cone`,
        a conical tread with the S1002 flange, ``0 < lambda < 0.5``),
        ``"60E1"`` / ``"UIC60"`` (rails), case-insensitive; otherwise a path
        to an existing file:
        ``.prw`` / ``.prr`` files and files with a ``point.begin`` line are
        read with :func:`read_simpack`, anything else with :func:`read_yz`
        (mm, z up).
    kind : {"wheel", "rail"}
        Which profile is wanted.

    Returns
    -------
    WheelProfile or RailProfile

    Raises
    ------
    ProfileError
        For an unknown name (listing the valid ones), a name of the other kind,
        a bad ``conical`` / ``flanged-cone`` value, a missing file or a bad
        profile file (see :func:`read_yz`); a file whose shape is that of the
        other kind is refused, e.g. ``"w.txt: this looks like a wheel profile,
        given as the rail (...)"``.
    """
    _check_kind("load_profile", kind)
    key = spec.strip()
    low = key.lower()
    names = WHEEL_NAMES if kind == "wheel" else RAIL_NAMES
    if kind == "wheel":
        if low == "s1002":
            return s1002()
        if low.startswith("flanged-cone:"):
            from railsim.contact.flanged_cone import flanged_cone, parse_flanged_cone

            return flanged_cone(parse_flanged_cone(key))
        if low.startswith("conical:"):
            value = key.split(":", 1)[1]
            try:
                lam = float(value)
            except ValueError:
                raise ProfileError(
                    f"load_profile: bad conicity {value!r} in {spec!r}, expected conical:<lambda>"
                ) from None
            return conical(lam)
    else:
        if low == "60e1":
            return rail_60e1()
        if low == "uic60":
            return uic60()
    p = Path(key).expanduser()
    other_kind = "rail" if kind == "wheel" else "wheel"
    other_names = {"s1002", "conical", "flanged-cone"} if kind == "rail" else {"60e1", "uic60"}
    other = low.split(":", 1)[0] in other_names
    if _exists(p) or (not other and ("/" in key or "\\" in key or p.suffix.lower() in _PROFILE_SUFFIXES)):
        lines = _read_lines(p)  # a missing file, a directory, ...: one line naming it
        common = {"name": p.stem, "mirror": False, "nominal_radius": 0.46, "flange_back": None}
        if p.suffix.lower() in (".prw", ".prr") or _has_point_list(lines):
            return _parse_simpack(str(p), lines, suffix=p.suffix.lower(), kind=kind, units=None, **common)
        return _parse_yz(str(p), lines, kind=kind, units="mm", z="up", **common)
    hint = f" ({spec!r} is a {other_kind} profile)" if other else ""
    raise ProfileError(
        f"unknown {kind} profile {spec!r}{hint}: expected one of {', '.join(names)} or a path to a profile file"
    )
