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
  contact plane) [N], the spin creep moment ``Msp_Li`` [N m], the
  derailment quotient ``YQ_Li = Y_Li / Q_Li`` [1], the creepages ``nux_Li``,
  ``nuy_Li`` [1] and ``nusp_Li`` [1/m], the wear number
  ``Tgamma_Li = -(Tx nux + Ty nuy + Msp nusp)`` [N] (the energy dissipated
  per metre rolled) and the contact power ``Pc_Li = V Tgamma_Li`` [W];
- per wheelset: the track-shifting force ``sumY_i = Y_Li + Y_Ri`` [N];
- per body: the lateral acceleration ``ay_<body>`` and, for bodies with a
  vertical DOF, the vertical acceleration ``az_<body>`` [m/s^2].

Each channel also says what it is (``quantity``, one of
:data:`OUTPUT_QUANTITIES`) and what it belongs to (the
wheelset ``body`` and ``side`` of a wheel channel, the ``element`` of a
suspension channel, the ``body`` of an acceleration), so that the analyses
select channels from the metadata, not from their names.
"""

from __future__ import annotations

from modelgen.elements import ELEMENT_KINDS, WheelRailContact, element_kind
from modelgen.system import OutputChannel

#: The quantities of a vehicle's output channels (:attr:`modelgen.system.OutputChannel.quantity`): those of
#: the element kinds, then the bodies' accelerations.
OUTPUT_QUANTITIES = (
    *dict.fromkeys(q for kind in ELEMENT_KINDS.values() for q in kind.quantities),
    "lateral acceleration",
    "vertical acceleration",
)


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
    """The output channels of a derived vehicle (see the module docstring), in channel order: every
    element's (:meth:`modelgen.elements.ElementKind.outputs`), suspension elements before contacts, then
    the bodies' accelerations."""
    kinds = [(element_kind(el), el) for el in d.spec.elements]
    contact = [(k, el) for k, el in kinds if isinstance(k, WheelRailContact)]
    others = [(k, el) for k, el in kinds if not isinstance(k, WheelRailContact)]
    return [ch for k, el in others + contact for ch in k.outputs(d, el)] + _acceleration_channels(d)
