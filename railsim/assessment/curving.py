"""Quasi-static curving: the vehicle's steady state in a circle, as engineers read it.

In: a vehicle (any contact), a radius R [m] (+ right), a cant h [m] and a speed
V [m/s] (or a cant deficiency, from which the speed follows).
Out: :class:`CurvingState` — per wheel the lateral force Y, the wheel load Q
and Y/Q, per wheelset the track-shifting force ΣY, its lateral displacement
and angle of attack (the yaw relative to the track's radial direction, +
nose to the right) and whether the outer wheel runs on its flange; the car
body's lateral shift and roll; with the EN 14363 quasi-static limits: Y/Q at
most 0.8 (1.2 below R = 250 m) and ΣY at most Prud'homme's 10 kN + P/3.

The state is the static equilibrium of the vehicle in a circle of constant
curvature and cant (:meth:`railsim.model.vehicle.VehicleModel.in_steady_curve`):
an autonomous system, solved by Newton's method from straight track in steps
of curvature (a cold start in the curve may not reach the flange).  In it the
sum of the lateral wheel-rail forces is the vehicle's mass times the
cant-deficiency acceleration in the plane of the rails,
a_q = V^2/R cos(phi) - g sin(phi) (exactly, to the solver's tolerance), with
sin(phi) = h / (2 a_0); the small-angle form V^2/R - g h / (2 a_0) differs
by V^2/R (1 - cos(phi)), about 0.5 % of V^2/R at 150 mm of cant.

Cant deficiency is given as the height I [m] by which the cant falls short of
balance: V^2 / R = g (h + I) / (2 a_0).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from railsim.assessment.safety import prudhomme_limit, yq_limit
from railsim.errors import InputError
from railsim.model.output_channels import channels, wheel_channels
from railsim.model.state_roles import state_roles
from railsim.track.design import cant_angle

#: Contact angle above which a wheel is on its flange [rad] (the flange root of the usual profiles is at
#: 30-40 degrees; the tread is below 5).
FLANGE_ANGLE = math.radians(30.0)
#: Steps of curvature from straight track to the curve (each Newton solve starts from the last).
CURVATURE_STEPS = 8


def cant_deficiency_speed(model, radius: float, cant: float, deficiency: float) -> float:
    """The speed [m/s] at which a curve of ``radius`` [m] and ``cant`` [m] has the cant ``deficiency`` [m]."""
    value = abs(radius) * float(model.params["g"]) * (cant + deficiency) / (2 * model.half_gauge)
    if value <= 0:
        raise InputError(f"a cant deficiency of {deficiency * 1e3:g} mm at cant {cant * 1e3:g} mm is no speed")
    return math.sqrt(value)


def cant_deficiency(model, radius: float, cant: float, speed: float) -> float:
    """The cant deficiency I [m] of ``speed`` [m/s] in a curve of ``radius`` [m] and ``cant`` [m]."""
    return 2 * model.half_gauge * speed**2 / (abs(radius) * float(model.params["g"])) - cant


def deficiency_radius(model, speed: float, cant: float, deficiency: float) -> float:
    """The radius [m] in which ``speed`` [m/s] has the cant ``deficiency`` [m] with ``cant`` [m]:
    R = 2 a_0 V^2 / (g (h + I)) (the inverse of :func:`cant_deficiency_speed`)."""
    if cant + deficiency <= 0:
        raise InputError(f"cant {cant * 1e3:g} mm and deficiency {deficiency * 1e3:g} mm: no curve")
    return 2 * model.half_gauge * speed**2 / (float(model.params["g"]) * (cant + deficiency))


def in_plane_acceleration(model, radius: float, cant: float, speed: float) -> float:
    """The cant-deficiency acceleration in the plane of the rails a_q = V^2/R cos(phi) - g sin(phi) [m/s^2], with
    the model's signs (kappa = 1/R, the cant's roll angle phi of R's sign; the bodies feel -m a_q along y)."""
    phi = float(cant_angle(math.copysign(cant, radius), model.half_gauge))
    return speed**2 / radius * math.cos(phi) - float(model.params["g"]) * math.sin(phi)


def balance_speed(model, radius: float, cant: float) -> float:
    """The speed [m/s] at which the in-plane acceleration vanishes: V^2 = g R tan(phi), sin(phi) = h / 2 a_0."""
    phi = float(cant_angle(cant, model.half_gauge))
    return math.sqrt(float(model.params["g"]) * abs(radius) * math.tan(phi))


@dataclass
class WheelsetCurving:
    """One wheelset in the steady curve (SI units; outer/inner relative to the curve)."""

    name: str
    lateral_m: float
    angle_of_attack_rad: float
    sum_y: float
    y_outer: float
    y_inner: float
    q_outer: float
    q_inner: float
    yq_outer: float
    yq_inner: float
    contact_angle_outer_rad: float
    flange_contact: bool

    def as_dict(self) -> dict:
        return dict(self.__dict__)


@dataclass
class CurvingState:
    """The quasi-static curving state of the vehicle in one circle (see the module docstring)."""

    radius_m: float
    cant_m: float
    speed_ms: float
    cant_deficiency_m: float
    in_plane_acceleration: float
    wheelsets: list[WheelsetCurving]
    car_body_lateral_m: float
    car_body_roll_rad: float
    mass_kg: float
    sum_y_total: float
    yq_limit: float
    sum_y_limit: float
    state: np.ndarray

    @property
    def yq_max(self) -> float:
        return max(max(abs(w.yq_outer), abs(w.yq_inner)) for w in self.wheelsets)

    @property
    def sum_y_max(self) -> float:
        return max(abs(w.sum_y) for w in self.wheelsets)

    @property
    def ok(self) -> bool:
        """Whether the EN 14363 quasi-static limits are met (Y/Q and ΣY of every wheel and wheelset)."""
        return self.yq_max <= self.yq_limit and self.sum_y_max <= self.sum_y_limit

    def as_dict(self) -> dict:
        return {
            "radius_m": self.radius_m,
            "cant_mm": 1e3 * self.cant_m,
            "speed_kmh": 3.6 * self.speed_ms,
            "cant_deficiency_mm": 1e3 * self.cant_deficiency_m,
            "in_plane_acceleration_ms2": self.in_plane_acceleration,
            "wheelsets": [w.as_dict() for w in self.wheelsets],
            "car_body_lateral_m": self.car_body_lateral_m,
            "car_body_roll_rad": self.car_body_roll_rad,
            "sum_y_total": self.sum_y_total,
            "mass_times_acceleration": self.mass_kg * self.in_plane_acceleration,
            "yq_max": self.yq_max,
            "yq_limit": self.yq_limit,
            "sum_y_max": self.sum_y_max,
            "sum_y_limit": self.sum_y_limit,
            "ok": self.ok,
        }


def total_mass(model) -> float:
    """The vehicle's mass [kg]: the spec's bodies with DOFs (every wheelset, frame and the car body)."""
    masses = {"wheelset": "M_w", "frame": "M_f", "car_body": "M_c"}
    roles = [b["role"] for b in model.metadata["bodies"]]
    return float(sum(model.params[masses[r]] for r in roles if r in masses))


def quasi_static_curving(model, radius: float, cant: float, speed: float) -> CurvingState:
    """The steady state of ``model`` in a circle of ``radius`` [m] (+ right) and ``cant`` [m] at ``speed`` [m/s].

    Reached from straight track in :data:`CURVATURE_STEPS` steps of curvature and cant, each equilibrium
    solved from the last (:func:`railsim.stability.equilibrium.equilibrium`).
    """
    if radius == 0 or not math.isfinite(radius):
        raise InputError(f"radius {radius!r}: a curve needs a finite non-zero radius")
    base = model.with_track(None).with_params(V=float(speed), **_steady_loads(model))
    vehicle = base.in_steady_curve(radius, cant)
    return _state(vehicle, radius, cant, speed, steady_curve_equilibrium(vehicle))


def steady_curve_of(model) -> tuple[float, float] | None:
    """(radius [m], cant [m]) of the steady curve ``model`` runs in; None on straight track."""
    track = model.track
    if track.is_straight:
        return None
    if not track.is_steady:
        raise InputError(f"track {track.description}: not a steady curve (a static state needs one circle)")
    kappa, phi = float(track.channels["curvature"][0]), float(track.channels["cant"][0])
    if kappa == 0:
        raise InputError(f"track {track.description}: a cant without a curve")
    return 1.0 / kappa, abs(2 * model.half_gauge * math.sin(phi))


def steady_curve_equilibrium(model, *, tol: float = 1e-9) -> np.ndarray:
    """The static equilibrium of ``model`` in its steady curve (:meth:`~railsim.model.vehicle.VehicleModel.
    in_steady_curve`), reached from straight track in :data:`CURVATURE_STEPS` steps of curvature and cant."""
    from railsim.stability.equilibrium import ContinuationError, continued, equilibrium

    curve = steady_curve_of(model)
    if curve is None:
        return equilibrium(model, tol=tol, max_iter=100)
    radius, cant = curve
    straight = model.with_track(None)

    def solve_at(share: float, guess) -> np.ndarray:
        """The equilibrium at ``share`` of the curve's curvature and cant."""
        return equilibrium(straight.in_steady_curve(radius / share, cant * share), x_guess=guess, tol=tol, max_iter=100)

    x = None
    try:
        for k in range(1, CURVATURE_STEPS + 1):
            x = continued(solve_at, (k - 1) / CURVATURE_STEPS, x, k / CURVATURE_STEPS)
    except ContinuationError as exc:
        speed = float(model.params["V"])
        deficiency = cant_deficiency(model, radius, cant, speed)
        raise ContinuationError(
            f"no steady state in R = {abs(radius):.0f} m, cant {1e3 * cant:.0f} mm at {3.6 * speed:.0f} "
            f"km/h (cant deficiency {1e3 * deficiency:.0f} mm; lost at {100 * exc.at:.0f} % of the "
            f"curvature): {exc}",
            exc.at,
        ) from None
    return x


def _steady_loads(model) -> dict:
    """The unsteady aerodynamic part switched off (a steady state has the mean loads only)."""
    return {"k_unsteady": 0.0} if "k_unsteady" in model.params else {}


def _state(vehicle, radius: float, cant: float, speed: float, x: np.ndarray) -> CurvingState:
    out = vehicle.outputs(0.0, x)
    names = vehicle.state_names
    roles = state_roles(vehicle)
    outer, inner = ("L", "R") if radius > 0 else ("R", "L")
    loads = wheel_channels(vehicle, "wheel load")
    forces = wheel_channels(vehicle, "lateral wheel force")
    sums = {i["body"]: i["name"] for _, i in channels(vehicle, "track-shifting force")}
    wheelsets = []
    for w in roles.bodies("wheelset"):
        contact = vehicle.contact_tables.get(w)
        y_w = float(x[names.index(f"y_{w}")])
        q = {s: float(out[vehicle.output_names[loads[(w, s)]]]) for s in ("L", "R")}
        y = {s: float(out[vehicle.output_names[forces[(w, s)]]]) for s in ("L", "R")}
        delta = np.interp(y_w, contact.y, contact.channels[f"delta_{outer}"]) if contact is not None else 0.0
        # Y on the outer wheel points inwards (the rail guides it); its magnitude is what Y/Q limits
        wheelsets.append(
            WheelsetCurving(
                w,
                y_w,
                float(x[names.index(f"psi_{w}")]),
                float(out[sums[w]]),
                y[outer],
                y[inner],
                q[outer],
                q[inner],
                y[outer] / q[outer],
                y[inner] / q[inner],
                float(delta),
                bool(abs(delta) > FLANGE_ANGLE),
            )
        )
    car = roles.bodies("car_body")[0]
    weight = float(vehicle.params["g"]) * total_mass(vehicle)
    return CurvingState(
        radius_m=float(radius),
        cant_m=float(cant),
        speed_ms=float(speed),
        cant_deficiency_m=cant_deficiency(vehicle, radius, cant, speed),
        in_plane_acceleration=in_plane_acceleration(vehicle, radius, cant, speed),
        wheelsets=wheelsets,
        car_body_lateral_m=float(x[names.index(f"y_{car}")]),
        car_body_roll_rad=float(x[names.index(f"phi_{car}")]),
        mass_kg=total_mass(vehicle),
        sum_y_total=float(sum(w.sum_y for w in wheelsets)),
        yq_limit=yq_limit(radius),
        sum_y_limit=prudhomme_limit(weight / max(len(wheelsets), 1)),
        state=x,
    )


def curving_table(
    model, radii, cant: float, *, deficiency: float | None = None, speed: float | None = None
) -> list[CurvingState]:
    """The quasi-static curving state at each radius [m], at one cant deficiency [m] or one speed [m/s]."""
    if (deficiency is None) == (speed is None):
        raise InputError("give a cant deficiency or a speed, not both")
    rows = []
    for radius in radii:
        v = speed if speed is not None else cant_deficiency_speed(model, radius, cant, deficiency)
        rows.append(quasi_static_curving(model, float(radius), float(cant), float(v)))
    return rows


def table_lines(rows: list[CurvingState]) -> list[str]:
    """The curving table for people: one block per radius, one line per wheelset.

    Signs are those of the curve, whichever its side: displacements and the angle of attack + outwards
    (the nose of the wheelset towards the outer rail), forces + towards the curve's centre (the rail
    guiding the wheel), outer and inner wheel side by side.
    """
    out = []
    for r in rows:
        k = 1.0 if r.radius_m > 0 else -1.0  # model y (right +) to inwards +
        side = "right" if r.radius_m > 0 else "left"
        out.append(
            f"R = {abs(r.radius_m):.0f} m to the {side}, cant {1e3 * r.cant_m:.0f} mm, {3.6 * r.speed_ms:.1f} km/h, "
            f"cant deficiency {1e3 * r.cant_deficiency_m:.0f} mm (a_q = {k * r.in_plane_acceleration:.3f} m/s^2): "
            f"Y/Q {r.yq_max:.3f} (limit {r.yq_limit:.1f}), sum Y {r.sum_y_max / 1e3:.1f} kN "
            f"(limit {r.sum_y_limit / 1e3:.1f} kN) {'ok' if r.ok else 'EXCEEDED'}"
        )
        out.append(
            "  wheelset  out [mm]  attack [mrad]  sum Y [kN]  Y out/in [kN]   Q out/in [kN]   Y/Q out/in  flange"
        )
        for w in r.wheelsets:
            out.append(
                f"  {w.name:<8} {-k * 1e3 * w.lateral_m:8.2f} {-k * 1e3 * w.angle_of_attack_rad:13.2f}"
                f" {k * w.sum_y / 1e3:11.2f}  {k * w.y_outer / 1e3:6.1f}/{k * w.y_inner / 1e3:<6.1f}"
                f"  {w.q_outer / 1e3:6.1f}/{w.q_inner / 1e3:<6.1f}  {k * w.yq_outer:5.2f}/{k * w.yq_inner:<5.2f}"
                f"  {'yes' if w.flange_contact else 'no'}"
            )
        out.append(
            f"  car body: {-k * 1e3 * r.car_body_lateral_m:.1f} mm outwards, rolled "
            f"{-k * math.degrees(r.car_body_roll_rad):.2f} deg outwards; sum of Y {k * r.sum_y_total / 1e3:.2f} kN"
            f" = mass x a_q {k * r.mass_kg * r.in_plane_acceleration / 1e3:.2f} kN"
        )
    return out
