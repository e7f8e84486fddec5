"""A contact per wheelset and per wheel: measured wheels that differ, from a TOML file.

In: a TOML file (``--contact wheels.toml`` on every command that builds a
vehicle) that says, for the whole vehicle and for single wheelsets, which
wheel profile runs on which rail, per side::

    # every wheel and rail unless a wheelset says otherwise
    wheel = "S1002"
    rail = "60E1"             # or rail_left / rail_right: a rail per side

    [wheelset.w1]             # the leading wheelset (its body name in the spec)
    wheel_left = "measured/w1_left.txt"
    wheel_right = "measured/w1_right.txt"
    radius_left_mm = 430.4    # a radius difference of the axle's two wheels

    [wheelset.w3]
    contact = "table:w3_functions.csv"   # or any contact name (conical:0.05, S1002/60E1)

Paths are relative to the TOML file.  Every profile is given in the
right-hand convention (the left ones are mirrored; see
:func:`railsim.contact.geometry.contact_geometry`).
Out: :class:`ContactSet`, the runtime table of each wheelset in the
vehicle's wheelset order, made by ``resolve`` (the vehicle's contact
resolution: the model's r_0, N_0, elastic constants and track).
Errors: one line naming the file, the table and the field.
"""

from __future__ import annotations

import math
import tomllib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path

from railsim.contact.names import anchored, anchored_path
from railsim.contact.tables import ContactTable
from railsim.errors import InputError

#: The keys of the vehicle-wide block and of a ``[wheelset.<name>]`` block.
SIDE_KEYS = ("wheel", "wheel_left", "wheel_right", "rail", "rail_left", "rail_right")
WHEELSET_KEYS = (*SIDE_KEYS, "contact", "radius_left_mm", "radius_right_mm")
#: Largest contact-set file [bytes].
MAX_FILE_BYTES = 1024**2


@dataclass(frozen=True)
class WheelsetContact:
    """What one wheelset runs on: a contact name, or a profile per side (names or paths) and wheel radii [m]."""

    contact: str | None = None
    wheel_left: str = "S1002"
    wheel_right: str = "S1002"
    rail_left: str = "60E1"
    rail_right: str = "60E1"
    radius_left: float | None = None
    radius_right: float | None = None

    def label(self) -> str:
        """A short name: the contact, or ``right|left`` per side where they differ."""
        if self.contact is not None:
            return self.contact

        def both(right: str, left: str) -> str:
            return right if right == left else f"{Path(right).name}|{Path(left).name}"

        text = f"{both(self.wheel_right, self.wheel_left)}/{both(self.rail_right, self.rail_left)}"
        radii = [f"r_{s} {1e3 * r:.2f} mm" for s, r in (("R", self.radius_right), ("L", self.radius_left)) if r]
        return text + (f" ({', '.join(radii)})" if radii else "")


@dataclass(frozen=True)
class ContactSet:
    """The runtime contact table of every wheelset, by wheelset name (the vehicle's order), and a name.

    Attributes
    ----------
    tables : dict of str to ContactTable
        Wheelset body name -> its table.
    description : str
        ``wheels.toml: w1 S1002|w1_left.txt/60E1, w2..w4 S1002/60E1`` (what headlines and files show).
    """

    tables: Mapping[str, ContactTable]
    description: str


def _where(path: Path, block: str, key: str | None = None) -> str:
    return f"{path}: {block}" + (f", field '{key}'" if key else "")


def _string(path: Path, block: str, data: dict, key: str) -> str | None:
    if key not in data:
        return None
    value = data[key]
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"{_where(path, block, key)}: expected a profile name or file, got {value!r}")
    return value.strip()


def _radius(path: Path, block: str, data: dict, key: str) -> float | None:
    if key not in data:
        return None
    value = data[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InputError(f"{_where(path, block, key)}: expected a radius in mm, got {value!r}")
    if not 200.0 < value < 700.0:
        raise InputError(f"{_where(path, block, key)}: {value!r} mm is not a wheel radius (200..700 mm)")
    return 1e-3 * float(value)


def _block(path: Path, block: str, data: dict, base: WheelsetContact | None) -> WheelsetContact:
    for key in data:
        if key not in WHEELSET_KEYS:
            raise InputError(f"{_where(path, block)}: unknown field {key!r} (expected {', '.join(WHEELSET_KEYS)})")
    values = {k: _string(path, block, data, k) for k in (*SIDE_KEYS, "contact")}
    if values["contact"] is not None and any(values[k] is not None for k in SIDE_KEYS):
        raise InputError(f"{_where(path, block)}: give either 'contact' or the profiles (wheel, rail), not both")
    for kind in ("wheel", "rail"):
        if values[kind] is not None and (values[f"{kind}_left"] or values[f"{kind}_right"]):
            raise InputError(f"{_where(path, block, kind)}: give '{kind}' or '{kind}_left'/'{kind}_right', not both")
    if values["contact"] is not None:
        return WheelsetContact(contact=anchored(values["contact"], path.parent))
    inherit = base if base is not None and base.contact is None else WheelsetContact()

    def side(kind: str, s: str) -> str:
        given = values[f"{kind}_{s}"] or values[kind]
        return anchored_path(given, path.parent) if given is not None else getattr(inherit, f"{kind}_{s}")

    return WheelsetContact(
        None,
        side("wheel", "left"),
        side("wheel", "right"),
        side("rail", "left"),
        side("rail", "right"),
        _radius(path, block, data, "radius_left_mm") or inherit.radius_left,
        _radius(path, block, data, "radius_right_mm") or inherit.radius_right,
    )


def read_contact_set(path: str | Path, wheelsets: list[str]) -> dict[str, WheelsetContact]:
    """What each wheelset of a vehicle runs on, from a contact-set TOML (module docstring).

    Parameters
    ----------
    path : str or Path
        The TOML file.
    wheelsets : list of str
        The vehicle's wheelsets (body names, e.g. ``w1`` … ``w4``).

    Raises
    ------
    InputError
        One line naming the file, block and field: a TOML error, an unknown field or wheelset, a field that
        is not a profile name or a radius.
    """
    p = Path(path).expanduser()
    try:
        if p.stat().st_size > MAX_FILE_BYTES:
            raise InputError(f"{p}: a contact set of {p.stat().st_size} bytes is too large for a TOML of profile names")
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{p}: no such contact-set file") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{p}: cannot read the contact-set file ({exc.__class__.__name__})") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{p}: not valid TOML ({str(exc).splitlines()[0]})") from None
    blocks = data.get("wheelset", {})
    if not isinstance(blocks, dict):
        raise InputError(f"{_where(p, 'wheelset')}: expected [wheelset.<name>] blocks, one per wheelset")
    unknown = [w for w in blocks if w not in wheelsets]
    if unknown:
        raise InputError(
            f"{_where(p, f'[wheelset.{unknown[0]}]')}: the vehicle has no wheelset {unknown[0]!r}"
            f" (its wheelsets: {', '.join(wheelsets)})"
        )
    vehicle = _block(p, "the vehicle block", {k: v for k, v in data.items() if k != "wheelset"}, None)
    out = {}
    for w in wheelsets:
        given = blocks.get(w)
        if given is not None and not isinstance(given, dict):
            raise InputError(f"{_where(p, f'[wheelset.{w}]')}: expected a table of fields")
        out[w] = vehicle if given is None else _block(p, f"[wheelset.{w}]", given, vehicle)
    return out


def describe(path: str | Path, contacts: Mapping[str, WheelsetContact]) -> str:
    """``wheels.toml: w1 A|B/60E1; w2, w3, w4 S1002/60E1`` (wheelsets grouped by what they run on)."""
    groups: dict[str, list[str]] = {}
    for w, c in contacts.items():
        groups.setdefault(c.label(), []).append(w)
    return f"{Path(path).name}: " + "; ".join(f"{', '.join(ws)} {label}" for label, ws in groups.items())


def contact_set(
    path: str | Path, wheelsets: list[str], resolve: Callable[[WheelsetContact], ContactTable]
) -> ContactSet:
    """The :class:`ContactSet` of a TOML file: each distinct wheelset contact resolved once."""
    contacts = read_contact_set(path, wheelsets)
    made: dict[WheelsetContact, ContactTable] = {}
    tables = {}
    for w, c in contacts.items():
        if c not in made:
            made[c] = resolve(c)
        tables[w] = made[c]
    return ContactSet(tables, describe(path, contacts))
