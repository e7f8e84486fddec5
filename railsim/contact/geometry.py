"""Rigid wheel–rail contact geometry from profiles (2-D, per lateral displacement).

In: a right-hand :class:`~railsim.contact.profile.WheelProfile` and
:class:`~railsim.contact.profile.RailProfile` (the left ones are their
mirror images), the track (rail inclination, gauge measured 14 mm below the
rail top) and the wheelset (flange-back spacing), and a grid of wheelset
lateral displacements y.
Out: :class:`ContactGeometry` — for every y the contact point on each wheel
and rail, rolling radii, contact angles, the wheelset roll and height that
keep both wheels on their rails, the principal curvatures at the contacts,
Hertz semi-axes at a reference load, Kalker's coefficients, and where the
contact point jumps (flange contact) or a second contact point exists.

Method: the wheels are rigid bodies on the axle; for a lateral displacement
y and a roll angle phi the wheel profiles are rotated about the axle centre
and the vertical gap to the rails is minimised over the sampled wheel
points on each side (refined between samples by a parabola).  The roll is
the root of "left gap = right gap" (so that both wheels touch), found by a
safeguarded Newton iteration whose derivative follows from the envelope
theorem; the axle height is then minus the common gap.  All displacements
are solved at once with NumPy.

Frames: track coordinates Y to the right, Z up, origin at the track centre
at the rail-top level; the model's conventions (z down, roll positive when
the right side goes down) are applied when the table is made.

Errors: a pair without a contact geometry (no roll puts both wheels on their
rails, a rail too shallow for the gauge, a non-finite result) and a search
beyond the grid and memory limits raise :class:`ContactGeometryError`, an
:class:`~railsim.errors.InputError` with one line naming the pair.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from railsim.contact.defaults import NORMAL_LOAD, POISSON, YOUNG_MODULUS
from railsim.contact.hertz import hertz_semi_axes_array
from railsim.contact.kalker import kalker_coefficients
from railsim.contact.profile import cant
from railsim.contact.tables import ContactTable
from railsim.errors import InputError
from railsim.limits import memory_budget

#: Gauge is measured this far below the rail top [m] (EN 13848 / benchmark).
GAUGE_DEPTH = 0.014
#: Width of the local fits that give slopes and curvatures of sampled profiles [m].
DERIVATIVE_WINDOW = 0.6e-3
#: Most points of a resampled wheel or rail profile (0.2 m at the default 10 um step is 20 000).
MAX_GRID_POINTS = 1_000_000
# The contact search keeps about eight arrays of (lateral displacements x searched wheel points) float64
# values alive at once (the default table, 3001 x 693, needs 0.13 GB); it must fit railsim.limits.memory_budget().
#: Largest wheelset lateral displacement [m]: the flanges touch the rails at about 8 mm.
MAX_DISPLACEMENT = 0.1


class ContactGeometryError(InputError):
    """No contact geometry exists for the profile pair (or it would not fit the memory budget).

    A bad input, not a numerical accident: the message names the pair (and
    the lateral displacement where the geometry failed) and what to check.
    """


@dataclass(frozen=True)
class Track:
    """Track and wheelset dimensions [m]."""

    gauge: float = 1.435
    inclination: float = 1.0 / 40.0
    flange_back_spacing: float = 1.360


@dataclass
class SideContact:
    """Contact data of one wheel over the y grid (arrays, SI units)."""

    s: np.ndarray  # contact position on the wheel profile (from the tape circle, + outward)
    Y: np.ndarray  # lateral position of the contact in track coordinates (+ to the right)
    radius: np.ndarray  # rolling radius
    angle: np.ndarray  # contact angle measured from the axle (wheel profile slope)
    angle_track: np.ndarray  # contact angle measured from the track plane (rail slope)
    curvature_wheel: np.ndarray  # transverse curvature of the wheel at the contact (+ convex)
    curvature_rail: np.ndarray  # transverse curvature of the rail at the contact (+ convex)
    second_gap: np.ndarray  # gap at the second-lowest local minimum [m] (inf when none)
    second_Y: np.ndarray  # its lateral position


@dataclass
class ContactGeometry:
    """Contact geometry of a profile pair over a grid of lateral displacements."""

    y: np.ndarray
    left: SideContact
    right: SideContact
    roll: np.ndarray  # wheelset roll, positive when the right side goes DOWN (model convention) [rad]
    height: np.ndarray  # vertical displacement of the axle, positive DOWN, 0 at y = 0 [m]
    a_left: np.ndarray = field(default_factory=lambda: np.zeros(0))
    b_left: np.ndarray = field(default_factory=lambda: np.zeros(0))
    a_right: np.ndarray = field(default_factory=lambda: np.zeros(0))
    b_right: np.ndarray = field(default_factory=lambda: np.zeros(0))
    normal_load: float = 0.0
    description: str = ""
    nominal_radius: float = 0.0
    contact_spacing: float = 0.0

    @property
    def delta_r(self) -> np.ndarray:
        """Rolling-radius difference r_R − r_L [m]."""
        return self.right.radius - self.left.radius

    def jumps(self, threshold: float = 1e-3) -> dict[str, np.ndarray]:
        """Lateral displacements where a contact point jumps by more than ``threshold`` [m]."""
        out = {}
        for side, c in (("left", self.left), ("right", self.right)):
            step = np.abs(np.diff(c.Y))
            out[side] = 0.5 * (self.y[1:] + self.y[:-1])[step > threshold]
        return out


def _rail_track(
    rail_u: np.ndarray, rail_h: np.ndarray, track: Track, pair: str = "", rail: str = "rail"
) -> tuple[np.ndarray, np.ndarray]:
    """Right rail in track coordinates: (Y, Z) with its gauge point at gauge/2.

    ``pair`` and ``rail`` name the pair and the rail in the error message.
    """
    gauge_side = rail_u < rail_u[np.argmax(rail_h)]
    u_g, h_g = rail_u[gauge_side], rail_h[gauge_side]
    if h_g.size < 2 or h_g.min() > -GAUGE_DEPTH:
        reach = -1e3 * float(h_g.min()) if h_g.size else 0.0
        raise ContactGeometryError(
            f"contact geometry {pair}: rail {rail!r}: its gauge side reaches only {reach:.3g} mm below the rail top"
            f" (canted), but the gauge is measured {1e3 * GAUGE_DEPTH:g} mm below it: give the rail profile down"
            " to at least 15 mm on the gauge side (u < 0), with the head pointing up"
        )
    # innermost crossing of the gauge depth on the gauge side
    k = np.nonzero(h_g >= -GAUGE_DEPTH)[0][0]
    if k == 0:
        u_gauge = u_g[0]
    else:
        t = (-GAUGE_DEPTH - h_g[k - 1]) / (h_g[k] - h_g[k - 1])
        u_gauge = u_g[k - 1] + t * (u_g[k] - u_g[k - 1])
    return rail_u - u_gauge + 0.5 * track.gauge, rail_h


def _grid(start: float, stop: float, step: float, what: str, step_name: str) -> np.ndarray:
    """``np.arange(start, stop, step)``, refused beyond :data:`MAX_GRID_POINTS` points before allocating."""
    n = (stop - start) / step
    if not n <= MAX_GRID_POINTS:
        raise ContactGeometryError(
            f"{what} resampled at {step:g} m would have {n:.3g} points, more than the limit of {MAX_GRID_POINTS}:"
            f" use a larger {step_name}"
        )
    return np.arange(start, stop, step)


def _refine(values: np.ndarray, k: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Parabolic refinement of the minimum at index k (rows): fractional offset and value."""
    n = values.shape[1]
    k = np.clip(k, 1, n - 2)
    rows = np.arange(values.shape[0])
    f0, f1, f2 = values[rows, k - 1], values[rows, k], values[rows, k + 1]
    den = f0 - 2 * f1 + f2
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(den > 0, 0.5 * (f0 - f2) / den, 0.0)
    t = np.clip(t, -1.0, 1.0)
    return k + t, f1 - 0.25 * (f0 - f2) * t


def smooth_derivatives(
    x: np.ndarray, f: np.ndarray, window: float, what: str = "profile"
) -> tuple[np.ndarray, np.ndarray]:
    """Slope and curvature of a sampled curve on a uniform grid (local cubic least squares).

    Profiles read from files carry rounding noise that plain second
    differences amplify; a local cubic least-squares fit over ``window`` [m]
    (Savitzky–Golay) gives derivatives that are exact for polynomial
    profiles up to degree three.  Near the ends the fit is one-sided.
    ``what`` names the curve in the error message.
    """
    if x.size < 5:
        raise ContactGeometryError(f"{what}: {x.size} samples are too few for its slope and curvature")
    h = x[1] - x[0]
    half = max(2, int(round(window / h / 2)))
    n = f.size
    if n < 2 * half + 1:
        raise ContactGeometryError(
            f"{what}: {n} samples over {1e3 * (x[-1] - x[0]):.3g} mm are too few for its slope and curvature"
            f" (a fit over {1e3 * window:g} mm needs {2 * half + 1}): the profile is too narrow"
        )
    t = np.arange(-half, half + 1, dtype=float)
    V = np.vander(t, 4, increasing=True)  # columns 1, t, t^2, t^3
    P = np.linalg.pinv(V)  # rows: coefficients c0..c3 of the local fit
    d1 = np.convolve(f, P[1][::-1], mode="same") / h
    d2 = 2.0 * np.convolve(f, P[2][::-1], mode="same") / h**2
    # one-sided fits for the first and last `half` points
    for idx, centre in ((np.arange(half), half), (np.arange(n - half, n), n - 1 - half)):
        c = P @ f[centre - half : centre + half + 1]
        dt = (idx - centre).astype(float)
        d1[idx] = (c[1] + 2 * c[2] * dt + 3 * c[3] * dt**2) / h
        d2[idx] = (2 * c[2] + 6 * c[3] * dt) / h**2
    return d1, d2 / (1 + d1**2) ** 1.5


class _Side:
    """Gap between one wheel and its rail as a function of (y, roll).

    The minimum over the wheel is searched on a coarse set of points and
    then on a fine window around the coarse minimum, refined by a parabola.
    """

    def __init__(
        self,
        s,
        height,
        r0,
        tape,
        rail_Y,
        rail_Z,
        mirror: float,
        rail_step: float,
        coarse: int,
        pair: str = "",
        wheel_slope=None,
        wheel_curv=None,
    ) -> None:
        self.s = s  # fine wheel grid
        self.height = height
        self.wheel_slope, self.wheel_curv = wheel_slope, wheel_curv  # the wheel's smoothed derivatives
        self.r0 = r0
        self.tape = tape
        self.mirror = mirror
        self.coarse = np.arange(0, s.size, coarse)
        self.window = np.arange(-coarse - 1, coarse + 2)
        # resample the right rail, then mirror it exactly for the left side
        Yg = _grid(rail_Y[0], rail_Y[-1], rail_step, f"contact geometry {pair}: the rail", "wheel_step")
        Zg = np.interp(Yg, rail_Y, rail_Z)
        slope, curv = smooth_derivatives(Yg, Zg, DERIVATIVE_WINDOW, f"contact geometry {pair}: the rail")
        if mirror < 0:
            Yg, Zg, slope, curv = -Yg[::-1], Zg[::-1], -slope[::-1], curv[::-1]
        self.rail_Y, self.rail_Z, self.rail_slope = Yg, Zg, slope
        self.rail_curvature = -curv  # + convex (the crown)

    def _gaps(self, y: np.ndarray, phi: np.ndarray, idx: np.ndarray):
        """Vertical gaps (without the axle height) at wheel points idx (rows or shared)."""
        Yw = self.mirror * (self.tape + self.s[idx])
        Zw = -(self.r0 + self.height[idx])
        c, s = np.cos(phi)[:, None], np.sin(phi)[:, None]
        Y = y[:, None] + Yw * c - Zw * s
        Z = Yw * s + Zw * c
        # beyond the rail the gap is large (10 m), so no contact is found there
        return Z - np.interp(Y, self.rail_Y, self.rail_Z, left=-10.0, right=-10.0), Y

    def gap(self, y: np.ndarray, phi: np.ndarray):
        """Minimum gap, its derivative in phi, the fractional wheel index and the coarse gaps."""
        g_coarse, _ = self._gaps(y, phi, self.coarse[None, :])
        k = self.coarse[np.argmin(g_coarse, axis=1)]
        idx = np.clip(k[:, None] + self.window[None, :], 0, self.s.size - 1)
        g_fine, Y_fine = self._gaps(y, phi, idx)
        j = np.argmin(g_fine, axis=1)
        jf, gmin = _refine(g_fine, j)
        kf = np.interp(jf, np.arange(idx.shape[1]), np.arange(idx.shape[1]))
        frac = idx[:, 0] + kf  # fractional index on the fine wheel grid
        Yw = self.mirror * (self.tape + np.interp(frac, np.arange(self.s.size), self.s))
        Zw = -(self.r0 + np.interp(frac, np.arange(self.s.size), self.height))
        c, s = np.cos(phi), np.sin(phi)
        Yc = y + Yw * c - Zw * s
        slope = np.interp(Yc, self.rail_Y, self.rail_slope)
        dZ = Yw * c - Zw * s
        dY = -Yw * s - Zw * c
        return gmin, dZ - slope * dY, frac, g_coarse


def _sampled(wheel, rail, track: Track, wheel_step: float, coarse: int, n_y: int, pair: str) -> tuple:
    """A wheel and its rail as one side's contact search needs them, in the right-hand convention.

    Returns the arguments of :class:`_Side` but its ``mirror``, ``rail_step`` and ``coarse``, grouped as
    ``(s, height, r0, tape, rail_Y, rail_Z)`` and ``(wheel_slope, wheel_curv)``; both wheels of a pair
    of the same profiles share them.
    """
    ru, rh = cant(rail, track.inclination)
    rail_Y, rail_Z = _rail_track(np.asarray(ru), np.asarray(rh), track, pair, rail.name)
    # wheel points that can touch: from the flange back to the field side
    s = _grid(wheel.s[0], wheel.s[-1], wheel_step, f"contact geometry {pair}: the wheel", "wheel_step")
    searched = s.size // coarse + 2 * coarse + 3  # wheel points of the coarse search and of its fine window
    needed = 8.0 * 8.0 * n_y * searched  # bytes: about eight float64 arrays (y x searched points) at once
    budget = memory_budget()
    if needed > budget:
        raise ContactGeometryError(
            f"contact geometry {pair}: the contact search over {n_y} lateral displacements x {searched} wheel"
            f" points would need {needed / 1024**3:.3g} GiB, over the {budget / 1024**3:g} GiB memory budget:"
            " use fewer lateral displacements (table points) or a larger wheel_step"
        )
    height = np.asarray(wheel.height_at(s), dtype=float)
    slope, curv = smooth_derivatives(s, height, DERIVATIVE_WINDOW, f"contact geometry {pair}: the wheel")
    tape = 0.5 * track.flange_back_spacing + wheel.flange_back
    return (s, height, float(wheel.nominal_radius), tape, rail_Y, rail_Z), (slope, curv)


def _solve_roll(
    left: _Side, right: _Side, y: np.ndarray, phi: np.ndarray, lo: np.ndarray, hi: np.ndarray, pair: str = ""
) -> None:
    """Roll angles (in place) at which both wheels touch: gap_L(phi) = gap_R(phi).

    Safeguarded Newton on the bracket [lo, hi]; the derivative of each
    minimum gap follows from the envelope theorem.  Only displacements that
    have not converged are iterated.

    Raises
    ------
    ContactGeometryError
        When some displacements have not converged after 80 iterations (no
        roll in +-0.1 rad puts both wheels on their rails), naming ``pair``
        and the displacements.
    """
    rows = np.arange(y.size)
    for _ in range(80):
        ya, pa = y[rows], phi[rows]
        gl, dl, _, _ = left.gap(ya, pa)
        gr, dr, _, _ = right.gap(ya, pa)
        h = gl - gr
        # converged: gap mismatch below 1e-13 m, or the bracket closed (where the
        # searched minimum switches between two valleys of the gap)
        active = (np.abs(h) > 1e-13) & (hi[rows] - lo[rows] > 1e-15)
        rows, h, pa, dh = rows[active], h[active], pa[active], (dl - dr)[active]
        if rows.size == 0:
            return
        lo[rows] = np.where(h > 0, pa, lo[rows])
        hi[rows] = np.where(h < 0, pa, hi[rows])
        with np.errstate(divide="ignore", invalid="ignore"):
            new = pa - h / dh
        bad = ~np.isfinite(new) | (dh >= 0) | (new <= lo[rows]) | (new >= hi[rows])
        phi[rows] = np.where(bad, 0.5 * (lo[rows] + hi[rows]), new)
    bad = np.sort(y[rows])
    where = "y = " + ", ".join(f"{1e3 * v:+.4g}" for v in bad[:4]) + (", ..." if bad.size > 4 else "") + " mm"
    raise ContactGeometryError(
        f"contact geometry {pair}: no wheelset roll puts both wheels on their rails at {where}"
        f" ({rows.size} of {y.size} lateral displacements): check that the profiles are a smooth wheel and rail,"
        " the right way up, and that the gauge and flange-back spacing fit them, or reduce the lateral range"
    )


def contact_geometry(
    wheel,
    rail,
    y: np.ndarray,
    *,
    track: Track = Track(),
    normal_load: float = NORMAL_LOAD,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
    wheel_step: float = 1e-5,
    coarse: int = 20,
    roll_coupling: bool = True,
    description: str = "",
    left_wheel=None,
    left_rail=None,
) -> ContactGeometry:
    """Contact geometry of a wheel/rail profile pair over lateral displacements ``y``.

    Parameters
    ----------
    wheel : WheelProfile
        Right wheel profile (``s`` from the tape circle, + outward; ``height``
        the radius increment).
    rail : RailProfile
        Right rail profile, uncanted (``u`` + outward, ``height`` z up).
    y : array_like
        Wheelset lateral displacements [m], increasing (+ to the right).
    track : Track
        Gauge (measured 14 mm below the rail top), rail inclination,
        flange-back spacing [m].
    normal_load : float
        Reference normal load of the Hertz semi-axes [N].
    young_modulus, poisson : float
        Elastic constants of wheel and rail.
    wheel_step : float
        Sampling step of the wheel profile [m] (the contact point is refined
        between samples).
    coarse : int
        The first search uses every ``coarse``-th wheel sample.
    roll_coupling : bool
        Rotate the wheel profiles with the wheelset roll when searching the
        contact points (exact rigid-body geometry).  With ``False`` the
        contacts are searched on the unrolled wheelset and the roll follows
        from the two gaps, the usual first-order simplification; then a
        conical tread gives exactly Δr = 2λy, whereas the exact geometry
        adds the contact shift r_0·φ along the axle (Δr = 2λ(y cos φ + h sin φ)
        for knife-edge rails, h the axle height).
    description : str
        Name of the pair, e.g. ``S1002/60E1 1:40`` (default from the profile
        names and the inclination); it names the pair in error messages.
    left_wheel, left_rail : WheelProfile, RailProfile, optional
        The left wheel and rail when they differ from the right ones (a
        measured pair): given in the same right-hand convention (``s`` + outward
        from the tape circle, ``u`` + towards the field side) and mirrored here.
        Each wheel keeps its own nominal radius, so a radius difference between
        the wheels is part of the geometry.  The centred position y = 0 is then
        not an equilibrium; the height is still measured from it.

    Returns
    -------
    ContactGeometry

    Raises
    ------
    ContactGeometryError
        One line naming the pair: no roll puts both wheels on their rails at
        some displacement (naming them), the rail does not reach the gauge
        depth, a non-finite or non-positive result, a grid beyond
        :data:`MAX_GRID_POINTS` points, or a contact search beyond
        the memory budget (:func:`railsim.limits.memory_budget`).
    """
    pair = description or f"{wheel.name}/{rail.name}" + (
        f" 1:{1 / track.inclination:g}" if track.inclination > 0 else ""
    )
    y = _checked_displacements(y, pair)
    wheel_step, coarse = float(wheel_step), int(coarse)
    if not (np.isfinite(wheel_step) and wheel_step > 0.0 and coarse >= 1):
        raise ContactGeometryError(
            f"contact geometry {pair}: wheel_step must be > 0 m and coarse >= 1, got {wheel_step!r} and {coarse!r}"
        )
    right_data = _sampled(wheel, rail, track, wheel_step, coarse, y.size, pair)
    left_data = right_data
    if left_wheel is not None or left_rail is not None:
        left_data = _sampled(left_wheel or wheel, left_rail or rail, track, wheel_step, coarse, y.size, pair)
    right = _Side(*right_data[0], +1.0, wheel_step, coarse, pair, *right_data[1])
    left = _Side(*left_data[0], -1.0, wheel_step, coarse, pair, *left_data[1])
    r0 = right.r0
    # roll: root of gap_L(phi) - gap_R(phi); decreasing in phi (phi > 0 lifts the right wheel)
    phi = np.zeros_like(y)
    lo, hi = np.full_like(y, -0.1), np.full_like(y, 0.1)
    if roll_coupling:
        _solve_roll(left, right, y, phi, lo, hi, pair)
    else:
        gl, _, fl, _ = left.gap(y, phi)
        gr, _, fr, _ = right.gap(y, phi)
        span = np.interp(fr, np.arange(right.s.size), right.s) + np.interp(fl, np.arange(left.s.size), left.s)
        span += right.tape + left.tape
        roll_gap = (gl - gr) / span
    gl, _, f_left, g_left = left.gap(y, phi)
    gr, _, f_right, g_right = right.gap(y, phi)
    axle = -0.5 * (gl + gr)  # axle height change (z up) so that both wheels touch
    roll_geo = phi if roll_coupling else roll_gap

    def side_data(side: _Side, kf: np.ndarray, g: np.ndarray) -> SideContact:
        s, height, r0, tape = side.s, side.height, side.r0, side.tape
        wheel_slope, wheel_curv = side.wheel_slope, side.wheel_curv
        grid = np.arange(s.size)
        sc = np.interp(kf, grid, s)
        # Newton on d(gap)/ds = 0 with smooth profile derivatives: the contact
        # point between samples, free of the rail's piecewise-linear sampling.
        m = side.mirror
        c, sn = np.cos(phi), np.sin(phi)
        for _ in range(3):
            h1 = np.interp(sc, s, wheel_slope)
            h2 = np.interp(sc, s, wheel_curv) * (1 + h1**2) ** 1.5
            Yw = m * (tape + sc)
            Zw = -(r0 + np.interp(sc, s, height))
            Yc = y + Yw * c - Zw * sn
            r1 = np.interp(Yc, side.rail_Y, side.rail_slope)
            r2 = -np.interp(Yc, side.rail_Y, side.rail_curvature) * (1 + r1**2) ** 1.5
            dY, dZ = m * c + h1 * sn, m * sn - h1 * c
            d2Y, d2Z = h2 * sn, -h2 * c
            g1 = dZ - r1 * dY
            g2 = d2Z - r2 * dY**2 - r1 * d2Y
            step = np.where(g2 > 0, -g1 / np.where(g2 > 0, g2, 1.0), 0.0)
            sc = np.clip(sc + np.clip(step, -2 * wheel_step, 2 * wheel_step), s[0], s[-1])
        kf = np.interp(sc, s, grid)
        angle = np.arctan(-np.interp(kf, grid, wheel_slope))
        radius = r0 + np.interp(kf, grid, height)
        k_w = -np.interp(kf, grid, wheel_curv)  # + convex towards the rail
        Yc_w = side.mirror * (tape + sc)
        Zc_w = -radius
        c, sn = np.cos(phi), np.sin(phi)
        Yc = y + Yc_w * c - Zc_w * sn
        slope = np.interp(Yc, side.rail_Y, side.rail_slope)
        k_r = np.interp(Yc, side.rail_Y, side.rail_curvature)
        angle_track = np.arctan(side.mirror * slope)  # + towards the flange, like `angle`
        # second contact point: lowest local minimum at least 2 mm away on the wheel
        s_coarse = s[side.coarse]
        far = np.abs(s_coarse[None, :] - sc[:, None]) > 2e-3
        interior = np.zeros_like(g, dtype=bool)
        interior[:, 1:-1] = (g[:, 1:-1] < g[:, :-2]) & (g[:, 1:-1] <= g[:, 2:]) & (g[:, 1:-1] < 1.0)
        cand = np.where(far & interior, g, np.inf)
        j = np.argmin(cand, axis=1)
        rows = np.arange(len(y))
        gmin = g.min(axis=1)
        second_gap = cand[rows, j] - gmin
        _, Yj = side._gaps(y, phi, side.coarse[None, :])
        return SideContact(
            s=sc,
            Y=Yc,
            radius=radius,
            angle=angle,
            angle_track=angle_track,
            curvature_wheel=k_w,
            curvature_rail=k_r,
            second_gap=second_gap,
            second_Y=Yj[rows, j],
        )

    L, R = side_data(left, f_left, g_left), side_data(right, f_right, g_right)
    k0 = int(np.argmin(np.abs(y)))
    geom = ContactGeometry(
        y=y,
        left=L,
        right=R,
        roll=-roll_geo,
        height=-(axle - axle[k0]),
        normal_load=normal_load,
        description=pair,
        nominal_radius=r0,
        contact_spacing=0.5 * (R.Y - L.Y).mean(),
    )
    _check_result(geom)
    for side, c in (("left", L), ("right", R)):
        A = np.cos(c.angle) / (2 * c.radius)
        B = 0.5 * (c.curvature_wheel + c.curvature_rail)
        B = np.maximum(B, 0.05 * A)  # conformal contact: keep a (long) ellipse
        try:
            a, b = hertz_semi_axes_array(normal_load, A, B, young_modulus, poisson)
        except ValueError as exc:
            raise ContactGeometryError(f"contact geometry {pair}: {side} contact ellipse: {exc}") from None
        setattr(geom, f"a_{side}", np.asarray(a))
        setattr(geom, f"b_{side}", np.asarray(b))
    return geom


def _checked_displacements(y: object, pair: str) -> np.ndarray:
    """The lateral displacements as a finite 1-D float array within :data:`MAX_DISPLACEMENT`."""
    try:
        arr = np.asarray(y, dtype=float)
    except (TypeError, ValueError):
        raise ContactGeometryError(f"contact geometry {pair}: the lateral displacements are not numbers") from None
    if arr.ndim != 1 or arr.size == 0:
        raise ContactGeometryError(f"contact geometry {pair}: the lateral displacements must be a non-empty 1-D grid")
    if not np.all(np.isfinite(arr)) or np.max(np.abs(arr)) > MAX_DISPLACEMENT:
        raise ContactGeometryError(
            f"contact geometry {pair}: the lateral displacements must be finite and within"
            f" +-{MAX_DISPLACEMENT:g} m (the flanges touch at about 8 mm)"
        )
    return arr


def _check_result(geom: ContactGeometry) -> None:
    """Refuse a geometry with non-finite values or a rolling radius <= 0 (naming the first displacement)."""
    channels = {
        "rolling radius": np.concatenate((geom.left.radius, geom.right.radius)),
        "contact angle": np.concatenate((geom.left.angle, geom.right.angle)),
        "curvature": np.concatenate(
            (geom.left.curvature_wheel, geom.right.curvature_wheel, geom.left.curvature_rail, geom.right.curvature_rail)
        ),
        "roll": geom.roll,
        "axle height": geom.height,
    }
    for name, values in channels.items():  # each a concatenation of arrays over the y grid
        bad = ~np.isfinite(values)
        if name == "rolling radius":
            bad |= ~(values > 0.0)
        if bad.any():
            at = 1e3 * geom.y[int(np.argmax(bad)) % geom.y.size]
            raise ContactGeometryError(
                f"contact geometry {geom.description}: the {name} is not finite"
                + (" or not positive" if name == "rolling radius" else "")
                + f" at y = {at:+.4g} mm: check the profiles and the nominal radius"
            )


def geometry_table(geom: ContactGeometry, poisson: float = POISSON, centre_radius: float | None = None) -> ContactTable:
    """The runtime :class:`ContactTable` (model conventions) of a contact geometry.

    With ``centre_radius`` both rolling radii are shifted by one constant so
    that the centred wheelset rolls on exactly that radius.  The model's
    creepages use the nominal radius r_0 as the pure-rolling reference; on
    real profiles the centred contact is not at the tape circle (S1002/60E1:
    0.09 mm smaller), and the shift keeps the centred wheelset free of
    longitudinal creep.  Radius differences, angles and curvatures are
    unchanged.
    """
    k0 = int(np.argmin(np.abs(geom.y)))
    shift = 0.0
    if centre_radius is not None:
        shift = centre_radius - 0.5 * (geom.left.radius[k0] + geom.right.radius[k0])
    ch: dict[str, np.ndarray] = {
        "r_L": geom.left.radius + shift,
        "r_R": geom.right.radius + shift,
        "delta_L": geom.left.angle,
        "delta_R": geom.right.angle,
        "phi_w": geom.roll,
        "z_w": geom.height,
        "a_L": geom.a_left,
        "b_L": geom.b_left,
        "a_R": geom.a_right,
        "b_R": geom.b_right,
    }
    for side, a, b in (("L", geom.a_left, geom.b_left), ("R", geom.a_right, geom.b_right)):
        c11, c22, c23, c33 = kalker_coefficients(a / b, poisson)
        ch.update(
            {
                f"C11_{side}": np.asarray(c11),
                f"C22_{side}": np.asarray(c22),
                f"C23_{side}": np.asarray(c23),
                f"C33_{side}": np.asarray(c33),
            }
        )
    return ContactTable(geom.y, ch, geom.description, geom.normal_load)
