"""Honest linearisation: equilibria that sit on a jump of the contact geometry, and a smoothed alternative.

In: a contact table (:class:`railsim.contact.tables.ContactTable`), the
vehicle and an equilibrium state.
Out: the jumps of the table (:func:`table_jumps`), the wheelsets whose
equilibrium lies within one table interval of one (:func:`jump_warnings`),
and the same table smoothed by a moving average (:func:`smoothed_table`), on
which :func:`smoothed_linear_critical_speed` linearises the vehicle again.

Why: the runtime table interpolates the contact geometry with shape-preserving
cubics, so a contact-point jump (two-point contact: for new S1002 on 60E1 1:40
the rolling-radius difference steps by 0.45 mm and the contact angle by
0.04 rad at y = ±0.205 mm) becomes a slope of some 45 (mm per mm) over one
table interval (10 µm).  A linearisation whose equilibrium sits there (a
steady crosswind pushes wheelsets 3–4 onto it) measures that local slope and
nothing a finite motion sees.  The smoothed table replaces every channel by
its mean over ±``half_width`` (default :data:`SMOOTHING_HALF_WIDTH`, 0.5 mm):
a jump becomes a ramp 1 mm wide, in the spirit of the equivalent conicity of
EN 15302, which averages Δr over the amplitude of the motion.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from railsim.contact.tables import ContactTable
from railsim.errors import InputError
from railsim.model.state_roles import state_roles

#: Half width of the moving average of :func:`smoothed_table` [m] (the mean over ±0.5 mm).
SMOOTHING_HALF_WIDTH = 0.5e-3
#: A step of the rolling-radius difference in one table interval above this is a jump [m] ...
RADIUS_JUMP = 20e-6
#: ... or a step of a contact angle above this [rad] ...
ANGLE_JUMP = 5e-3
#: ... provided the step is also this many times the median step of that channel over the table.
JUMP_RATIO = 10.0


@dataclass(frozen=True)
class ContactJump:
    """A jump of the contact geometry in a table.

    Attributes
    ----------
    y : float
        Position [m]: the middle of the interval with the largest step.
    lo, hi : float
        The grid points that enclose the jump's intervals [m].
    delta_r_step : float
        Change of the rolling-radius difference r_R − r_L across the jump [m].
    angle_step : float
        Largest change of a contact angle across the jump [rad].
    """

    y: float
    lo: float
    hi: float
    delta_r_step: float
    angle_step: float


@dataclass(frozen=True)
class JumpWarning:
    """A wheelset linearised within one table interval of a contact-geometry jump.

    Attributes
    ----------
    wheelset : int
        Wheelset number (1 = leading).
    state : str
        Its lateral displacement state (``y_w1`` ...).
    y : float
        Its equilibrium lateral displacement [m].
    jump : ContactJump
        The jump.
    interval : float
        The table interval [m].
    """

    wheelset: int
    state: str
    y: float
    jump: ContactJump
    interval: float

    def message(self) -> str:
        """One line: which wheelset, where, which jump."""
        j = self.jump
        return (
            f"wheelset {self.wheelset} is linearised at y = {1e3 * self.y:.3f} mm, within one table interval"
            f" ({1e3 * self.interval:.3g} mm) of the contact-geometry jump at {1e3 * j.y:.3f} mm"
            f" (delta r steps by {1e3 * j.delta_r_step:.3g} mm, the contact angle by {j.angle_step:.3g} rad):"
            " the linearisation sees the jump's local slope"
        )

    def as_dict(self) -> dict:
        """JSON-ready (mm, rad)."""
        return {
            "wheelset": self.wheelset,
            "state": self.state,
            "y_mm": 1e3 * self.y,
            "jump_mm": 1e3 * self.jump.y,
            "jump_range_mm": [1e3 * self.jump.lo, 1e3 * self.jump.hi],
            "delta_r_step_mm": 1e3 * self.jump.delta_r_step,
            "angle_step_rad": self.jump.angle_step,
            "table_interval_mm": 1e3 * self.interval,
            "message": self.message(),
        }


def table_jumps(
    table: ContactTable,
    *,
    radius_step: float = RADIUS_JUMP,
    angle_step: float = ANGLE_JUMP,
    ratio: float = JUMP_RATIO,
) -> list[ContactJump]:
    """The jumps of a contact table: intervals where Δr or a contact angle steps abruptly.

    An interval is part of a jump when the step of r_R − r_L across it exceeds
    ``radius_step`` [m], or that of delta_L or delta_R exceeds ``angle_step``
    [rad], and the step is also ``ratio`` times the channel's median step
    (so that a coarse table of a smooth geometry has none).  Adjacent
    intervals form one jump.

    Parameters
    ----------
    table : ContactTable
        The table (uniform grid).
    radius_step, angle_step, ratio : float
        Thresholds (see above).

    Returns
    -------
    list of ContactJump
        In increasing y.
    """
    ch = table.channels
    steps = {
        "dr": (np.abs(np.diff(ch["r_R"] - ch["r_L"])), radius_step),
        "dL": (np.abs(np.diff(ch["delta_L"])), angle_step),
        "dR": (np.abs(np.diff(ch["delta_R"])), angle_step),
    }
    flag = np.zeros(table.y.size - 1, dtype=bool)
    for d, threshold in steps.values():
        typical = float(np.median(d))
        flag |= (d > threshold) & (d > ratio * typical)
    jumps: list[ContactJump] = []
    k = 0
    n = flag.size
    while k < n:
        if not flag[k]:
            k += 1
            continue
        end = k
        while end + 1 < n and flag[end + 1]:
            end += 1
        sl = slice(k, end + 1)
        dr = ch["r_R"] - ch["r_L"]
        ang = max(
            abs(float(ch["delta_L"][end + 1] - ch["delta_L"][k])), abs(float(ch["delta_R"][end + 1] - ch["delta_R"][k]))
        )
        big = k + int(np.argmax(steps["dr"][0][sl] + steps["dL"][0][sl] * 1e-2 + steps["dR"][0][sl] * 1e-2))
        jumps.append(
            ContactJump(
                y=float(0.5 * (table.y[big] + table.y[big + 1])),
                lo=float(table.y[k]),
                hi=float(table.y[end + 1]),
                delta_r_step=float(dr[end + 1] - dr[k]),
                angle_step=ang,
            )
        )
        k = end + 1
    return jumps


def wheelset_states(states) -> list[tuple[int, int, str]]:
    """(wheelset number, state index, state name) of the lateral displacement of every wheelset.

    ``states`` is a model (or anything :func:`railsim.model.state_roles.state_roles`
    takes); the wheelsets are numbered from 1 (the leading one) in state order.
    """
    roles = state_roles(states)
    names = roles.names
    return [(k, names.index(n), n) for k, n in enumerate(roles.lateral("wheelset"), start=1)]


def jump_warnings(table: ContactTable, states, x_eq, jumps: list[ContactJump] | None = None) -> list[JumpWarning]:
    """The wheelsets whose lateral displacement in ``x_eq`` lies within one table interval of a jump.

    "Within one table interval" of a jump spanning grid points [lo, hi]
    means y in [lo − dy, hi + dy], dy the table's grid spacing: there the
    cubic of the wheelset's interval, or of its neighbour, carries the jump.

    Parameters
    ----------
    table : ContactTable
        The table the model was linearised with (a wheelset with a table of its own,
        ``states.contact_tables``, is checked against that one).
    states : model
        The model linearised (its wheelsets from its state roles, :func:`wheelset_states`).
    x_eq : array_like
        The equilibrium [SI].
    jumps : list of ContactJump, optional
        The table's jumps (default: :func:`table_jumps`).
    """
    jumps = table_jumps(table) if jumps is None else jumps
    x = np.asarray(x_eq, dtype=float)
    own = getattr(states, "contact_tables", {}) or {}  # a vehicle whose wheelsets have tables of their own
    found = {id(table): jumps}
    out = []
    for number, index, name in wheelset_states(states):
        t = own.get(name.removeprefix("y_"), table)
        if id(t) not in found:
            found[id(t)] = table_jumps(t)
        y, dy = float(x[index]), t.dy
        for j in found[id(t)]:
            if j.lo - dy <= y <= j.hi + dy:
                out.append(JumpWarning(number, name, y, j, dy))
                break
    return out


def smoothed_table(table: ContactTable, half_width: float = SMOOTHING_HALF_WIDTH) -> ContactTable:
    """The table with every channel replaced by its moving average over ±``half_width`` [m].

    The window holds 2k + 1 grid points, k = round(half_width / dy); at the
    table's ends the end values are repeated.  The grid and the reference
    load are unchanged; the description gains ``smoothed ±0.5 mm``.

    Raises
    ------
    ValueError
        When ``half_width`` is not positive or the window is wider than the table.
    """
    from scipy.ndimage import uniform_filter1d

    if not half_width > 0:
        raise InputError(f"smoothed_table: half_width must be positive, got {half_width!r}")
    k = int(round(half_width / table.dy))
    if 2 * k + 1 > table.y.size:
        raise InputError(
            f"smoothed_table: a ±{1e3 * half_width:g} mm window is wider than the table"
            f" ({1e3 * (table.y[-1] - table.y[0]):g} mm)"
        )
    if k == 0:
        k = 1
    channels = {
        c: uniform_filter1d(np.asarray(v, dtype=float), size=2 * k + 1, mode="nearest")
        for c, v in table.channels.items()
    }
    return ContactTable(
        table.y.copy(), channels, f"{table.description}, smoothed ±{1e3 * half_width:g} mm", table.normal_load
    )


def smoothed_linear_critical_speed(model, half_width: float = SMOOTHING_HALF_WIDTH, **search):
    """:func:`railsim.stability.linear.linear_critical_speed` of ``model`` on its contact table smoothed over
    ±``half_width`` [m] (a new vehicle value with that table, N_0 kept as ``model`` has it).

    ``search`` goes to :func:`~railsim.stability.linear.linear_critical_speed`
    (``v_min``, ``v_max``, ``v_limit``, ``tol``, ``n``; speeds in m/s).
    """
    from railsim.stability.linear import linear_critical_speed

    tables = dict(model.contact_tables) or {"": model.contact_table}
    if len({id(t) for t in tables.values()}) == 1:
        smoothed = model.with_contact(smoothed_table(model.contact_table, half_width))
    else:  # a table per wheelset: each smoothed
        from railsim.contact.contact_set import ContactSet

        made = {id(t): smoothed_table(t, half_width) for t in tables.values()}
        description = f"{model.contact_description}, smoothed ±{1e3 * half_width:g} mm"
        smoothed = model.with_contact(ContactSet({w: made[id(t)] for w, t in tables.items()}, description))
    if "N_0" in model.params:  # the table's load is N_0 unless the model overrides it: keep what it has
        smoothed = smoothed.with_params(N_0=model.params["N_0"])
    return linear_critical_speed(smoothed, **search)
