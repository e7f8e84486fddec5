"""Flanged cone: a conical tread of conicity lambda joined to the S1002 flange.

The paper's LMA wheel (on CHN60 rail) is not public; it is reported with a low
nominal equivalent conicity (about 0.04) and a flange that bounds the hunting
cycle.  :func:`flanged_cone` is the documented stand-in: an exactly conical
tread with the S1002 (EN 13715) flange, so that the tread conicity is a free
parameter and the flange is a real one.

Construction (``S``, ``F`` in mm as in :func:`~railsim.contact.standard_profiles.s1002_radius_increment_mm`;
``S`` from the tape circle, flange at ``S < 0``; ``F`` the radius increment)
---------------------------------------------------------------------------------------------------
S1002's flange root (section D) is a circle of radius ``R = 13`` mm about
``(S_c, F_c) = (-26.210665, 16.446)``, tangent to the straight 70° flank E at
``S_E = -38.426669071``.  The flanged cone keeps that circle and everything
outwards of it (sections D–H), lifted by a constant ``c``, and replaces the
S1002 tread (sections A–C) by the cone ``F = -lambda S``.  ``c`` is chosen so
that the cone line is tangent to the lifted circle (distance of the centre
from the line equal to ``R``)::

    c(lambda)  = R sqrt(1 + lambda^2) - F_c - lambda S_c
               = 13 sqrt(1 + lambda^2) - 16.446 + 26.210665 lambda        [mm]
    S_1(lambda) = S_c - R lambda / sqrt(1 + lambda^2)                       [mm]

so that, with ``F_S1002`` the S1002 definition::

    F(S) = -lambda S                                   S >= S_1   (tread, exact cone)
    F(S) = F_c + c - sqrt(R^2 - (S - S_c)^2)           S_E < S < S_1   (root arc, R13)
    F(S) = F_S1002(S) + c                              -70 <= S <= S_E   (flank E, flange F–H)

On ``[S_E, -35]`` the root arc *is* S1002 section D plus ``c``; between
-35 mm and ``S_1`` it is the same circle continued (S1002 has its tread
polynomial C there).  The tangency point lies at ``S_1`` from -26.21 mm
(lambda -> 0) to -32.0 mm (lambda = 0.5), so the tread is a straight cone
through the tape circle over at least ``-26.2 mm <= S <= +60 mm``, for every
admissible lambda.  The join is C1 (value and slope continuous; the slope
``dF/dS`` decreases monotonically from ``-lambda`` on the cone to
``-tan 70° = -2.7475`` on the flank, the curvature jumps from 0 to 1/13 mm),
as at S1002's own section boundaries.

Flange height (flange tip, S = -55 mm, above the tape circle; S1002: 28 mm)::

    h_f(lambda) = 28 + c(lambda) = 11.554 + 13 sqrt(1 + lambda^2) + 26.210665 lambda   [mm]

e.g. 24.82 mm (lambda = 0.01), 25.61 (0.04), 25.88 (0.05), 26.69 (0.08),
27.79 (0.12), 28.63 (0.15), 30.05 (0.2), 32.99 (0.3).  The flange shape
(thickness and angle measured from the flange tip) is exactly S1002's.
A low cone lies below S1002's curved tread near the root, so for small
lambda the flange is lowered (c < 0) and sits slightly further from the rail:
the flange clearance grows as lambda falls.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from railsim.contact.profile import MIN_PROFILE_POINTS, ArrayLike, WheelProfile, as_output
from railsim.contact.standard_profiles import S1002_FLANGE_BACK, S1002_SECTIONS, s1002_radius_increment_mm
from railsim.errors import InputError

__all__ = [
    "FLANGED_CONE_PREFIX",
    "FLANK_END_MM",
    "ROOT_CENTRE_MM",
    "ROOT_RADIUS_MM",
    "FlangedConeShape",
    "flanged_cone_shape",
    "flanged_cone_radius_increment_mm",
    "flanged_cone",
    "parse_flanged_cone",
]

#: Name prefix understood by :func:`railsim.contact.profile_io.load_profile` (``flanged-cone:<lambda>``).
FLANGED_CONE_PREFIX = "flanged-cone:"

_SECTION = {sec.name: sec for sec in S1002_SECTIONS}
#: S1002 flange-root circle (section D): centre (S, F) and radius [mm].
ROOT_CENTRE_MM = (-26.210665, 16.446)
ROOT_RADIUS_MM = 13.0
#: Lower end of S1002 section D = upper end of the straight 70° flank E [mm].
FLANK_END_MM = _SECTION["D"].lower
#: Height of the S1002 flange tip above the tape circle [mm] (section G at S = -55 mm).
S1002_FLANGE_HEIGHT_MM = 28.0
_S_MIN_MM, _S_MAX_MM = -70.0, 60.0


class FlangedConeShape(NamedTuple):
    """Derived dimensions of a flanged cone (mm, see the module docstring)."""

    conicity: float  # lambda [-]
    shift: float  # c: vertical shift of the S1002 flange [mm]
    tangent: float  # S_1: where the cone meets the R13 root arc [mm]
    flange_height: float  # flange tip above the tape circle, 28 + c [mm]


def _checked_conicity(conicity: float) -> float:
    try:
        lam = float(conicity)
    except (TypeError, ValueError):
        raise InputError(f"flanged_cone: conicity must be a number, got {conicity!r}") from None
    if not (math.isfinite(lam) and 0.0 < lam < 0.5):
        raise InputError(f"flanged_cone: conicity must be finite with 0 < lambda < 0.5, got {conicity!r}")
    return lam


def flanged_cone_shape(conicity: float) -> FlangedConeShape:
    """Flange shift, tangency point and flange height of the flanged cone of conicity ``lambda``.

    Parameters
    ----------
    conicity : float
        Tread conicity ``lambda`` [-], ``0 < lambda < 0.5``.

    Returns
    -------
    FlangedConeShape
        ``shift = 13 sqrt(1 + lambda^2) - 16.446 + 26.210665 lambda`` [mm],
        ``tangent = -26.210665 - 13 lambda / sqrt(1 + lambda^2)`` [mm],
        ``flange_height = 28 + shift`` [mm].

    Raises
    ------
    ValueError
        If ``lambda`` is not finite or outside ``(0, 0.5)``.
    """
    lam = _checked_conicity(conicity)
    sc, fc = ROOT_CENTRE_MM
    n = math.hypot(1.0, lam)
    shift = ROOT_RADIUS_MM * n - fc - lam * sc
    return FlangedConeShape(lam, shift, sc - ROOT_RADIUS_MM * lam / n, S1002_FLANGE_HEIGHT_MM + shift)


def flanged_cone_radius_increment_mm(S: ArrayLike, conicity: float) -> ArrayLike:
    """Analytic radius increment ``F(S)`` [mm] of the flanged cone.

    Parameters
    ----------
    S : float or array_like
        Lateral position [mm] from the tape circle, flange at negative S, on
        ``-70 <= S <= 60``.
    conicity : float
        Tread conicity ``lambda`` [-], ``0 < lambda < 0.5``.

    Returns
    -------
    float or numpy.ndarray
        ``-lambda S`` on the tread (``S >= S_1``), the lifted S1002 R13 root
        circle on ``S_E < S < S_1`` and ``F_S1002(S) + c`` on ``S <= S_E``
        (module docstring); 0 at S = 0.

    Raises
    ------
    ValueError
        If ``lambda`` is invalid or any ``S`` lies outside ``[-70, 60]`` mm.
    """
    shape = flanged_cone_shape(conicity)
    Sa = np.asarray(S, dtype=float)
    if np.any((Sa < _S_MIN_MM) | (Sa > _S_MAX_MM)) or not np.all(np.isfinite(Sa)):
        raise InputError("flanged_cone: S must lie in [-70, 60] mm")
    sc, fc = ROOT_CENTRE_MM
    tread = Sa >= shape.tangent
    flange = Sa <= FLANK_END_MM
    root = ~tread & ~flange
    out = np.empty_like(Sa)
    out[tread] = -shape.conicity * Sa[tread]
    out[root] = fc + shape.shift - np.sqrt(np.clip(ROOT_RADIUS_MM**2 - (Sa[root] - sc) ** 2, 0.0, None))
    out[flange] = np.asarray(s1002_radius_increment_mm(Sa[flange])) + shape.shift
    return as_output(S, out)


def flanged_cone(
    conicity: float,
    nominal_radius: float = 0.46,
    n: int = 2601,
    name: str | None = None,
) -> WheelProfile:
    """Conical tread of conicity ``lambda`` joined (C1) to the S1002 flange by S1002's R13 root arc.

    Parameters
    ----------
    conicity : float
        Tread conicity ``lambda`` [-], finite, ``0 < lambda < 0.5``.
    nominal_radius : float, optional
        Tape-circle radius ``r0`` [m].
    n : int, optional
        Number of equally spaced samples over ``-70 <= S <= 60`` mm (default
        2601: 0.05 mm spacing); the section boundaries and the cone/arc
        tangency point are added as exact samples.
    name : str, optional
        Profile label (default ``flanged-cone:<lambda>``).

    Returns
    -------
    WheelProfile
        ``s = S / 1000`` [m], ``height = F(S) / 1000`` [m] from
        :func:`flanged_cone_radius_increment_mm`, ``flange_back = 0.070`` m.
        On ``s >= S_1 / 1000`` (at least ``-26.2 mm <= s <= 60 mm``) the samples
        are exactly ``-lambda s``, and so is the (PCHIP) interpolant
        :meth:`~WheelProfile.height_at` on every sample interval not adjacent to
        ``S_1``.

    Raises
    ------
    ValueError
        One line, for a non-finite ``lambda`` or one outside ``(0, 0.5)``.

    Notes
    -----
    Tangency point, flange shift and flange height: module docstring and
    :func:`flanged_cone_shape`; the flange tip is
    ``11.554 + 13 sqrt(1 + lambda^2) + 26.210665 lambda`` mm above the tape
    circle (25.88 mm for lambda = 0.05, S1002: 28 mm).
    """
    shape = flanged_cone_shape(conicity)
    if n < MIN_PROFILE_POINTS:
        raise InputError(f"flanged_cone: n must be >= {MIN_PROFILE_POINTS}, got {n}")
    grid = np.linspace(_S_MIN_MM, _S_MAX_MM, int(n))
    breaks = np.array([sec.lower for sec in S1002_SECTIONS if sec.lower <= FLANK_END_MM] + [0.0, shape.tangent])
    spacing = (_S_MAX_MM - _S_MIN_MM) / (int(n) - 1)
    near = np.min(np.abs(grid[:, None] - breaks[None, :]), axis=1) < 0.02 * spacing
    S = np.unique(np.concatenate((grid[~near], breaks)))
    F = flanged_cone_radius_increment_mm(S, shape.conicity)
    label = name or f"{FLANGED_CONE_PREFIX}{shape.conicity:g}"
    return WheelProfile(label, S * 1e-3, F * 1e-3, nominal_radius, S1002_FLANGE_BACK)


def parse_flanged_cone(spec: str) -> float | None:
    """The conicity of a ``flanged-cone:<lambda>`` name (case-insensitive), ``None`` for other names.

    Parameters
    ----------
    spec : str
        A profile name, e.g. ``"flanged-cone:0.05"``.

    Returns
    -------
    float or None
        ``lambda`` [-], or ``None`` when ``spec`` does not start with ``flanged-cone:``.

    Raises
    ------
    ValueError
        One line, when the value is not a number or not in ``(0, 0.5)``.
    """
    key = spec.strip()
    if not key.lower().startswith(FLANGED_CONE_PREFIX):
        return None
    value = key[len(FLANGED_CONE_PREFIX) :].strip()
    try:
        lam = float(value)
    except ValueError:
        raise InputError(
            f"bad conicity {value!r} in {spec!r}: expected flanged-cone:<lambda>, e.g. flanged-cone:0.05"
        ) from None
    if not (math.isfinite(lam) and 0.0 < lam < 0.5):
        raise InputError(f"bad conicity {value!r} in {spec!r}: flanged-cone:<lambda> needs 0 < lambda < 0.5")
    return lam
