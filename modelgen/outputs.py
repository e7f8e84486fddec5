"""Output channels of a derived vehicle: what an engineer reads from a run.

In: a :class:`~modelgen.derive.Derivation`.
Out: the :class:`~modelgen.system.OutputChannel` list the generated
``outputs(t, x)`` function computes, from the same symbolic elements as the
right-hand side (nothing is recomputed by hand in Python):

- every suspension element force by its spec name [N] (spring-dampers,
  series dampers, piecewise-linear springs); a piecewise-linear spring
  (bump stop) also gives its deflection ``<name>_deflection`` [m] and
  ``<name>_engaged`` (1 where its characteristic is non-zero, else 0);
- per wheel (side ``L``/``R``, wheelset suffix ``i``): the vertical wheel
  load ``Q_Li`` [N] (upward force of the rail on the wheel), the lateral
  wheel–rail force ``Y_Li`` [N] (force of the rail on the wheel along the
  track's y axis, positive to the right), the normal force ``N_Li`` [N], the
  saturated creep forces ``Tx_Li`` (longitudinal) and ``Ty_Li`` (lateral,
  contact plane) [N], the spin creep moment ``Msp_Li`` [N m] and the
  derailment quotient ``YQ_Li = Y_Li / Q_Li`` [1];
- per wheelset: the track-shifting force ``sumY_i = Y_Li + Y_Ri`` [N];
- per body: the lateral acceleration ``ay_<body>`` and, for bodies with a
  vertical DOF, the vertical acceleration ``az_<body>`` [m/s^2].

Each channel also says what it is (``quantity``, one of
:data:`modelgen.system.OUTPUT_QUANTITIES`) and what it belongs to (the
wheelset ``body`` and ``side`` of a wheel channel, the ``element`` of a
suspension channel, the ``body`` of an acceleration), so that the analyses
select channels from the metadata, not from their names.
"""

from __future__ import annotations

import sympy as sp

from modelgen.spec import AXES
from modelgen.system import OutputChannel


def _suspension_channels(d) -> list[OutputChannel]:
    out: list[OutputChannel] = []
    for el in d.spec.elements:
        if el.kind not in ("spring_damper", "series_damper", "pwl_spring"):
            continue
        F = d.symbols[el.name]
        label = el.label or el.kind.replace("_", " ")
        out.append(OutputChannel(el.name, F, "N", f"force of the {label}", "element force", element=el.name))
        if el.kind == "pwl_spring":
            f = el.fields
            ax = AXES.index(f["axis"])
            delta = d.displacement(f["to"])[ax] - d.displacement(f["from"])[ax]
            out.append(
                OutputChannel(
                    f"{el.name}_deflection",
                    sp.expand(delta),
                    "m",
                    f"deflection of the {label}",
                    "element deflection",
                    element=el.name,
                )
            )
            engaged = sp.Piecewise((sp.S.One, sp.Abs(F) > 0), (sp.S.Zero, True))
            out.append(
                OutputChannel(
                    f"{el.name}_engaged",
                    engaged,
                    "1",
                    f"1 where the {label} carries force (characteristic non-zero)",
                    "element engaged",
                    element=el.name,
                )
            )
    return out


def _wheel_channels(d) -> list[OutputChannel]:
    out: list[OutputChannel] = []
    S = d.symbols
    for el in d.spec.elements:
        if el.kind != "wheel_rail_contact":
            continue
        sfx = el.fields["suffix"]
        w = el.fields["wheelset"]
        Y: dict[str, sp.Expr] = {}
        for side, name in (("L", "left"), ("R", "right")):
            Q = -(S[f"N_{side}z{sfx}"] + S[f"F_{side}z{sfx}"])
            Y[side] = S[f"N_{side}y{sfx}"] + S[f"F_{side}y{sfx}"]
            eps = S[f"eps_{side}{sfx}"]
            tag = f"{name} wheel of {w}"
            wheel = [  # name prefix, expression, unit, description, quantity
                ("Q", Q, "N", f"vertical wheel load, {tag} (upward force of the rail)", "wheel load"),
                (
                    "Y",
                    Y[side],
                    "N",
                    f"lateral wheel-rail force, {tag} (on the wheel, track y, right +)",
                    "lateral wheel force",
                ),
                ("N", S[f"N_{side}{sfx}"], "N", f"normal contact force, {tag}", "normal force"),
                (
                    "Tx",
                    eps * S[f"Fxi_{side}{sfx}"],
                    "N",
                    f"longitudinal creep force (saturated), {tag}",
                    "longitudinal creep force",
                ),
                (
                    "Ty",
                    eps * S[f"Feta_{side}{sfx}"],
                    "N",
                    f"lateral creep force (saturated), {tag}",
                    "lateral creep force",
                ),
                (
                    "Msp",
                    eps * S[f"Mzeta_{side}{sfx}"],
                    "N m",
                    f"spin creep moment (saturated), {tag}",
                    "spin creep moment",
                ),
                ("YQ", Y[side] / Q, "1", f"derailment quotient Y/Q, {tag}", "derailment quotient"),
            ]
            out += [
                OutputChannel(f"{prefix}_{side}{sfx}", expr, unit, desc, quantity, body=w, side=side)
                for prefix, expr, unit, desc, quantity in wheel
            ]
        out.append(
            OutputChannel(
                f"sumY_{sfx}",
                Y["L"] + Y["R"],
                "N",
                f"track-shifting force (sum of Y) of wheelset {w}",
                "track-shifting force",
                body=w,
            )
        )
    return out


def _acceleration_channels(d) -> list[OutputChannel]:
    out: list[OutputChannel] = []
    for e in d.equations:
        if e.dof in ("y", "z"):
            label = d.spec.bodies[e.body].label or e.body
            what = "lateral" if e.dof == "y" else "vertical"
            accel = e.symbol / e.inertia
            channel = OutputChannel(
                f"a{e.dof}_{e.body}", accel, "m/s^2", f"{what} acceleration, {label}", f"{what} acceleration", e.body
            )
            out.append(channel)
    return out


def output_channels(d) -> list[OutputChannel]:
    """The output channels of a derived vehicle (see the module docstring), in channel order."""
    return _suspension_channels(d) + _wheel_channels(d) + _acceleration_channels(d)
