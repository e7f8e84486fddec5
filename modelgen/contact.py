"""The wheel–rail contact element (paper, Sect. 2.2 and Eqs. 5–9).

In: a ``wheel_rail_contact`` element of a spec and the derivation so far.
Out: intermediates for the contact geometry of the wheelset (read at run
time from a cubic table over the lateral displacement y), the quasi-static
normal forces, Kalker creep forces with Shen–Hedrick–Elkins saturation, and
their loads on the wheelset.

Geometry (table channels, functions of the wheelset lateral displacement
y; see :data:`CONTACT_CHANNELS`): rolling radii r_L, r_R; contact angles
delta_L, delta_R measured from the wheelset axle; wheelset roll phi_w and
vertical displacement z_w (track axes, z down); Hertz semi-axes a, b at the
reference normal load N_0; Kalker coefficients C11, C22, C23, C33.

Frames and signs (x forward, y right, z down, left wheel at -y): the
contact normal on the left wheel is ``Rz(psi)(0, sin thL, -cos thL)`` with
``thL = delta_L + phi_w``; on the right ``Rz(psi)(0, -sin thR, -cos thR)``
with ``thR = delta_R - phi_w`` (both functions of y alone: their sines and
cosines are derived table channels); the contact points lie at
``Rz(psi)(0, -/+ a_0, r)`` from the wheelset centre; the wheel spins at
``beta' - V/r_0`` about the yawed axle.

Normal forces come from the wheelset's vertical and roll equilibrium under
every other load on it (primary suspension, gravity), with the normal
contact forces as the only unknowns; creep forces are left out of this
balance (they are small against the wheel load on the tread), which keeps
the system explicit.  Creepages are the slip velocity of the wheel material
at the contact point, projected on the contact axes, divided by V; spin
creepage is the angular velocity along the normal divided by V.  The
semi-axes scale with (N/N_0)^(1/3), so f11, f22 ~ (N/N_0)^(2/3),
f23 ~ N/N_0, f33 ~ (N/N_0)^(4/3); the products a b C11, a b C22,
(a b)^1.5 C23 and (a b)^2 C33 at N_0 are derived table channels.
"""

from __future__ import annotations

import sympy as sp

from modelgen.channels import CONTACT_CHANNELS, RHS_CHANNELS, TRACK_CHANNELS
from modelgen.kinematics import ZERO3
from modelgen.runtime_functions import CbrtPos, SatEps, table_channel
from modelgen.spec_types import AXES, COORDINATES, Element
from modelgen.system import OutputChannel

#: The inputs of a contact element, each a field naming a parameter or quantity of the spec: a_0 (half the
#: lateral distance of the contact points), r_0, mu, G, N_0 (the normal load of the table's semi-axes), V.
CONTACT_INPUTS = ("half_gauge", "rolling_radius", "friction", "shear_modulus", "reference_load", "speed")


def _channel(slot: int, name: str, y: sp.Symbol) -> sp.Expr:
    return table_channel(slot, CONTACT_CHANNELS.index(name), 0, name)(y)


def _track(slot: int, name: str, order: int = 0):
    # labelled track_<channel>: a SymPy function class must not be called "level" (a printer attribute)
    return table_channel(slot, TRACK_CHANNELS.index(name), order, f"track_{name}")


def track_inputs(d, el: Element) -> dict[str, sp.Expr]:
    """The track under the wheelset of ``el`` as expressions of time: position, irregularities, their slopes.

    Without a ``track`` table the track is ideal: every irregularity is 0.
    With one, the wheelset is at s = V t + position on the track, and the
    alignment y_t, level z_t and cross-level phi_t are read there; their
    slopes d/ds give the rail's yaw angle and the rates V d/ds.
    """
    f = el.fields
    if "track" not in f:
        zero = sp.S.Zero
        return {"s": zero, "y_t": zero, "z_t": zero, "phi_t": zero, "yaw_t": zero, "dz_t": zero, "dphi_t": zero}
    V = d.symbols[f["inputs"]["speed"]]
    slot = d.spec.tables[f["track"]].slot
    s = V * d.time + f["position"]
    return {
        "s": s,
        "curvature": _track(slot, "curvature")(s),
        "cant": _track(slot, "cant")(s),
        "y_t": _track(slot, "alignment")(s),
        "z_t": _track(slot, "level")(s),
        "phi_t": _track(slot, "cross_level")(s),
        "yaw_t": _track(slot, "alignment", 1)(s),  # the rail's yaw angle dy_t/ds
        "dz_t": V * _track(slot, "level", 1)(s),
        "dphi_t": V * _track(slot, "cross_level", 1)(s),
    }


def contact_geometry(d, el: Element) -> None:
    """Define the constrained coordinates z, phi of the wheelset and the table look-ups.

    The contact geometry is read at the wheelset's lateral displacement
    relative to the track, y - y_t; the track's level and cross-level add to
    the wheelset's height and roll (so the primary suspension sees them).
    """
    f = el.fields
    w = f["wheelset"]
    sfx = f["suffix"]
    slot = d.spec.tables[f["table"]].slot
    y = d.coordinates[w]["y"]
    track = track_inputs(d, el)
    # table look-ups take expressions of the states and time (the C code reads every table first)
    y_rel = y - track["y_t"]
    g = {}
    for ch in RHS_CHANNELS:
        g[ch] = d.define(f"{ch}{sfx}", _channel(slot, ch, y_rel), "geometry", el.name, "contact table")
    for coord, ch, on_track in (("phi", "phi_w", "phi_t"), ("z", "z_w", "z_t")):
        val = _channel(slot, ch, y - track["y_t"]) + track[on_track]  # explicit in t: for the rate
        q = d.define(f"{coord}_{w}", val, "geometry", el.name, "contact table")
        dq = d.define(f"d{coord}_{w}", d.time_derivative(val), "geometry", el.name, "contact table")
        d.coordinates[w][coord] = q
        d.rates[w][coord] = dq
    f["geometry"] = g
    f["track_inputs"] = track


def contact_closure(d, el: Element) -> None:
    """Normal forces, creepages, creep forces and the contact loads on the wheelset."""
    f = el.fields
    w = f["wheelset"]
    sfx = f["suffix"]
    g = f["geometry"]
    S = d.symbols
    names = f["inputs"]  # the parameters or quantities the spec names for each input
    a0, r0, mu, G, N0, V = (S[names[k]] for k in CONTACT_INPUTS)
    body = d.spec.bodies[w]
    c, v = d.coordinates[w], d.rates[w]
    # the wheelset's yaw and rates relative to the rails (which an irregular track turns and moves):
    # creepages are slip velocities against the rail
    track = f["track_inputs"]
    psi = c["psi"] - track["yaw_t"]
    dy, dpsi = v["y"] - V * track["yaw_t"], v["psi"]
    dphi, dz = v["phi"] - track["dphi_t"], v["z"] - track["dz_t"]
    spin_rate = v[body.spin] - V / r0
    # on a curve the wheelset's track frame yaws at V kappa: its angular velocity about z (the creepages'
    # +-a_0 kappa), and the spinning wheelset turned by it carries the gyroscopic roll moment
    # I_spin V kappa (beta' - V/r_0) (it loads the outer wheel), part of the roll balance below
    yaw_rate = dpsi
    if w in d.curve:
        kappa = d.curve[w]["kappa"]
        yaw_rate = dpsi + V * kappa
        I_spin = body.inertia[AXES[COORDINATES[body.spin][1]]]
        gyro = d.define(
            f"Mx_gyro_curve{sfx}",
            I_spin * V * kappa * spin_rate,
            "contact",
            el.name,
            "",
            "gyroscopic roll moment of the spinning wheelset in the curve",
        )
        d.add_load(w, ZERO3, ZERO3, el.name, moment=(gyro, sp.S.Zero, sp.S.Zero))

    # theta_L = delta_L + phi_w, theta_R = delta_R - phi_w: tabulated sine and cosine
    sL, cL, sR, cR = (g[c] for c in ("sin_theta_L", "cos_theta_L", "sin_theta_R", "cos_theta_R"))
    rL, rR = g["r_L"], g["r_R"]

    # Quasi-static vertical and roll balance of the wheelset: N_L, N_R.
    others = [ld for ld in d.loads if ld.body == w]
    Fz = sum((ld.force[2] for ld in others), sp.S.Zero)
    Mx = sum((ld.arm[1] * ld.force[2] - ld.arm[2] * ld.force[1] + ld.moment[0] for ld in others), sp.S.Zero)
    Fz_s = d.define(
        f"Fz_susp{sfx}",
        sp.expand(Fz),
        "contact",
        el.name,
        "",
        "vertical load on the wheelset from suspension and gravity",
    )
    Mx_s = d.define(
        f"Mx_susp{sfx}",
        sp.expand(Mx),
        "contact",
        el.name,
        "",
        "roll moment on the wheelset from suspension and gravity",
    )
    # N_L cL + N_R cR = Fz ;  N_L (a0 cL - rL sL) + N_R (-a0 cR + rR sR) = -Mx
    a11, a12 = cL, cR
    a21, a22 = a0 * cL - rL * sL, -a0 * cR + rR * sR
    det = d.define(f"det_N{sfx}", a11 * a22 - a12 * a21, "contact", el.name)
    NL = d.define(f"N_L{sfx}", (Fz_s * a22 + Mx_s * a12) / det, "contact", el.name, "", "left normal force")
    NR = d.define(f"N_R{sfx}", (-a11 * Mx_s - a21 * Fz_s) / det, "contact", el.name, "", "right normal force")

    t1 = (sp.S.One, psi, sp.S.Zero)
    omega = (dphi - psi * spin_rate, spin_rate, yaw_rate)
    v0 = (V, dy, dz)
    for side, N, th_s, th_c, r, lat in (("L", NL, sL, cL, rL, -1), ("R", NR, sR, cR, rR, 1)):
        if side == "L":
            n = (-psi * th_s, th_s, -th_c)
            t2 = (-psi * th_c, th_c, th_s)
        else:
            n = (psi * th_s, -th_s, -th_c)
            t2 = (-psi * th_c, th_c, -th_s)
        rho = (-lat * a0 * psi, lat * a0, r)
        vc = tuple(
            v0[k] + (omega[(k + 1) % 3] * rho[(k + 2) % 3] - omega[(k + 2) % 3] * rho[(k + 1) % 3]) for k in range(3)
        )
        dot = lambda a, b: a[0] * b[0] + a[1] * b[1] + a[2] * b[2]  # noqa: E731
        xi_x = d.define(
            f"xi_x{side}{sfx}", sp.expand(dot(vc, t1) / V), "contact", el.name, "", f"longitudinal creepage, {side}"
        )
        xi_y = d.define(
            f"xi_y{side}{sfx}", sp.expand(dot(vc, t2) / V), "contact", el.name, "", f"lateral creepage, {side}"
        )
        xi_sp = d.define(
            f"xi_sp{side}{sfx}", sp.expand(dot(omega, n) / V), "contact", el.name, "", f"spin creepage [1/m], {side}"
        )
        scl = d.define(
            f"s_{side}{sfx}", CbrtPos(N / N0), "contact", el.name, "", f"semi-axis scale (N/N_0)^(1/3), {side}"
        )
        s2 = d.define(f"s2_{side}{sfx}", scl**2, "contact", el.name, "", f"(N/N_0)^(2/3), {side}")
        # f11 = G a b C11, f22 = G a b C22, f23 = G (ab)^1.5 C23, f33 = G (ab)^2 C33 with a, b scaled by s:
        # the products a0 b0 C11, ... at the reference load are tabulated
        f11 = d.define(f"f11_{side}{sfx}", G * g[f"abC11_{side}"] * s2, "contact", el.name, "Kalker")
        f22 = d.define(f"f22_{side}{sfx}", G * g[f"abC22_{side}"] * s2, "contact", el.name, "Kalker")
        f23 = d.define(f"f23_{side}{sfx}", G * g[f"ab15C23_{side}"] * s2 * scl, "contact", el.name, "Kalker")
        f33 = d.define(f"f33_{side}{sfx}", G * g[f"ab2C33_{side}"] * s2 * s2, "contact", el.name, "Kalker")
        Fxi = d.define(f"Fxi_{side}{sfx}", -f11 * xi_x, "contact", el.name, "Eq. 5")
        Feta = d.define(f"Feta_{side}{sfx}", -f22 * xi_y - f23 * xi_sp, "contact", el.name, "Eq. 5")
        Mzeta = d.define(f"Mzeta_{side}{sfx}", f23 * xi_y - f33 * xi_sp, "contact", el.name, "Eq. 5")
        eps = d.define(
            f"eps_{side}{sfx}", SatEps(Fxi, Feta, mu * N), "contact", el.name, "Eqs. 6-8", f"saturation factor, {side}"
        )
        Fc = tuple(eps * (Fxi * t1[k] + Feta * t2[k]) for k in range(3))
        Mc = tuple(eps * Mzeta * n[k] for k in range(3))
        Fn = tuple(N * n[k] for k in range(3))
        F_sym = tuple(d.define(f"F_{side}{a}{sfx}", Fc[k], "contact", el.name, "Eq. 9") for k, a in enumerate("xyz"))
        M_sym = tuple(d.define(f"M_{side}{a}{sfx}", Mc[k], "contact", el.name, "Eq. 9") for k, a in enumerate("xyz"))
        N_sym = tuple(d.define(f"N_{side}{a}{sfx}", Fn[k], "contact", el.name) for k, a in enumerate("xyz"))
        total = tuple(F_sym[k] + N_sym[k] for k in range(3))
        d.add_load(w, total, rho, el.name, moment=M_sym)


def wheel_channels(d, el: Element) -> list[OutputChannel]:
    """The output channels of one contact: per wheel Q, Y, N, Tx, Ty, Msp, Y/Q, the creepages nux, nuy,
    nusp, the wear number Tgamma and the contact power Pc, and the axle's sum of Y (see :mod:`modelgen.outputs`)."""
    out: list[OutputChannel] = []
    S = d.symbols
    V = S[el.fields["inputs"]["speed"]]
    sfx = el.fields["suffix"]
    w = el.fields["wheelset"]
    Y: dict[str, sp.Expr] = {}
    for side, name in (("L", "left"), ("R", "right")):
        Q = -(S[f"N_{side}z{sfx}"] + S[f"F_{side}z{sfx}"])
        Y[side] = S[f"N_{side}y{sfx}"] + S[f"F_{side}y{sfx}"]
        eps = S[f"eps_{side}{sfx}"]
        tag = f"{name} wheel of {w}"
        # T gamma = -(Tx nu_x + Ty nu_y + Msp nu_sp) >= 0: the creep forces oppose the creepages
        tgamma = -eps * (
            S[f"Fxi_{side}{sfx}"] * S[f"xi_x{side}{sfx}"]
            + S[f"Feta_{side}{sfx}"] * S[f"xi_y{side}{sfx}"]
            + S[f"Mzeta_{side}{sfx}"] * S[f"xi_sp{side}{sfx}"]
        )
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
            ("nux", S[f"xi_x{side}{sfx}"], "1", f"longitudinal creepage, {tag}", "longitudinal creepage"),
            ("nuy", S[f"xi_y{side}{sfx}"], "1", f"lateral creepage, {tag}", "lateral creepage"),
            ("nusp", S[f"xi_sp{side}{sfx}"], "1/m", f"spin creepage, {tag}", "spin creepage"),
            (
                "Tgamma",
                tgamma,
                "N",
                f"wear number T gamma (creep forces times creepages, energy dissipated per metre rolled), {tag}",
                "wear number",
            ),
            ("Pc", V * tgamma, "W", f"power dissipated in the contact (V T gamma), {tag}", "contact power"),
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
    track = el.fields["track_inputs"]
    if "track" in el.fields:
        out += [
            OutputChannel(name, expr, unit, f"{desc} of wheelset {w}", quantity, body=w)
            for name, expr, unit, desc, quantity in (
                (f"s_{sfx}", track["s"], "m", "position on the track", "track position"),
                (f"y_t{sfx}", track["y_t"], "m", "track alignment (+ right) under the wheels", "track alignment"),
                (f"z_t{sfx}", track["z_t"], "m", "track level (+ down) under the wheels", "track level"),
                (
                    f"phi_t{sfx}",
                    track["phi_t"],
                    "rad",
                    "track cross-level as roll angle under the wheels",
                    "track cross-level",
                ),
                (
                    f"kappa_t{sfx}",
                    track["curvature"],
                    "1/m",
                    "track curvature (+ right) under the wheels",
                    "track curvature",
                ),
                (
                    f"cant_t{sfx}",
                    track["cant"],
                    "rad",
                    "track cant (superelevation) as roll angle under the wheels",
                    "track cant",
                ),
            )
        ]
    return out
