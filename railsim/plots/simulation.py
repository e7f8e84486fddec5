"""Figures of one simulation run (``railsim simulate --plot DIR``), and Poincaré crossings between output rows.

In: a :class:`railsim.running.simulate.SimulationResult` of the vehicle, its model
(for the forcing frequency f_a), the aerodynamic mode and the final window.
Out: time histories with a zoom on the last cycles, the spectrum of y_w1,
the Poincaré section y_w1 = 0 (dy_w1 < 0) and, under unsteady loads, the
stroboscopic maps every 1/f_a and the labelled combination spectrum.

Poincaré points come from the events DOPRI5 located in C; for runs without
events (RK4 and the SciPy methods) :func:`poincare_crossings` finds the
crossings between the stored rows by cubic Hermite interpolation with the
stored velocity. Sections and maps use every point after the transient
(:func:`settled_start`); with fewer than
:data:`railsim.plots.figures.MIN_MAP_POINTS` the titles say so, and a short
stroboscopic map prints one warning line on stderr.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from scipy.optimize import brentq

from railsim.errors import InputError
from railsim.model.state_roles import leading_wheelset_lateral, state_roles

#: The first part of a run taken as transient in sections and maps (a fraction of the simulated time).
SETTLING_FRACTION = 0.5

#: Projections of the Poincaré section y_w1 = 0 (so on the other states).
SECTION_PAIRS = (
    ("y_w2", "y_w3"),
    ("y_w2", "y_w4"),
    ("y_w2", "y_f1"),
    ("y_w2", "y_f2"),
    ("y_w2", "y_c"),
    ("dy_w1", "y_w2"),
)

#: Projections of the stroboscopic samples.
STROBOSCOPIC_PAIRS = (
    ("y_w1", "y_w2"),
    ("y_w1", "y_w3"),
    ("y_w1", "y_w4"),
    ("y_w1", "y_f1"),
    ("y_w1", "y_f2"),
    ("y_w1", "y_c"),
)

#: Length of the zoom on the time histories [s].
ZOOM_S = 0.5


def settled_start(result, window: float) -> float:
    """First time [s] of the points shown in sections and maps.

    The first :data:`SETTLING_FRACTION` (half) of the run is taken as the
    transient, but the final ``window`` seconds are always included: the
    earlier of ``t0 + SETTLING_FRACTION (t_end − t0)`` and ``t_end − window``.
    """
    t0, t1 = float(result.t[0]), float(result.t[-1])
    return max(t0, min(t0 + SETTLING_FRACTION * (t1 - t0), t1 - window))


def _hermite_coefficients(h, y0, y1, d0, d1) -> tuple:
    """Cubic a s³ + b s² + c s + d on s ∈ [0, 1] with values y0, y1 and derivatives d0, d1 (per unit time)."""
    a = 2.0 * y0 + h * d0 - 2.0 * y1 + h * d1
    b = -3.0 * y0 - 2.0 * h * d0 + 3.0 * y1 - h * d1
    return a, b, h * d0, y0


def _cubic(s: float, a: float, b: float, c: float, d: float) -> float:
    """a s³ + b s² + c s + d."""
    return ((a * s + b) * s + c) * s + d


def _lagrange_rows(t: np.ndarray, k: int, tc: float) -> tuple[np.ndarray, np.ndarray]:
    """Rows and weights of the cubic Lagrange interpolation at ``tc`` through rows k−1 … k+2 (clipped to the grid)."""
    n = t.size
    if n < 4:
        rows = np.array([k, k + 1])
        s = (tc - t[k]) / (t[k + 1] - t[k])
        return rows, np.array([1.0 - s, s])
    start = min(max(k - 1, 0), n - 4)
    rows = np.arange(start, start + 4)
    nodes = t[rows]
    w = np.ones(4)
    for i in range(4):
        for j in range(4):
            if i != j:
                w[i] *= (tc - nodes[j]) / (nodes[i] - nodes[j])
    return rows, w


def interpolate_states(result, k: int, tc: float) -> np.ndarray:
    """All states at ``tc`` ∈ [t_k, t_{k+1}] [SI].

    A position whose velocity is a state (the model's state roles,
    :mod:`railsim.model.state_roles`) is interpolated by the cubic Hermite
    polynomial of its values and velocities at rows k and k+1; the others
    (velocities, damper states) by the cubic Lagrange polynomial through
    rows k−1 … k+2. Both are fourth-order accurate in the row spacing.
    """
    t, X = result.t, result.x
    rows, w = _lagrange_rows(t, k, tc)
    x = w @ X[rows]
    h = t[k + 1] - t[k]
    s = (tc - t[k]) / h
    for j, v in _velocity_columns(result):
        x[j] = _cubic(s, *_hermite_coefficients(h, X[k, j], X[k + 1, j], X[k, v], X[k + 1, v]))
    return x


def _velocity_columns(result) -> list[tuple[int, int]]:
    """(column of a position, column of its velocity) of every position with a velocity state."""
    roles = state_roles(result)
    names = list(result.state_names)
    pairs = ((n, roles.velocity_of(n)) for n in roles.of_kind("position"))
    return [(names.index(n), names.index(v)) for n, v in pairs if v is not None]


def poincare_crossings(
    result, state: str = "y_w1", direction: int = -1, value: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """Times and states where ``state`` crosses ``value`` between output rows (a Poincaré section).

    Between rows k and k+1 with ``state − value`` changing sign in the given
    direction, the crossing is the root in [t_k, t_{k+1}] (Brent, to 1e-14 of
    the interval) of the cubic Hermite interpolant of the state with its
    stored velocity (its velocity state in the model's roles; without one,
    the velocity is estimated by second-order differences); the other states are interpolated there
    (:func:`interpolate_states`) and the section state is set to ``value``.
    For a row spacing h and a motion of angular frequency ω the time error
    is of order ω³h⁴ (about 1e-11 s for 2 Hz hunting stored every 1 ms).
    Use this for runs without located events (RK4, the SciPy methods).

    Parameters
    ----------
    result : SimulationResult
        The run, with ``t`` [s], ``x`` [SI] and ``state_names``.
    state : str
        The section state (the paper's y_w1).
    direction : {-1, 1, 0}
        −1 decreasing (the paper's section: dy_w1 < 0), +1 increasing, 0 both.
    value : float
        The section level [unit of the state, SI].

    Returns
    -------
    t : numpy.ndarray
        Crossing times [s], shape (n,), increasing.
    x : numpy.ndarray
        States there [SI], shape (n, n_states).

    Raises
    ------
    KeyError
        If the result has no state ``state``.
    ValueError
        If ``direction`` is not −1, 0 or 1.
    """
    if direction not in (-1, 0, 1):
        raise InputError(f"direction must be -1, 0 or 1, got {direction!r}")
    t = np.asarray(result.t, dtype=float)
    g = np.asarray(result.dof(state), dtype=float) - value
    n_states = len(result.state_names)
    if t.size < 2:
        return np.zeros(0), np.zeros((0, n_states))
    vname = state_roles(result).velocity_of(state)
    dg = result.dof(vname) if vname is not None else np.gradient(g, t)
    falling = (g[:-1] > 0) & (g[1:] <= 0)
    rising = (g[:-1] < 0) & (g[1:] >= 0)
    mask = {-1: falling, 1: rising, 0: falling | rising}[direction]
    j = result.state_names.index(state)
    times, states = [], []
    for k in np.flatnonzero(mask):
        h = t[k + 1] - t[k]
        coef = _hermite_coefficients(h, g[k], g[k + 1], dg[k], dg[k + 1])
        s = 1.0 if g[k + 1] == 0.0 else brentq(_cubic, 0.0, 1.0, args=coef, xtol=1e-14, rtol=4 * np.finfo(float).eps)
        tc = t[k] + s * h
        x = interpolate_states(result, int(k), tc)
        x[j] = value
        times.append(tc)
        states.append(x)
    if not times:
        return np.zeros(0), np.zeros((0, n_states))
    return np.array(times), np.array(states)


def warn_short_map(n: int, what: str = "stroboscopic map") -> None:
    """One line on stderr when a section or map has fewer than :data:`railsim.plots.figures.MIN_MAP_POINTS` points."""
    from railsim.plots.figures import MIN_MAP_POINTS

    if n < MIN_MAP_POINTS:
        print(f"railsim: the {what} has {n} points (< {MIN_MAP_POINTS}): simulate longer (--t-end)", file=sys.stderr)


def write_simulation_plots(result, model, *, aero: str, window: float, directory) -> list[str]:
    """Write the figures of one run of the vehicle into ``directory``; return their paths.

    - ``time_histories.png``: lateral DOFs over the run, the last
      :data:`ZOOM_S` seconds, and phase plots over the final ``window``;
      with output channels (``--outputs``) also Q, Y and Y/Q of the wheels
      of the leading wheelsets (:data:`railsim.plots.figures.FORCE_ROWS`);
    - ``spectrum_y_w1.png``: the amplitude spectrum of y_w1 over the window
      (for every figure, y_w1 stands for the lateral displacement of the
      model's first wheelset, which names the file);
    - ``poincare.png``: the section y_w1 = 0, dy_w1 < 0 from
      :func:`settled_start` on — DOPRI5's located events, or else
      :func:`poincare_crossings` between the stored rows (skipped when there
      is no crossing), projected on :data:`SECTION_PAIRS` (for a vehicle
      without those states, every other position against dy_w1);
    - under unsteady loads: ``stroboscopic.png`` and
      ``stroboscopic_bodies.png`` (samples every 1/f_a from
      :func:`settled_start` on; fewer than
      :data:`railsim.plots.figures.MIN_MAP_POINTS` are noted in the titles and by one
      line on stderr) and ``combination_spectrum_y_w1.png`` (in mm, its peaks labelled).

    Parameters
    ----------
    result : SimulationResult
        The run (SI units).
    model : VehicleModel
        Its model (``f_a`` [Hz] under unsteady loads).
    aero : str
        ``none``, ``steady`` or ``unsteady``.
    window : float
        Final window of the phase plots and spectra [s], > 0.
    directory : path
        Existing or new directory of the figures.

    Returns
    -------
    list of str
        The paths written.
    """
    from railsim.plots.figures import (
        plot_body_sections,
        plot_sections,
        plot_spectra,
        plot_time_histories,
        short_note,
        state_units,
    )

    d = Path(directory)
    names = result.state_names
    si = state_units(result)
    lead = leading_wheelset_lateral(result)  # the paper's y_w1: the section and the spectrum are of it
    plots = [str(plot_time_histories(result, d / "time_histories.png", window=window, zoom=ZOOM_S))]
    plots.append(str(plot_spectra({aero: result}, d / f"spectrum_{lead}.png", name=lead, window=window)))
    t_start = settled_start(result, window)
    if result.event_t.size:
        tc, xc, how = result.event_t, result.event_x, "located by DOPRI5"
    else:
        tc, xc = poincare_crossings(result, lead, -1)
        how = "interpolated between output rows"
    late = tc >= t_start
    n = int(late.sum())
    pairs = _pairs_present(SECTION_PAIRS, result, lead, against_velocity=True)
    if n and pairs:
        speed = state_roles(result).velocity_of(lead) or f"d{lead}/dt"
        title = f"Poincaré section {lead} = 0, {speed} < 0: {n} points from t = {t_start:g} s ({how}){short_note(n)}"
        plots.append(str(plot_sections(xc[late], names, pairs, d / "poincare.png", title, si)))
    if aero == "unsteady":
        period = 1.0 / model.params["f_a"]
        ts, xs = result.stroboscopic(period, t_start=t_start)
        warn_short_map(ts.size)
        title = f"stroboscopic samples every {period:g} s: {ts.size} points from t = {t_start:g} s{short_note(ts.size)}"
        pairs = _pairs_present(STROBOSCOPIC_PAIRS, result, lead, against_velocity=False)
        plots.append(str(plot_sections(xs, names, pairs, d / "stroboscopic.png", title, si)))
        plots.append(str(plot_body_sections(result, period, d / "stroboscopic_bodies.png", t_start=t_start)))
        plots += _combination_spectrum(result, model, window, d)
    return plots


def _pairs_present(pairs, result, lead: str, *, against_velocity: bool) -> list[tuple[str, str]]:
    """The paper vehicle's projections whose states ``result`` has; for another vehicle, each other position
    against ``lead``'s velocity (a section on ``lead`` = 0) or against ``lead`` (a stroboscopic map), at most six."""
    names = set(result.state_names)
    present = [(a, b) for a, b in pairs if a in names and b in names]
    if present:
        return present
    roles = state_roles(result)
    axis = roles.velocity_of(lead) if against_velocity else lead
    if axis is None:
        return []
    return [(axis, n) for n in roles.of_kind("position") if n != lead][:6]


def _combination_spectrum(result, model, window: float, d: Path) -> list[str]:
    """The labelled spectrum of the leading wheelset's lateral displacement over the final window (none when
    too short or non-uniform)."""
    from railsim.analysis import combination_peaks
    from railsim.plots.figures import plot_combination_spectrum

    sel = result.window(window)
    lead = leading_wheelset_lateral(result)
    t, y = result.t[sel], result.dof(lead)[sel]
    try:
        peaks = combination_peaks(t, y, model.params["f_a"])
    except ValueError:
        return []
    path = d / f"combination_spectrum_{lead}.png"
    unit = state_roles(result).units.get(lead)
    return [str(plot_combination_spectrum(t, y, peaks, path, title=lead, si_unit=unit, name=lead))]
