"""Contact names, parsed in one place: what ``--contact``, ``load_vehicle(contact=...)`` and studies accept.

In: a name such as ``S1002/60E1``, ``flanged-cone:0.05/60E1``,
``conical:0.05``, ``conical:0.05/60E1``, ``/data/w.prw::/data/r.prr`` or a
wheel alone (``S1002``, a wheel file, ``flanged-cone:0.03``).
Out: :class:`ContactName` — either the analytic cone (``conical:<lambda>``
alone: Δr = 2λy, no flange, :func:`railsim.contact.tables.conical_table`)
or a (wheel, rail) pair of profile names or files for the contact-geometry
solver, or ``table:FILE``, contact functions tabulated by another tool
(:mod:`railsim.contact.table_file`), or ``FILE.toml``, a contact per
wheelset and wheel (:mod:`railsim.contact.contact_set`).
``conical:<lambda>`` with a rail is the conical wheel *profile* on that
rail, solved like any pair; a wheel alone runs on :data:`DEFAULT_RAIL`.

Pair rules, in order:

1. ``WHEEL::RAIL`` or ``WHEEL,RAIL``: split at the (first) ``::``, else at
   the (first) comma; either side may be any path.
2. ``WHEEL/RAIL``: split at the first ``/`` whose left part is a built-in
   wheel name (:data:`WHEEL_PREFIXES`) or an existing file; failing that, at
   the first ``/`` whose left part ends in a profile-file suffix, so that a
   missing file is reported by name rather than as a bad pair.
3. A name without a separator, or a wheel file alone, is a wheel on the
   default rail.

The profiles themselves are read by :func:`railsim.contact.profile_io.load_profile`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

from railsim.contact.profile_io import PROFILE_SUFFIXES, RAIL_NAMES, split_options
from railsim.errors import InputError

#: The rail a wheel named alone runs on.
DEFAULT_RAIL = "60E1"
#: Separators of a profile pair that never occur in a profile name, tried before ``/``.
PAIR_SEPARATORS = ("::", ",")
#: Built-in wheel names and name prefixes (case-insensitive).
WHEEL_PREFIXES = ("s1002", "conical:", "flanged-cone:")
#: The analytic cone's prefix.
CONICAL = "conical:"
#: The prefix of tabulated contact functions (:mod:`railsim.contact.table_file`).
TABLE = "table:"


@dataclass(frozen=True)
class ContactName:
    """A parsed contact name: the analytic cone (``conicity``) or a profile pair (``wheel``, ``rail``)."""

    text: str
    conicity: float | None = None
    wheel: str | None = None
    rail: str | None = None
    table: str | None = None
    contact_set: str | None = None

    @property
    def analytic(self) -> bool:
        """True for the analytic cone (``conical:<lambda>`` alone)."""
        return self.conicity is not None


def parse_contact(name: str) -> ContactName:
    """Parse a contact name (see the module docstring); :class:`InputError` naming it when it is malformed."""
    text = name.strip()
    if not text:
        raise InputError("contact '': expected WHEEL/RAIL (e.g. S1002/60E1), a wheel name or conical:<conicity>")
    if text.lower().endswith(".toml"):
        return ContactName(text, contact_set=text)
    if text.lower().startswith(TABLE):
        path = text[len(TABLE) :].strip()
        if not path:
            raise InputError(f"contact {name!r}: expected table:FILE, a file of tabulated contact functions")
        return ContactName(text, table=path)
    if text.lower().startswith(CONICAL) and not any(sep in text for sep in (*PAIR_SEPARATORS, "/")):
        value = text[len(CONICAL) :]
        try:
            lam = float(value)
        except ValueError:
            raise InputError(f"contact {name!r}: expected conical:<conicity>, e.g. conical:0.05") from None
        if not (math.isfinite(lam) and lam > 0):
            raise InputError(f"contact {name!r}: the conicity must be a positive number, got {value!r}")
        return ContactName(text, conicity=lam)
    wheel, rail = split_pair(text)
    return ContactName(text, wheel=wheel, rail=rail)


def split_pair(name: str) -> tuple[str, str]:
    """A profile-pair name split into (wheel, rail) by the rules of the module docstring."""
    text = name.strip()
    if not text:
        raise InputError("contact '': expected WHEEL/RAIL (e.g. S1002/60E1), a wheel name or conical:<conicity>")
    for sep in PAIR_SEPARATORS:
        if sep in text:
            wheel, _, rail = text.partition(sep)
            if not wheel.strip() or not rail.strip():
                raise InputError(f"contact {name!r}: expected WHEEL{sep}RAIL with a wheel and a rail on either side")
            return wheel.strip(), rail.strip()
    if "/" not in text:
        return text, DEFAULT_RAIL
    cuts = [i for i, ch in enumerate(text) if ch == "/" and 0 < i < len(text) - 1]
    for i in cuts:
        if _is_wheel(text[:i]):
            return text[:i], text[i + 1 :]
    if _is_wheel(text):  # a wheel file alone
        return text, DEFAULT_RAIL
    for i in cuts:
        if Path(split_options(text[:i])[0]).suffix.lower() in PROFILE_SUFFIXES:
            return text[:i], text[i + 1 :]
    raise InputError(
        f"contact {name!r}: expected WHEEL/RAIL (e.g. S1002/60E1 or flanged-cone:0.05/60E1) with a known wheel name"
        " or an existing wheel file before a '/'; for file paths write WHEEL::RAIL or use --wheel FILE --rail FILE"
    )


def _is_wheel(text: str) -> bool:
    """Whether ``text`` names a built-in wheel profile (value not checked) or an existing file."""
    low = text.strip().lower()
    if low == WHEEL_PREFIXES[0] or low.startswith(WHEEL_PREFIXES[1:]):
        return True
    try:
        return Path(split_options(text)[0]).expanduser().is_file()
    except (OSError, ValueError):
        return False


def is_builtin_profile(name: str) -> bool:
    """Whether ``name`` is a built-in wheel or rail profile (``S1002``, ``conical:…``, ``60E1`` …), not a file."""
    low = name.strip().lower()
    return low == WHEEL_PREFIXES[0] or low.startswith(WHEEL_PREFIXES[1:]) or low in {n.lower() for n in RAIL_NAMES}


def anchored_path(path: str, base: Path) -> str:
    """A profile or table file named relative to a file in the folder ``base``, as a path from there.

    Built-in profile names and absolute paths stay as they are; options in brackets (``w.txt[mirror]``)
    are kept.
    """
    text = path.strip()
    file, sep, options = text.partition("[")
    candidate = Path(file.strip()).expanduser()
    if is_builtin_profile(text) or candidate.is_absolute():
        return text
    return str((base / candidate).resolve()) + sep + options


def anchored(name: str, base: Path) -> str:
    """A contact name with its relative file paths made absolute against the folder ``base`` where they exist.

    A study file names its contact relative to itself: ``table:functions.csv``, ``wheels.toml`` or a profile
    pair of files (rewritten as ``WHEEL::RAIL``).  Names, and paths not found under ``base``, stay as they
    are (they are looked up where the command runs, and refused there if missing).
    """

    def here(path: str) -> str:
        found = anchored_path(path, base)
        return found if Path(found.partition("[")[0]).is_file() else path.strip()

    text = name.strip()
    if text.lower().startswith(TABLE):
        return TABLE + here(text[len(TABLE) :])
    if text.lower().endswith(".toml"):
        return here(text)
    if text.lower().startswith(CONICAL) and not any(sep in text for sep in (*PAIR_SEPARATORS, "/")):
        return text
    try:
        wheel, rail = split_pair(text)
    except InputError:
        return text
    new_wheel, new_rail = here(wheel), here(rail)
    return text if (new_wheel, new_rail) == (wheel, rail) else f"{new_wheel}::{new_rail}"
