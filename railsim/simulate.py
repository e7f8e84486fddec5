"""Time integration of a compiled model, with results you can keep.

In: a model (:class:`modelgen.model.CompiledODE` or a vehicle), the time
span, a step or tolerances, an initial state, the integrator and parameter
overrides.
Out: :class:`SimulationResult` — the time grid and states with their names,
how the run ended (status and a one-line message naming the time and the
state when it stopped early), events (Poincaré crossings), and conversion to
an xarray Dataset / NetCDF file.

Integrators: ``rk4`` (fixed step, the paper's method) and ``dopri5``
(adaptive Dormand–Prince 5(4) with dense output and event location) run in
C, a whole chunk of the trajectory per call; ``radau``, ``bdf`` and
``lsoda`` use :func:`scipy.integrate.solve_ivp` with the compiled
right-hand side and Jacobian.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

METHODS = ("rk4", "dopri5", "radau", "bdf", "lsoda")
#: Default stop: a wheelset lateral displacement beyond this [m] (past the flange, off the contact table).
FLANGE_LIMIT = 0.014
#: Relative tolerances the adaptive methods accept (double precision cannot honour less than ~1e-13).
RTOL_RANGE = (1e-13, 1.0)
#: A wheelset displacement beyond this many flange limits is a numerical blow-up, not a flange climb.
DIVERGED_FACTOR = 10.0
#: Step-doubling check at a flange hit: a gap between one step and two half steps above this
#: fraction of the flange limit means the step was too long (``diverged``).
DIVERGED_GAP = 0.1


@dataclass(frozen=True)
class Event:
    """A zero crossing of ``state - value`` (direction +1 rising, -1 falling, 0 both)."""

    state: str
    value: float = 0.0
    direction: int = -1


#: The paper's Poincaré section: y_w1 = 0 crossed with y_w1 decreasing.
POINCARE_SECTION = Event("y_w1", 0.0, -1)


@dataclass
class SimulationResult:
    """A computed trajectory.

    Attributes
    ----------
    t : numpy.ndarray
        Output times [s], shape (n,).
    x : numpy.ndarray
        States at those times (SI units), shape (n, n_states).
    state_names : list of str
        Names of the columns of ``x``.
    status : str
        ``ok``; or why the run stopped early: ``non-finite`` or ``diverged``
        (a numerical blow-up: the step is too long for the motion),
        ``flange`` (a wheelset past the flange limit, with a trustworthy
        step), ``step-size``, ``max-steps``, ``event``, or ``interrupted``
        (SIGINT; the result is partial).
    message : str
        One line describing how the run ended.
    params : dict
        Parameter values used [SI].
    method : str
        Integrator.
    wall_s : float
        Wall-clock time of the integration [s].
    model_hash : str
        Fingerprint of the compiled model.
    event_t, event_x : numpy.ndarray
        Times [s] and states (SI) of the located events (dopri5), in time
        order, shapes (n_events,) and (n_events, n_states).
    event_index : numpy.ndarray
        Which event each row of ``event_t`` is: the index into the
        ``events`` list passed to :func:`simulate`, integer, shape
        (n_events,) (empty for runs without events, and for files written
        before it was stored).
    attrs : dict
        Further metadata (aerodynamic mode, contact table, versions).
    state_units : list of str
        SI unit of each state (empty when the model does not say).
    output_names, output_units, output_descriptions : list of str
        The model's output channels (element forces, wheel loads Q, lateral
        forces Y, Y/Q, sum Y, accelerations; see :meth:`outputs`).
    y : numpy.ndarray or None
        The output channels at the output times, shape (n, n_outputs), once
        computed (:meth:`compute_outputs`) or loaded from a file.
    model : CompiledODE or None
        The model that computed the run (not stored in files), used to
        compute the output channels on demand.
    """

    t: np.ndarray
    x: np.ndarray
    state_names: list[str]
    status: str
    message: str
    params: dict[str, float] = field(default_factory=dict)
    method: str = "rk4"
    wall_s: float = 0.0
    model_hash: str = ""
    event_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    event_x: np.ndarray = field(default_factory=lambda: np.zeros((0, 0)))
    attrs: dict = field(default_factory=dict)
    state_units: list[str] = field(default_factory=list)
    output_names: list[str] = field(default_factory=list)
    output_units: list[str] = field(default_factory=list)
    output_descriptions: list[str] = field(default_factory=list)
    y: np.ndarray | None = None
    event_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    model: object = field(default=None, repr=False, compare=False)

    @property
    def ok(self) -> bool:
        """True when the run reached its end time."""
        return self.status == "ok"

    @property
    def partial(self) -> bool:
        """True when the run stopped before its end time (for any reason)."""
        return self.status != "ok"

    def dof(self, name: str) -> np.ndarray:
        """Time history of state ``name``."""
        try:
            return self.x[:, self.state_names.index(name)]
        except ValueError:
            raise KeyError(f"no state {name!r} in this result") from None

    # -- derived measures --------------------------------------------------
    def window(self, seconds: float | None) -> np.ndarray:
        """Mask of the final ``seconds`` of the run (all of it for None)."""
        if seconds is None:
            return np.ones(self.t.size, dtype=bool)
        return self.t >= self.t[-1] - seconds

    def amplitude(self, name: str, window: float | None = None) -> float:
        """Nominal amplitude: half the peak-to-peak value over the final ``window`` seconds [SI].

        The extremes are refined between output rows by a parabola through
        the extreme sample and its neighbours, so that a coarse output
        interval (a few points per cycle) does not shrink the amplitude.
        """
        y = self.dof(name)[self.window(window)]
        return 0.5 * float(_refined_extreme(y) + _refined_extreme(-y))

    def dominant_frequency(self, name: str, window: float | None = None) -> float:
        """Frequency of the largest spectral peak (mean removed, Hann window), refined between bins [Hz].

        See :func:`railsim.analysis.signals.dominant_frequency`.
        """
        from railsim.analysis import dominant_frequency

        sel = self.window(window)
        return dominant_frequency(self.t[sel], self.dof(name)[sel])

    def stroboscopic(self, period: float, t_start: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """States sampled every ``period`` seconds (interpolated), from ``t_start`` (default: the start)."""
        t0 = self.t[0] if t_start is None else t_start
        ts = np.arange(t0, self.t[-1] + 1e-12, period)
        xs = np.column_stack([np.interp(ts, self.t, self.x[:, k]) for k in range(self.x.shape[1])])
        return ts, xs

    def poincare(self, event: int | None = None) -> np.ndarray:
        """States at the located events (Poincaré section points).

        Parameters
        ----------
        event : int, optional
            Only the crossings of this event (its index in the ``events``
            list of the run); default: all of them, in time order.

        Returns
        -------
        numpy.ndarray
            Shape (n_crossings, n_states), SI units.
        """
        if event is None:
            return self.event_x
        return self.event_x[self.event_index == event]

    # -- output channels -----------------------------------------------------
    def compute_outputs(self, model=None) -> np.ndarray:
        """Compute the model's output channels at every output row (stored in ``y``) and return them.

        Parameters
        ----------
        model : CompiledODE, optional
            The model to evaluate (default: the one that ran the simulation).
            Its parameters are set to those of the run for the call and
            restored afterwards; it must have the run's states and contact
            table.

        Returns
        -------
        numpy.ndarray
            Shape (n, n_outputs), SI units (see ``output_units``).
        """
        m = self.model if model is None else model
        if m is None:
            raise ValueError(
                "this result holds no output channels and no model to compute them: pass the model, "
                "or save the run with outputs (railsim simulate --outputs)"
            )
        if list(m.state_names) != list(self.state_names):
            raise ValueError(f"model {m.name!r} does not have the states of this result")
        if not m.output_names:
            raise ValueError(f"model {m.name!r} has no output channels")
        table = getattr(m, "contact_table", None)
        if table is not None and self.attrs.get("contact", table.description) != table.description:
            raise ValueError(
                f"the model's contact table ({table.description}) is not the run's ({self.attrs['contact']})"
            )
        saved = {k: m.params[k] for k in self.params if k in m.params}
        try:
            for k, v in self.params.items():
                if k in m.params:
                    m.params[k] = v
            self.y = m.outputs_many(self.t, self.x)
        finally:
            for k, v in saved.items():
                m.params[k] = v
        self.output_names = list(m.output_names)
        self.output_units = list(m.output_units)
        self.output_descriptions = list(m.output_descriptions)
        return self.y

    def outputs(self, model=None):
        """The output channels as an :class:`xarray.Dataset` (one variable per channel over ``time``).

        Each variable carries ``units`` and ``long_name`` (its description).
        Channels (DESIGN §4): every suspension element force by its spec
        name (bump stops with ``<name>_deflection`` and ``<name>_engaged``),
        per wheel ``Q_L1…Q_R4`` (vertical load), ``Y_L1…Y_R4`` (lateral
        force on the wheel, track axes), ``N_L1…N_R4``, the creep forces
        ``Tx``, ``Ty`` and moment ``Msp``, ``YQ_L1…YQ_R4``; per wheelset
        ``sumY_1…sumY_4``; per body ``ay_<body>`` (and ``az_<body>``).
        Computed on first use with ``model`` (default: the run's model).
        """
        import xarray as xr

        if self.y is None:
            self.compute_outputs(model)
        data = {
            name: (("time",), self.y[:, j], {"units": unit, "long_name": desc})
            for j, (name, unit, desc) in enumerate(zip(self.output_names, self.output_units, self.output_descriptions))
        }
        return xr.Dataset(data, coords={"time": ("time", self.t, {"units": "s"})})

    def max_outputs(self, window: float | None = None, model=None) -> dict[str, float | None]:
        """Largest absolute value of every output channel over the final ``window`` seconds [SI].

        None for a channel that is never finite (e.g. Y/Q where the wheel is unloaded).
        """
        if self.y is None:
            self.compute_outputs(model)
        sel = self.window(window)
        out: dict[str, float | None] = {}
        for j, name in enumerate(self.output_names):
            col = np.abs(self.y[sel, j])
            col = col[np.isfinite(col)]
            out[name] = float(col.max()) if col.size else None
        return out

    # -- storage -------------------------------------------------------------
    def to_xarray(self, *, outputs: bool = False, precision: str = "float64"):
        """An :class:`xarray.Dataset`: one variable per state over ``time`` (each stored once, with units).

        Parameters
        ----------
        outputs : bool
            Also store the output channels (computed now when needed).
        precision : {"float64", "float32"}
            Storage type of the states and outputs (time stays float64).
        """
        import xarray as xr

        if precision not in ("float64", "float32"):
            raise ValueError(f"precision must be float64 or float32, got {precision!r}")
        dtype = np.dtype(precision)
        units = self.state_units if len(self.state_units) == len(self.state_names) else [""] * len(self.state_names)
        coords = {"time": ("time", self.t, {"units": "s"}), "state": ("state", list(self.state_names))}
        data = {
            name: (("time",), self.x[:, k].astype(dtype), {"units": units[k], "kind": "state"})
            for k, name in enumerate(self.state_names)
        }
        if outputs:
            if self.y is None:
                self.compute_outputs()
            for j, name in enumerate(self.output_names):
                attrs = {"units": self.output_units[j], "long_name": self.output_descriptions[j], "kind": "output"}
                data[name] = (("time",), self.y[:, j].astype(dtype), attrs)
        if self.event_t.size:
            coords["event"] = ("event", np.arange(self.event_t.size))
            data["event_t"] = (("event",), self.event_t, {"units": "s"})
            data["event_x"] = (("event", "state"), self.event_x)
            if self.event_index.size == self.event_t.size:
                ev_attrs = {"long_name": "index into the events of the run"}
                data["event_index"] = (("event",), self.event_index.astype(np.int32), ev_attrs)
        attrs = {
            "status": self.status,
            "partial": int(self.partial),
            "message": self.message,
            "method": self.method,
            "wall_s": self.wall_s,
            "model_hash": self.model_hash,
            **{f"param_{k}": float(v) for k, v in self.params.items()},
            **{k: v for k, v in self.attrs.items() if isinstance(v, str | int | float)},
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def save(
        self, path: str | Path, *, outputs: bool = False, precision: str = "float64", compress: bool = False
    ) -> Path:
        """Write the result to NetCDF (to a temporary file, then renamed).

        Parameters
        ----------
        path : path
            The ``.nc`` file.
        outputs : bool
            Also store the output channels (see :meth:`outputs`).
        precision : {"float64", "float32"}
            Storage type of the states and outputs; float32 halves the file
            (about 7 significant digits).
        compress : bool
            NetCDF-4 (HDF5) with zlib compression through ``h5netcdf``
            instead of NetCDF-3; :meth:`load` reads both.
        """
        from railsim.atomic import atomic_write

        data = self.to_xarray(outputs=outputs, precision=precision)
        if not compress:
            return atomic_write(path, lambda tmp: data.to_netcdf(tmp, engine="scipy"))
        encoding = {name: {"zlib": True, "complevel": 4} for name in data.data_vars if data[name].dtype.kind == "f"}
        return atomic_write(path, lambda tmp: data.to_netcdf(tmp, engine="h5netcdf", encoding=encoding))

    @classmethod
    def load(cls, path: str | Path) -> SimulationResult:
        """Read a result written by :meth:`save`."""
        import xarray as xr

        with xr.open_dataset(path, engine=_engine(path)) as ds:
            ds.load()
            attrs = dict(ds.attrs)
            params = {k[6:]: float(v) for k, v in attrs.items() if k.startswith("param_")}
            extra = {
                k: v
                for k, v in attrs.items()
                if not k.startswith("param_")
                and k not in ("status", "partial", "message", "method", "wall_s", "model_hash")
            }
            names = [str(s) for s in ds["state"].values]
            if "x" in ds:  # files of railsim before the states were stored once
                x = ds["x"].values.astype(float)
            else:
                x = np.column_stack([ds[n].values.astype(float) for n in names])
            out_names = [n for n in ds.data_vars if ds[n].attrs.get("kind") == "output"]
            has_events = "event_t" in ds
            return cls(
                t=ds["time"].values.copy(),
                x=x,
                state_names=names,
                status=str(attrs["status"]),
                message=str(attrs["message"]),
                params=params,
                method=str(attrs["method"]),
                wall_s=float(attrs["wall_s"]),
                model_hash=str(attrs["model_hash"]),
                event_t=ds["event_t"].values.copy() if has_events else np.zeros(0),
                event_x=ds["event_x"].values.copy() if has_events else np.zeros((0, len(names))),
                event_index=ds["event_index"].values.astype(np.int64)
                if "event_index" in ds
                else np.zeros(0, dtype=np.int64),
                state_units=[str(ds[n].attrs.get("units", "")) for n in names] if "x" not in ds else [],
                output_names=[str(n) for n in out_names],
                output_units=[str(ds[n].attrs.get("units", "")) for n in out_names],
                output_descriptions=[str(ds[n].attrs.get("long_name", "")) for n in out_names],
                y=np.column_stack([ds[n].values.astype(float) for n in out_names]) if out_names else None,
                attrs=extra,
            )


def _engine(path: str | Path) -> str:
    """The xarray engine of a result file: ``h5netcdf`` for NetCDF-4 (HDF5), ``scipy`` for NetCDF-3."""
    with open(path, "rb") as f:
        return "h5netcdf" if f.read(8) == b"\x89HDF\r\n\x1a\n" else "scipy"


def _refined_extreme(y: np.ndarray) -> float:
    """The maximum of a sampled signal, refined by a parabola through the largest sample and its neighbours."""
    k = int(np.argmax(y))
    if 0 < k < y.size - 1:
        a, b, c = float(y[k - 1]), float(y[k]), float(y[k + 1])
        curv = a - 2.0 * b + c
        if curv < 0.0:
            return b - 0.125 * (c - a) ** 2 / curv
    return float(y[k])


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


def _progress(done: float, total: float, start: float, enabled: bool) -> None:
    if not enabled:
        return
    frac = min(1.0, done / total)
    bar = "#" * int(30 * frac)
    rate = done / max(time.perf_counter() - start, 1e-9)
    sys.stderr.write(f"\r[{bar:<30}] {100 * frac:5.1f}%  t = {done:8.3f} s  ({rate:6.1f} s/s)")
    if frac >= 1.0:
        sys.stderr.write("\n")
    sys.stderr.flush()


def _wheelset_columns(model) -> list[int]:
    """State indices of the wheelsets' lateral displacements (the flange-limit check).

    From the derivation's state roles: the ``y`` positions of the bodies that
    run on a wheel–rail contact (the metadata's ``wheelsets``); none for a
    model without them.
    """
    wheelsets = set(getattr(model, "metadata", {}).get("wheelsets", []))
    return [
        k
        for k, info in enumerate(getattr(model, "state_info", []))
        if info["kind"] == "position" and info["dof"] == "y" and info["body"] in wheelsets
    ]


def _flange_check(model, X: np.ndarray, t: np.ndarray, limit: float | None) -> tuple[int, str] | None:
    """First output row where a wheelset is past the flange limit, with its description."""
    if limit is None:
        return None
    cols = _wheelset_columns(model)
    if not cols:
        return None
    over = np.abs(X[:, cols]) > limit
    rows = np.nonzero(over.any(axis=1))[0]
    if rows.size == 0:
        return None
    r = int(rows[0])
    c = cols[int(np.argmax(over[r]))]
    name = model.state_names[c]
    return r, f"{name} = {1e3 * X[r, c]:+.2f} mm passed the flange limit ±{1e3 * limit:g} mm at t = {t[r]:.4f} s"


def _blown_up(model, x: np.ndarray, limit: float) -> bool:
    """Whether a wheelset is so far off the track centre that only a numerical blow-up explains it."""
    cols = _wheelset_columns(model)
    return bool(cols) and float(np.max(np.abs(x[cols]))) > DIVERGED_FACTOR * limit


def _step_doubling_gap(model, t_prev: float, x_prev: np.ndarray, dt: float, n: int) -> float:
    """Largest difference of the wheelset displacements after ``n`` RK4 steps and after ``2n`` half steps [m]."""
    cols = _wheelset_columns(model)
    _, a, taken_a = model.core.rk4(t_prev, x_prev, dt, n, n)
    _, b, taken_b = model.core.rk4(t_prev, x_prev, 0.5 * dt, 2 * n, 2 * n)
    if taken_a < n or taken_b < 2 * n:
        return float("inf")
    return float(np.max(np.abs(a[-1, cols] - b[-1, cols])))


def _diverged_message(message: str, gap: float | None, dt: float | None) -> str:
    detail = "" if gap is None else f"; one step and two half steps differ by {1e3 * gap:.3g} mm"
    advice = f"; shorten the step (now {dt:g} s)" if dt else "; tighten the tolerances"
    return f"numerical blow-up: {message.replace('passed the flange limit', 'beyond the flange limit')}{detail}{advice}"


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
    progress: bool = False,
    chunk: float = 1.0,
    keep_partial_on_interrupt: bool = False,
    **params: float,
) -> SimulationResult:
    """Integrate ``model`` from ``t0`` to ``t_end``.

    Parameters
    ----------
    model : CompiledODE
        The compiled model; parameters are read from ``model.params``.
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
        Stop when a wheelset state ``y_w*`` exceeds this in magnitude [m].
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
    **params : float
        Parameter overrides applied to ``model.params`` before the run.

    Returns
    -------
    SimulationResult
        Whatever was computed, also when the run stopped early.
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r} (available: {', '.join(METHODS)})")
    if dt is not None and not dt > 0:
        raise ValueError(f"dt must be positive, got {dt!r}")
    if not (np.isfinite(t_end) and t_end > t0):
        raise ValueError(f"t_end must be after t0 = {t0} s, got {t_end!r}")
    if output_dt is not None and not output_dt > 0:
        raise ValueError(f"output_dt must be positive, got {output_dt!r}")
    if method != "rk4" and not (RTOL_RANGE[0] <= rtol < RTOL_RANGE[1] and atol > 0):
        raise ValueError(
            f"rtol must lie in [{RTOL_RANGE[0]:g}, {RTOL_RANGE[1]:g}) and atol be positive, got rtol {rtol!r}, "
            f"atol {atol!r} (below 1e-13 the steps shrink to round-off and the run never ends)"
        )
    for k, v in params.items():
        model.params[k] = v
    x = np.zeros(model.n_states) if x0 is None else np.asarray(x0, dtype=float).copy()
    if x.shape != (model.n_states,):
        raise ValueError(f"x0 must have {model.n_states} entries, got shape {x.shape}")
    if not np.all(np.isfinite(x)):
        raise ValueError("x0 must be finite")
    _check_size(model.n_states, t_end - t0, method, dt, output_dt)
    start = time.perf_counter()
    if method == "rk4":
        out = _run_rk4(model, x, t0, t_end, 1e-4 if dt is None else dt, output_dt, flange_limit, progress, chunk, start)
    elif method == "dopri5":
        out = _run_dopri5(
            model, x, t0, t_end, output_dt or 1e-3, rtol, atol, events or [], flange_limit, progress, chunk, start, dt
        )
    else:
        out = _run_scipy(model, x, t0, t_end, method, output_dt or 1e-3, rtol, atol, flange_limit, dt)
    t, X, status, message, ev_t, ev_x, ev_k = out
    if status == "interrupted" and not keep_partial_on_interrupt:
        raise KeyboardInterrupt
    if progress and status != "ok":
        sys.stderr.write("\n")  # end the progress bar's line before any message
    return SimulationResult(
        t,
        X,
        list(model.state_names),
        status,
        message,
        dict(model.params),
        method,
        time.perf_counter() - start,
        getattr(model, "fingerprint", ""),
        ev_t,
        ev_x,
        _attrs(model),
        event_index=ev_k,
        state_units=[i["unit"] for i in getattr(model, "metadata", {}).get("state_info", [])],
        output_names=list(getattr(model, "output_names", [])),
        output_units=list(getattr(model, "output_units", [])),
        output_descriptions=list(getattr(model, "output_descriptions", [])),
        model=model,
    )


def _check_size(n_states: int, span: float, method: str, dt: float | None, output_dt: float | None) -> None:
    """Refuse a run whose steps or stored output exceed the limits of :mod:`railsim.limits`."""
    from railsim.limits import check_memory, check_steps, output_bytes

    if method == "rk4":
        step = 1e-4 if dt is None else dt
        steps = span / step
        check_steps(steps, "shorten t_end or lengthen dt")
        rows = steps / max(1.0, round((output_dt or step) / step)) + 1
    else:
        rows = span / (output_dt or 1e-3) + 1
    check_memory(
        f"the output ({rows:.3g} rows x {n_states} states)",
        output_bytes(rows, n_states),
        "raise the output interval (--output-dt) or shorten the run (--t-end)",
    )


def _attrs(model) -> dict:
    import platform

    import railsim

    out = {
        "railsim_version": railsim.__version__,
        "numpy_version": np.__version__,
        "python_version": platform.python_version(),
    }
    if getattr(model, "contact_table", None) is not None:
        out["contact"] = model.contact_table.description
    if getattr(model, "aero", None):
        out["aero"] = model.aero
    return out


def _run_rk4(model, x, t0, t_end, dt, output_dt, flange_limit, progress, chunk, start):
    nsteps_total = int(round((t_end - t0) / dt))
    if nsteps_total < 1:
        raise ValueError(f"dt = {dt} s is longer than the run ({t_end - t0} s)")
    every = 1 if output_dt is None else max(1, int(round(output_dt / dt)))
    per_chunk = max(every, int(round(chunk / dt)) // every * every)
    ts, xs = [np.array([t0])], [x[None, :].copy()]
    done, status, message = 0, "ok", f"integrated {nsteps_total} RK4 steps of {dt:g} s"
    try:
        while done < nsteps_total:
            n = min(per_chunk, nsteps_total - done)
            tc, Xc, taken = model.core.rk4(t0 + done * dt, x, dt, n, every)
            ts.append(tc[1:])
            xs.append(Xc[1:])
            hit = _flange_check(model, Xc[1:], tc[1:], flange_limit)
            if hit is not None:
                r, message = hit
                ts[-1], xs[-1] = ts[-1][: r + 1], xs[-1][: r + 1]
                gap = _step_doubling_gap(model, float(tc[r]), Xc[r], dt, min(every, n))
                if _blown_up(model, Xc[r + 1], flange_limit) or gap > DIVERGED_GAP * flange_limit:
                    status, message = "diverged", _diverged_message(message, gap, dt)
                else:
                    status = "flange"
                break
            if taken < n:
                # the rows written so far are finite; the step after t0 + (done + taken) dt was not
                status = "non-finite"
                message = _nonfinite_message(model, Xc[-1], float(tc[-1]))
                message += f"; the next step from t = {t0 + (done + taken) * dt:.6g} s failed"
                break
            x = Xc[-1].copy()
            done += n
            _progress(done * dt, t_end - t0, start, progress)
    except KeyboardInterrupt:
        status, message = _interrupted(ts)
    return np.concatenate(ts), np.concatenate(xs), status, message, *_no_events(model)


def _no_events(model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Event times, states and indices of a run that locates no events."""
    return np.zeros(0), np.zeros((0, model.n_states)), np.zeros(0, dtype=np.int64)


def _interrupted(ts: list[np.ndarray]) -> tuple[str, str]:
    """Status and message of a run stopped by SIGINT after the output rows in ``ts``."""
    t_last = float(ts[-1][-1]) if ts[-1].size else float(ts[0][0])
    return "interrupted", f"interrupted at t = {t_last:.6g} s; the result is partial"


_DOPRI_STATUS = {0: "ok", 1: "non-finite", 2: "step-size", 3: "max-steps", 4: "event"}


def _run_dopri5(model, x, t0, t_end, output_dt, rtol, atol, events, flange_limit, progress, chunk, start, h0):
    """DOPRI5 in C, one call per chunk of whole output intervals, with step-size control carried across.

    Every call starts on the output grid t0 + k ``output_dt`` and ends on it
    (the last one at ``t_end``), so the rows of all chunks form one grid;
    their times are set to t0 + k ``output_dt`` exactly (the C loop counts
    from the chunk's start, which differs by round-off).  The step control
    of each call (``ctrl``: proposed step, last error ratio) starts the
    next, so a chunk boundary costs one RHS call and the shortened step
    that lands on it, not a new initial-step guess and a restarted
    controller.
    """
    spec = [(model.state_index(e.state), float(e.value), int(e.direction)) for e in events]
    ts, xs, evt, evx, evk = [np.array([t0])], [x[None, :].copy()], [], [], []
    k_end = int(np.floor((t_end - t0) / output_dt + 1e-9))  # last grid row at or before t_end
    per_chunk = max(1, int(round(chunk / output_dt)))  # grid intervals per call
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
                rtol=rtol,
                atol=atol,
                out_dt=output_dt,
                events=spec,
                h0=0.0 if h0 is None else h0,
                ctrl=ctrl,
            )
            ctrl = r["ctrl"]
            steps, rejected, calls = steps + r["steps"], rejected + r["rejected"], calls + r["rhs_calls"]
            ts.append(_on_grid(r["t"][1:], t0, k, output_dt, t_end))
            xs.append(r["x"][1:])
            evt.append(r["event_t"])
            evx.append(r["event_x"])
            evk.append(r["event_index"])
            hit = _flange_check(model, r["x"][1:], r["t"][1:], flange_limit)
            if hit is not None:
                row, message = hit
                ts[-1], xs[-1] = ts[-1][: row + 1], xs[-1][: row + 1]
                keep = evt[-1] <= ts[-1][-1]  # no events after the last row kept
                evt[-1], evx[-1], evk[-1] = evt[-1][keep], evx[-1][keep], evk[-1][keep]
                status = "flange"
                if _blown_up(model, xs[-1][-1], flange_limit):
                    status, message = "diverged", _diverged_message(message, None, None)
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
            _progress(t - t0, t_end - t0, start, progress)
    except KeyboardInterrupt:
        status, message = _interrupted(ts)
    if status == "ok":
        message = f"DOPRI5: {steps} steps ({rejected} rejected), {calls} RHS calls, rtol {rtol:g}"
    ev_t = np.concatenate(evt) if evt else np.zeros(0)
    ev_x = np.concatenate(evx) if evx else np.zeros((0, model.n_states))
    ev_k = np.concatenate(evk).astype(np.int64) if evk else np.zeros(0, dtype=np.int64)
    return np.concatenate(ts), np.concatenate(xs), status, message, ev_t, ev_x.reshape(-1, model.n_states), ev_k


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


def _run_scipy(model, x, t0, t_end, method, output_dt, rtol, atol, flange_limit, h0):
    from scipy.integrate import solve_ivp

    names = {"radau": "Radau", "bdf": "BDF", "lsoda": "LSODA"}
    t_eval = np.arange(t0, t_end + 0.5 * output_dt, output_dt)
    t_eval = t_eval[t_eval <= t_end]
    stop = None
    if flange_limit is not None:
        cols = _wheelset_columns(model)
        if cols:

            def stop(t, y):  # noqa: ARG001
                return flange_limit - np.max(np.abs(y[cols]))

            stop.terminal = True
    kw = {"first_step": h0} if h0 else {}
    sol = solve_ivp(
        lambda t, y: model.core.rhs(t, y),
        (t0, t_end),
        x,
        method=names[method],
        t_eval=t_eval,
        jac=lambda t, y: model.core.jacobian(t, y),
        rtol=rtol,
        atol=atol,
        events=stop,
        **kw,
    )
    X = sol.y.T
    if sol.status == 1:
        status = "flange"
        message = f"a wheelset passed the flange limit ±{1e3 * flange_limit:g} mm at t = {sol.t_events[0][0]:.4f} s"
    elif sol.status < 0:
        status = "non-finite" if X.size and not np.all(np.isfinite(X[-1])) else "step-size"
        message = f"{names[method]} failed after t = {sol.t[-1] if sol.t.size else t0:.6g} s: {sol.message}"
    else:
        status, message = "ok", f"{names[method]}: {sol.nfev} RHS and {sol.njev} Jacobian evaluations"
    return sol.t, X, status, message, *_no_events(model)
