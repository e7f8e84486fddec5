"""The integrators behind :func:`railsim.running.simulate.simulate`: one run of a compiled model, options in, trajectory
out.

In: a compiled model (:class:`modelgen.model.CompiledODE` or a vehicle),
its initial state and one :class:`IntegrationOptions` (method, time span,
steps, tolerances, events, a bound on some states, chunking).
Out: a :class:`BackendRun` — output times and states, how the run ended
(status and a one-line message) and the located events.

Backends: ``rk4`` (fixed step, the paper's method) and ``dopri5`` (adaptive
Dormand–Prince 5(4) with dense output and event location) run in C, a
whole chunk of the trajectory per call, with the bound check, the
blow-up diagnosis and the progress bar between chunks; ``radau``, ``bdf``
and ``lsoda`` use :func:`scipy.integrate.solve_ivp` with the compiled
right-hand side and Jacobian.  :func:`integrate` picks the backend.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import leading_wheelset_lateral

#: The integrators, by the name :func:`railsim.running.simulate.simulate` takes.
METHODS = ("rk4", "dopri5", "radau", "bdf", "lsoda")
#: RK4 step when none is given [s].
RK4_STEP = 1e-4
#: Output interval of the adaptive methods when none is given [s].
ADAPTIVE_OUTPUT_DT = 1e-3


@dataclass(frozen=True)
class StateBound:
    """A stop the caller supplies: the run ends when one of ``states`` leaves ±``limit``.

    The integrators know no vehicle: the vehicle layer supplies its checks
    as bounds (:func:`railsim.running.vehicle_checks.flange_stop`: the wheelsets'
    lateral displacements against the flange).  A state past the bound by
    more than ``blow_up_factor`` limits, or (RK4) one step and two half
    steps from the last row before the hit differing by more than
    ``step_gap`` limits, is a numerical blow-up (status ``diverged``), not
    a real excursion.

    Attributes
    ----------
    states : tuple of str
        The bounded states.
    limit : float
        The bound, in the states' SI unit.
    status : str
        The run's status when it stops at the bound.
    blow_up_factor, step_gap : float
        The blow-up criteria above, in limits.
    """

    states: tuple[str, ...]
    limit: float
    status: str = "bound"
    blow_up_factor: float = 10.0
    step_gap: float = 0.1

    def columns(self, model) -> list[int]:
        """State indices of the bounded states in ``model``."""
        return [model.state_index(n) for n in self.states]

    def show(self, value: float) -> str:
        """A value of the bounded states in messages (SI as it is)."""
        return f"{value:.3g}"

    def message(self, name: str, value: float, t: float) -> str:
        """One line: state ``name`` at ``value`` passed the bound at time ``t`` [s]."""
        return f"{name} = {value:+.6g} passed the bound ±{self.limit:g} at t = {t:.4f} s"

    def blow_up_message(self, message: str) -> str:
        """``message`` of a hit, reworded for a numerical blow-up."""
        return message.replace("passed the", "beyond the")


@dataclass(frozen=True)
class Event:
    """A zero crossing of ``state - value`` (direction +1 rising, -1 falling, 0 both)."""

    state: str
    value: float = 0.0
    direction: int = -1


#: The paper's Poincaré section: y_w1 = 0 crossed with y_w1 decreasing.
POINCARE_SECTION = Event("y_w1", 0.0, -1)


def poincare_section(model) -> Event:
    """:data:`POINCARE_SECTION` on ``model``'s first wheelset (y_w1 of the paper's vehicle)."""
    return Event(leading_wheelset_lateral(model), POINCARE_SECTION.value, POINCARE_SECTION.direction)


@dataclass(frozen=True)
class IntegrationOptions:
    """How to integrate one run, every default already resolved for the method.

    Attributes
    ----------
    t_end : float
        End time [s], after ``t0``.
    method : {"rk4", "dopri5", "radau", "bdf", "lsoda"}
        Integrator (see :data:`METHODS`).
    t0 : float
        Start time [s].
    step : float
        Fixed step of ``rk4`` [s]; unused by the adaptive methods.
    first_step : float or None
        First step of the adaptive methods [s]; None (or 0) lets the
        integrator choose it.  Unused by ``rk4``.
    output_dt : float or None
        Interval of the stored rows [s].  ``rk4``: rounded to a whole
        number of steps (at least one), None stores every step.  The
        adaptive methods need it (rows on t0 + k ``output_dt``, then
        ``t_end``).
    rtol : float
        Relative tolerance of the adaptive methods [-].
    atol : float
        Absolute tolerance of the adaptive methods [SI units of each state].
    events : tuple of Event
        Zero crossings to locate (``dopri5`` only), in the order that
        :attr:`BackendRun.event_index` refers to.
    bound : StateBound or None
        Stop when one of its states leaves its bound (the vehicle's flange
        stop); None never stops.
    progress : bool
        Draw a progress bar on stderr.
    chunk : float
        Simulated time per call into C [s] (``rk4``, ``dopri5``); the
        bound check and the progress bar run between chunks.  ``rk4``
        rounds it down to whole output intervals, ``dopri5`` to the nearest
        whole number of them, each at least one.
    """

    t_end: float
    method: str = "rk4"
    t0: float = 0.0
    step: float = RK4_STEP
    first_step: float | None = None
    output_dt: float | None = None
    rtol: float = 1e-8
    atol: float = 1e-10
    events: tuple[Event, ...] = ()
    bound: StateBound | None = None
    progress: bool = False
    chunk: float = 1.0

    def __post_init__(self) -> None:
        if self.method not in METHODS:
            raise InputError(f"unknown method {self.method!r} (available: {', '.join(METHODS)})")
        if self.method != "rk4" and self.output_dt is None:
            raise InputError(f"{self.method} needs an output interval (output_dt)")


@dataclass(frozen=True)
class BackendRun:
    """What one backend computed: the trajectory and how it ended.

    Attributes
    ----------
    t : numpy.ndarray
        Output times [s], shape (n,), starting at ``t0``.
    x : numpy.ndarray
        States at those times (SI units), shape (n, n_states); every row finite.
    status : str
        ``ok``, ``non-finite``, ``diverged``, ``flange``, ``step-size``,
        ``max-steps``, ``event``, ``interrupted`` or ``error`` (see
        :class:`railsim.running.simulate.SimulationResult`).
    message : str
        One line describing how the run ended.
    event_t : numpy.ndarray
        Times of the located events [s], in time order, shape (n_events,).
    event_x : numpy.ndarray
        States at the events (SI units), shape (n_events, n_states).
    event_index : numpy.ndarray
        Index into :attr:`IntegrationOptions.events` of each event, int64,
        shape (n_events,).
    """

    t: np.ndarray
    x: np.ndarray
    status: str
    message: str
    event_t: np.ndarray
    event_x: np.ndarray
    event_index: np.ndarray

    @classmethod
    def without_events(cls, t: np.ndarray, x: np.ndarray, status: str, message: str, n_states: int) -> BackendRun:
        """A run that located no events (empty event arrays of the right shapes)."""
        return cls(t, x, status, message, np.zeros(0), np.zeros((0, n_states)), np.zeros(0, dtype=np.int64))


def integrate(model, x0: np.ndarray, options: IntegrationOptions) -> BackendRun:
    """Run the backend of ``options.method`` on ``model`` from ``x0``.

    Parameters
    ----------
    model : CompiledODE
        The compiled model with the parameters of the run (``model.p``).
    x0 : numpy.ndarray
        Initial state at ``options.t0`` (SI units), shape (n_states,),
        finite; the backend does not modify it.
    options : IntegrationOptions
        Method, span, steps, tolerances, events, bound, chunking.

    Returns
    -------
    BackendRun
        Whatever was computed, also when the run stopped early (SIGINT
        gives status ``interrupted``; it does not raise).
    """
    return _BACKENDS[options.method](model, x0, options)


#: Most RK4 steps in one call into C (about 0.1 s for the paper's vehicle): Ctrl-C, SIGTERM and the
#: progress bar are served between calls, so a tiny step (``--dt 5e-11``) still stops at once.
#: A fixed count, not a wall time, so that where calls begin never depends on the machine's speed.
MAX_CALL_STEPS = 20_000


def run_rk4(model, x0: np.ndarray, options: IntegrationOptions) -> BackendRun:
    """Classical RK4 in C with a fixed step, one call per chunk of whole output intervals.

    A call takes at most :data:`MAX_CALL_STEPS` steps; an output interval
    longer than that is integrated in several calls (rows only on the grid).

    A state past ``options.bound`` stops the run with the bound's status
    when one step and two half steps from the last row before it agree
    (within ``step_gap`` limits) and the excursion is below
    ``blow_up_factor`` limits, ``diverged`` otherwise.  See
    :func:`integrate` for the parameters.
    """
    start = time.perf_counter()
    t0, t_end, dt, output_dt, bound = options.t0, options.t_end, options.step, options.output_dt, options.bound
    x = x0
    nsteps_total = int(round((t_end - t0) / dt))
    if nsteps_total < 1:
        raise InputError(f"dt = {dt} s is longer than the run ({t_end - t0} s)")
    every = 1 if output_dt is None else max(1, int(round(output_dt / dt)))
    per_call = min(int(round(options.chunk / dt)), MAX_CALL_STEPS)
    per_chunk = max(every, per_call // every * every)  # whole output intervals per call ...
    split = every > MAX_CALL_STEPS  # ... or, when one is longer than a call may be, parts of one
    ts, xs = [np.array([t0])], [x[None, :].copy()]
    done, status, message = 0, "ok", f"integrated {nsteps_total} RK4 steps of {dt:g} s"
    try:
        while done < nsteps_total:
            if split:  # rows of the call: its start and, when all n steps were taken, its end
                n = min(MAX_CALL_STEPS, every - done % every, nsteps_total - done)
                tc, Xc, taken = model.core.rk4(t0 + done * dt, x, dt, n, n, model.p)
                if taken == n and (done + n) % every:  # the end lies inside an output interval: no row
                    x = Xc[-1].copy()
                    done += n
                    _progress(done * dt, t_end - t0, start, options.progress)
                    continue
            else:
                n = min(per_chunk, nsteps_total - done)
                tc, Xc, taken = model.core.rk4(t0 + done * dt, x, dt, n, every, model.p)
            ts.append(tc[1:])
            xs.append(Xc[1:])
            hit = _bound_check(model, Xc[1:], tc[1:], bound)
            if hit is not None:
                r, message = hit
                ts[-1], xs[-1] = ts[-1][: r + 1], xs[-1][: r + 1]
                gap = _step_doubling_gap(model, bound, float(tc[r]), Xc[r], dt, min(every, n))
                if _blown_up(model, Xc[r + 1], bound) or gap > bound.step_gap * bound.limit:
                    status, message = "diverged", _diverged_message(bound, message, gap, dt)
                else:
                    status = bound.status
                break
            if taken < n:
                # the rows written so far are finite; the step after t0 + (done + taken) dt was not
                status = "non-finite"
                message = _nonfinite_message(model, Xc[-1], float(tc[-1]))
                message += f"; the next step from t = {t0 + (done + taken) * dt:.6g} s failed"
                break
            x = Xc[-1].copy()
            done += n
            _progress(done * dt, t_end - t0, start, options.progress)
    except KeyboardInterrupt:
        status, message = _interrupted(ts)
    return BackendRun.without_events(np.concatenate(ts), np.concatenate(xs), status, message, model.n_states)


_DOPRI_STATUS = {0: "ok", 1: "non-finite", 2: "step-size", 3: "max-steps", 4: "event"}


def run_dopri5(model, x0: np.ndarray, options: IntegrationOptions) -> BackendRun:
    """DOPRI5 in C, one call per chunk of whole output intervals, with step-size control carried across.

    Every call starts on the output grid t0 + k ``output_dt`` and ends on it
    (the last one at ``t_end``), so the rows of all chunks form one grid;
    their times are set to t0 + k ``output_dt`` exactly (the C loop counts
    from the chunk's start, which differs by round-off).  The step control
    of each call (``ctrl``: proposed step, last error ratio) starts the
    next, so a chunk boundary costs one RHS call and the shortened step
    that lands on it, not a new initial-step guess and a restarted
    controller.  A call that took more than :data:`MAX_CALL_STEPS` steps
    shortens the following ones in proportion (from the step count, not the
    wall time: the same on every machine).  Events past the last row kept
    at a bound's stop are dropped.  See :func:`integrate` for the parameters.
    """
    start = time.perf_counter()
    t0, t_end, output_dt, bound = options.t0, options.t_end, options.output_dt, options.bound
    x = x0
    spec = [(model.state_index(e.state), float(e.value), int(e.direction)) for e in options.events]
    ts, xs, evt, evx, evk = [np.array([t0])], [x[None, :].copy()], [], [], []
    k_end = int(np.floor((t_end - t0) / output_dt + 1e-9))  # last grid row at or before t_end
    per_chunk = max(1, int(round(options.chunk / output_dt)))  # grid intervals per call
    k, t = 0, t0
    status, message = "ok", ""
    steps = rejected = calls = 0
    ctrl = None  # step-size control carried from chunk to chunk
    try:
        while t < t_end:
            k_next = k + per_chunk
            t_next = t0 + k_next * output_dt if k_next < k_end else t_end
            r = model.core.dopri5(
                t,
                x,
                t_next,
                rtol=options.rtol,
                atol=options.atol,
                out_dt=output_dt,
                events=spec,
                h0=0.0 if options.first_step is None else options.first_step,
                ctrl=ctrl,
                p=model.p,
            )
            ctrl = r["ctrl"]
            steps, rejected, calls = steps + r["steps"], rejected + r["rejected"], calls + r["rhs_calls"]
            if r["steps"] > MAX_CALL_STEPS:  # small steps: shorter calls, so that signals are served soon
                per_chunk = max(1, per_chunk * MAX_CALL_STEPS // r["steps"])
            ts.append(_on_grid(r["t"][1:], t0, k, output_dt, t_end))
            xs.append(r["x"][1:])
            evt.append(r["event_t"])
            evx.append(r["event_x"])
            evk.append(r["event_index"])
            hit = _bound_check(model, r["x"][1:], r["t"][1:], bound)
            if hit is not None:
                row, message = hit
                ts[-1], xs[-1] = ts[-1][: row + 1], xs[-1][: row + 1]
                keep = evt[-1] <= ts[-1][-1]  # no events after the last row kept
                evt[-1], evx[-1], evk[-1] = evt[-1][keep], evx[-1][keep], evk[-1][keep]
                status = bound.status
                if _blown_up(model, xs[-1][-1], bound):
                    status, message = "diverged", _diverged_message(bound, message, None, None)
                break
            if r["status"] != 0:
                status = _DOPRI_STATUS.get(r["status"], "error")
                last = r["x"][-1] if r["x"].shape[0] else x
                t_last = float(r["t"][-1]) if r["t"].size else t
                message = (
                    _nonfinite_message(model, last, t_last)
                    if status == "non-finite"
                    else f"DOPRI5 stopped ({status}) at t = {t_last:.6g} s"
                )
                break
            x, t, k = r["x"][-1].copy(), t_next, k_next
            _progress(t - t0, t_end - t0, start, options.progress)
    except KeyboardInterrupt:
        status, message = _interrupted(ts)
    if status == "ok":
        message = f"DOPRI5: {steps} steps ({rejected} rejected), {calls} RHS calls, rtol {options.rtol:g}"
    n = model.n_states
    ev_t = np.concatenate(evt) if evt else np.zeros(0)
    ev_x = np.concatenate(evx) if evx else np.zeros((0, n))
    ev_k = np.concatenate(evk).astype(np.int64) if evk else np.zeros(0, dtype=np.int64)
    return BackendRun(np.concatenate(ts), np.concatenate(xs), status, message, ev_t, ev_x.reshape(-1, n), ev_k)


def _on_grid(t: np.ndarray, t0: float, k0: int, output_dt: float, t_end: float) -> np.ndarray:
    """Output times of a chunk that started at grid row ``k0``, snapped to t0 + k ``output_dt`` exactly.

    Parameters
    ----------
    t : numpy.ndarray
        The chunk's row times after its first row [s]: grid rows
        t(k0) + j ``output_dt`` (j = 1, 2, ...) counted by the C loop from
        the chunk's start, then possibly one final row off the grid (the
        end time, or where the run stopped).
    t0 : float
        Start of the run [s].
    k0 : int
        Grid row at which the chunk started.
    output_dt : float
        Output interval [s].
    t_end : float
        End of the run [s]: a grid time within 1e-8 ``output_dt`` of it is
        ``t_end`` itself (as the C loop snaps its last row).

    Returns
    -------
    numpy.ndarray
        ``t`` with every row within 1e-8 ``output_dt`` of its grid time
        replaced by that time.
    """
    grid = t0 + (k0 + np.arange(1, t.size + 1)) * output_dt
    grid[np.abs(grid - t_end) <= 1e-8 * output_dt] = t_end
    return np.where(np.abs(t - grid) <= 1e-8 * output_dt, grid, t)


_SCIPY_NAMES = {"radau": "Radau", "bdf": "BDF", "lsoda": "LSODA"}


def run_scipy(model, x0: np.ndarray, options: IntegrationOptions) -> BackendRun:
    """SciPy's implicit solvers (``radau``, ``bdf``, ``lsoda``) with the compiled RHS and Jacobian, step by step.

    Rows at t0 + k ``output_dt`` up to ``t_end`` from each step's dense
    output; a row past ``options.bound`` stops the run with the bound's
    status (as the RK4 and DOPRI5 backends, at the first row past it).  The
    solver is stepped here (not through ``solve_ivp``), so that Ctrl-C
    between two steps keeps the rows computed so far (status
    ``interrupted``).  No user events.  See
    :func:`integrate` for the parameters.
    """
    from scipy.integrate import BDF, LSODA, Radau

    t0, t_end, output_dt, bound = options.t0, options.t_end, options.output_dt, options.bound
    name = _SCIPY_NAMES[options.method]
    solver_class = {"Radau": Radau, "BDF": BDF, "LSODA": LSODA}[name]
    t_eval = np.arange(t0, t_end + 0.5 * output_dt, output_dt)
    t_eval = t_eval[t_eval <= t_end]
    cols = bound.columns(model) if bound is not None else []
    kw = {"first_step": options.first_step} if options.first_step else {}
    solver = solver_class(
        lambda t, y: model.core.rhs(t, y, model.p),
        t0,
        np.array(x0, dtype=float),
        t_end,
        rtol=options.rtol,
        atol=options.atol,
        jac=lambda t, y: model.core.jacobian(t, y, model.p),
        **kw,
    )
    ts, xs = [t0], [np.array(x0, dtype=float)]
    k, status, message = 1, "ok", ""
    start = time.perf_counter()
    try:
        while solver.status == "running" and status == "ok":
            _progress(solver.t - t0, t_end - t0, start, options.progress)
            failure = solver.step()
            if solver.status == "failed":
                last = solver.y
                status = "non-finite" if not np.all(np.isfinite(last)) else "step-size"
                message = f"{name} failed after t = {solver.t:.6g} s: {failure}"
                break
            dense = solver.dense_output() if k < t_eval.size and t_eval[k] <= solver.t else None
            while dense is not None and k < t_eval.size and t_eval[k] <= solver.t:
                x = dense(t_eval[k])
                ts.append(float(t_eval[k]))
                xs.append(x)
                k += 1
                if cols and np.max(np.abs(x[cols])) > bound.limit:
                    c = cols[int(np.argmax(np.abs(x[cols])))]
                    status = bound.status
                    message = bound.message(model.state_names[c], float(x[c]), ts[-1])
                    break
    except KeyboardInterrupt:
        status, message = _interrupted([np.array(ts)])
    if status == "ok":
        message = f"{name}: {solver.nfev} RHS and {solver.njev} Jacobian evaluations"
    return BackendRun.without_events(np.array(ts), np.array(xs), status, message, model.n_states)


_BACKENDS: dict[str, Callable[..., BackendRun]] = {
    "rk4": run_rk4,
    "dopri5": run_dopri5,
    "radau": run_scipy,
    "bdf": run_scipy,
    "lsoda": run_scipy,
}


def _interrupted(ts: list[np.ndarray]) -> tuple[str, str]:
    """Status and message of a run stopped by SIGINT after the output rows in ``ts``."""
    t_last = float(ts[-1][-1]) if ts[-1].size else float(ts[0][0])
    return "interrupted", f"interrupted at t = {t_last:.6g} s; the result is partial"


#: Least wall time between two progress lines [s]: on a terminal (one line redrawn) and in a log.
PROGRESS_EVERY_TTY = 0.25
PROGRESS_EVERY_LOG = 10.0
_progress_shown: dict[float, float] = {}  # the run's start time -> when its last line was shown


def progress_due(start: float, frac: float, every: float) -> bool:
    """Whether the run started at ``start`` (its ``time.perf_counter()``) shows a progress line now.

    Its first line and its last (``frac`` 1) always show, in between one per ``every`` seconds of wall
    time; a line shown is recorded (one run's record at a time).
    """
    now = time.perf_counter()
    last = _progress_shown.get(start)
    if last is not None and frac < 1.0 and now - last < every:
        return False
    _progress_shown.clear()
    _progress_shown[start] = now
    return True


def _progress(done: float, total: float, start: float, enabled: bool) -> None:
    """Show how far the run is: a redrawn bar on a terminal, plain lines in a log (stderr redirected).

    The first call of a run and the last always show; in between at most one
    line per :data:`PROGRESS_EVERY_TTY` (terminal) or
    :data:`PROGRESS_EVERY_LOG` seconds of wall time.
    """
    if not enabled:
        return
    frac = min(1.0, done / total)
    tty = sys.stderr.isatty()
    if not progress_due(start, frac, PROGRESS_EVERY_TTY if tty else PROGRESS_EVERY_LOG):
        return
    rate = done / max(time.perf_counter() - start, 1e-9)
    if tty:
        bar = "#" * int(30 * frac)
        sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {done:8.3f} s  ({rate:8.3g} s/s)")
        if frac >= 1.0:
            sys.stderr.write("\n")
    else:
        sys.stderr.write(f"progress: {100 * frac:5.1f}%  t = {done:.6g} s of {total:.6g} s  ({rate:.3g} s/s)\n")
    sys.stderr.flush()


def _bound_check(model, X: np.ndarray, t: np.ndarray, bound: StateBound | None) -> tuple[int, str] | None:
    """First output row where a bounded state is past the bound, with its description."""
    if bound is None:
        return None
    cols = bound.columns(model)
    if not cols:
        return None
    over = np.abs(X[:, cols]) > bound.limit
    rows = np.nonzero(over.any(axis=1))[0]
    if rows.size == 0:
        return None
    r = int(rows[0])
    c = cols[int(np.argmax(over[r]))]
    return r, bound.message(model.state_names[c], float(X[r, c]), float(t[r]))


def _blown_up(model, x: np.ndarray, bound: StateBound) -> bool:
    """Whether a bounded state is so far out that only a numerical blow-up explains it."""
    cols = bound.columns(model)
    return bool(cols) and float(np.max(np.abs(x[cols]))) > bound.blow_up_factor * bound.limit


def _step_doubling_gap(model, bound: StateBound, t_prev: float, x_prev: np.ndarray, dt: float, n: int) -> float:
    """Largest difference of the bounded states after ``n`` RK4 steps and after ``2n`` half steps [SI]."""
    cols = bound.columns(model)
    _, a, taken_a = model.core.rk4(t_prev, x_prev, dt, n, n, model.p)
    _, b, taken_b = model.core.rk4(t_prev, x_prev, 0.5 * dt, 2 * n, 2 * n, model.p)
    if taken_a < n or taken_b < 2 * n:
        return float("inf")
    return float(np.max(np.abs(a[-1, cols] - b[-1, cols])))


def _diverged_message(bound: StateBound, message: str, gap: float | None, dt: float | None) -> str:
    detail = "" if gap is None else f"; one step and two half steps differ by {bound.show(gap)}"
    advice = f"; shorten the step (now {dt:g} s)" if dt else "; tighten the tolerances"
    return f"numerical blow-up: {bound.blow_up_message(message)}{detail}{advice}"


def _nonfinite_message(model, x_last: np.ndarray, t_last: float) -> str:
    """Name the state whose derivative first turns non-finite from the last finite state."""
    try:
        f = model.rhs(t_last, x_last)
        bad = np.nonzero(~np.isfinite(f))[0]
    except Exception:  # noqa: BLE001 - only for the message
        bad = np.zeros(0, dtype=int)
    big = int(np.argmax(np.abs(x_last)))
    where = model.state_names[int(bad[0])] if bad.size else model.state_names[big]
    return (
        f"the state became non-finite after t = {t_last:.6g} s "
        f"(first in d/dt {where}; largest state {model.state_names[big]} = {x_last[big]:.3g})"
    )
