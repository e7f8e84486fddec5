"""Roles of a vehicle's states, read from the derivation's metadata (no state name is read for its role).

In: a compiled model (``model.state_info``: per state its kind, body, DOF
and SI unit; ``model.metadata["wheelsets"]``; the Jacobian sparsity), a
:class:`railsim.simulate.SimulationResult` (the roles of the model that
computed it), or a :class:`StateRoles`.
Out: :class:`StateRoles` (:func:`state_roles`) and the selections the
analyses and figures use: :func:`lateral_displacements` (the paper's Fig. 8
DOFs), :func:`wheelset_lateral`, :func:`leading_wheelset_lateral` (the
paper's y_w1), :func:`bogie_dofs`, :func:`vehicle_dofs` (the paper's
numbering of 17 DOFs), the velocity of a position
(:meth:`StateRoles.velocity_of`) and :func:`is_rotation`.

Bodies. The wheelsets are the metadata's ``wheelsets`` (the bodies of the
wheel–rail contacts; without that entry the bodies with a spin state).  The
metadata does not say which of the other bodies are bogie frames, so that
is read off the model's structure: a *frame* is a body coupled directly to
a wheelset — one of its positions or velocities enters the wheelset's
equations of motion (a non-zero of the Jacobian sparsity) — and its
*bogie* is the wheelsets so coupled; every other body is a *car body*.
Bodies are listed in state order.

Fallback. A result whose model is not at hand (loaded from a file, or
built by hand) records only ``state_names`` and perhaps ``state_units``.
Its roles are then rebuilt from the names by the vehicle's naming
(``<dof>_<body>`` positions, ``d<position>`` their velocities, a
displacement without a velocity a damper's internal state, wheelsets
``w<i>``, frames ``f<i>``): :func:`roles_from_names` is the only place in
railsim that reads a role from a state's name, and the recorded units take
precedence over the names'.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

#: Kinds of bodies: the wheelsets, the bogie frames (coupled to wheelsets) and the car bodies (the rest).
BODY_KINDS = ("wheelset", "frame", "car body")


@dataclass(frozen=True, eq=False)
class StateRoles:
    """The role of every state of a model and the kinds of its bodies.

    Attributes
    ----------
    info : tuple of dict
        Per state, in state order: ``name``, ``kind`` (``position``,
        ``velocity``, ``internal`` or ``state``), ``body``, ``dof``, ``unit``
        (SI: m, rad, m/s, rad/s) and ``spin`` (see
        :func:`modelgen.generated.state_info`).
    body_kinds : dict of str to str
        Kind (one of :data:`BODY_KINDS`) of every body with position states, in state order.
    bogies : tuple of (str, tuple of str)
        Each frame with the wheelsets of its bogie, in state order.
    """

    info: tuple[dict, ...]
    body_kinds: dict[str, str] = field(default_factory=dict)
    bogies: tuple[tuple[str, tuple[str, ...]], ...] = ()

    def __post_init__(self) -> None:
        object.__setattr__(self, "info", tuple(self.info))
        object.__setattr__(self, "_index", {i["name"]: k for k, i in enumerate(self.info)})
        velocities = {(i["body"], i["dof"]): i["name"] for i in self.info if i["kind"] == "velocity"}
        object.__setattr__(
            self,
            "_velocity",
            {i["name"]: velocities.get((i["body"], i["dof"])) for i in self.info if i["kind"] == "position"},
        )

    @property
    def names(self) -> tuple[str, ...]:
        """The state names, in state order."""
        return tuple(i["name"] for i in self.info)

    def role(self, name: str) -> dict:
        """The ``info`` entry of state ``name``; KeyError naming it if there is none."""
        try:
            return self.info[self._index[name]]
        except KeyError:
            raise KeyError(f"no state {name!r}") from None

    def unit(self, name: str) -> str:
        """SI unit of state ``name`` ("" when the model does not say)."""
        return self.role(name)["unit"]

    @property
    def units(self) -> dict[str, str]:
        """SI unit of every state by name, in state order."""
        return {i["name"]: i["unit"] for i in self.info}

    def of_kind(self, *kinds: str) -> tuple[str, ...]:
        """The states of the given kinds (``position``, ``velocity``, ``internal``, ``state``), in state order."""
        return tuple(i["name"] for i in self.info if i["kind"] in kinds)

    def bodies(self, kind: str | None = None) -> tuple[str, ...]:
        """The bodies of one kind (:data:`BODY_KINDS`; all for None), in state order."""
        if kind is not None and kind not in BODY_KINDS:
            raise ValueError(f"body kind must be one of {', '.join(BODY_KINDS)}, got {kind!r}")
        return tuple(b for b, k in self.body_kinds.items() if kind is None or k == kind)

    def positions(
        self, dof: str | None = None, body_kind: str | None = None, *, body: str | None = None
    ) -> tuple[str, ...]:
        """Position states, in state order: of one DOF (``y``, ``psi``, ...), of the bodies of one kind
        (:data:`BODY_KINDS`) and of one body where given."""
        bodies = set(self.bodies(body_kind)) if body is None else {body}
        return tuple(
            i["name"]
            for i in self.info
            if i["kind"] == "position" and (dof is None or i["dof"] == dof) and i["body"] in bodies
        )

    def lateral(self, body_kind: str | None = None) -> tuple[str, ...]:
        """Lateral displacements [m] (DOF ``y``) of the bodies of one kind (all bodies for None), in state order."""
        return self.positions("y", body_kind)

    def velocity_of(self, name: str) -> str | None:
        """The velocity state of position ``name`` (same body and DOF), None when it has none."""
        return self._velocity.get(name)


def is_rotation(info: dict | str) -> bool:
    """True for an angle or angular rate (SI unit ``rad``, ``rad/s``), False otherwise.

    Parameters
    ----------
    info : dict or str
        A state's role (its ``unit`` is read) or an SI unit.
    """
    unit = info["unit"] if isinstance(info, dict) else str(info)
    return unit.partition("/")[0] == "rad"


# ---------------------------------------------------------------------------
# roles of a model, of a result, and the one fallback from names
# ---------------------------------------------------------------------------

_MODEL_ROLES: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def state_roles(source) -> StateRoles:
    """The roles of the states of a model, of a result, or of a list of state names.

    Parameters
    ----------
    source : CompiledODE, SimulationResult, StateRoles or sequence of str
        A model (its ``state_info``, ``metadata["wheelsets"]`` and Jacobian
        sparsity); a result (the roles of its ``model``, when that has the
        result's states; otherwise :func:`roles_from_names` of its
        ``state_names`` and ``state_units``); roles (returned as given); or
        state names (:func:`roles_from_names`).

    Returns
    -------
    StateRoles
    """
    if isinstance(source, StateRoles):
        return source
    if hasattr(source, "state_info") and hasattr(source, "jacobian_sparsity"):
        return _model_roles(source)
    names = getattr(source, "state_names", None)
    if names is not None:
        model = getattr(source, "model", None)
        if model is not None and hasattr(model, "state_info") and list(model.state_names) == list(names):
            return _model_roles(model)
        return roles_from_names(names, getattr(source, "state_units", None))
    if isinstance(source, Sequence) and not isinstance(source, str) and all(isinstance(n, str) for n in source):
        return roles_from_names(source)
    raise TypeError(f"no state roles in {type(source).__name__!r}: give a model, a result or state names")


def _model_roles(model) -> StateRoles:
    try:
        cached = _MODEL_ROLES.get(model)
    except TypeError:  # not weak-referenceable
        cached = None
    if cached is not None:
        return cached
    roles = _roles_of_model(model)
    try:
        _MODEL_ROLES[model] = roles
    except TypeError:
        pass
    return roles


def _roles_of_model(model) -> StateRoles:
    info = [dict(i) for i in model.state_info]
    bodies = list(dict.fromkeys(i["body"] for i in info if i["kind"] == "position" and i["body"]))
    metadata = getattr(model, "metadata", None)
    listed = metadata.get("wheelsets") if isinstance(metadata, dict) else None
    if listed is None:
        listed = [i["body"] for i in info if i.get("spin")]
    wheelsets = [b for b in bodies if b in set(listed)]
    coupled = _coupling(model, info, bodies, wheelsets) if wheelsets else {}
    kinds, bogies = {}, []
    for b in bodies:
        if b in wheelsets:
            kinds[b] = "wheelset"
        elif coupled.get(b):
            kinds[b] = "frame"
            bogies.append((b, tuple(coupled[b])))
        else:
            kinds[b] = "car body"
    return StateRoles(tuple(info), kinds, tuple(bogies))


def _coupling(model, info: list[dict], bodies: list[str], wheelsets: list[str]) -> dict[str, list[str]]:
    """The wheelsets whose accelerations depend on each non-wheelset body's positions or velocities."""
    pattern = model.jacobian_sparsity().tocsr()
    rows = {b: [k for k, i in enumerate(info) if i["body"] == b and i["kind"] == "velocity"] for b in wheelsets}
    out: dict[str, list[str]] = {}
    for b in bodies:
        if b in wheelsets:
            continue
        cols = [k for k, i in enumerate(info) if i["body"] == b and i["kind"] in ("position", "velocity")]
        out[b] = [w for w in wheelsets if rows[w] and pattern[rows[w]][:, cols].count_nonzero() > 0]
    return out


#: The coordinates of the vehicle's naming and their SI units (the fallback of :func:`roles_from_names`).
_NAMED_COORDINATES = {"x": "m", "y": "m", "z": "m", "phi": "rad", "beta": "rad", "psi": "rad", "theta": "rad"}


def roles_from_names(names: Iterable[str], units: Sequence[str] | None = None) -> StateRoles:
    """Roles rebuilt from state names: the fallback for a result without its model (e.g. loaded from a file).

    The only place in railsim that reads a role from a name; the vehicle's
    naming is assumed: ``<dof>_<body>`` is a position (DOF ``y``, ``z`` [m],
    ``phi``, ``beta``, ``psi`` [rad], ...), ``d<position>`` its velocity, a
    displacement without a velocity while other positions have theirs an
    internal state of a series damper [m], anything else a ``state`` with no
    unit; bodies ``w<i>`` are wheelsets, ``f<i>`` frames (the wheelsets
    shared out among them in order), the others car bodies.

    Parameters
    ----------
    names : iterable of str
        State names, in state order.
    units : sequence of str, optional
        The recorded SI unit of each state; where given (one per name) it
        takes precedence over the unit the name implies.

    Returns
    -------
    StateRoles
    """
    names = list(names)
    recorded = list(units or [])
    if len(recorded) != len(names):
        recorded = [""] * len(names)
    present = set(names)
    coordinate = {}
    for n in names:
        dof, sep, body = n.partition("_")
        if sep and body and dof in _NAMED_COORDINATES:
            coordinate[n] = (dof, body)
    has_velocities = any(("d" + n) in present for n in coordinate)
    info = []
    for n, unit in zip(names, recorded):
        if n in coordinate:
            dof, body = coordinate[n]
            internal = has_velocities and ("d" + n) not in present
            kind = "internal" if internal else "position"
            info.append(_entry(n, kind, "" if internal else body, dof, unit or _NAMED_COORDINATES[dof]))
        elif n.startswith("d") and n[1:] in coordinate:
            dof, body = coordinate[n[1:]]
            info.append(_entry(n, "velocity", body, dof, unit or _NAMED_COORDINATES[dof] + "/s"))
        else:
            info.append(_entry(n, "state", "", "", unit))
    bodies = list(dict.fromkeys(i["body"] for i in info if i["kind"] == "position"))
    kinds = {b: _named_body_kind(b) for b in bodies}
    wheelsets = [b for b in bodies if kinds[b] == "wheelset"]
    frames = [b for b in bodies if kinds[b] == "frame"]
    share = len(wheelsets) // len(frames) if frames and len(wheelsets) % len(frames) == 0 else 0
    bogies = tuple((f, tuple(wheelsets[k * share : (k + 1) * share])) for k, f in enumerate(frames))
    return StateRoles(tuple(info), kinds, bogies)


def _entry(name: str, kind: str, body: str, dof: str, unit: str) -> dict:
    return {"name": name, "kind": kind, "body": body, "dof": dof, "unit": unit, "spin": False}


def _named_body_kind(body: str) -> str:
    head, digits = body[:1], body[1:]
    if digits.isdigit() and head in ("w", "f"):
        return "wheelset" if head == "w" else "frame"
    return "car body"


# ---------------------------------------------------------------------------
# the selections the analyses use
# ---------------------------------------------------------------------------


def lateral_displacements(source) -> tuple[str, ...]:
    """Lateral displacements [m] of the wheelsets, frames and car bodies, in state order (the paper's Fig. 8).

    ``source`` is anything :func:`state_roles` takes.
    """
    return state_roles(source).lateral()


def wheelset_lateral(source) -> tuple[str, ...]:
    """Lateral displacements [m] of the wheelsets, in state order."""
    return state_roles(source).lateral("wheelset")


def leading_wheelset_lateral(source) -> str:
    """The lateral displacement [m] of the first wheelset in state order: the paper's y_w1, the DOF whose
    frequency, spectrum, Poincaré section and disturbance the analyses report; KeyError for a model without
    wheelsets."""
    lateral = wheelset_lateral(source)
    if not lateral:
        raise KeyError("the model has no wheelset with a lateral displacement")
    return lateral[0]


def bogie_dofs(source) -> dict[int, tuple[tuple[str, ...], tuple[str, ...]]]:
    """The lateral displacements [m] and yaw angles [rad] of the wheelsets and the frame of each bogie.

    Returns
    -------
    dict of int to (tuple of str, tuple of str)
        Bogie number (1 = the first frame in state order) -> (lateral
        displacements, yaw angles), each the bogie's wheelsets then its frame.
    """
    roles = state_roles(source)
    out = {}
    for k, (frame, wheelsets) in enumerate(roles.bogies, start=1):
        bodies = (*wheelsets, frame)
        out[k] = tuple(tuple(_position(roles, b, dof) for b in bodies) for dof in ("y", "psi"))
    return out


def _position(roles: StateRoles, body: str, dof: str) -> str:
    found = roles.positions(dof, body=body)
    if not found:
        raise KeyError(f"body {body!r} has no position DOF {dof!r}")
    return found[0]


def vehicle_dofs(source) -> tuple[str, ...]:
    """The paper's 17 DOFs in its numbering (Sect. 3.3): ``vehicle_dofs(...)[k]`` is DOF number k + 1.

    Translations first, the lateral displacements (wheelsets, frames, car
    body: DOFs 1–7); then the rotations: wheelset yaw (8–11), frame roll
    (12–13), frame yaw (14–15), car-body roll (16) and yaw (17).
    """
    roles = state_roles(source)
    car = tuple(n for b in roles.bodies("car body") for dof in ("phi", "psi") for n in roles.positions(dof, body=b))
    return (
        *roles.lateral(),
        *roles.positions("psi", "wheelset"),
        *roles.positions("phi", "frame"),
        *roles.positions("psi", "frame"),
        *car,
    )
