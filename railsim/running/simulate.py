"""Time integration of a compiled model, with results you can keep: the entry point.

In: a model (:class:`modelgen.model.CompiledODE` or a vehicle), the time
span, a step or tolerances, an initial state, the integrator and parameter
overrides.
Out: :class:`SimulationResult` — the time grid and states with their names,
how the run ended (status and a one-line message naming the time and the
state when it stopped early), events (Poincaré crossings), and conversion to
an xarray Dataset / NetCDF file.

:func:`simulate` checks the request, applies the parameter overrides,
resolves the defaults into one :class:`~railsim.running.integrators.IntegrationOptions`,
runs the backend (:mod:`railsim.running.integrators`: ``rk4`` and ``dopri5`` in C,
``radau``, ``bdf`` and ``lsoda`` through SciPy) and assembles the result
(:mod:`railsim.running.result`).  The vehicle's flange stop and wheel-lift
stop come from :mod:`railsim.running.vehicle_checks`: the flange stop is a
bound the integrators check as they go; wheel lift is looked for after the
integration, in the output channels of the rows (computed once and kept in
the result), and cuts the run after the first row with a wheel's normal
force <= 0 over 2 m of track (status ``wheel-lift``).
"""

from __future__ import annotations

import dataclasses
import sys
import time
from collections.abc import Mapping

import numpy as np

from railsim.errors import InputError
from railsim.model.state_roles import state_roles
from railsim.running.integrators import (
    ADAPTIVE_OUTPUT_DT,
    METHODS,
    POINCARE_SECTION,
    RK4_STEP,
    BackendRun,
    Event,
    IntegrationOptions,
    integrate,
    poincare_section,
)
from railsim.running.result import SimulationResult
from railsim.running.vehicle_checks import FLANGE_LIMIT, WheelLift, first_wheel_lift, flange_stop

__all__ = [
    "MAX_DEFAULT_ROWS",
    "METHODS",
    "POINCARE_SECTION",
    "RTOL_RANGE",
    "Event",
    "SimulationResult",
    "default_output_dt",
    "poincare_section",
    "simulate",
]

#: Relative tolerances the adaptive methods accept, both ends included: double precision cannot honour
#: less than ~1e-13, and above 1e-3 the motion is not resolved (the paper's vehicle at 550 km/h, DOPRI5:
#: car-body amplitude 8 % off at 1e-3, 70 % at 1e-2 against 1e-8; at 0.5 a false flange hit after 0.045 s).
RTOL_RANGE = (1e-13, 1e-3)


#: Output interval of ``railsim simulate`` for long runs: at most this many rows (a 300 s run stays
#: below 50 MB with every state stored once in double precision).
MAX_DEFAULT_ROWS = 80_000


def default_output_dt(t_end: float, dt: float | None = None) -> float:
    """The command line's default output interval [s]: 1 ms, coarser for runs longer than 80 s.

    ``t_end / MAX_DEFAULT_ROWS`` rounded up to a multiple of the RK4 step
    ``dt``, so that a 300 s run stores 79 000 rows (39 MB for 62 states).
    """
    out = max(1e-3, t_end / MAX_DEFAULT_ROWS)
    if dt:
        out = dt * np.ceil(out / dt - 1e-9)
    return float(out)


def simulate(
    model,
    *,
    t_end: float,
    dt: float | None = None,
    x0=None,
    method: str = "rk4",
    t0: float = 0.0,
    output_dt: float | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    events: list[Event] | None = None,
    flange_limit: float | None = FLANGE_LIMIT,
    stop_at_wheel_lift: bool = True,
    progress: bool = False,
    chunk: float = 1.0,
    keep_partial_on_interrupt: bool = False,
    params: Mapping[str, float] | None = None,
    **overrides: float,
) -> SimulationResult:
    """Integrate ``model`` from ``t0`` to ``t_end``.

    Parameters
    ----------
    model : CompiledODE
        The compiled model; its parameters (``model.params``) with the overrides ``params`` and
        ``overrides`` are the run's.  ``model`` itself is never changed.
    t_end : float
        End time [s]; must exceed ``t0``.
    dt : float, optional
        RK4 step [s] (default 1e-4 s); for the other methods the first step.
    x0 : array_like, optional
        Initial state (default: zeros).
    method : {"rk4", "dopri5", "radau", "bdf", "lsoda"}
        Integrator.
    t0 : float
        Start time [s].
    output_dt : float, optional
        Interval of the stored output [s] (default: every RK4 step, 1 ms
        for the adaptive methods).
    rtol, atol : float
        Tolerances of the adaptive methods.
    events : list of Event, optional
        Zero crossings to locate (dopri5), e.g. :data:`POINCARE_SECTION`.
    flange_limit : float or None
        The vehicle's flange stop (:func:`railsim.running.vehicle_checks.flange_stop`):
        stop when a wheelset's lateral displacement exceeds this in
        magnitude [m]; None, or a model without wheelsets, never stops.
    stop_at_wheel_lift : bool
        End the run at the first output row where a wheel's normal force,
        averaged over the last 2 m of track (EN 14363's sliding mean; a
        shorter tensile spike is a flange impact, reported by the safety
        assessment), is not positive
        (:func:`railsim.running.vehicle_checks.first_wheel_lift`):
        the result stops at that row, with status ``wheel-lift`` and a
        message naming the wheel's channel, the time [s], the distance V t
        [m] and the force [kN].  Checked after the integration, on the
        output rows only (a lift that begins and ends between two rows is
        not seen: ``output_dt`` sets how closely).  A run stopped for another
        reason (``flange``, ``step-size``, ``interrupted``, ...) with a lift
        on an earlier row ends ``wheel-lift`` too (it came first); a
        numerical blow-up (``diverged``, ``non-finite``) keeps its status,
        its message naming the lift (the rows before a blow-up are no
        evidence of one).  The output channels computed for the check are
        kept in the result (``y``) when the rows are 1 ms apart or more
        (denser rows are checked every millisecond:
        :data:`railsim.running.vehicle_checks.CHECK_INTERVAL_S`).  A model
        without normal-force channels is not affected.
    progress : bool
        Show a progress bar on stderr.
    keep_partial_on_interrupt : bool
        On SIGINT return what was computed, with status ``interrupted``
        (the command line does this), instead of re-raising
        ``KeyboardInterrupt`` (the default, so that analyses calling
        :func:`simulate` in a loop stop at once).
    chunk : float
        Simulated seconds per call into C [s] (progress and flange checks
        happen between chunks).  For dopri5 it is rounded to a whole number
        of output intervals (at least one), so that the output grid stays
        t0 + k ``output_dt``, and the step-size control carries over from
        one chunk to the next.
    params : mapping of str to float, optional
        Parameter overrides for this run by name (SI units), e.g. ``{"V": 500 / 3.6}``.
    **overrides : float
        The same as keywords (``V=500 / 3.6``); they win over ``params``.

    Returns
    -------
    SimulationResult
        Whatever was computed, also when the run stopped early.  ``wall_s``
        is the time of the integration, without the wheel-lift check.
    """
    if method not in METHODS:
        raise InputError(f"unknown method {method!r} (available: {', '.join(METHODS)})")
    if dt is not None and not dt > 0:
        raise InputError(f"dt must be positive, got {dt!r}")
    if not (np.isfinite(t_end) and t_end > t0):
        raise InputError(f"t_end must be after t0 = {t0} s, got {t_end!r}")
    if output_dt is not None and not output_dt > 0:
        raise InputError(f"output_dt must be positive, got {output_dt!r}")
    if method != "rk4" and not (RTOL_RANGE[0] <= rtol <= RTOL_RANGE[1] and atol > 0):
        raise InputError(
            f"rtol must lie in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}] and atol be positive, got rtol {rtol!r}, "
            f"atol {atol!r} (below 1e-13 the steps shrink to round-off and the run never ends; above 1e-3 the "
            "motion is not resolved)"
        )
    if params or overrides:
        model = model.with_params({**dict(params or {}), **overrides})
    x = np.zeros(model.n_states) if x0 is None else np.asarray(x0, dtype=float).copy()
    if x.shape != (model.n_states,):
        raise InputError(f"x0 must have {model.n_states} entries, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise InputError("x0 must be finite")
    options = IntegrationOptions(
        t_end=t_end,
        method=method,
        t0=t0,
        step=RK4_STEP if dt is None else dt,
        first_step=dt,
        output_dt=output_dt if method == "rk4" else output_dt or ADAPTIVE_OUTPUT_DT,
        rtol=rtol,
        atol=atol,
        events=tuple(events or ()),
        bound=flange_stop(model, flange_limit),
        progress=progress,
        chunk=chunk,
    )
    _check_size(model.n_states, options)
    start = time.perf_counter()
    run = integrate(model, x, options)
    if run.status == "interrupted" and not keep_partial_on_interrupt:
        raise KeyboardInterrupt
    wall_s = time.perf_counter() - start
    y = None
    if stop_at_wheel_lift:
        lift, y = first_wheel_lift(model, run.t, run.x)
        run = _stopped_at_wheel_lift(run, lift)
        if y is not None and len(y) < run.t.size:  # a blow-up keeps its rows after the lift: their channels too
            y = np.concatenate([y, model.outputs_many(run.t[len(y) :], run.x[len(y) :])])
    if progress and run.status != "ok":
        sys.stderr.write("\n")  # end the progress bar's line before any message
    result = _result(model, run, method, wall_s)
    result.y = y
    return result


#: Stops that say the integration itself failed (the step too long for the motion): their rows are no evidence of
#: a wheel lift (a blow-up unloads wheels before it is seen), so they keep their status and name the lift.
NUMERICAL_STOPS = ("diverged", "non-finite")


def _stopped_at_wheel_lift(run: BackendRun, lift: WheelLift | None) -> BackendRun:
    """``run`` cut after the row of ``lift``, status ``wheel-lift``.

    Unchanged without a lift, or when the run stopped for another reason at that very row (its last: that reason
    was seen first); a numerical blow-up (:data:`NUMERICAL_STOPS`) keeps its status and rows, its message naming
    the earlier lift.
    """
    if lift is None or (run.status != "ok" and lift.row >= run.t.size - 1):
        return run
    if run.status in NUMERICAL_STOPS:
        before = f"{lift.channel} = {1e-3 * lift.force:.2f} kN at t = {lift.t:.4f} s"
        return dataclasses.replace(run, message=f"{run.message}; a wheel had lifted earlier ({before})")
    rows = slice(0, lift.row + 1)
    events = run.event_t <= run.t[lift.row]
    return dataclasses.replace(
        run,
        t=run.t[rows],
        x=run.x[rows],
        status="wheel-lift",
        message=lift.message(),
        event_t=run.event_t[events],
        event_x=run.event_x[events],
        event_index=run.event_index[events],
    )


def _result(model, run: BackendRun, method: str, wall_s: float) -> SimulationResult:
    """The :class:`SimulationResult` of a backend's run, with the model's names, units, parameters, metadata and
    track table (a model on an irregular track)."""
    track = getattr(model, "track", None)
    return SimulationResult(
        run.t,
        run.x,
        list(model.state_names),
        run.status,
        run.message,
        dict(model.params),
        method,
        wall_s,
        getattr(model, "fingerprint", ""),
        run.event_t,
        run.event_x,
        _attrs(model),
        event_index=run.event_index,
        state_units=[i["unit"] for i in getattr(model, "metadata", {}).get("state_info", [])],
        output_names=list(getattr(model, "output_names", [])),
        output_units=list(getattr(model, "output_units", [])),
        output_descriptions=list(getattr(model, "output_descriptions", [])),
        output_info=[dict(o) for o in getattr(model, "output_info", [])],
        model=model,
        roles=state_roles(model),
        track=track if track is not None and not track.is_ideal else None,
    )


def _check_size(n_states: int, options: IntegrationOptions) -> None:
    """Refuse a run whose steps or stored output exceed the limits of :mod:`railsim.limits`."""
    from railsim.limits import check_memory, check_steps, output_bytes

    span = options.t_end - options.t0
    if options.method == "rk4":
        step = options.step
        steps = span / step
        check_steps(steps, "shorten t_end or lengthen dt")
        rows = steps / max(1.0, round((options.output_dt or step) / step)) + 1
    else:
        rows = span / options.output_dt + 1
    check_memory(
        f"the output ({rows:.3g} rows x {n_states} states)",
        output_bytes(rows, n_states),
        "raise the output interval (--output-dt) or shorten the run (--t-end)",
    )


def _attrs(model) -> dict:
    """Metadata of a run: package versions, and the model's contact table and aerodynamic mode when it has them."""
    import platform

    import railsim

    out = {
        "railsim_version": railsim.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
    }
    if getattr(model, "contact_table", None) is not None:
        out["contact"] = model.contact_description
    if getattr(model, "aero", None):
        out["aero"] = model.aero
    track = getattr(model, "track", None)
    if track is not None:
        out["track"] = track.description
        out["track_start_m"] = float(track.start)
    wind = getattr(model, "wind", None)
    if wind is not None and not wind.is_none:
        out["wind"] = wind.description
    return out
