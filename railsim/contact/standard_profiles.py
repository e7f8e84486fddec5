"""Standard wheel and rail profiles: S1002, 60E1 (UIC60) and conical wheels.

In: the sample count or spacing of a generated profile, the nominal radius
of a wheel, the conicity of a cone.
Out: a :class:`~railsim.contact.profile.WheelProfile` (:func:`s1002`, the
EN 13715 wheel from its analytic sections :data:`S1002_SECTIONS`;
:func:`conical`, a flangeless cone) or a
:class:`~railsim.contact.profile.RailProfile` (:func:`rail_60e1` and its
alias :func:`uic60`, the EN 13674-1 head, uncanted).  A conical tread with
the S1002 flange is :func:`railsim.contact.flanged_cone.flanged_cone`.

Units: the published S1002 formulas and the 60E1 radii are in millimetres
(``S``, ``F`` and ``*_MM``); the profiles they give are in metres.  A sample
count outside :data:`~railsim.contact.profile.MIN_PROFILE_POINTS` to
:data:`~railsim.contact.profile.MAX_PROFILE_POINTS`, or a bad conicity,
width, spacing or depth, raises :class:`~railsim.contact.profile.ProfileError`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from railsim.contact.profile import (
    MAX_PROFILE_POINTS,
    MIN_PROFILE_POINTS,
    ArrayLike,
    ProfileError,
    RailProfile,
    WheelProfile,
    as_output,
)

__all__ = [
    "S1002Section",
    "S1002_SECTIONS",
    "S1002_FLANGE_BACK",
    "s1002_radius_increment_mm",
    "s1002",
    "conical",
    "rail_60e1",
    "uic60",
]


def _check_sample_count(owner: str, n: float, advice: str = "use fewer samples") -> None:
    """Refuse a generated profile of fewer than 10 or more than :data:`MAX_PROFILE_POINTS` samples."""
    if not MIN_PROFILE_POINTS <= n <= MAX_PROFILE_POINTS:
        raise ProfileError(
            f"{owner}: {n:.6g} samples, expected {MIN_PROFILE_POINTS} to {MAX_PROFILE_POINTS}"
            + (f": {advice}" if n > MAX_PROFILE_POINTS else "")
        )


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
    return as_output(S, out)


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
    n = max(MIN_PROFILE_POINTS, int(math.ceil(arc[-1] / (spacing * 1e3))) + 1)
    n += 1 - n % 2  # odd, so that the crown point u = 0 is a sample
    u_mm = np.interp(np.linspace(0.0, arc[-1], n), arc, fine_u)
    u_mm = 0.5 * (u_mm - u_mm[::-1])  # exactly symmetric, crown point u = 0 kept for odd n
    z_mm = _head_height_mm(u_mm, geo)
    return RailProfile(name, u_mm * 1e-3, z_mm * 1e-3)


def uic60(spacing: float = 5e-5, depth: float = 0.020, name: str = "UIC60") -> RailProfile:
    """UIC60 rail head: alias of :func:`rail_60e1` (same geometry, label ``'UIC60'``)."""
    return rail_60e1(spacing=spacing, depth=depth, name=name)
