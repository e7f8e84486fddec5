"""Roles of a vehicle's states and bodies, as the spec declares them (nothing is read from a name or guessed).

In: a compiled model (``model.state_info``: per state its kind, body, DOF
and SI unit; ``model.metadata["bodies"]``: each body's declared ``role``,
``wheelset``, ``frame`` or ``car_body``, and a wheelset's ``bogie``), a
:class:`railsim.running.simulate.SimulationResult` (the roles of the model that
computed it, which it also stores in its file), or a :class:`StateRoles`.
Out: :class:`StateRoles` (:func:`state_roles`) and the selections the
analyses and figures use: :func:`lateral_displacements` (the paper's Fig. 8
DOFs), :func:`wheelset_lateral`, :func:`leading_wheelset_lateral` (the
paper's y_w1), :func:`bogie_dofs`, :func:`vehicle_dofs` (the paper's
numbering of 17 DOFs), the velocity of a position
(:meth:`StateRoles.velocity_of`) and :func:`is_rotation`.

A model without declared bodies (:func:`modelgen.build_ode`) has states of
kind ``state`` and no bodies; samples without any model are described by
:meth:`StateRoles.plain` (names and units, no bodies).
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable
from dataclasses import dataclass, field

import numpy as np

from railsim.errors import InputError, UnknownNameError

#: Kinds of bodies, as a spec's ``role`` field names them (:data:`modelgen.spec.BODY_ROLES` but ``fixed``).
BODY_KINDS = ("wheelset", "frame", "car_body")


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

    @classmethod
    def declared(cls, info: Iterable[dict], bodies: Iterable[dict]) -> StateRoles:
        """The roles of a model's states and bodies from its metadata.

        Parameters
        ----------
        info : iterable of dict
            ``state_info``: per state ``name``, ``kind``, ``body``, ``dof``, ``unit``, ``spin``.
        bodies : iterable of dict
            Per body ``name``, ``role`` (:data:`BODY_KINDS`) and ``bogie`` (a wheelset's frame, or None).
        """
        info = tuple(dict(i) for i in info)
        bodies = [dict(b) for b in bodies]
        with_positions = {i["body"] for i in info if i["kind"] == "position"}
        kinds = {b["name"]: b["role"] for b in bodies if b["name"] in with_positions and b["role"] in BODY_KINDS}
        bogies = tuple(
            (b["name"], tuple(w["name"] for w in bodies if w.get("bogie") == b["name"] and w["name"] in kinds))
            for b in bodies
            if kinds.get(b["name"]) == "frame"
        )
        return cls(info, kinds, bogies)

    @classmethod
    def plain(cls, names: Iterable[str], units: Iterable[str]) -> StateRoles:
        """Roles of states that belong to no declared body (e.g. columns of samples): names and SI units only."""
        names, units = list(names), list(units)
        if len(names) != len(units):
            raise InputError(f"{len(names)} names but {len(units)} units")
        info = tuple(
            {"name": n, "kind": "state", "body": "", "dof": "", "unit": str(u), "spin": False}
            for n, u in zip(names, units)
        )
        return cls(info)

    def bodies_metadata(self) -> list[dict]:
        """The bodies as :meth:`declared` reads them (name, role, bogie): what a result file stores."""
        bogie_of = {w: frame for frame, wheelsets in self.bogies for w in wheelsets}
        return [{"name": b, "role": k, "bogie": bogie_of.get(b)} for b, k in self.body_kinds.items()]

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
            raise UnknownNameError(f"no state {name!r}") from None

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
            raise InputError(f"body kind must be one of {', '.join(BODY_KINDS)}, got {kind!r}")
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
    """The roles of the states of a model or of a result.

    Parameters
    ----------
    source : CompiledODE, SimulationResult or StateRoles
        A model (its ``state_info`` and declared ``bodies``); a result (the
        roles of its ``model`` when that has the result's states, otherwise
        the roles it stores, as read from its file, or for a result that
        records only its states' units, :meth:`StateRoles.plain` of those);
        or roles (returned as given).

    Returns
    -------
    StateRoles

    Raises
    ------
    TypeError
        If ``source`` carries no roles (e.g. a bare list of names: describe
        those with :meth:`StateRoles.plain`).
    """
    if isinstance(source, StateRoles):
        return source
    if hasattr(source, "state_info") and hasattr(source, "metadata"):
        return _model_roles(source)
    names = getattr(source, "state_names", None)
    if names is not None:
        model = getattr(source, "model", None)
        if model is not None and hasattr(model, "state_info") and list(model.state_names) == list(names):
            return _model_roles(model)
        stored = getattr(source, "roles", None)
        if isinstance(stored, StateRoles) and list(stored.names) == list(names):
            return stored
        units = list(getattr(source, "state_units", None) or [])
        if len(units) == len(names):  # a result of no model that records units only: no bodies
            return StateRoles.plain(names, units)
    raise TypeError(
        f"no state roles in {type(source).__name__!r}: give a model, a result or StateRoles "
        "(StateRoles.plain(names, units) for states of no declared body)"
    )


def _model_roles(model) -> StateRoles:
    try:
        cached = _MODEL_ROLES.get(model)
    except TypeError:  # not weak-referenceable
        cached = None
    if cached is not None:
        return cached
    metadata = model.metadata if isinstance(model.metadata, dict) else {}
    roles = StateRoles.declared(model.state_info, metadata.get("bodies", ()))
    try:
        _MODEL_ROLES[model] = roles
    except TypeError:
        pass
    return roles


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
        raise UnknownNameError("the model has no wheelset with a lateral displacement")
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
        raise UnknownNameError(f"body {body!r} has no position DOF {dof!r}")
    return found[0]


def vehicle_dofs(source) -> tuple[str, ...]:
    """The paper's 17 DOFs in its numbering (Sect. 3.3): ``vehicle_dofs(...)[k]`` is DOF number k + 1.

    Translations first, the lateral displacements (wheelsets, frames, car
    body: DOFs 1–7); then the rotations: wheelset yaw (8–11), frame roll
    (12–13), frame yaw (14–15), car-body roll (16) and yaw (17).
    """
    roles = state_roles(source)
    car = tuple(n for b in roles.bodies("car_body") for dof in ("phi", "psi") for n in roles.positions(dof, body=b))
    return (
        *roles.lateral(),
        *roles.positions("psi", "wheelset"),
        *roles.positions("phi", "frame"),
        *roles.positions("psi", "frame"),
        *car,
    )


def neutral_states(model) -> list[int]:
    """Indices of the states no equation depends on (structurally zero Jacobian columns, e.g. the wheelsets'
    spin angles): a property of the model's structure, read from its Jacobian sparsity."""
    counts = np.diff(model.jacobian_sparsity().indptr)
    return [int(j) for j in np.nonzero(counts == 0)[0]]
