"""What each output channel of a run is, read from the derivation's metadata (no channel name is read for it).

In: a :class:`railsim.running.result.SimulationResult` whose output
channels are computed or loaded (its ``output_info``: per channel the
``quantity``, see :data:`modelgen.system.OUTPUT_QUANTITIES`, and the
``body``, ``side`` or ``element`` it belongs to), or a model
(``model.output_info``).
Out: :func:`output_info` (one entry per channel, in channel order),
:func:`channels` (the columns of one quantity), :func:`wheel_channels`
(one quantity by wheel: (wheelset, side) -> column) and
:func:`element_channels` (one quantity by suspension element).
"""

from __future__ import annotations

from railsim.errors import InputError

#: The fields of a channel's entry: what the model records of it (its unit, description and role).
OUTPUT_FIELDS = ("name", "unit", "description", "quantity", "body", "side", "element")
#: The fields that say what a channel is (stored as attributes of its variable in result files).
ROLE_FIELDS = OUTPUT_FIELDS[3:]

def output_info(source) -> list[dict]:
    """One entry per output channel of ``source`` (a result or a model), in channel order.

    The entries the model or the file recorded.

    Raises
    ------
    ValueError
        If ``source`` does not say what its channels are (its entries do not
        match its channel names).
    """
    names = list(getattr(source, "output_names", []))
    info = list(getattr(source, "output_info", []) or [])
    if [i.get("name") for i in info] == names and all(i.get("quantity") for i in info):
        return info
    raise InputError(
        "the result does not say what its output channels are: compute them from its model "
        "(result.compute_outputs()) or save it again with outputs=True"
    )


def channels(source, quantity: str) -> list[tuple[int, dict]]:
    """(column, entry) of every channel of ``quantity``, in channel order."""
    return [(j, i) for j, i in enumerate(output_info(source)) if i["quantity"] == quantity]


def wheel_channels(source, quantity: str) -> dict[tuple[str, str], int]:
    """Column of ``quantity`` (e.g. ``wheel load``) of every wheel, by (wheelset, side), in channel order."""
    return {(i["body"], i["side"]): j for j, i in channels(source, quantity)}


def element_channels(source, quantity: str) -> dict[str, int]:
    """Column of ``quantity`` (e.g. ``element engaged``) of every suspension element that has one, by element."""
    return {i["element"]: j for j, i in channels(source, quantity)}
