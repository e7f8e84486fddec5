"""The result of a time integration: a trajectory you can analyse, keep and reload.

In: what an integrator computed (output times, states, how the run ended,
located events) with the model's names, units and output channels, or a
NetCDF file written earlier.
Out: :class:`SimulationResult` — states by name, derived measures
(amplitude, dominant frequency, stroboscopic samples, Poincaré points),
the model's output channels (element forces, Q, Y, Y/Q, ...), and
conversion to an xarray Dataset / NetCDF file and back.

:func:`railsim.running.simulate.simulate` makes these; the name is also importable
from :mod:`railsim.simulate`.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railsim.errors import InputError, UnknownNameError
from railsim.model.output_channels import ROLE_FIELDS
from railsim.model.state_roles import StateRoles, state_roles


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
        ``events`` list passed to :func:`~railsim.running.simulate.simulate`,
        integer, shape (n_events,) (empty for runs without events).
    attrs : dict
        Further metadata (aerodynamic mode, contact table, versions).
    state_units : list of str
        SI unit of each state (empty when the model does not say).
    output_names, output_units, output_descriptions : list of str
        The model's output channels (element forces, wheel loads Q, lateral
        forces Y, Y/Q, sum Y, accelerations; see :meth:`outputs`).
    output_info : list of dict
        What each channel is (``quantity``, ``body``, ``side``, ``element``;
        see :mod:`railsim.model.output_channels`), from the model or the file.
    y : numpy.ndarray or None
        The output channels at the output times, shape (n, n_outputs), once
        computed (:meth:`compute_outputs`) or loaded from a file.
    model : CompiledODE or None
        The model that computed the run (not stored in files), used to
        compute the output channels on demand.
    roles : StateRoles or None
        The roles of the states and bodies (:mod:`railsim.model.state_roles`):
        the model's, stored in the file (per state variable ``state_kind``,
        ``body``, ``dof``; the declared bodies in the attribute ``bodies``)
        and read back from it.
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
    output_info: list[dict] = field(default_factory=list)
    y: np.ndarray | None = None
    event_index: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int64))
    model: object = field(default=None, repr=False, compare=False)
    roles: StateRoles | None = field(default=None, repr=False, compare=False)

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
            raise UnknownNameError(f"no state {name!r} in this result") from None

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
            It is evaluated with the run's parameters (the model itself is
            unchanged); it must have the run's states and contact table.

        Returns
        -------
        numpy.ndarray
            Shape (n, n_outputs), SI units (see ``output_units``).
        """
        m = self.model if model is None else model
        if m is None:
            raise InputError(
                "this result holds no output channels and no model to compute them: pass the model, "
                "or save the run with outputs (railsim simulate --outputs)"
            )
        if list(m.state_names) != list(self.state_names):
            raise InputError(f"model {m.name!r} does not have the states of this result")
        if not m.output_names:
            raise InputError(f"model {m.name!r} has no output channels")
        table = getattr(m, "contact_table", None)
        if table is not None and self.attrs.get("contact", table.description) != table.description:
            raise InputError(
                f"the model's contact table ({table.description}) is not the run's ({self.attrs['contact']})"
            )
        run = m.with_params({k: v for k, v in self.params.items() if k in m.params})
        self.y = run.outputs_many(self.t, self.x)
        self.output_names = list(m.output_names)
        self.output_units = list(m.output_units)
        self.output_descriptions = list(m.output_descriptions)
        self.output_info = [dict(o) for o in getattr(m, "output_info", [])]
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
            raise InputError(f"precision must be float64 or float32, got {precision!r}")
        dtype = np.dtype(precision)
        units = self.state_units if len(self.state_units) == len(self.state_names) else [""] * len(self.state_names)
        coords = {"time": ("time", self.t, {"units": "s"}), "state": ("state", list(self.state_names))}
        roles = self._roles()
        data = {
            name: (("time",), self.x[:, k].astype(dtype), {"units": units[k], "kind": "state", **_role_attrs(roles, k)})
            for k, name in enumerate(self.state_names)
        }
        if outputs:
            if self.y is None:
                self.compute_outputs()
            info = self.output_info if len(self.output_info) == len(self.output_names) else None
            for j, name in enumerate(self.output_names):
                attrs = {"units": self.output_units[j], "long_name": self.output_descriptions[j], "kind": "output"}
                if info is not None:  # what the channel is, as the model says (railsim.model.output_channels)
                    attrs.update({k: str(info[j].get(k, "")) for k in ROLE_FIELDS})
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
            **({"bodies": json.dumps(roles.bodies_metadata())} if roles is not None else {}),
            **{f"param_{k}": float(v) for k, v in self.params.items()},
            **{k: v for k, v in self.attrs.items() if isinstance(v, str | int | float)},
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def _roles(self) -> StateRoles | None:
        """The roles of this result's states (its model's, or those read from its file), None when unknown."""
        try:
            return state_roles(self)
        except TypeError:
            return None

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
                and k not in ("status", "partial", "message", "method", "wall_s", "model_hash", "bodies")
            }
            names = [str(s) for s in ds["state"].values]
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
                state_units=[str(ds[n].attrs.get("units", "")) for n in names],
                output_names=[str(n) for n in out_names],
                output_units=[str(ds[n].attrs.get("units", "")) for n in out_names],
                output_descriptions=[str(ds[n].attrs.get("long_name", "")) for n in out_names],
                output_info=[_stored_output_info(ds[n], str(n)) for n in out_names]
                if all("quantity" in ds[n].attrs for n in out_names)
                else [],
                y=np.column_stack([ds[n].values.astype(float) for n in out_names]) if out_names else None,
                attrs=extra,
                roles=_stored_roles(ds, names, attrs),
            )


def _role_attrs(roles: StateRoles | None, k: int) -> dict:
    """The role of state ``k`` as attributes of its variable (empty when the roles are unknown)."""
    if roles is None:
        return {}
    info = roles.info[k]
    return {"state_kind": info["kind"], "body": info["body"], "dof": info["dof"], "spin": int(bool(info["spin"]))}


def _stored_roles(ds, names: list[str], attrs: dict) -> StateRoles | None:
    """The state roles a file stores (see :meth:`SimulationResult.to_xarray`), None for a file without them."""
    if "bodies" not in attrs or not all("state_kind" in ds[n].attrs for n in names):
        return None
    info = [
        {
            "name": n,
            "kind": str(ds[n].attrs["state_kind"]),
            "body": str(ds[n].attrs.get("body", "")),
            "dof": str(ds[n].attrs.get("dof", "")),
            "unit": str(ds[n].attrs.get("units", "")),
            "spin": bool(int(ds[n].attrs.get("spin", 0))),
        }
        for n in names
    ]
    return StateRoles.declared(info, json.loads(str(attrs["bodies"])))


def _stored_output_info(variable, name: str) -> dict:
    """The ``output_info`` entry of an output channel read from a file."""
    a = variable.attrs
    return {
        "name": name,
        "unit": str(a.get("units", "")),
        "description": str(a.get("long_name", "")),
        **{k: str(a.get(k, "")) for k in ROLE_FIELDS},
    }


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
