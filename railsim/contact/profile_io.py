"""Profile files: text and SIMPACK point lists, their checks, and profiles by command-line name.

In: a profile file (two-column ``lateral height`` text, or a SIMPACK
``.prw`` wheel / ``.prr`` rail point list), what it is meant to be (wheel
or rail), its length unit and orientation; or a command-line name
(``S1002``, ``conical:<lambda>``, ``flanged-cone:<lambda>``, ``60E1``,
``UIC60``) or path.
Out: a :class:`~railsim.contact.profile.WheelProfile` or
:class:`~railsim.contact.profile.RailProfile` in the package conventions
(:mod:`railsim.contact.profile`): :func:`read_yz`, :func:`read_simpack`,
:func:`load_profile`.  A rail's declared own inclination (a comment line
``# cant 1/40`` or ``# inclination = 1/40``, in a SIMPACK file also a
header key ``inclination = 1/40``) is kept as
:attr:`~railsim.contact.profile.RailProfile.inclination`.

Errors
------
Every bad file raises :class:`~railsim.contact.profile.ProfileError` with
one line naming the file (and line) and what to do.  The readers check sizes
before allocating (:data:`MAX_FILE_BYTES`,
:data:`~railsim.contact.profile.MAX_PROFILE_POINTS`), the magnitudes and
extents of the points (a wrong length unit shows as a profile spanning
metres or fractions of a millimetre), that the profile is smooth, and that
its shape is that of the requested kind (a broad rail head pointing up, a
narrow wheel flange on the flange side pointing up), so that a wheel file
given as the rail is refused.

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
    offset); the file agrees with the EN 13715 formulas of
    :func:`~railsim.contact.standard_profiles.s1002` to the 1.6e-6 mm
    printing precision of the file.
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
    :class:`~railsim.contact.profile.RailProfile` read from this file is
    therefore **canted**: do not cant it again.

Options on the command line
---------------------------
A profile file's name may end in options in brackets, wherever a profile is
named (``--wheel``, ``--rail``, ``--contact``, a contact-set TOML):
``w.txt[mirror]`` negates the lateral coordinate, ``[z=down]`` the heights,
``[units=m]`` reads metres, e.g. ``--wheel "measured.txt[mirror,z=down]"``
(:func:`split_options`).

MiniProf files
--------------
``.whl`` (wheel) and ``.ban`` (rail) files of the MiniProf instrument: header
lines ``Key=Value`` (``ColumnDef=X,Y`` names the columns, X lateral and Y
vertical in mm; ``XOffset``/``YOffset`` are added to them), a blank line, then
one point per line.  The heights' sign and, for a wheel, the side of the
flange are taken from the shape (the flange is made to point up, towards
negative ``s``; a rail head up); a wheel measured from its flange back (all
X >= 0) gets its tape circle 70 mm from it.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Literal, NamedTuple

import numpy as np
from scipy.interpolate import PchipInterpolator

from railsim.contact.flanged_cone import flanged_cone, parse_flanged_cone
from railsim.contact.profile import (
    MAX_COORDINATE,
    MAX_INCLINATION,
    MAX_PROFILE_POINTS,
    MIN_PROFILE_POINTS,
    Kind,
    ProfileError,
    RailProfile,
    WheelProfile,
)
from railsim.contact.standard_profiles import conical, rail_60e1, s1002, uic60
from railsim.errors import InputError
from railsim.text_files import read_text_lines

__all__ = [
    "read_yz",
    "read_simpack",
    "load_profile",
    "inclination_from_text",
    "WHEEL_NAMES",
    "RAIL_NAMES",
    "PROFILE_SUFFIXES",
    "MAX_FILE_BYTES",
    "MIN_LATERAL_EXTENT",
    "MAX_LATERAL_EXTENT",
    "MAX_HEIGHT_EXTENT",
]

#: Largest profile file read [bytes] (the benchmark files are 15 kB).
MAX_FILE_BYTES = 64 * 1024**2

_UNIT_FACTORS = {"mm": 1e-3, "m": 1.0}  # metres per file unit
_SPLIT = re.compile(r"[,\s]+")
_COMMENT = re.compile(r"[#!]")
_DECIMAL_COMMA = re.compile(r"\d,\d")
#: Suffixes that make a profile name a file path even when the file does not exist.
PROFILE_SUFFIXES = (".prw", ".prr", ".txt", ".dat", ".csv", ".prf", ".whe", ".rai", ".whl", ".ban")
#: MiniProf (Greenwood) wheel and rail measurement files.
MINIPROF_SUFFIXES = (".whl", ".ban")
#: Options after a profile file's name, in brackets: ``w.txt[mirror,z=down,units=m]``.
_OPTIONS = re.compile(r"^(?P<path>.*\S)\s*\[(?P<options>[^\[\]]*)\]\s*$")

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
_THIN_OUT = "a profile needs a few thousand (0.05 mm spacing over 130 mm is 2600): thin it out"


# ---------------------------------------------------------------------------
# Declared inclination
# ---------------------------------------------------------------------------

_DECLARED = re.compile(r"^\s*(?:cant|inclination)\s*[:=]?\s*([-+0-9./:]+|none)\s*$", re.IGNORECASE)


def inclination_from_text(text: str | float) -> float:
    """The slope [-] written ``1/40``, ``1:40``, ``0.025`` or ``40`` (meaning 1:40); not range-checked.

    Raises
    ------
    ValueError
        When ``text`` is neither a number nor a ratio of two numbers (or the
        ratio divides by zero).
    """
    if isinstance(text, int | float):
        value = float(text)
    else:
        t = text.strip().replace(":", "/")
        try:
            if "/" in t:
                num, den = t.split("/", 1)
                value = float(num) / float(den)
            else:
                value = float(t)
        except ZeroDivisionError:
            raise InputError(f"{text!r} divides by zero") from None
        if not all(math.isfinite(float(v)) for v in t.split("/") if v.strip()):
            raise InputError(f"{text!r}: not a finite slope (e.g. 1/40)")
    if not math.isfinite(value):
        raise InputError(f"{text!r}: not a finite slope (e.g. 1/40)")
    return 1.0 / value if value > 1 else value  # "40" means 1:40


def _parse_declared(where: str, lineno: int | None, text: str) -> float:
    """A declared rail inclination (``1/40``, ``1:40``, ``0.025``, ``40``, ``0``, ``none``) [-]."""
    at = f"{where}: line {lineno}" if lineno else where
    try:
        value = 0.0 if text.strip().lower() == "none" else inclination_from_text(text)
    except ValueError:
        raise ProfileError(f"{at}: declared inclination {text!r}: expected e.g. 1/40, 0.025 or 0") from None
    if not 0 <= value < MAX_INCLINATION:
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
# Lines, numbers and the checks of the points
# ---------------------------------------------------------------------------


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
        more than twice :data:`~railsim.contact.profile.MAX_PROFILE_POINTS` lines, or a binary
        (non-text) file.
    """
    where = str(path)
    lines = read_text_lines(
        path,
        noun="profile file",
        max_bytes=MAX_FILE_BYTES,
        error=ProfileError,
        regular_hint="give a profile text file",
        size_hint=" (a measured profile has a few thousand points, some 100 kB): thin it out",
        empty_hint="a profile file lists one point 'y z' per line",
        text_hint="a profile file is plain text with one point per line",
    )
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


def _check_data_lines(where: str, lines: list[str], *, comments: str, allowance: int, what: str) -> None:
    """Refuse at once a file of more than ``MAX_PROFILE_POINTS + allowance`` data lines (before parsing).

    ``comments`` are the characters that open a comment line, ``what`` names
    the lines in the message.
    """
    n_data = sum(1 for raw in lines if raw.strip()[:1] not in ("", *comments))
    if n_data > MAX_PROFILE_POINTS + allowance:
        raise ProfileError(f"{where}: {n_data} {what}, more than the limit of {MAX_PROFILE_POINTS} points; {_THIN_OUT}")


class _Points:
    """The points of a file as they are read, with their line numbers (for the messages)."""

    def __init__(self, where: str) -> None:
        self.where = where
        self.rows: list[list[float]] = []
        self.linenos: list[int] = []

    def add(self, lineno: int, text: str, allowed: tuple[int, ...]) -> None:
        """Add the point (the first two numbers) of the data line ``text``; refuse one point too many."""
        self.rows.append(_parse_numbers(self.where, lineno, text, allowed)[:2])
        self.linenos.append(lineno)
        if len(self.rows) > MAX_PROFILE_POINTS:
            raise ProfileError(f"{self.where}: line {lineno}: more than {MAX_PROFILE_POINTS} points; {_THIN_OUT}")


class _Request(NamedTuple):
    """What the caller asks of a profile file.

    ``kind`` is None when the file is to tell; ``mirror`` negates the lateral
    coordinate; ``nominal_radius`` and ``flange_back`` (None: from the file)
    are a wheel's, as in :func:`read_yz`.
    """

    kind: str | None
    name: str
    mirror: bool = False
    nominal_radius: float = 0.46
    flange_back: float | None = None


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
                " the crown (SIMPACK files: z down, mirror.z = 0); fix the sign of the heights (FILE[z=down] on the"
                " command line)"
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
            " (FILE[z=down] on the command line)"
        )
    if flange_up and up[0] > 0.5 * (x[0] + x[-1]):  # type: ignore[index]
        raise ProfileError(
            f"{where}: the wheel's flange is on the field side (at the end of increasing lateral position):"
            " the lateral axis must point away from the flange; mirror it (FILE[mirror] on the command line,"
            " mirror=True in Python, SIMPACK mirror.y)"
        )


def _build_profile(
    where: str,
    request: _Request,
    x: np.ndarray,
    h: np.ndarray,
    lines: np.ndarray,
    *,
    units_note: str,
    inclination: float | None = None,
) -> WheelProfile | RailProfile:
    """Check, order, de-duplicate, re-reference and wrap points already in the package conventions (m).

    ``request.kind`` is resolved (``"wheel"`` or ``"rail"``); ``units_note``
    says how the file's length unit was read and how to change it (for the
    messages on implausible extents); ``inclination`` is a rail's declared
    own inclination.
    """
    kind, flange_back = str(request.kind), request.flange_back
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
    if x.size < MIN_PROFILE_POINTS:
        raise ProfileError(f"{where}: needs at least {MIN_PROFILE_POINTS} distinct lateral positions, got {x.size}")
    dx = np.diff(x)
    if np.any(dx <= 0.0):
        j = int(np.argmax(dx <= 0.0)) + 1
        raise ProfileError(
            f"{where}: line {lines[j]}: lateral coordinate not monotonic ({x[j]:.9g} m after {x[j - 1]:.9g} m);"
            " the profile must be a single-valued graph"
        )
    _check_shape(where, kind, x, h, lines)
    if kind == "rail":
        return RailProfile(request.name, x, h, inclination)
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
    return WheelProfile(request.name, x, h, request.nominal_radius, fb)


def _check_kind(where: str, kind: str) -> None:
    if kind not in ("wheel", "rail"):
        raise ProfileError(f"{where}: kind must be 'wheel' or 'rail', got {kind!r}")


# ---------------------------------------------------------------------------
# Two-column text files
# ---------------------------------------------------------------------------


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
    :data:`~railsim.contact.profile.MAX_PROFILE_POINTS`, within
    :data:`~railsim.contact.profile.MAX_COORDINATE` of the origin,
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
    request = _Request(kind, name or p.stem, mirror, nominal_radius, flange_back)
    return _parse_yz(where, _read_lines(p), request, units=units, z=z)


def _parse_yz(where: str, lines: list[str], request: _Request, *, units: str, z: str) -> WheelProfile | RailProfile:
    """:func:`read_yz` on the lines of the file ``where``."""
    factor = _unit_factor(where, units)
    _check_data_lines(where, lines, comments="#!", allowance=0, what="data lines")
    points = _Points(where)
    for lineno, raw in enumerate(lines, start=1):
        text = _COMMENT.split(raw, maxsplit=1)[0]
        if not text.strip():
            continue
        if text.strip().lower() in ("point.begin", "header.begin", "spline.begin"):
            raise ProfileError(
                f"{where}: line {lineno}: {_show(text)} is SIMPACK syntax; name a SIMPACK profile .prw (wheel)"
                " or .prr (rail)"
            )
        points.add(lineno, text, (2,))
    if len(points.rows) < MIN_PROFILE_POINTS:
        raise ProfileError(f"{where}: needs at least {MIN_PROFILE_POINTS} data lines, found {len(points.rows)}")
    data = np.asarray(points.rows) * factor  # factor <= 1: no overflow
    x = -data[:, 0] if request.mirror else data[:, 0]
    h = data[:, 1] if z == "up" else -data[:, 1]
    return _build_profile(
        where,
        request,
        x,
        h,
        np.asarray(points.linenos),
        units_note=f"read in {units}; read_yz(units=...) sets the unit, the command line reads mm",
        inclination=_declared_in_comments(where, lines) if request.kind == "rail" else None,
    )


# ---------------------------------------------------------------------------
# SIMPACK files
# ---------------------------------------------------------------------------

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
        One line naming the file and, for data errors, the line number; the
        points are checked as by :func:`read_yz` (see its Notes).
    """
    p = Path(path)
    request = _Request(kind, name or p.stem, mirror, nominal_radius, flange_back)
    return _parse_simpack(str(p), _read_lines(p), request, suffix=p.suffix.lower(), units=units)


def _parse_simpack(
    where: str, lines: list[str], request: _Request, *, suffix: str, units: str | None
) -> WheelProfile | RailProfile:
    """:func:`read_simpack` on the lines of the file ``where`` (``suffix`` its lower-case extension)."""
    _check_data_lines(where, lines, comments="!", allowance=_SIMPACK_HEADER_LINES, what="lines of data")
    header: dict[str, str] = {}
    points = _Points(where)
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
                last = points.linenos[-1] if points.linenos else begin
                raise ProfileError(
                    f"{where}: line {lineno}: {_show(text)} inside the point list: point.end is missing"
                    f" after the last point (line {last}); add a point.end line there"
                )
            points.add(lineno, text, (2, 3))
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
    if len(points.rows) < MIN_PROFILE_POINTS:
        raise ProfileError(f"{where}: needs at least {MIN_PROFILE_POINTS} points, found {len(points.rows)}")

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

    kind = request.kind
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

    data = np.asarray(points.rows)
    ln = np.asarray(points.linenos)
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
    if request.mirror:
        y = -y
    h = zz if kind == "wheel" else -zz
    declared = None
    if kind == "rail":
        key = next((k for k in ("inclination", "cant") if k in header), None)
        declared = _parse_declared(where, None, header[key]) if key else _declared_in_comments(where, lines)
    return _build_profile(where, request._replace(kind=kind), y, h, ln, units_note=units_note, inclination=declared)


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
    key, options = split_options(key)
    p = Path(key).expanduser()
    other_kind = "rail" if kind == "wheel" else "wheel"
    other_names = {"s1002", "conical", "flanged-cone"} if kind == "rail" else {"60e1", "uic60"}
    other = low.split(":", 1)[0] in other_names
    if options.given and not (_exists(p) or p.suffix.lower() in PROFILE_SUFFIXES):
        raise ProfileError(f"{spec!r}: options in brackets apply to profile files, and {key!r} is not one")
    if _exists(p) or (not other and ("/" in key or "\\" in key or p.suffix.lower() in PROFILE_SUFFIXES)):
        lines = _read_lines(p)  # a missing file, a directory, ...: one line naming it
        request = _Request(kind, p.stem, options.mirror)
        if p.suffix.lower() in (".prw", ".prr") or _has_point_list(lines):
            if options.z is not None:
                raise ProfileError(f"{p}: a SIMPACK file says its orientation in its header (mirror.z): drop [z=...]")
            return _parse_simpack(str(p), lines, request, suffix=p.suffix.lower(), units=options.units)
        if p.suffix.lower() in MINIPROF_SUFFIXES or _is_miniprof(lines):
            return _parse_miniprof(str(p), lines, request, units=options.units or "mm", z=options.z)
        return _parse_yz(str(p), lines, request, units=options.units or "mm", z=options.z or "up")
    hint = f" ({spec!r} is a {other_kind} profile)" if other else ""
    raise ProfileError(
        f"unknown {kind} profile {spec!r}{hint}: expected one of {', '.join(names)} or a path to a profile file"
    )


# ---------------------------------------------------------------------------
# Options after a file name, and MiniProf files
# ---------------------------------------------------------------------------


class ProfileOptions(NamedTuple):
    """What the options in brackets after a profile file's name ask (:func:`split_options`)."""

    mirror: bool = False
    z: Literal["up", "down"] | None = None
    units: Literal["mm", "m"] | None = None

    @property
    def given(self) -> bool:
        return self != ProfileOptions()


def split_options(spec: str) -> tuple[str, ProfileOptions]:
    """``"w.txt[mirror,z=down,units=m]"`` -> ``("w.txt", ProfileOptions(True, "down", "m"))``.

    A name without brackets has no options.  Options: ``mirror`` (negate the lateral coordinate),
    ``z=up|down`` (``down``: negate the heights), ``units=mm|m``; an unknown one raises
    :class:`ProfileError` naming it.
    """
    m = _OPTIONS.match(spec.strip())
    if not m:
        return spec.strip(), ProfileOptions()
    path, text = m.group("path").strip(), m.group("options")
    mirror, z, units = False, None, None
    for item in (t.strip() for t in text.split(",")):
        key, sep, value = (v.strip().lower() for v in item.partition("="))
        if item.lower() == "mirror":
            mirror = True
        elif key == "z" and value in ("up", "down"):
            z = value
        elif key == "units" and value in ("mm", "m"):
            units = value
        else:
            raise ProfileError(
                f"{spec!r}: unknown profile option {item!r} (the options are mirror, z=up|down and units=mm|m,"
                " e.g. w.txt[mirror,z=down])"
            )
    return path, ProfileOptions(mirror, z, units)  # type: ignore[arg-type]


_MINIPROF_KEY = re.compile(r"^\s*([A-Za-z][\w. ]*?)\s*=\s*(.*?)\s*$")
_MINIPROF_COMMENTS = re.compile(r"[!\"%#]")
#: A MiniProf wheel measured from its flange back has its tape circle this far from it [m] (EN 13715).
MINIPROF_TAPE_CIRCLE = 0.070


def _is_miniprof(lines: list[str]) -> bool:
    """Whether a file starts with MiniProf's ``Key=Value`` header (a ``ColumnDef`` or ``XYPoints`` key)."""
    for raw in lines[:200]:
        m = _MINIPROF_KEY.match(raw)
        if m and m.group(1) in ("ColumnDef", "XYPoints", "MPTypeNo", "MPSerNo"):
            return True
    return False


def _parse_miniprof(
    where: str, lines: list[str], request: _Request, *, units: str, z: str | None
) -> WheelProfile | RailProfile:
    """A MiniProf ``.whl``/``.ban`` file (module docstring); ``z`` None: the orientation from the shape."""
    factor = _unit_factor(where, units)
    header: dict[str, str] = {}
    points = _Points(where)
    columns = ["X", "Y"]
    in_header = True
    for lineno, raw in enumerate(lines, start=1):
        text = _MINIPROF_COMMENTS.split(raw, maxsplit=1)[0]
        if not text.strip():
            if header:
                in_header = False
            continue
        m = _MINIPROF_KEY.match(text)
        if m and not _is_number_line(text):
            if not in_header:
                raise ProfileError(f"{where}: line {lineno}: header key {m.group(1)!r} after the points")
            header[m.group(1)] = m.group(2)
            if m.group(1) == "ColumnDef":
                columns = [c.strip().upper() for c in m.group(2).split(",") if c.strip()]
                if "X" not in columns or "Y" not in columns:
                    raise ProfileError(f"{where}: line {lineno}: ColumnDef={m.group(2)!r} names no X and Y columns")
            continue
        in_header = False
        values = _parse_numbers(where, lineno, text, (len(columns),) if len(columns) > 2 else (2, 3, 4, 5, 6))
        points.rows.append([values[columns.index("X")], values[columns.index("Y")]])
        points.linenos.append(lineno)
        if len(points.rows) > MAX_PROFILE_POINTS:
            raise ProfileError(f"{where}: line {lineno}: more than {MAX_PROFILE_POINTS} points; {_THIN_OUT}")
    if len(points.rows) < MIN_PROFILE_POINTS:
        raise ProfileError(f"{where}: needs at least {MIN_PROFILE_POINTS} points, found {len(points.rows)}")
    offsets = []
    for key in ("XOffset", "YOffset"):
        text = header.get(key, header.get(key.replace("Offset", "offset"), "0"))
        try:
            offsets.append(float(text.split()[0]) if text.strip() else 0.0)
        except ValueError:
            raise ProfileError(f"{where}: {key}={text!r} is not a number") from None
    data = np.asarray(points.rows, dtype=float)
    x = (data[:, 0] + offsets[0]) * factor
    h = (data[:, 1] + offsets[1]) * factor
    order = np.argsort(x, kind="stable")
    x, h, linenos = x[order], h[order], np.asarray(points.linenos)[order]
    if request.mirror:
        x = -x[::-1]
        h, linenos = h[::-1], linenos[::-1]
    notes = f"read in {units} (MiniProf); FILE[units=m] reads metres"
    if z == "down":
        h = -h
    elif z is None:
        h = _upright(x, h, request.kind)
    flange_back = request.flange_back
    if request.kind == "wheel":
        up = _top_width(x, h, _SHAPE_DEPTH)
        if not request.mirror and up is not None and up[1] < _HEAD_MIN_WIDTH and up[0] > 0.5 * (x[0] + x[-1]):
            x, h, linenos = -x[::-1], h[::-1], linenos[::-1]  # the flange on the field side: measured mirrored
        if flange_back is None and x[0] >= -1e-3 and x[-1] > 0:
            flange_back = MINIPROF_TAPE_CIRCLE  # measured from the flange back
    request = request._replace(flange_back=flange_back)
    return _build_profile(where, request, x, h, linenos, units_note=notes)


def _is_number_line(text: str) -> bool:
    try:
        [float(t) for t in _SPLIT.split(text.strip()) if t]
    except ValueError:
        return False
    return True


def _upright(x: np.ndarray, h: np.ndarray, kind: str | None) -> np.ndarray:
    """The heights with the wheel's flange (a narrow top) or the rail's head (a broad top) pointing up."""
    up, down = _top_width(x, h, _SHAPE_DEPTH), _top_width(x, -h, _SHAPE_DEPTH)
    if kind == "rail":
        wrong = (down is not None and down[1] >= _HEAD_MIN_WIDTH) and not (up is not None and up[1] >= _HEAD_MIN_WIDTH)
    else:
        flange_up = up is not None and up[1] < _HEAD_MIN_WIDTH
        flange_down = down is not None and down[1] < _HEAD_MIN_WIDTH
        wrong = flange_down and not flange_up
    return -h if wrong else h
