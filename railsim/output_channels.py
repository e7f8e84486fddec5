"""What each output channel of a run is, read from the derivation's metadata (no channel name is read for it).

In: a :class:`railsim.simulation_result.SimulationResult` whose output
channels are computed or loaded (its ``output_info``: per channel the
``quantity``, see :data:`modelgen.system.OUTPUT_QUANTITIES`, and the
``body``, ``side`` or ``element`` it belongs to), or a model
(``model.output_info``).
Out: :func:`output_info` (one entry per channel, in channel order),
:func:`channels` (the columns of one quantity), :func:`wheel_channels`
(one quantity by wheel: (wheelset, side) -> column) and
:func:`element_channels` (one quantity by suspension element).

Fallback. A result read from a file written before the channels said what
they are records only their names, units and descriptions; its entries are
then rebuilt from the vehicle's naming (``Q_L1`` the wheel load of the left
wheel of ``w1``, ``sumY_1`` the track-shifting force of ``w1``,
``<element>_deflection`` / ``<element>_engaged``, ``ay_<body>``, any other
name an element force): :func:`info_from_names` is the only place in railsim
that reads what a channel is from its name.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence

#: The fields of a channel's entry: what the model records of it (its unit, description and role).
OUTPUT_FIELDS = ("name", "unit", "description", "quantity", "body", "side", "element")
#: The fields that say what a channel is (stored as attributes of its variable in result files).
ROLE_FIELDS = OUTPUT_FIELDS[3:]

#: Name prefix of each per-wheel channel in the vehicle's naming (the fallback only).
_WHEEL_PREFIXES = {
    "Q": "wheel load",
    "Y": "lateral wheel force",
    "N": "normal force",
    "Tx": "longitudinal creep force",
    "Ty": "lateral creep force",
    "Msp": "spin creep moment",
    "YQ": "derailment quotient",
}
_WHEEL = re.compile(r"^(Q|Y|N|Tx|Ty|Msp|YQ)_([LR])(\w+)$")
_AXLE = re.compile(r"^sumY_(\w+)$")
_ACCELERATION = re.compile(r"^a([yz])_(\w+)$")


def _entry(name: str, unit: str, description: str, quantity: str, body="", side="", element="") -> dict:
    return dict(zip(OUTPUT_FIELDS, (name, unit, description, quantity, body, side, element), strict=True))


def info_from_names(
    names: Iterable[str], units: Sequence[str] | None = None, descriptions: Sequence[str] | None = None
) -> list[dict]:
    """Channel entries rebuilt from the vehicle's naming, for results whose file does not say (the fallback)."""
    names = list(names)
    units = list(units or [""] * len(names))
    descriptions = list(descriptions or [""] * len(names))
    out = []
    for name, unit, desc in zip(names, units, descriptions, strict=True):
        if m := _WHEEL.match(name):
            prefix, side, suffix = m.groups()
            out.append(_entry(name, unit, desc, _WHEEL_PREFIXES[prefix], f"w{suffix}", side))
        elif m := _AXLE.match(name):
            out.append(_entry(name, unit, desc, "track-shifting force", f"w{m.group(1)}"))
        elif m := _ACCELERATION.match(name):
            what = "lateral" if m.group(1) == "y" else "vertical"
            out.append(_entry(name, unit, desc, f"{what} acceleration", m.group(2)))
        elif name.endswith(("_deflection", "_engaged")):
            element, _, what = name.rpartition("_")
            out.append(_entry(name, unit, desc, f"element {what}", element=element))
        else:
            out.append(_entry(name, unit, desc, "element force", element=name))
    return out


def output_info(source) -> list[dict]:
    """One entry per output channel of ``source`` (a result or a model), in channel order.

    The entries the model or the file recorded; for an older file without
    them, those :func:`info_from_names` rebuilds.
    """
    names = list(getattr(source, "output_names", []))
    info = list(getattr(source, "output_info", []) or [])
    if [i.get("name") for i in info] == names and all(i.get("quantity") for i in info):
        return info
    return info_from_names(names, getattr(source, "output_units", None), getattr(source, "output_descriptions", None))


def channels(source, quantity: str) -> list[tuple[int, dict]]:
    """(column, entry) of every channel of ``quantity``, in channel order."""
    return [(j, i) for j, i in enumerate(output_info(source)) if i["quantity"] == quantity]


def wheel_channels(source, quantity: str) -> dict[tuple[str, str], int]:
    """Column of ``quantity`` (e.g. ``wheel load``) of every wheel, by (wheelset, side), in channel order."""
    return {(i["body"], i["side"]): j for j, i in channels(source, quantity)}


def element_channels(source, quantity: str) -> dict[str, int]:
    """Column of ``quantity`` (e.g. ``element engaged``) of every suspension element that has one, by element."""
    return {i["element"]: j for j, i in channels(source, quantity)}
