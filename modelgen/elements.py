"""The force elements of a spec: one class per kind, each reading its fields, yielding its loads and its channels.

In: an ``[[element]]`` block of a spec (read through a :class:`FieldReader`)
and, once read, the :class:`~modelgen.derive.Derivation` it acts in.
Out, per kind (:class:`ElementKind`): the checked fields (:meth:`read`), the
internal states it adds (:meth:`internal_states`), its intermediates and
loads on the bodies in the derivation's three passes (:meth:`prepare` before
any load, :meth:`apply` in spec order, :meth:`close` after every other load
and gravity), its output channels (:meth:`outputs`) and its lines of the
equations document (:meth:`document`).  :data:`ELEMENT_KINDS` maps each
kind's name to its class; a new kind is one class added there.

Sign convention of the two-point elements: the deflection is
Δ = u_to − u_from along the element's axis (a rotation about it for the
rotational ones); the force (moment) F acts as +F on ``from`` and −F on
``to``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, ClassVar

import sympy as sp

from modelgen.contact import CONTACT_INPUTS, contact_closure, contact_geometry, wheel_channels
from modelgen.kinematics import ROTATION_OF_AXIS, ZERO3, scale, unit
from modelgen.runtime_functions import pwl_function
from modelgen.spec_reader import SpecReader, body_ref, brief, kind_of, read_point, shown
from modelgen.spec_types import AXES, IDENTIFIER, MAX_NAME_LENGTH, RESERVED_NAMES, SUFFIX, Element, Point, Spec
from modelgen.system import OutputChannel


@dataclass
class FieldReader:
    """The fields of one expanded ``[[element]]`` block, read with one-line errors naming the element."""

    rd: SpecReader
    spec: Spec
    edef: dict[str, Any]
    env: dict[str, Any]
    symbols: dict[str, Any]
    states: dict[str, str]
    where: str

    def required(self, key: str) -> Any:
        """The raw value of field ``key``; an error when it is missing."""
        if key not in self.edef:
            raise self.rd.err(self.where, f"field {key!r} is missing")
        return self.edef[key]

    def field(self, key: str) -> str:
        """``<element>, field '<key>'``: where an error in field ``key`` is."""
        return f"{self.where}, field '{key}'"

    def point(self, key: str) -> Point:
        """An attachment point ``{ body, at = [x, y, z], bearing }``."""
        return read_point(self.rd, self.spec, self.required(key), self.where, key, self.env, self.symbols)

    def body(self, key: str) -> str:
        """The name of a body of the spec."""
        return body_ref(self.rd, self.spec, self.required(key), self.field(key), self.env)

    def axis(self, key: str = "axis") -> str:
        """A track axis ``x``, ``y`` or ``z``."""
        a = self.edef.get(key)
        if a not in AXES:
            raise self.rd.err(self.field(key), f"unknown axis {shown(a)} (use x, y or z)")
        return a

    def table(self, key: str, kind: str) -> str:
        """The name of a runtime table of ``kind`` (``pwl`` or ``contact``), marked used; ``{i}`` and the other
        indices of ``over`` are filled in (``contact{i}``: a table per wheelset)."""
        t = self.edef.get(key)
        if isinstance(t, str):
            t = self.rd.fill(t, self.env, self.field(key))
        if not isinstance(t, str) or t not in self.spec.tables:
            raise self.rd.err(self.field(key), f"unknown table {shown(t)}")
        if self.spec.tables[t].kind != kind:
            raise self.rd.err(self.field(key), f"table {t!r} is not a {kind} table")
        self.rd.used.add(t)
        return t

    def expression(self, key: str, default: Any = None, *, sign: bool = False) -> sp.Expr:
        """An expression of parameters and quantities (required without ``default``); ``sign``: >= 0."""
        raw = self.required(key) if default is None else self.edef.get(key, default)
        value = self.rd.expr(raw, self.symbols, self.field(key), self.env)
        if sign:
            self.rd.non_negative(value, raw, self.field(key))
        return value

    def components(self, key: str, allowed: tuple[str, ...], *, sign: bool = False) -> dict[str, sp.Expr]:
        """A table ``{ component = expression }`` with components from ``allowed`` (missing ones 0)."""
        raw = self.edef.get(key, {})
        if not isinstance(raw, dict):
            raise self.rd.err(
                self.field(key), f"must be a table of {', '.join(allowed)} = expression, got {kind_of(raw)}"
            )
        out = {}
        for c, value in raw.items():
            if c not in allowed:
                raise self.rd.err(self.field(key), f"unknown component {shown(c)} (use {', '.join(allowed)})")
            where = f"{self.where}, field '{key}.{c}'"
            out[c] = self.rd.expr(value, self.symbols, where, self.env)
            if sign:
                self.rd.non_negative(out[c], value, where)
        return out

    def new_state(self, key: str) -> str:
        """The name of a new state (an identifier no parameter, quantity or state has)."""
        raw = self.required(key)
        if not isinstance(raw, str):
            raise self.rd.err(self.field(key), f"must be a string, got {kind_of(raw)}")
        st = self.rd.fill(raw, self.env, self.field(key))
        if not IDENTIFIER.fullmatch(st) or len(st) > MAX_NAME_LENGTH or st in RESERVED_NAMES:
            raise self.rd.err(self.field(key), f"{shown(st)} must be an identifier")
        if st in self.symbols or st in self.states:
            raise self.rd.err(self.field(key), f"{st!r} must be a new identifier")
        return st

    def symbol_name(self, key: str) -> str:
        """The name of a parameter or quantity (marked used): an input the element reads by that name."""
        raw = self.required(key)
        if not isinstance(raw, str) or raw not in self.symbols or raw in ("t", "pi"):
            raise self.rd.err(self.field(key), f"{shown(raw)} is not a parameter or quantity of the spec")
        self.rd.used.add(raw)
        return raw


@dataclass(frozen=True)
class Latex:
    """What an element's :meth:`ElementKind.document` writes with: LaTeX of a symbol name and of an expression."""

    name: Callable[[str], str]
    expr: Callable[[sp.Expr], str]


class ElementKind:
    """One kind of force element: its fields, its loads in the derivation, its output channels, its document.

    The derivation ``d`` offers ``define`` (a named intermediate),
    ``displacement``/``velocity`` (of an attachment point), ``coordinates``
    and ``rates`` (per body and coordinate, constrained ones included once
    :meth:`prepare` has run), ``add_load``, ``parse``, ``symbols`` and
    ``internal_rates``.
    """

    #: The ``kind`` of the spec's ``[[element]]`` block.
    kind: ClassVar[str] = ""
    #: The fields of the kind (besides kind, name, label, equation, note, over).
    fields: ClassVar[tuple[str, ...]] = ()
    #: The quantities of its output channels (:attr:`modelgen.system.OutputChannel.quantity`).
    quantities: ClassVar[tuple[str, ...]] = ()

    def read(self, r: FieldReader) -> dict[str, Any]:
        """The checked fields of one element."""
        raise NotImplementedError

    def internal_states(self, el: Element) -> tuple[tuple[str, str], ...]:
        """(name, body) of each internal state [m] the element adds, in order (after every body's velocities);
        the body is the one whose motion the state follows."""
        return ()

    def prepare(self, d, el: Element) -> None:
        """Before any load: define what other elements use (e.g. constrained coordinates)."""

    def apply(self, d, el: Element) -> None:
        """The element's forces and moments on the bodies, in spec order."""

    def close(self, d, el: Element) -> None:
        """After every other load and gravity: what depends on them (e.g. quasi-static contact forces)."""

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        """The element's output channels, in channel order."""
        return []

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        """Markdown lines of the element in the equations document's *Force elements* section."""
        return []


def _rotation(d, body: str, axis: str) -> tuple[sp.Expr, sp.Expr]:
    """Rotation of ``body`` about track ``axis`` and its rate (0 for a coordinate the body does not have)."""
    c = ROTATION_OF_AXIS[axis]
    return d.coordinates[body].get(c, sp.S.Zero), d.rates[body].get(c, sp.S.Zero)


def _force_document(d, el: Element, tex: Latex, names: tuple[str, ...] = (), extra: tuple[str, ...] = ()) -> list[str]:
    """The element's label and equation, the definitions of its forces (``names``; its own name by default),
    ``extra`` lines and its note."""
    ref = f" — Eq. {el.equation}" if el.equation else ""
    lines = [f"**{el.label}**{ref}\n"]
    forces = d.element_forces()
    lines += [f"$${tex.name(name)} = {tex.expr(forces[name])}$$\n" for name in names or (el.name,)]
    lines += list(extra)
    if el.note:
        lines.append(f"> Correction/assumption: {el.note}\n")
    return lines


def _pair_of_forces(d, source: str, a: Point, b: Point, axis: str, F: sp.Expr) -> None:
    """Newton's third law for a force ``F`` along track ``axis``: +F at point ``a`` (``from``), -F at ``b``."""
    e = unit(axis)
    d.add_load(a.body, scale(F, e), a.at, source, bearing=a.bearing)
    d.add_load(b.body, scale(-F, e), b.at, source, bearing=b.bearing)


def _force_channel(d, el: Element, name: str, unit_: str, what: str, quantity: str) -> OutputChannel:
    label = el.label or el.kind.replace("_", " ")
    return OutputChannel(name, d.symbols[name], unit_, f"{what} of the {label}", quantity, element=el.name)


class SpringDamper(ElementKind):
    """Linear spring and viscous damper between two points along one axis: F = K Δ + C Δ̇ + preload."""

    kind = "spring_damper"
    fields = ("from", "to", "axis", "stiffness", "damping", "preload")
    quantities = ("element force",)

    def read(self, r: FieldReader) -> dict[str, Any]:
        return {
            "from": r.point("from"),
            "to": r.point("to"),
            "axis": r.axis(),
            "stiffness": r.expression("stiffness", 0, sign=True),
            "damping": r.expression("damping", 0, sign=True),
            "preload": r.expression("preload", 0),
        }

    def apply(self, d, el: Element) -> None:
        f = el.fields
        ax = AXES.index(f["axis"])
        a, b = f["from"], f["to"]
        delta = d.displacement(b)[ax] - d.displacement(a)[ax]
        rate = d.velocity(b)[ax] - d.velocity(a)[ax]
        F = d.define(
            el.name,
            f["stiffness"] * delta + f["damping"] * rate + f["preload"],
            "element",
            el.name,
            el.equation,
            el.label,
        )
        _pair_of_forces(d, el.name, a, b, f["axis"], F)

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        return [_force_channel(d, el, el.name, "N", "force", "element force")]

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        return _force_document(d, el, tex)


class PwlSpring(ElementKind):
    """Piecewise-linear spring between two points along one axis (a bump stop): F = characteristic(Δ)."""

    kind = "pwl_spring"
    fields = ("from", "to", "axis", "characteristic")
    quantities = ("element force", "element deflection", "element engaged")

    def read(self, r: FieldReader) -> dict[str, Any]:
        return {
            "from": r.point("from"),
            "to": r.point("to"),
            "axis": r.axis(),
            "characteristic": r.table("characteristic", "pwl"),
        }

    def _deflection(self, d, el: Element) -> sp.Expr:
        ax = AXES.index(el.fields["axis"])
        return d.displacement(el.fields["to"])[ax] - d.displacement(el.fields["from"])[ax]

    def apply(self, d, el: Element) -> None:
        f = el.fields
        table = d.spec.tables[f["characteristic"]]
        F = d.define(
            el.name,
            pwl_function(table.slot, "value", table.name)(self._deflection(d, el)),
            "element",
            el.name,
            el.equation,
            el.label,
        )
        _pair_of_forces(d, el.name, f["from"], f["to"], f["axis"], F)

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        label = el.label or el.kind.replace("_", " ")
        F = d.symbols[el.name]
        return [
            _force_channel(d, el, el.name, "N", "force", "element force"),
            OutputChannel(
                f"{el.name}_deflection",
                sp.expand(self._deflection(d, el)),
                "m",
                f"deflection of the {label}",
                "element deflection",
                element=el.name,
            ),
            OutputChannel(
                f"{el.name}_engaged",
                sp.Piecewise((sp.S.One, sp.Abs(F) > 0), (sp.S.Zero, True)),
                "1",
                f"1 where the {label} carries force (characteristic non-zero)",
                "element engaged",
                element=el.name,
            ),
        ]

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        return _force_document(d, el, tex)


class SeriesDamper(ElementKind):
    """A spring in series with a tabulated damper, their common point an internal state s.

    F = K (u_spring_end − s) acts as −F on ``spring_end`` and +F on
    ``damper_end``; ṡ = u̇_damper_end + F_d⁻¹(F) with F_d the damper's
    force–velocity characteristic.
    """

    kind = "series_damper"
    fields = ("spring_end", "damper_end", "axis", "stiffness", "characteristic", "state")
    quantities = ("element force",)

    def read(self, r: FieldReader) -> dict[str, Any]:
        return {
            "spring_end": r.point("spring_end"),
            "damper_end": r.point("damper_end"),
            "axis": r.axis(),
            "stiffness": r.expression("stiffness", sign=True),
            "characteristic": r.table("characteristic", "pwl"),
            "state": r.new_state("state"),
        }

    def internal_states(self, el: Element) -> tuple[tuple[str, str], ...]:
        return ((el.fields["state"], el.fields["damper_end"].body),)

    def apply(self, d, el: Element) -> None:
        f = el.fields
        ax = AXES.index(f["axis"])
        e = unit(f["axis"])
        s: Point = f["spring_end"]
        m: Point = f["damper_end"]
        state = d.symbols[f["state"]]
        F = d.define(
            el.name, f["stiffness"] * (d.displacement(s)[ax] - state), "element", el.name, el.equation, el.label
        )
        d.add_load(s.body, scale(-F, e), s.at, el.name, bearing=s.bearing)
        d.add_load(m.body, scale(F, e), m.at, el.name, bearing=m.bearing)
        table = d.spec.tables[f["characteristic"]]
        d.internal_rates[state] = d.velocity(m)[ax] + pwl_function(table.slot, "inverse", table.name)(F)

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        return [_force_channel(d, el, el.name, "N", "force", "element force")]

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        s = d.symbols[el.fields["state"]]
        rate = f"$$\\dot{{{tex.name(s.name)}}} = {tex.expr(d.internal_rates[s])}$$\n"
        return _force_document(d, el, tex, extra=(rate,))


class RotationalSpringDamper(ElementKind):
    """Torsional spring and damper between two bodies about one axis (an anti-roll bar about x).

    M = K Δθ + C Δθ̇ + preload with Δθ = θ_to − θ_from the rotation about
    ``axis`` (``phi``, ``beta``, ``psi`` for x, y, z; 0 for a body without
    that coordinate, such as a fixed frame); +M on ``from``, −M on ``to``.
    Stiffness in N m/rad, damping in N m s/rad.
    """

    kind = "rotational_spring_damper"
    fields = ("from", "to", "axis", "stiffness", "damping", "preload")
    quantities = ("element moment",)

    def read(self, r: FieldReader) -> dict[str, Any]:
        out = {
            "from": r.body("from"),
            "to": r.body("to"),
            "axis": r.axis(),
            "stiffness": r.expression("stiffness", 0, sign=True),
            "damping": r.expression("damping", 0, sign=True),
            "preload": r.expression("preload", 0),
        }
        if out["from"] == out["to"]:
            raise r.rd.err(r.field("to"), f"the element joins body {out['to']!r} to itself")
        return out

    def apply(self, d, el: Element) -> None:
        f = el.fields
        (th_a, w_a), (th_b, w_b) = _rotation(d, f["from"], f["axis"]), _rotation(d, f["to"], f["axis"])
        expr = f["stiffness"] * (th_b - th_a) + f["damping"] * (w_b - w_a) + f["preload"]
        M = d.define(el.name, expr, "element", el.name, el.equation, el.label)
        e = unit(f["axis"])
        d.add_load(f["from"], ZERO3, ZERO3, el.name, moment=scale(M, e))
        d.add_load(f["to"], ZERO3, ZERO3, el.name, moment=scale(-M, e))

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        return [_force_channel(d, el, el.name, "N m", "moment", "element moment")]

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        return _force_document(d, el, tex)


#: The components of a bushing: translations along and rotations about the track axes.
BUSHING_COMPONENTS = ("x", "y", "z", "phi", "beta", "psi")
#: The track axis of each rotation coordinate.
AXIS_OF_ROTATION = {c: a for a, c in ROTATION_OF_AXIS.items()}


class Bushing(ElementKind):
    """Six-component spring–damper between two points: three translations and three rotations.

    Per translation a (x, y, z): F_a = K_a Δ_a + C_a Δ̇_a with Δ_a = u_to − u_from
    at the points, +F on ``from`` and −F on ``to`` (with the moments of their
    lever arms); per rotation (phi, beta, psi about x, y, z):
    M = K Δθ + C Δθ̇, +M on ``from``, −M on ``to``.  ``stiffness`` and
    ``damping`` are tables of the components (N/m, N s/m; N m/rad,
    N m s/rad); a missing component is 0.  The channels are
    ``<name>_F<a>`` [N] and ``<name>_M<a>`` [N m] of the non-zero components.
    """

    kind = "bushing"
    fields = ("from", "to", "stiffness", "damping")
    quantities = ("element force", "element moment")

    def read(self, r: FieldReader) -> dict[str, Any]:
        out = {
            "from": r.point("from"),
            "to": r.point("to"),
            "stiffness": r.components("stiffness", BUSHING_COMPONENTS, sign=True),
            "damping": r.components("damping", BUSHING_COMPONENTS, sign=True),
        }
        if out["from"].body == out["to"].body:
            raise r.rd.err(r.field("to"), f"the element joins body {out['to'].body!r} to itself")
        if not out["stiffness"] and not out["damping"]:
            raise r.rd.err(r.where, "a bushing needs at least one stiffness or damping component")
        return out

    def _components(self, el: Element) -> list[tuple[str, str, str]]:
        """(component, its track axis, channel name) of every component given, in :data:`BUSHING_COMPONENTS` order."""
        f = el.fields
        out = []
        for c in BUSHING_COMPONENTS:
            if c in f["stiffness"] or c in f["damping"]:
                axis = c if c in AXES else AXIS_OF_ROTATION[c]
                out.append((c, axis, f"{el.name}_{'F' if c in AXES else 'M'}{axis}"))
        return out

    def apply(self, d, el: Element) -> None:
        f = el.fields
        a, b = f["from"], f["to"]
        for c, axis, name in self._components(el):
            K, C = f["stiffness"].get(c, sp.S.Zero), f["damping"].get(c, sp.S.Zero)
            e = unit(axis)
            if c in AXES:
                ax = AXES.index(c)
                delta = d.displacement(b)[ax] - d.displacement(a)[ax]
                rate = d.velocity(b)[ax] - d.velocity(a)[ax]
                F = d.define(name, K * delta + C * rate, "element", el.name, el.equation, el.label)
                _pair_of_forces(d, el.name, a, b, axis, F)
            else:
                (th_a, w_a), (th_b, w_b) = _rotation(d, a.body, axis), _rotation(d, b.body, axis)
                M = d.define(name, K * (th_b - th_a) + C * (w_b - w_a), "element", el.name, el.equation, el.label)
                d.add_load(a.body, ZERO3, ZERO3, el.name, moment=scale(M, e))
                d.add_load(b.body, ZERO3, ZERO3, el.name, moment=scale(-M, e))

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        out = []
        for c, axis, name in self._components(el):
            if c in AXES:
                out.append(_force_channel(d, el, name, "N", f"force along {axis}", "element force"))
            else:
                out.append(_force_channel(d, el, name, "N m", f"moment about {axis}", "element moment"))
        return out

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        return _force_document(d, el, tex, tuple(name for _, _, name in self._components(el)))


class Load(ElementKind):
    """A force and moment at a body's centre of mass, given as expressions of states, parameters, quantities, t."""

    kind = "load"
    fields = ("body", "force", "moment")

    def read(self, r: FieldReader) -> dict[str, Any]:
        out: dict[str, Any] = {"body": r.body("body")}
        for key in ("force", "moment"):
            comps = r.edef.get(key, {})
            if not isinstance(comps, dict):
                raise r.rd.err(r.field(key), f"must be a table of axis = expression, got {kind_of(comps)}")
            values = {}
            for ax, val in comps.items():
                if ax not in AXES:
                    raise r.rd.err(f"{r.where}, field '{key}.{brief(ax)}'", "unknown axis (use x, y or z)")
                # checked and filled in here; parsed in the derivation, where the state names exist
                values[ax] = r.rd.load_text(val, r.env, f"{r.where}, field '{key}.{ax}'")
            out[key] = values
        out["env"] = r.env
        return out

    def apply(self, d, el: Element) -> None:
        f = el.fields
        where = f"{d.spec.path.name}: element {el.name!r}"
        force = tuple(d.parse(f["force"].get(a, 0), f"{where}, field 'force.{a}'", f["env"]) for a in AXES)
        moment = tuple(d.parse(f["moment"].get(a, 0), f"{where}, field 'moment.{a}'", f["env"]) for a in AXES)
        F = tuple(
            sp.S.Zero if c.is_zero else d.define(f"{el.name}_F{a}", c, "load", el.name, el.equation, el.label)
            for a, c in zip(AXES, force)
        )
        M = tuple(
            sp.S.Zero if c.is_zero else d.define(f"{el.name}_M{a}", c, "load", el.name, el.equation, el.label)
            for a, c in zip(AXES, moment)
        )
        d.add_load(f["body"], F, ZERO3, el.name, moment=M)

    def document(self, d, el: Element, tex: Latex) -> list[str]:
        lines = [f"**{el.label}** — {el.equation}\n"]
        lines += [
            f"$${tex.name(i.symbol.name)} = {tex.expr(i.expr)}$$\n" for i in d.intermediates if i.element == el.name
        ]
        if el.note:
            lines.append(f"> Correction/assumption: {el.note}\n")
        return lines


class WheelRailContact(ElementKind):
    """The wheel–rail contact of one wheelset (paper, Sect. 2.2, Eqs. 5–9; :mod:`modelgen.contact`).

    Fields: ``wheelset`` (a body of role wheelset with DOFs y, psi, a spin DOF
    and constrained z, phi), ``table`` (a contact table), ``suffix`` of its
    symbols, and the names of the parameters or quantities it reads:
    ``half_gauge`` (a_0, half the lateral distance of the contact points
    [m]), ``rolling_radius`` (r_0 [m]), ``friction`` (μ [1]),
    ``shear_modulus`` (G [Pa]), ``reference_load`` (N_0 [N], the normal load
    of the table's semi-axes) and ``speed`` (V [m/s]).  Optional: ``track``
    (a track table: the wheelset runs on its irregularities) with
    ``position``, the wheelset's longitudinal position ahead of the vehicle's
    reference point [m] (the wheelset is at s = V t + position on the track).
    """

    kind = "wheel_rail_contact"
    #: The inputs the contact reads, by field: what the spec names as each.
    inputs: ClassVar[tuple[str, ...]] = CONTACT_INPUTS
    fields = ("wheelset", "table", "suffix", *inputs, "track", "position")
    quantities = (
        "wheel load",
        "lateral wheel force",
        "normal force",
        "longitudinal creep force",
        "lateral creep force",
        "spin creep moment",
        "derailment quotient",
        "longitudinal creepage",
        "lateral creepage",
        "spin creepage",
        "wear number",
        "contact power",
        "track-shifting force",
        "track position",
        "track alignment",
        "track level",
        "track cross-level",
        "track curvature",
        "track cant",
    )

    def read(self, r: FieldReader) -> dict[str, Any]:
        w = r.body("wheelset")
        body = r.spec.bodies[w]
        if body.role != "wheelset":
            raise r.rd.err(r.field("wheelset"), f"body {w!r} has role {body.role!r}, not 'wheelset'")
        if set(body.constrained) != {"z", "phi"} or body.spin is None or not {"y", "psi"} <= set(body.dofs):
            raise r.rd.err(
                r.field("wheelset"), f"body {w!r} must have DOFs y, psi and a spin DOF, and constrained z, phi"
            )
        out: dict[str, Any] = {"wheelset": w, "table": r.table("table", "contact")}
        suffix = r.rd.fill(r.rd.string(r.edef, "suffix", r.where, ""), r.env, r.field("suffix"))
        if not SUFFIX.fullmatch(suffix) or len(suffix) > MAX_NAME_LENGTH // 2:
            raise r.rd.err(r.field("suffix"), f"{shown(suffix)} must be a few letters, digits or '_'")
        out["suffix"] = suffix
        out["inputs"] = {key: r.symbol_name(key) for key in self.inputs}
        if "track" in r.edef:  # the wheelset runs on the track irregularities of this table
            out["track"] = r.table("track", "track")
            # where the wheelset is: the body's own position unless the element gives one (older specs)
            out["position"] = r.expression("position") if "position" in r.edef else body.position
            if "position" in r.edef and body.position != 0 and sp.expand(out["position"] - body.position) != 0:
                raise r.rd.err(
                    r.field("position"), f"differs from the position of body {w!r} ({body.position}): give it once"
                )
            if r.spec.curve is not None and r.spec.curve["track"] != out["track"]:
                raise r.rd.err(r.field("track"), f"the [curve] block follows table {r.spec.curve['track']!r}")
        elif "position" in r.edef:
            raise r.rd.err(r.field("position"), "a wheelset position is read only with a 'track' table")
        return out

    def prepare(self, d, el: Element) -> None:
        contact_geometry(d, el)

    def close(self, d, el: Element) -> None:
        contact_closure(d, el)

    def outputs(self, d, el: Element) -> list[OutputChannel]:
        return wheel_channels(d, el)


#: Every element kind by its name in the spec.
ELEMENT_KINDS: dict[str, ElementKind] = {
    k.kind: k()
    for k in (SpringDamper, SeriesDamper, PwlSpring, RotationalSpringDamper, Bushing, WheelRailContact, Load)
}


def element_kind(el: Element) -> ElementKind:
    """The kind object of an element read from a spec."""
    return ELEMENT_KINDS[el.kind]


def read_element(
    rd: SpecReader, spec: Spec, kind: str, edef: dict, env: dict, symbols: dict, base: str, states: dict[str, str]
) -> Element:
    """One expanded ``[[element]]`` block of ``kind`` (a key of :data:`ELEMENT_KINDS`), checked."""
    element_class = ELEMENT_KINDS[kind]
    name = rd.name(rd.fill(rd.string(edef, "name", base), env, base + ", field 'name'"), base)
    where = f"element {name!r}"
    allowed = {*element_class.fields, "kind", "name", "label", "equation", "note", "over"}
    rd.known_fields(edef, allowed, where, f" for kind {kind!r}")
    el = Element(
        kind,
        name,
        rd.fill(rd.string(edef, "label", where, ""), env, where + ", field 'label'"),
        rd.string(edef, "equation", where, ""),
        rd.fill(rd.string(edef, "note", where, ""), env, where + ", field 'note'"),
    )
    el.fields.update(element_class.read(FieldReader(rd, spec, edef, env, symbols, states, where)))
    return el
