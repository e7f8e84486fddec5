"""Profile pairs by name: profiles → contact geometry → runtime table and conicity.

In: wheel and rail names (``S1002``, ``60E1``, ``conical:<lambda>``,
``flanged-cone:<lambda>`` or a file path), the track (inclination, gauge,
flange-back spacing), the nominal radius, the reference load and the
elastic constants.
Out: a :class:`PairResult` with the :class:`ContactGeometry`, the runtime
:class:`ContactTable` the compiled vehicle reads, and the equivalent
conicity curve (EN 15302, Klingel integration).  Results are memoised per
process: loading the vehicle twice does not recompute the table.
"""

from __future__ import annotations

import hashlib
import math
import warnings
from dataclasses import astuple, dataclass
from functools import lru_cache
from pathlib import Path
from typing import NamedTuple

import numpy as np

from railsim.contact import table_cache
from railsim.contact.conicity import conicity_by_amplitude
from railsim.contact.defaults import NOMINAL_RADIUS, NORMAL_LOAD, POISSON, YOUNG_MODULUS
from railsim.contact.geometry import (
    MAX_DISPLACEMENT,
    ContactGeometry,
    ContactGeometryError,
    Track,
    contact_geometry,
    geometry_table,
)
from railsim.contact.profile import MAX_INCLINATION, head_inclination
from railsim.contact.profile_io import MAX_FILE_BYTES, inclination_from_text, load_profile, split_options
from railsim.contact.tables import ContactTable
from railsim.errors import InputError

#: The paper's LMA/CHN60 profiles are not public; this pair stands in for them.
DEFAULT_PAIR = ("S1002", "60E1")
#: Lateral range and size of the runtime table.
TABLE_HALF_RANGE = 0.015
TABLE_POINTS = 3001
#: Most points of a table (0.3 um steps over +-15 mm); the contact search also has a memory budget.
MAX_TABLE_POINTS = 100_001
#: A rail measured as inclined by at least this in its own coordinates is already canted (half of 1:40).
MIN_OWN_INCLINATION = 1.0 / 80.0
#: A requested inclination within this fraction of the rail's own is the same cant (not applied twice).
SAME_INCLINATION = 0.2


class ContactNotice(UserWarning):
    """A notice about a profile pair that changed nothing wrong but should be known (e.g. a cant not re-applied).

    The command line prints it as one ``note:`` line on stderr.
    """


def _ratio(inclination: float) -> str:
    """``1:40`` for 0.025 (one decimal when not a whole ratio)."""
    if inclination == 0:
        return "0"
    n = 1.0 / inclination
    return f"1:{n:.0f}" if abs(n - round(n)) < 0.05 else f"1:{n:.1f}"


def own_inclination(rail) -> tuple[float, str]:
    """The inclination a rail profile has in its own coordinates and how it is known.

    Returns
    -------
    (inclination, source)
        ``source`` is ``"declared"`` (the file says so, see
        :class:`railsim.contact.profile.RailProfile`), ``"measured"``
        (:func:`railsim.contact.profile.head_inclination` is at least
        :data:`MIN_OWN_INCLINATION`, towards the track centre as a cant is) or
        ``""`` (not inclined: 0).  A head measured as inclined the other way
        is not taken as canted: gauge-corner wear reads so (1.5 mm of it on
        60E1: -1:95).
    """
    if rail.inclination is not None:
        return float(rail.inclination), "declared" if rail.inclination else ""
    measured = head_inclination(rail)
    if math.isfinite(measured) and measured >= MIN_OWN_INCLINATION:
        return float(measured), "measured"
    return 0.0, ""


def applied_inclination(rail, requested: float, where: str) -> tuple[float, float, str]:
    """The rotation to apply to a rail so that it is never canted twice.

    Parameters
    ----------
    rail : RailProfile
        The rail in its own coordinates.
    requested : float
        The rail inclination asked for (``--rail-inclination``) [-].
    where : str
        The rail's name, for the messages.

    Returns
    -------
    (applied, own, note)
        ``applied`` is the rotation to give the profile, ``own`` the
        inclination it already has, ``note`` a notice ("" when none):

        - a rail not inclined in its own coordinates: ``applied = requested``;
        - an inclined rail and ``requested`` 0: used as it is (``applied`` 0);
        - an inclined rail and ``requested`` within :data:`SAME_INCLINATION`
          of its own: used as it is, with a notice.

    Raises
    ------
    ContactGeometryError
        An inclined rail and another non-zero ``requested``: canting it again
        would incline it twice (one line: pass ``--rail-inclination 0``).
    """
    own, source = own_inclination(rail)
    if not source:
        return requested, 0.0, ""
    how = "declared in the file" if source == "declared" else "measured from the symmetry of its head"
    if requested == 0:
        return 0.0, own, ""
    if abs(requested - own) <= SAME_INCLINATION * abs(own):
        return (
            0.0,
            own,
            f"rail {where} is already inclined {_ratio(own)} in its own coordinates ({how}); it is not canted again"
            f" by the requested {_ratio(requested)} (pass --rail-inclination 0 to use it as it is without this note)",
        )
    raise ContactGeometryError(
        f"rail {where}: already inclined {_ratio(own)} in its own coordinates ({how}); canting it by a further"
        f" {_ratio(requested)} would incline it twice: pass --rail-inclination 0 to use it as it is, or give an"
        " uncanted rail (a header line '# cant 0' declares a file uncanted)"
    )


@dataclass(frozen=True)
class PairResult:
    """Contact geometry, runtime table and conicity of a wheel/rail pair."""

    geometry: ContactGeometry | None
    table: ContactTable
    conicity: dict[float, float]  # amplitude [m] -> equivalent conicity [-]
    rail_own_inclination: float = 0.0  # the rail's inclination in its own coordinates [-] (0: none)
    notes: tuple[str, ...] = ()  # notices (e.g. a cant not applied twice), also issued as ContactNotice

    @property
    def description(self) -> str:
        return self.table.description


def parse_inclination(text: str | float) -> float:
    """Rail inclination from ``1/40``, ``0.025`` or ``40`` (meaning 1:40)."""
    try:
        value = inclination_from_text(text)
    except ValueError:
        raise InputError(f"rail inclination {text!r}: expected e.g. 1/40") from None
    if not 0 <= value < MAX_INCLINATION:
        raise InputError(f"rail inclination {text!r}: expected a small slope such as 1/40")
    return value


def profile_pair(
    wheel: str = DEFAULT_PAIR[0],
    rail: str = DEFAULT_PAIR[1],
    *,
    inclination: float = 1.0 / 40.0,
    gauge: float = 1.435,
    flange_back_spacing: float = 1.360,
    nominal_radius: float = NOMINAL_RADIUS,
    normal_load: float = NORMAL_LOAD,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
    half_range: float = TABLE_HALF_RANGE,
    points: int = TABLE_POINTS,
    left_wheel: str | None = None,
    left_rail: str | None = None,
    left_radius: float | None = None,
) -> PairResult:
    """Contact table and conicity of a named wheel/rail pair (memoised on all arguments).

    Parameters
    ----------
    wheel, rail : str
        ``S1002`` / ``60E1`` (alias ``UIC60``), ``conical:<lambda>`` or
        ``flanged-cone:<lambda>`` (wheel only; a conical tread with the S1002
        flange, :func:`railsim.contact.flanged_cone.flanged_cone`), or a
        profile file (``.prw``/``.prr`` SIMPACK, else two-column ``y z`` text
        in mm, z up).  The table description is ``"{wheel}/{rail} 1:{1/inclination}"``,
        e.g. ``flanged-cone:0.05/60E1 1:40``.
    inclination : float
        Rail inclination (1/40).
    gauge, flange_back_spacing : float
        Track gauge measured 14 mm below the rail top and wheelset
        flange-back spacing [m].
    nominal_radius : float
        Wheel radius at the tape circle [m].
    normal_load : float
        Reference normal load of the semi-axes [N].
    young_modulus, poisson : float
        Elastic constants.
    half_range, points : float, int
        The table covers y in [-half_range, half_range] with ``points`` points.
    left_wheel, left_rail : str, optional
        The left wheel and rail when they differ from ``wheel`` and ``rail`` (the right ones): a measured
        pair.  Every profile is given in the right-hand convention and mirrored for the left side
        (:func:`railsim.contact.geometry.contact_geometry`); the description names both sides,
        e.g. ``S1002|w1_left.txt/60E1 1:40`` (right | left).
    left_radius : float, optional
        The left wheel's radius at its tape circle [m] when it differs from ``nominal_radius`` (measured
        wheels of one axle differ by tenths of a millimetre: a rolling-radius difference at y = 0).

    Raises
    ------
    ProfileError
        For an unknown name or a bad profile file (one line naming the file).
    ContactGeometryError
        When the pair has no contact geometry or conicity curve, or the table
        would exceed :data:`MAX_TABLE_POINTS` or the memory budget (one line
        naming the pair).

    Notes
    -----
    A profile file is memoised by path, size, modification time and content,
    so an edited file is read again.

    A rail is never canted twice: a rail file already inclined in its own
    coordinates (declared in its header, ``# cant 1/40``, or measured from
    the symmetry of its head, :func:`own_inclination`) is used as it is when
    ``inclination`` is 0 or (within 20 %) its own inclination, the latter
    with a :class:`ContactNotice`; another ``inclination`` raises
    :class:`ContactGeometryError` (see :func:`applied_inclination`).
    """
    if not 2 <= points <= MAX_TABLE_POINTS:
        raise ContactGeometryError(
            f"profile pair {wheel}/{rail}: points must lie in [2, {MAX_TABLE_POINTS}], got {points!r}: use fewer"
            " table points"
        )
    if not 0.0 < half_range <= MAX_DISPLACEMENT:
        raise ContactGeometryError(
            f"profile pair {wheel}/{rail}: half_range must lie in (0, {MAX_DISPLACEMENT:g}] m, got {half_range!r}"
        )
    settings = PairSettings(
        float(inclination),
        float(gauge),
        float(flange_back_spacing),
        float(nominal_radius),
        float(normal_load),
        float(young_modulus),
        float(poisson),
        float(half_range),
        int(points),
    )
    radius = float(nominal_radius if left_radius is None else left_radius)
    left = LeftSide(left_wheel or wheel, left_rail or rail, radius)
    if left == (wheel, rail, nominal_radius):
        left, left_stamps = None, None
    else:
        if not (math.isfinite(left.radius) and 0.2 < left.radius < 0.7):
            raise ContactGeometryError(f"profile pair {wheel}/{rail}: the left wheel's radius must lie in (0.2, 0.7) m")
        left_stamps = (_file_stamp(left.wheel), _file_stamp(left.rail))
    result = _pair(wheel, rail, _file_stamp(wheel), _file_stamp(rail), settings, left, left_stamps)
    for note in result.notes:
        warnings.warn(note, ContactNotice, stacklevel=2)
    return result


def _file_stamp(spec: str) -> tuple[int, int, str] | None:
    """(size, modification time, content digest) of the profile file ``spec``; None for a name.

    The digest tells an edited file from the memoised one even within one
    modification-time tick; files too large to be read as a profile get none
    (they are refused when read).
    """
    try:
        path = Path(split_options(spec)[0]).expanduser()
    except InputError:
        return None  # a bad option: refused when the profile is read
    try:
        st = path.stat()
        digest = (
            hashlib.blake2b(path.read_bytes()).hexdigest() if path.is_file() and st.st_size <= MAX_FILE_BYTES else ""
        )
    except (OSError, ValueError):
        return None
    return st.st_size, st.st_mtime_ns, digest


@dataclass(frozen=True)
class PairSettings:
    """Every number a pair's tables depend on besides the profiles (SI units; see :func:`profile_pair`)."""

    inclination: float
    gauge: float
    flange_back_spacing: float
    nominal_radius: float
    normal_load: float
    young_modulus: float
    poisson: float
    half_range: float
    points: int


class LeftSide(NamedTuple):
    """The left wheel and rail of a pair whose sides differ (names or files), and the left wheel's radius [m]."""

    wheel: str
    rail: str
    radius: float


@lru_cache(maxsize=16)
def _pair(
    wheel: str,
    rail: str,
    wheel_stamp: tuple[int, int, str] | None,
    rail_stamp: tuple[int, int, str] | None,
    settings: PairSettings,
    left: LeftSide | None = None,
    left_stamps: tuple | None = None,
) -> PairResult:
    """:func:`profile_pair` with every argument given, so that equal pairs share one memo entry.

    ``wheel_stamp`` and ``rail_stamp`` (:func:`_file_stamp`) are only part of the memo key.  Behind
    the memo is the disk cache (:mod:`railsim.contact.table_cache`), keyed by the files' content.
    """
    stamps = (wheel_stamp, rail_stamp, *(left_stamps or ()))
    digests = tuple(stamp and stamp[2] for stamp in stamps)
    key = table_cache.cache_key((wheel, rail, *digests[:2], *astuple(settings), *(left or ()), *digests[2:]))
    result = table_cache.load(key)
    if not isinstance(result, PairResult):
        result = _compute_pair(wheel, rail, settings, left)
        table_cache.store(key, result)
    return result


def pair_profiles(
    wheel: str,
    rail: str,
    *,
    inclination: float,
    gauge: float,
    flange_back_spacing: float,
    nominal_radius: float,
) -> tuple:
    """The profiles of a named pair as the contact geometry takes them, and the track they sit on.

    Returns
    -------
    (wheel, rail, track, own, note)
        The wheel with ``nominal_radius``, the rail, the :class:`Track` with the inclination actually
        applied (:func:`applied_inclination`: a rail already inclined is not canted again), the rail's own
        inclination and the notice about it ("" when none).
    """
    w = _with_radius(load_profile(wheel, "wheel"), nominal_radius)
    r = load_profile(rail, "rail")
    applied, own, note = applied_inclination(r, inclination, rail)
    track = Track(gauge=gauge, inclination=applied, flange_back_spacing=flange_back_spacing)
    return w, r, track, own, note


def _compute_pair(wheel: str, rail: str, settings: PairSettings, left: LeftSide | None = None) -> PairResult:
    """Solve the contact geometry of a pair and build its runtime table and conicity curve.

    ``left``: the left wheel, rail and radius when they differ from the right ones.
    """
    inclination, gauge, flange_back_spacing = settings.inclination, settings.gauge, settings.flange_back_spacing
    nominal_radius, normal_load = settings.nominal_radius, settings.normal_load
    young_modulus, poisson, half_range = settings.young_modulus, settings.poisson, settings.half_range
    y = np.linspace(-half_range, half_range, settings.points)
    w, r, track, own, note = pair_profiles(
        wheel,
        rail,
        inclination=inclination,
        gauge=gauge,
        flange_back_spacing=flange_back_spacing,
        nominal_radius=nominal_radius,
    )
    lw = lr = None
    wheel_name, rail_name = wheel, rail
    if left is not None:
        lw = _with_radius(load_profile(left.wheel, "wheel") if left.wheel != wheel else w, left.radius)
        lr = load_profile(left.rail, "rail") if left.rail != rail else r
        if lr is not r and applied_inclination(lr, inclination, left.rail)[0] != track.inclination:
            raise ContactGeometryError(
                f"rails {rail} and {left.rail}: one is inclined in its own coordinates and the other is not; give"
                " both uncanted (or both canted) so that one rail inclination applies to both"
            )
        if left.wheel != wheel:
            wheel_name = f"{wheel}|{left.wheel}"
        if left.radius != nominal_radius:
            wheel_name += f" (left r {1e3 * left.radius:.2f} mm)"
        if left.rail != rail:
            rail_name = f"{rail}|{left.rail}"
    if own:
        description = f"{wheel_name}/{rail_name} {_ratio(own)} (the rail file's own)"
    else:
        description = (
            f"{wheel_name}/{rail_name} 1:{1 / inclination:g}" if inclination > 0 else f"{wheel_name}/{rail_name}"
        )
    if gauge != Track.gauge or flange_back_spacing != Track.flange_back_spacing:
        description += f", gauge {1e3 * gauge:g} mm, flange-back spacing {1e3 * flange_back_spacing:g} mm"
    geom = contact_geometry(
        w,
        r,
        y,
        track=track,
        normal_load=normal_load,
        young_modulus=young_modulus,
        poisson=poisson,
        description=description,
        left_wheel=lw,
        left_rail=lr,
    )
    try:
        table = geometry_table(geom, poisson, centre_radius=nominal_radius)
    except ValueError as exc:
        raise ContactGeometryError(f"contact geometry {description}: the runtime table: {exc}") from None
    try:
        conicity = conicity_by_amplitude(y, geom.delta_r, nominal_radius, geom.contact_spacing)
    except ValueError as exc:
        raise ContactGeometryError(
            f"contact geometry {description}: no equivalent conicity: {exc}; the rolling-radius difference of this"
            " pair does not restore the wheelset: check that the profiles are a smooth wheel and rail"
        ) from None
    return PairResult(geom, table, conicity, own, (note,) if note else ())


def _with_radius(wheel, radius: float):
    from dataclasses import replace

    return replace(wheel, nominal_radius=radius) if wheel.nominal_radius != radius else wheel
