"""Ensembles: many trajectories of one compiled model in one C call, on threads over the members.

In: a compiled model (a vehicle or any :func:`modelgen.build_ode` model),
the members' initial states and parameter vectors (so several speeds,
disturbances or parameter sets go together), the time span and what to
watch.
Out: :class:`EnsembleResult` — per member the end state, how it ended
(``ok``, ``diverged``, ``flange``, ``wheel-lift``, ``max-steps``,
``step-size``, ``interrupted``), its Poincaré samples (the crossings of a
section, with the range of every watched state over each cycle), its
stroboscopic samples and the range of the watched states over the record.

The runtime's ensemble loops (``rt_ens_rk4``, ``rt_ens_dopri5`` in
``rt.h``) do in C what a loop over :func:`railsim.running.simulate.simulate` calls
would do in Python, with the watch (flange and divergence guards, wheel
loads, section crossings on the cubic Hermite interpolant of each step)
inside the step loop.  A member's arithmetic is that of one single
trajectory (``CompiledModel.rk4`` / ``dopri5``), so its result is the same
bit for bit whatever the number of threads or their timing.  Runs are split
into calls of about ``chunk`` simulated seconds per member, with the
per-member records carried across, so that progress is reported and Ctrl-C
stops a run within one call.
"""

from __future__ import annotations

import os
import sys
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from railsim.errors import InputError, UnknownNameError

#: Member status codes of the runtime (rt.h, RT_ENS_*), by name.
STATUS_NAMES = ("ok", "diverged", "flange", "wheel-lift", "max-steps", "step-size")


def default_threads(members: int) -> int:
    """Threads for an ensemble of ``members``: ``RAILSIM_THREADS`` if set, else the CPUs this process may use.

    Never more than the members.  Parallel studies run their workers with
    ``RAILSIM_THREADS=1`` so that workers and threads do not oversubscribe
    the cores.
    """
    env = os.environ.get("RAILSIM_THREADS", "").strip()
    if env:
        try:
            n = int(env)
        except ValueError:
            raise InputError(f"RAILSIM_THREADS={env!r}: expected a whole number of threads >= 1") from None
        if n < 1:
            raise InputError(f"RAILSIM_THREADS={env!r}: expected a whole number of threads >= 1")
    else:
        try:
            n = len(os.sched_getaffinity(0))
        except (AttributeError, OSError):
            n = os.cpu_count() or 1
    return max(1, min(n, members, 64))


@dataclass(frozen=True)
class Watch:
    """What every member of an ensemble records while it runs.

    Attributes
    ----------
    watch : tuple of str
        States whose range is kept over every cycle and over the record
        (e.g. the lateral displacements of the wheelsets, frames and car body).
    guard : tuple of str
        States bounded by ``flange_limit`` (the wheelsets' lateral displacements).
    flange_limit : float or None
        |guard| beyond this [m] stops the member with status ``flange``.
    diverge_limit : float or None
        |guard| beyond this [m] (or any non-finite state) is ``diverged``.
    wheel_loads : tuple of int
        Output channels of the vertical wheel loads (see
        :mod:`railsim.model.output_channels`); empty: no wheel-lift check.
    lift_load : float
        A wheel load below this [N] is ``wheel-lift``.
    check_every : int
        RK4 steps between wheel-load checks (each costs one output evaluation).
    section : str or None
        State of the Poincaré section (None: no section samples).
    section_direction : int
        -1: crossings with the state falling, +1 rising, 0 both.
    """

    watch: tuple[str, ...] = ()
    guard: tuple[str, ...] = ()
    flange_limit: float | None = None
    diverge_limit: float | None = None
    wheel_loads: tuple[int, ...] = ()
    lift_load: float = 0.0
    check_every: int = 10
    section: str | None = None
    section_direction: int = -1

    def __post_init__(self) -> None:
        if self.section_direction not in (-1, 0, 1):
            raise InputError(f"section_direction must be -1, 0 or +1, got {self.section_direction!r}")
        if self.check_every < 1:
            raise InputError(f"check_every must be >= 1, got {self.check_every!r}")
        for name, v in (("flange_limit", self.flange_limit), ("diverge_limit", self.diverge_limit)):
            if v is not None and not (np.isfinite(v) and v > 0):
                raise InputError(f"{name} must be positive, got {v!r}")


@dataclass
class EnsembleResult:
    """What an ensemble run computed, per member (member-major arrays).

    Attributes
    ----------
    t : numpy.ndarray
        Time reached by each member [s], shape (m,).
    x : numpy.ndarray
        End state of each member, shape (m, n).
    status : list of str
        How each member ended (see :data:`STATUS_NAMES`; ``interrupted`` after Ctrl-C).
    steps : numpy.ndarray
        Steps taken by each member (DOPRI5: attempted).
    watch : list of str
        The watched states (columns of ``section_range``, ``record_min``, ``record_max``).
    section_t, section_x, section_range : list of numpy.ndarray
        Per member its Poincaré samples: times [s] (k,), states (k, n) and,
        RK4 only, half the range of each watched state over the cycle that
        ended at the sample (k, n_watch); the first sample's cycle starts
        at the record's start (a part cycle).
    section_dropped : numpy.ndarray
        Samples found beyond the stored ``max_sections`` per member.
    strobe_t, strobe_x : list of numpy.ndarray
        Per member the stroboscopic samples (RK4): times (k,) and states (k, n).
    record_min, record_max : numpy.ndarray
        Range of each watched state over the record, shape (m, n_watch).
    record_start : float
        Start of the record [s] (samples and ranges are kept from there).
    state_names : list of str
        The model's states (columns of ``x``, ``section_x``, ``strobe_x``).
    wall_s : float
        Wall time of the run [s].
    threads : int
        Threads used.
    """

    t: np.ndarray
    x: np.ndarray
    status: list[str]
    steps: np.ndarray
    watch: list[str]
    section_t: list[np.ndarray]
    section_x: list[np.ndarray]
    section_range: list[np.ndarray]
    section_dropped: np.ndarray
    strobe_t: list[np.ndarray]
    strobe_x: list[np.ndarray]
    record_min: np.ndarray
    record_max: np.ndarray
    record_start: float
    state_names: list[str] = field(default_factory=list)
    wall_s: float = 0.0
    threads: int = 1
    rhs_calls: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))

    def __len__(self) -> int:
        return int(self.x.shape[0])

    @property
    def record_amplitude(self) -> np.ndarray:
        """Half the range of each watched state over the record, shape (m, n_watch) [state units]."""
        return 0.5 * (self.record_max - self.record_min)


def member_parameters(model, params: Sequence[Mapping[str, float]] | np.ndarray | None, members: int) -> np.ndarray:
    """The members' parameter vectors, shape (members, n_params): the model's values with each member's overrides.

    ``params`` is None (every member at the model's values), a sequence of
    ``members`` mappings of overrides by name (SI units), or an array of
    whole vectors in ``model.param_names`` order.
    """
    base = model.params.vector()
    width = max(base.size, 1)
    P = np.zeros((members, width))
    P[:, : base.size] = base
    if params is None:
        return P
    if isinstance(params, np.ndarray):
        arr = np.asarray(params, dtype=float)
        if arr.shape != (members, base.size):
            raise InputError(f"params must have shape ({members}, {base.size}), got {arr.shape}")
        P[:, : base.size] = arr
    else:
        rows = list(params)
        if len(rows) != members:
            raise InputError(f"params: {len(rows)} parameter sets for {members} members")
        index = {n: i for i, n in enumerate(model.param_names)}
        for k, row in enumerate(rows):
            for name, value in dict(row).items():
                if name not in index:
                    raise UnknownNameError(f"model {model.name!r} has no parameter {name!r}")
                P[k, index[name]] = float(value)
    if not np.all(np.isfinite(P)):
        raise InputError("params: every parameter of every member must be finite")
    return P


def integrate_ensemble(
    model,
    x0,
    *,
    t_end: float,
    params: Sequence[Mapping[str, float]] | np.ndarray | None = None,
    t0: float = 0.0,
    method: str = "rk4",
    dt: float = 1e-4,
    record_from: float | None = None,
    watch: Watch | None = None,
    section_values=None,
    section_states: Sequence[str] | None = None,
    strobe_period: float | None = None,
    max_sections: int | None = None,
    rtol: float = 1e-8,
    atol: float = 1e-10,
    check_dt: float = 5e-3,
    max_steps: int = 50_000_000,
    threads: int | None = None,
    chunk: float = 1.0,
    progress: bool = False,
) -> EnsembleResult:
    """Integrate every member of an ensemble from ``t0`` to ``t_end`` in C, threads over the members.

    Parameters
    ----------
    model : CompiledODE
        Any compiled model; its parameters are the base of every member's.
    x0 : array_like
        Initial states, shape (m, n) (one row per member).
    t_end : float
        End time [s].
    params : sequence of mapping, or array, optional
        Per member the parameter overrides by name, or whole vectors (see
        :func:`member_parameters`); default: the model's parameters.
    t0 : float
        Start time [s].
    method : {"rk4", "dopri5"}
        RK4 with the fixed step ``dt`` (the paper's method; the cycle ranges
        and stroboscopic samples are RK4's), or adaptive DOPRI5 with
        ``rtol``, ``atol`` (guards and wheel loads checked every ``check_dt``).
    dt : float
        RK4 step [s]; the run is ``round((t_end - t0) / dt)`` steps.
    record_from : float, optional
        Start of the record [s] (default ``t0``): samples and ranges are kept from there.
    watch : Watch, optional
        What to record and guard (default: nothing but finiteness).
    section_values : array_like, optional
        Per member the value of the section state (default 0), e.g. its
        equilibrium value, so that a motion about an offset equilibrium crosses it.
    section_states : sequence of str, optional
        Per member the section state (default ``watch.section`` for all),
        e.g. the wheelset that hunts most.
    strobe_period : float, optional
        Stroboscopic samples every this [s] from the record's start (RK4;
        rounded to whole steps), e.g. the forcing period 1/f_a.
    max_sections : int, optional
        Poincaré samples stored per member (default: 60 per second of record, at least 64).
    check_dt : float
        DOPRI5: interval of the guard and wheel-load checks [s].
    max_steps : int
        DOPRI5: attempted steps per member at most.
    threads : int, optional
        Default :func:`default_threads`.
    chunk : float
        Simulated seconds per member and C call (progress and Ctrl-C between calls).
    progress : bool
        A progress line on stderr.

    Returns
    -------
    EnsembleResult
        Also after Ctrl-C (members still running get status ``interrupted``;
        KeyboardInterrupt is raised again only by the caller's choice:
        :attr:`EnsembleResult.status` says so).
    """
    if method not in ("rk4", "dopri5"):
        raise InputError(f"ensemble method must be rk4 or dopri5, got {method!r}")
    X = np.array(x0, dtype=float, copy=True, ndmin=2)
    n = model.n_states
    if X.ndim != 2 or X.shape[1] != n or X.shape[0] < 1:
        raise InputError(f"x0 must have shape (members, {n}), got {np.shape(x0)}")
    if not np.all(np.isfinite(X)):
        raise InputError("x0: every initial state must be finite")
    if not (np.isfinite(t0) and np.isfinite(t_end) and t_end > t0):
        raise InputError(f"need finite t0 < t_end, got t0={t0!r}, t_end={t_end!r}")
    if not (np.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be positive, got {dt!r}")
    m = X.shape[0]
    watch = watch or Watch()
    P = member_parameters(model, params, m)
    sv = np.zeros(m) if section_values is None else np.array(section_values, dtype=float).reshape(-1)
    if sv.shape != (m,) or not np.all(np.isfinite(sv)):
        raise InputError(f"section_values must hold {m} finite values")
    if section_states is None:
        ss = np.full(m, -1 if watch.section is None else model.state_index(watch.section), dtype=np.intc)
    else:
        ss = np.array([model.state_index(n) for n in section_states], dtype=np.intc)
        if ss.shape != (m,):
            raise InputError(f"section_states must name {m} states")
    record_from = t0 if record_from is None else float(record_from)
    if not t0 <= record_from <= t_end:
        raise InputError(f"record_from must lie in [t0, t_end], got {record_from!r}")
    nsteps_total = int(round((t_end - t0) / dt))
    if method == "rk4" and nsteps_total < 1:
        raise InputError(f"dt = {dt} s is longer than the run ({t_end - t0} s)")
    record_step = int(round((record_from - t0) / dt))
    if max_sections is None:
        max_sections = max(64, int(60 * (t_end - record_from)) + 16)
    strobe_every = 0 if strobe_period is None else max(1, int(round(strobe_period / dt)))
    max_strobe = 1 if not strobe_every else (nsteps_total - record_step) // strobe_every + 2
    idx = model.state_index
    w = np.array([idx(s) for s in watch.watch], dtype=np.intc)
    g = np.array([idx(s) for s in watch.guard], dtype=np.intc)
    loads = np.array(watch.wheel_loads, dtype=np.intc)
    nw = w.size
    a = {
        "p": P,
        "section_value": sv,
        "section_state": ss,
        "t": np.full(m, float(t0)),
        "x": X,
        "carry": np.zeros((m, model.core.ensemble_carry_size(nw))),
        "status": np.zeros(m, dtype=np.intc),
        "steps": np.zeros(m, dtype=np.int64),
        "n_sec": np.zeros(m, dtype=np.int64),
        "sec_t": np.zeros((m, max_sections)),
        "sec_x": np.zeros((m, max_sections, n)),
        "sec_range": np.zeros((m, max_sections, max(nw, 0))),
        "n_strobe": np.zeros(m, dtype=np.int64),
        "strobe_t": np.zeros((m, max_strobe)),
        "strobe_x": np.zeros((m, max_strobe, n)),
        "rec_min": np.zeros((m, nw)),
        "rec_max": np.zeros((m, nw)),
        "ctrl": np.zeros((m, 3)),
        "n_rhs": np.zeros(m, dtype=np.int64),
        "watch": w,
        "guard": g,
        "load": loads,
    }
    threads = default_threads(m) if threads is None else max(1, min(int(threads), m, 64))
    o = {
        "flange_limit": float(watch.flange_limit or 0.0),
        "diverge_limit": float(watch.diverge_limit or 0.0),
        "lift_load": float(watch.lift_load),
        "check_every": int(watch.check_every),
        "section": idx(watch.section) if watch.section is not None else -1,
        "section_direction": int(watch.section_direction),
        "strobe_every": strobe_every,
        "record_from": record_step,
        "t0": float(t0),
        "dt": float(dt),
        "nsteps": 0,
        "t_end": float(t_end),
        "rtol": float(rtol),
        "atol": float(atol),
        "hmax": 0.0,
        "check_dt": float(check_dt),
        "record_t": record_from,
        "max_steps": int(max_steps),
        "threads": threads,
    }
    start = time.perf_counter()
    interrupted = False
    try:
        if method == "rk4":
            per_call = max(1, int(round(chunk / dt)))
            done = 0
            while done < nsteps_total and np.any(a["status"] == 0):
                o["nsteps"] = min(per_call, nsteps_total - done)
                model.core.ensemble_advance("rk4", a, o)
                done += o["nsteps"]
                _progress(progress, done * dt, nsteps_total * dt, m, start)
        else:
            t_call = float(t0)
            while t_call < t_end and np.any(a["status"] == 0):
                t_call = min(float(t_end), t_call + chunk)
                o["t_end"] = t_call
                model.core.ensemble_advance("dopri5", a, o)
                _progress(progress, t_call - t0, t_end - t0, m, start)
    except KeyboardInterrupt:
        interrupted = True
    status = [STATUS_NAMES[int(s)] if 0 <= int(s) < len(STATUS_NAMES) else "error" for s in a["status"]]
    if interrupted:
        reached = a["t"] < t_end - 0.5 * dt
        status = [("interrupted" if s == "ok" and r else s) for s, r in zip(status, reached)]
    kept = np.minimum(a["n_sec"], max_sections)
    kept_strobe = np.minimum(a["n_strobe"], max_strobe)
    res = EnsembleResult(
        t=a["t"],
        x=a["x"],
        status=status,
        steps=a["steps"],
        watch=list(watch.watch),
        section_t=[a["sec_t"][k, : kept[k]].copy() for k in range(m)],
        section_x=[a["sec_x"][k, : kept[k]].copy() for k in range(m)],
        section_range=[a["sec_range"][k, : kept[k]].copy() for k in range(m)],
        section_dropped=a["n_sec"] - kept,
        strobe_t=[a["strobe_t"][k, : kept_strobe[k]].copy() for k in range(m)],
        strobe_x=[a["strobe_x"][k, : kept_strobe[k]].copy() for k in range(m)],
        record_min=a["rec_min"],
        record_max=a["rec_max"],
        record_start=record_from,
        state_names=list(model.state_names),
        wall_s=time.perf_counter() - start,
        threads=threads,
        rhs_calls=a["n_rhs"],
    )
    if interrupted:
        raise EnsembleInterrupted(res)
    return res


class EnsembleInterrupted(KeyboardInterrupt):
    """Ctrl-C during an ensemble run; ``result`` holds what was computed."""

    def __init__(self, result: EnsembleResult) -> None:
        super().__init__("ensemble interrupted")
        self.result = result


def _progress(enabled: bool, done: float, total: float, members: int, start: float) -> None:
    """A redrawn line on a terminal; in a log (stderr redirected) plain lines, at most one per
    :data:`railsim.running.integrators.PROGRESS_EVERY_LOG` seconds besides the first and the last."""
    if not enabled:
        return
    from railsim.running.integrators import PROGRESS_EVERY_LOG, progress_due

    frac = min(1.0, done / total) if total > 0 else 1.0
    rate = members * done / max(time.perf_counter() - start, 1e-9)
    text = f"ensemble of {members}: {100 * frac:5.1f}%  t = {done:7.2f} s  ({rate:6.1f} s/s)"
    if sys.stderr.isatty():
        sys.stderr.write(f"\r  {text}")
        if frac >= 1.0:
            sys.stderr.write("\n")
    elif progress_due(start, frac, PROGRESS_EVERY_LOG):
        sys.stderr.write(f"progress: {text}\n")
    sys.stderr.flush()
