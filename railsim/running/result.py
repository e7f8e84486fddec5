"""The result of a time integration: a trajectory you can analyse, keep and reload.

In: what an integrator computed (output times, states, how the run ended,
located events) with the model's names, units and output channels, or a
NetCDF file written earlier.
Out: :class:`SimulationResult` — states by name, derived measures
(amplitude, dominant frequency, stroboscopic samples, Poincaré points),
the model's output channels (element forces, Q, Y, Y/Q, ...), the track
table the run was on, and conversion to an xarray Dataset / NetCDF file and
back.

Files: :meth:`SimulationResult.save` stores a checksum (:data:`CHECKSUM_ATTR`,
``sha256:<hex>`` over every variable's values, dimensions and attributes and
the file's attributes, see :func:`checksum`) and writes atomically;
:meth:`SimulationResult.load` raises :class:`~railsim.errors.ResultFileError`,
naming the file, for a missing, truncated or corrupted file, one that is not
a railsim result, and one whose content no longer matches its checksum
(changed after it was written).  A railsim result without a checksum
(written before railsim stored one) still loads, with a
:class:`ResultFileWarning`: its data cannot be verified.

The layout (:meth:`SimulationResult.to_xarray`; issue 25): every time series
is a variable over ``time`` only (``to_dataframe()`` gives one row per output
time): the states, in state order (file attribute ``state_names``), with
``units``, ``long_name`` and their roles, and the output channels; each
parameter is a 0-d variable of its name with ``units``, ``long_name`` and
``source`` (``kind = "parameter"``; the speed ``V`` [m/s] with ``speed_kmh``);
the file attribute ``title`` gives speed, aerodynamics, contact and track in
one line.  Files written before (the states as a coordinate ``state``, the
parameters as attributes ``param_<name>``) still load.
:mod:`railsim.running.export` writes the time series as CSV.

A run on a stored track keeps the root of the file on the one dimension
``time``, so that ``to_dataframe()`` is one row per time step for every run:

- the track under the car body's centre as time series named by channel
  (DESIGN §4): ``track_distance`` [m], ``alignment`` [m], ``level`` [m],
  ``cross_level`` [rad], ``curvature`` [1/m] and ``cant`` [rad]
  (``kind = "track"``, model axes: :mod:`railsim.model.track_input`);
- the track table itself, exactly, as the 0-d variable ``track_table`` whose
  attributes hold its grid (``grid_start_m``, ``spacing_m``) and each channel
  (``table_<channel>``, an array attribute, with ``units_<channel>``), so
  that the output channels of a loaded run can be computed again
  (:meth:`SimulationResult.compute_outputs`);
- located events likewise as the 0-d variable ``events`` (``event_t``,
  ``event_index``, ``event_x`` flattened row by row).

Files written before (the table over a dimension ``track_distance``, the
events over ``event`` and ``state``) still load.

:func:`railsim.running.simulate.simulate` makes these; the name is also importable
from :mod:`railsim.simulate`.
"""

from __future__ import annotations

import gc
import hashlib
import json
import os
import stat
import sys
import warnings
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from railsim.errors import InputError, ResultFileError, UnknownNameError
from railsim.model.output_channels import ROLE_FIELDS
from railsim.model.state_roles import StateRoles, state_roles
from railsim.model.track_input import IRREGULARITY_CHANNELS, TABLE_CHANNELS, TrackTable
from railsim.units import kmh

#: The file attribute holding the checksum of a result file (``sha256:<hex>``, see :func:`checksum`).
CHECKSUM_ATTR = "railsim_checksum"

#: The file attributes every railsim result has (a NetCDF file without them is not one).
REQUIRED_ATTRS = ("status", "message", "method", "wall_s", "model_hash")

#: The coordinate of a stored track table: the track distance of its grid points [m].
TRACK_COORD = "track_distance"
#: The 0-d variable whose attributes hold the track table (grid and channels), and the prefix of a channel's.
TRACK_TABLE_VAR = "track_table"
TABLE_ATTR_PREFIX = "table_"
#: The 0-d variable whose attributes hold the located events.
EVENTS_VAR = "events"
#: What each stored track channel is (its variable's ``units`` and ``long_name``; model axes x forward, y right,
#: z down, see :mod:`railsim.model.track_input`).
TRACK_VARIABLES = {
    "alignment": ("m", "track alignment: lateral displacement of the track centre line, + to the right (model axes)"),
    "level": ("m", "track level: vertical displacement of the track, + downward (model axes)"),
    "cross_level": ("rad", "track cross-level: the track's roll angle, + when the right rail is lower (model axes)"),
    "curvature": ("1/m", "designed track curvature, + for a curve to the right"),
    "cant": ("rad", "designed track cant (superelevation) as roll angle, + when the right rail is lower"),
}

#: The description of the ideal track (``attrs["track"]`` of a run on it; such a run stores no table).
IDEAL_TRACK = TrackTable.ideal().description

#: The parameter that is the vehicle's speed [m/s] (DESIGN §4).
SPEED_PARAM = "V"
#: The file attribute listing the states in state order (names separated by single spaces).
STATE_NAMES_ATTR = "state_names"
#: File attributes made from the rest when a result is saved, not carried into ``attrs`` when it is loaded.
DERIVED_ATTRS = ("title", "status", "partial", "message", "method", "wall_s", "model_hash", "bodies", STATE_NAMES_ATTR)
#: The prefix of the parameter attributes of files written before railsim stored parameters as variables.
OLD_PARAM_PREFIX = "param_"

#: The first bytes of an HDF5 (NetCDF-4) file and of a NetCDF-3 file.
HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
NETCDF3_MAGIC = b"CDF"


class ResultFileWarning(UserWarning):
    """A result file that loads but cannot be verified (written before railsim stored a checksum)."""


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
        step), ``wheel-lift`` (a wheel's normal force became non-positive:
        the wheel left the rail, where the model's quasi-static normal
        forces no longer hold; the last row is the first such row),
        ``step-size``, ``max-steps``, ``event``, or ``interrupted`` (SIGINT;
        the result is partial).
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
    track : TrackTable or None
        The track irregularities the run was on (:mod:`railsim.model.track_input`),
        stored in the file and read back from it; None on the ideal track
        and for files written before railsim stored the table.
    state_descriptions : list of str
        What each state is (``lateral displacement of wheelset 1``), as read
        from a file; empty: described from the model or the roles when saved
        (:meth:`describe_states`).
    param_info : dict of str to dict
        Per parameter its ``unit``, ``description`` and ``source``, as read
        from a file; empty: taken from the model when saved (files written
        before railsim stored them hold the values only).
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
    track: TrackTable | None = field(default=None, repr=False, compare=False)
    state_descriptions: list[str] = field(default_factory=list)
    param_info: dict[str, dict] = field(default_factory=dict, repr=False, compare=False)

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

        sel = self.window(window) & self.grid_rows()
        return dominant_frequency(self.t[sel], self.dof(name)[sel])

    def grid_rows(self) -> np.ndarray:
        """Mask of the rows on the uniform output grid: all but a last row off it.

        An adaptive run that stopped early (or ended off the grid) has its
        final state as a last row at the time it stopped; spectra need the
        uniform rows only.
        """
        rows = np.ones(self.t.size, dtype=bool)
        if self.t.size >= 3:
            step = self.t[-2] - self.t[-3]
            if abs((self.t[-1] - self.t[-2]) - step) > 1e-6 * abs(step):
                rows[-1] = False
        return rows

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
            It is evaluated with the run's parameters and, when the result
            holds its track table (``track``), on that track (the model
            itself is unchanged); it must have the run's states and contact
            table.

        Returns
        -------
        numpy.ndarray
            Shape (n, n_outputs), SI units (see ``output_units``).

        Raises
        ------
        InputError
            No model; a model with other states, without output channels or
            with another contact table; or a run on a track this result does
            not hold (a file written before railsim stored the track table)
            and the model is not on it.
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
        m = self._on_the_run_track(m)
        wind = getattr(m, "wind", None)
        own = "none" if wind is None or wind.is_none else wind.description
        if self.attrs.get("wind", "none") != own:
            raise InputError(
                f"the run ran in a time-dependent wind ({self.attrs.get('wind', 'none')}) that the model "
                f"({own}) does not have and this result does not store: save the run with its output channels "
                "(railsim simulate --outputs)"
            )
        run = m.with_params({k: v for k, v in self.params.items() if k in m.params})
        self.y = run.outputs_many(self.t, self.x)
        self.output_names = list(m.output_names)
        self.output_units = list(m.output_units)
        self.output_descriptions = list(m.output_descriptions)
        self.output_info = [dict(o) for o in getattr(m, "output_info", [])]
        return self.y

    def _on_the_run_track(self, m):
        """``m`` on the track of the run: itself, or a copy on the stored table (or on the ideal track).

        Raises InputError for a run on a track this result does not hold (a file written before the table was
        stored) when ``m`` is on another one.
        """
        track = getattr(m, "track", None)
        if track is None:
            return m
        if self.track is not None:
            same = track.description == self.track.description and _same_table(track, self.track)
            return m if same else m.with_track(self.track)
        run_track = self.attrs.get("track", track.description)
        if run_track == IDEAL_TRACK and not track.is_ideal:
            return m.with_track(None)
        if run_track != track.description:
            raise InputError(
                f"the model's track ({track.description}) is not the run's ({run_track}) and this result does not "
                "hold the track table (written before railsim stored it): run again, or save the run with its "
                "output channels (railsim simulate --outputs)"
            )
        return m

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
    def describe_states(self) -> list[str]:
        """What each state is, in state order, e.g. ``lateral displacement of wheelset 1`` (its ``long_name``).

        The descriptions read from a file when there are some; otherwise made
        from the roles the model declares (kind, body, DOF; the body's label
        from the model's metadata), ``state <name>`` for a state without a
        declared role (:func:`modelgen.build_ode`).
        """
        if len(self.state_descriptions) == len(self.state_names):
            return list(self.state_descriptions)
        roles = self._roles()
        meta = getattr(self.model, "metadata", None)
        bodies = meta.get("bodies", ()) if isinstance(meta, dict) else ()
        labels = {str(b.get("name")): str(b.get("label") or "") for b in bodies if isinstance(b, dict)}
        if roles is None:
            return [f"state {n}" for n in self.state_names]
        return [_state_description(info, labels, roles.body_kinds) for info in roles.info]

    def parameter_table(self) -> list[dict]:
        """The parameters of the run: per parameter ``name``, ``value`` [SI], ``unit``, ``description``, ``source``.

        Units, descriptions and sources are the file's (:attr:`param_info`)
        or the model's (``model.parameter_info``); "" where neither says.
        The speed ``V`` [m/s] is described with its value in km/h (the
        spec's description names the default speed).
        """
        known = self.param_info or getattr(self.model, "parameter_info", None) or {}
        rows = []
        for name, value in self.params.items():
            info = known.get(name, {}) if isinstance(known, dict) else {}
            row = {
                "name": str(name),
                "value": float(value),
                "unit": str(info.get("unit", "")),
                "description": str(info.get("description", "")),
                "source": str(info.get("source", "")),
            }
            if name == SPEED_PARAM and row["unit"] in ("m/s", ""):
                row["unit"] = "m/s"
                row["description"] = f"vehicle speed, {_kmh(row['value'])} km/h"
            rows.append(row)
        return rows

    def to_xarray(self, *, outputs: bool = False, precision: str = "float64"):
        """An :class:`xarray.Dataset` of the run (the layout of a result file).

        Parameters
        ----------
        outputs : bool
            Also store the output channels (computed now when needed).
        precision : {"float64", "float32"}
            Storage type of the states and outputs (time, parameters and the track table stay float64).

        Returns
        -------
        xarray.Dataset
            Tidy: every time series is a variable over ``time`` [s] only, so
            that ``to_dataframe()`` gives one row per output time.

            - one variable per state (in state order, also listed in the file
              attribute ``state_names``) with ``units`` (SI), ``long_name``
              (:meth:`describe_states`), ``kind = "state"`` and its role
              (``state_kind``, ``body``, ``dof``, ``spin``);
            - with ``outputs``, one variable per output channel with
              ``units``, ``long_name``, ``kind = "output"`` and what it is
              (``quantity``, ``body``, ``side``, ``element``);
            - one 0-d float64 variable per parameter, named by it, with
              ``units``, ``long_name``, ``source`` and ``kind = "parameter"``
              (the speed ``V`` [m/s] with ``speed_kmh``); ``to_dataframe()``
              shows them as constant columns;
            - file attributes: ``status``, ``message``, ``method``,
              ``wall_s``, ``model_hash``, ``title`` (speed, aerodynamics,
              contact and track in one line), ``aero``, ``contact``,
              ``track``, versions.

            No other dimension: on a stored track the track under the car
            body's centre as time series ``track_distance``, ``alignment``,
            ``level``, ``cross_level``, ``curvature``, ``cant``
            (``kind = "track"``) and the table itself in the attributes of
            the 0-d variable ``track_table``; located events in those of the
            0-d variable ``events`` (module docstring).

        Raises
        ------
        InputError
            A precision other than float64/float32; two of the states,
            outputs, parameters and track channels with one name; a state
            name with white space (the names are listed in one attribute).
        """
        import xarray as xr

        if precision not in ("float64", "float32"):
            raise InputError(f"precision must be float64 or float32, got {precision!r}")
        dtype = np.dtype(precision)
        units = self.state_units if len(self.state_units) == len(self.state_names) else [""] * len(self.state_names)
        bad = [n for n in self.state_names if not n or n != "".join(n.split())]
        if bad:
            raise InputError(f"state name {bad[0]!r}: a state name cannot be empty or hold white space")
        coords = {"time": ("time", self.t, {"units": "s", "long_name": "time", "kind": "time"})}
        roles = self._roles()
        descriptions = self.describe_states()
        data = {
            name: (
                ("time",),
                self.x[:, k].astype(dtype),
                {"units": units[k], "long_name": descriptions[k], "kind": "state", **_role_attrs(roles, k)},
            )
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
                _refuse_clash(data, name, "an output")
                data[name] = (("time",), self.y[:, j].astype(dtype), attrs)
        if self.track is not None:
            clash = [c for c in (*TABLE_CHANNELS, TRACK_COORD, TRACK_TABLE_VAR) if c in data]
            if clash:
                raise InputError(f"the result has a state or output named {clash[0]!r}, the name of a track channel")
            speed = self.params.get(SPEED_PARAM)
            data.update(_track_variables(self.track, self.t, None if speed is None else float(speed), dtype))
        if self.event_t.size:
            _refuse_clash(data, EVENTS_VAR, "the events")
            data[EVENTS_VAR] = _events_variable(self.event_t, self.event_x, self.event_index)
        for row in self.parameter_table():
            _refuse_clash({**data, **coords}, row["name"], "a parameter")
            attrs = {"units": row["unit"], "long_name": row["description"], "source": row["source"]}
            if row["name"] == SPEED_PARAM and row["unit"] == "m/s":
                attrs["speed_kmh"] = kmh(row["value"])
            data[row["name"]] = ((), np.float64(row["value"]), {**attrs, "kind": "parameter"})
        attrs = {
            "title": self.title(),
            "status": self.status,
            "partial": int(self.partial),
            "message": self.message,
            "method": self.method,
            "wall_s": self.wall_s,
            "model_hash": self.model_hash,
            "state_names": " ".join(self.state_names),
            **({"bodies": json.dumps(roles.bodies_metadata())} if roles is not None else {}),
            **{k: v for k, v in self.attrs.items() if isinstance(v, str | int | float) and k not in DERIVED_ATTRS},
        }
        return xr.Dataset(data, coords=coords, attrs=attrs)

    def title(self) -> str:
        """The run in one line: speed, aerodynamics, contact, track and how it ended (the file's ``title``)."""
        parts = []
        if SPEED_PARAM in self.params:
            v = float(self.params[SPEED_PARAM])
            parts.append(f"{_kmh(v)} km/h (V = {v:.6g} m/s)")
        for key, label in (("aero", "aero"), ("contact", "contact"), ("track", "track")):
            if key in self.attrs:
                parts.append(f"{label} {self.attrs[key]}")
        parts.append(f"{self.method}, status {self.status}")
        return "railsim run: " + ", ".join(parts)

    def _roles(self) -> StateRoles | None:
        """The roles of this result's states (its model's, or those read from its file), None when unknown."""
        try:
            return state_roles(self)
        except TypeError:
            return None

    def save(
        self, path: str | Path, *, outputs: bool = False, precision: str = "float64", compress: bool = False
    ) -> Path:
        """Write the result to NetCDF with its checksum (made in memory, written to a temporary file, renamed).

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

        Returns
        -------
        Path
            ``path``.

        Raises
        ------
        OSError
            The file could not be written (e.g. a full disk): the message
            names ``path``; nothing is left behind (no temporary file, no
            directory created for it).
        """
        from railsim.atomic import atomic_write

        data = self.to_xarray(outputs=outputs, precision=precision)
        data.attrs[CHECKSUM_ATTR] = checksum(data)
        if compress:
            encoding = {n: {"zlib": True, "complevel": 4} for n in data.data_vars if data[n].dtype.kind == "f"}
            payload = data.to_netcdf(engine="h5netcdf", encoding=encoding)
        else:
            payload = data.to_netcdf(engine="scipy")
        # The file is made in memory and written by Python: HDF5 writing straight to a full disk fails at every
        # later call (close included), prints pages of tracebacks and crashes the interpreter at exit.
        return atomic_write(path, bytes(payload))

    @classmethod
    def load(cls, path: str | os.PathLike) -> SimulationResult:
        """Read a result written by :meth:`save`, verifying its checksum.

        Parameters
        ----------
        path : path
            A ``.nc`` file written by :meth:`save` (NetCDF-3 or, compressed, NetCDF-4).

        Returns
        -------
        SimulationResult
            The run as it was saved (``model`` is None).

        Raises
        ------
        ResultFileError
            The file is missing or unreadable, truncated or corrupted, not a
            railsim result, or changed after it was written (its content does
            not match its checksum); the message names the file.

        Warns
        -----
        ResultFileWarning
            A railsim result without a checksum (written before railsim
            stored one) is loaded, but its data cannot be verified.
        """
        shown = os.fspath(path)
        ds = _read_dataset(shown)
        missing = [k for k in REQUIRED_ATTRS if k not in ds.attrs]
        if len(missing) == len(REQUIRED_ATTRS):
            raise ResultFileError(
                f"{shown}: not a railsim result (a NetCDF file without the attributes {', '.join(missing)}): "
                "give a file written by railsim simulate --out"
            )
        names_known = STATE_NAMES_ATTR in ds.attrs or "state" in ds.variables  # new layout, or before issue 25
        if missing or not names_known or "time" not in ds.variables:
            what = f"the attribute {', '.join(missing)}" if missing else "the state names or the time variable"
            raise ResultFileError(f"{shown}: a railsim result without {what}: damaged; compute the run again")
        stored = ds.attrs.get(CHECKSUM_ATTR)
        if stored is None:
            warnings.warn(
                f"{shown}: no checksum (written before railsim stored one): its data cannot be verified; "
                "save it again to add one",
                ResultFileWarning,
                stacklevel=2,
            )
        elif str(stored) != checksum(ds):
            raise ResultFileError(
                f"{shown}: the content does not match the checksum stored when the file was written: the file was "
                "changed or damaged after it was written; compute the run again"
            )
        try:
            return cls._from_dataset(ds)
        except (ValueError, TypeError, KeyError, IndexError, AttributeError) as exc:
            raise ResultFileError(f"{shown}: not a consistent railsim result ({_printable(str(exc))})") from None

    @classmethod
    def _from_dataset(cls, ds) -> SimulationResult:
        """The result stored in a loaded Dataset (its structure checked here; ValueError when it is wrong).

        Reads the layout of :meth:`to_xarray` and the one before it (files
        written before issue 25: the state names as a coordinate ``state``,
        the parameters as file attributes ``param_<name>`` without units).
        """
        attrs = dict(ds.attrs)
        if ds["time"].dims != ("time",):
            raise ValueError("time must be a one-dimensional coordinate")
        param_vars = [str(n) for n in ds.data_vars if ds[n].attrs.get("kind") == "parameter"]
        old_params = {k: v for k, v in attrs.items() if k.startswith(OLD_PARAM_PREFIX)}
        if STATE_NAMES_ATTR in attrs:
            names = str(attrs[STATE_NAMES_ATTR]).split()
        else:  # written before issue 25
            if ds["state"].dims != ("state",):
                raise ValueError("state must be a one-dimensional coordinate")
            names = [str(s) for s in ds["state"].values]
        for n in param_vars:
            if ds[n].dims != () or ds[n].dtype.kind != "f":
                raise ValueError(f"parameter {n} is not a floating-point scalar")
        params = {n: float(ds[n].values) for n in param_vars}
        params.update({k[len(OLD_PARAM_PREFIX) :]: float(v) for k, v in old_params.items() if not param_vars})
        param_info = {
            n: {
                k: str(ds[n].attrs.get(a, ""))
                for k, a in (("unit", "units"), ("description", "long_name"), ("source", "source"))
            }
            for n in param_vars
        }
        extra = {k: v for k, v in attrs.items() if k not in old_params and k not in (*DERIVED_ATTRS, CHECKSUM_ATTR)}
        out_names = [n for n in ds.data_vars if ds[n].attrs.get("kind") == "output"]
        for n in [*names, *out_names]:
            if n not in ds.data_vars or ds[n].dims != ("time",) or ds[n].dtype.kind != "f":
                raise ValueError(f"{n} is not a floating-point variable over time")
            if ds[n].attrs.get("kind") == "track":
                raise ValueError(f"{n} is a track channel, not a state")
        if not names:
            raise ValueError("no states")
        if len(set(names)) != len(names):
            raise ValueError("a state is listed twice")
        x = np.column_stack([ds[n].values.astype(float) for n in names])
        event_t, event_x, event_index = _stored_events(ds, len(names))
        if event_x.shape != (event_t.size, len(names)):
            raise ValueError(f"event_x has shape {event_x.shape}, not ({event_t.size}, {len(names)})")
        return cls(
            t=ds["time"].values.astype(float),
            x=x,
            state_names=names,
            status=str(attrs["status"]),
            message=str(attrs["message"]),
            params=params,
            method=str(attrs["method"]),
            wall_s=float(attrs["wall_s"]),
            model_hash=str(attrs["model_hash"]),
            event_t=event_t,
            event_x=event_x,
            event_index=event_index,
            state_units=[str(ds[n].attrs.get("units", "")) for n in names],
            state_descriptions=[str(ds[n].attrs["long_name"]) for n in names]
            if all("long_name" in ds[n].attrs for n in names)
            else [],
            param_info=param_info,
            output_names=[str(n) for n in out_names],
            output_units=[str(ds[n].attrs.get("units", "")) for n in out_names],
            output_descriptions=[str(ds[n].attrs.get("long_name", "")) for n in out_names],
            output_info=[_stored_output_info(ds[n], str(n)) for n in out_names]
            if all("quantity" in ds[n].attrs for n in out_names)
            else [],
            y=np.column_stack([ds[n].values.astype(float) for n in out_names]) if out_names else None,
            attrs=extra,
            roles=_stored_roles(ds, names, attrs),
            track=_stored_track(ds, attrs),
        )


def checksum(ds) -> str:
    """The checksum of a result Dataset: ``sha256:<hex>``, as stored in :data:`CHECKSUM_ATTR`.

    Over, in a fixed order: the file's attributes (but the checksum itself),
    then each variable by name — its name, dimensions, shape, attributes
    (those not starting with ``_``) and values.  Values are hashed in a form
    the NetCDF round trip keeps (floats as little-endian float64 with one NaN,
    integers as int64, strings as UTF-8), so that the Dataset written and the
    one read back give the same checksum whatever the format (NetCDF-3,
    NetCDF-4, float32).

    Parameters
    ----------
    ds : xarray.Dataset
        A result, as :meth:`SimulationResult.to_xarray` makes it or as read from a file.

    Returns
    -------
    str
    """
    h = hashlib.sha256()

    def put(obj) -> None:
        h.update(json.dumps(obj, sort_keys=True, ensure_ascii=False).encode("utf-8", "surrogatepass") + b"\n")

    put({str(k): _attr_value(v) for k, v in ds.attrs.items() if k != CHECKSUM_ATTR})
    for name in sorted(str(n) for n in ds.variables):
        var = ds.variables[name]
        values = np.asarray(var.values)
        attrs = {str(k): _attr_value(v) for k, v in var.attrs.items() if not str(k).startswith("_")}
        put([name, [str(d) for d in var.dims], list(values.shape), attrs])
        h.update(_value_bytes(values))
    return "sha256:" + h.hexdigest()


def _attr_value(value):
    """An attribute value in the form the NetCDF round trip keeps (a 1-element array is its element)."""
    if isinstance(value, bytes):
        return value.decode("utf-8", "replace")
    if isinstance(value, str):
        return str(value)
    a = np.asarray(value)
    if a.size != 1:
        return [_attr_value(v) for v in a.ravel().tolist()]
    v = a.ravel()[0]
    if a.dtype.kind in "biu":
        return int(v)
    if a.dtype.kind == "f":
        return float(v)
    return _attr_value(v) if isinstance(v, bytes | str) else str(v)


def _value_bytes(values: np.ndarray) -> bytes:
    """The values of a variable as bytes that the NetCDF round trip keeps (see :func:`checksum`)."""
    kind = values.dtype.kind
    if kind == "f":
        a = np.ascontiguousarray(values, dtype="<f8")
        return np.where(np.isnan(a), np.nan, a).astype("<f8").tobytes()
    if kind in "biu":
        return np.ascontiguousarray(values, dtype="<i8").tobytes()
    if kind in "USO":
        text = [v.decode("utf-8", "replace") if isinstance(v, bytes) else str(v) for v in values.ravel().tolist()]
        return json.dumps(text, ensure_ascii=False).encode("utf-8", "surrogatepass")
    return np.ascontiguousarray(values).tobytes()


def _read_dataset(shown: str):
    """The Dataset in a result file, loaded into memory; ResultFileError (naming the file) when it cannot be read."""
    import xarray as xr

    try:
        fd = os.open(shown, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))  # a FIFO must not block the open
    except OSError as exc:
        raise ResultFileError(f"{shown}: cannot read ({exc.strerror or exc})") from None
    if not stat.S_ISREG(os.fstat(fd).st_mode):
        os.close(fd)
        raise ResultFileError(f"{shown}: not a regular file: give a result file written by railsim simulate --out")
    with os.fdopen(fd, "rb") as f:
        magic = f.read(8)
    if not magic.startswith(NETCDF3_MAGIC) and magic != HDF5_MAGIC:
        what = "an empty file" if not magic else "not a NetCDF file"
        raise ResultFileError(f"{shown}: {what}: give a result file written by railsim simulate --out")
    engine = "h5netcdf" if magic == HDF5_MAGIC else "scipy"
    # NetCDF-3 is read, not memory-mapped: a mapped file cut short by another process would crash the reader
    # (SIGBUS), and closing a damaged mapped file warns on stderr
    options = {"mmap": False} if engine == "scipy" else {}
    try:
        with xr.open_dataset(shown, engine=engine, **options) as ds:
            return ds.load()
    except Exception as exc:  # noqa: BLE001 - a damaged file makes the readers fail in any way (IndexError, ...)
        detail = _printable(f"{type(exc).__name__}: {exc}")
        failure = exc
    if engine == "h5netcdf":
        with _quiet_hdf5_finalizers():
            del failure  # its traceback holds what h5netcdf made of the file: collected here, quietly
            gc.collect(1)  # young objects only: a full collection costs 0.1 s in a big process
    raise ResultFileError(
        f"{shown}: truncated or corrupted, cannot be read as NetCDF ({detail}): compute the run again"
    )


@contextmanager
def _quiet_hdf5_finalizers() -> Iterator[None]:
    """Collect, without a word, what h5netcdf and h5py leave of a damaged file they failed to open.

    h5netcdf's ``File.__del__`` raises AttributeError on a file whose opening
    failed half-way; Python would print its traceback ("Exception ignored
    in ...") on stderr, beside the one-line error.  Other unraisable
    exceptions are reported as usual.
    """
    previous = sys.unraisablehook

    def hook(unraisable) -> None:
        module = getattr(unraisable.object, "__module__", "") or ""
        if not module.startswith(("h5netcdf", "h5py")):
            previous(unraisable)

    sys.unraisablehook = hook
    try:
        yield
    finally:
        sys.unraisablehook = previous


def _printable(text: str, limit: int = 200) -> str:
    """``text`` on one line, at most ``limit`` characters, without characters stderr cannot print."""
    return " ".join(text.encode("utf-8", "backslashreplace").decode("utf-8").split())[:limit]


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


def track_under_car_body(track: TrackTable, t: np.ndarray, speed: float) -> dict[str, np.ndarray]:
    """The track under the car body's centre at the times ``t`` [s] at ``speed`` [m/s]: ``track_distance``
    (start + V t) [m] and each channel of :data:`TRACK_VARIABLES`, linear between the table's grid points."""
    s = track.start + float(speed) * np.asarray(t, dtype=float)
    grid = track.s0 + track.ds * np.arange(track.n_points)
    out = {TRACK_COORD: s}
    for name in TRACK_VARIABLES:
        out[name] = np.interp(s, grid, np.asarray(track.channels[name], dtype=float))
    return out


def _track_variables(track: TrackTable, t: np.ndarray, speed: float | None, dtype) -> dict:
    """The time series of the track under the car body (when the speed is known) and the 0-d ``track_table``
    holding the table exactly (float64 array attributes)."""
    table_attrs = {
        "kind": "track table",
        "long_name": "the track table the run read: channel c is the attribute table_<c> over the grid"
        " grid_start_m + k spacing_m (k = 0 .. n_points - 1)",
        "grid_start_m": float(track.s0),
        "spacing_m": float(track.ds),
        "n_points": int(track.n_points),
        "channels": " ".join(TRACK_VARIABLES),
    }
    for name, (unit, _desc) in TRACK_VARIABLES.items():
        table_attrs[TABLE_ATTR_PREFIX + name] = np.asarray(track.channels[name], dtype=np.float64)
        table_attrs["units_" + name] = unit
    data: dict = {TRACK_TABLE_VAR: ((), np.int32(track.n_points), table_attrs)}
    if speed is not None:
        series = track_under_car_body(track, t, speed)
        where = "under the car body's centre"
        data[TRACK_COORD] = (
            ("time",),
            series[TRACK_COORD],
            {"units": "m", "long_name": "track distance of the car body's centre, start + V t", "kind": "track"},
        )
        for name, (unit, desc) in TRACK_VARIABLES.items():
            attrs = {"units": unit, "long_name": f"{desc}, {where}", "kind": "track"}
            data[name] = (("time",), series[name].astype(dtype), attrs)
    return data


def _events_variable(event_t: np.ndarray, event_x: np.ndarray, event_index: np.ndarray) -> tuple:
    """The 0-d ``events`` variable: the located events' times, indices and states as array attributes."""
    attrs = {
        "kind": "events",
        "long_name": "the located events: event_t [s], event_index (into the run's events) and event_x, the"
        " states at each event row by row (state_names order)",
        "n_events": int(event_t.size),
        "event_t": np.asarray(event_t, dtype=np.float64),
        "event_x": np.asarray(event_x, dtype=np.float64).ravel(),
    }
    if event_index.size == event_t.size:
        attrs["event_index"] = np.asarray(event_index, dtype=np.int32)
    return ((), np.int32(event_t.size), attrs)


def _stored_events(ds, n_states: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(event_t, event_x, event_index) a file stores: the ``events`` variable, or the layout before it."""
    if EVENTS_VAR in ds.variables and ds[EVENTS_VAR].attrs.get("kind") == "events":
        a = ds[EVENTS_VAR].attrs
        n = int(a["n_events"])
        event_t = np.atleast_1d(np.asarray(a["event_t"], dtype=float))
        event_x = np.atleast_1d(np.asarray(a["event_x"], dtype=float))
        if event_t.size != n or event_x.size != n * n_states:
            raise ValueError(f"events: {event_t.size} times and {event_x.size} state values for {n} events")
        index = np.atleast_1d(np.asarray(a.get("event_index", np.zeros(0)), dtype=np.int64))
        return event_t, event_x.reshape(n, n_states), index
    if "event_t" not in ds:
        return np.zeros(0), np.zeros((0, n_states)), np.zeros(0, dtype=np.int64)
    event_t = ds["event_t"].values.astype(float)
    event_x = ds["event_x"].values.astype(float)
    index = ds["event_index"].values.astype(np.int64) if "event_index" in ds else np.zeros(0, dtype=np.int64)
    return event_t, event_x, index


def _stored_track(ds, attrs: dict) -> TrackTable | None:
    """The track table a file stores (see :meth:`SimulationResult.to_xarray`), None for a file without one."""
    description = str(attrs.get("track", "track table of the result file"))
    start = float(attrs.get("track_start_m", 0.0))
    if TRACK_TABLE_VAR in ds.variables:
        a = ds[TRACK_TABLE_VAR].attrs
        if a.get("kind") != "track table":
            raise ValueError(f"{TRACK_TABLE_VAR} is not a track table")
        missing = [c for c in IRREGULARITY_CHANNELS if TABLE_ATTR_PREFIX + c not in a]
        if missing or "grid_start_m" not in a or "spacing_m" not in a:
            raise ValueError(f"a track table without {', '.join(missing) or 'its grid'}")
        channels = {
            c: np.atleast_1d(np.asarray(a[TABLE_ATTR_PREFIX + c], dtype=float))
            for c in TABLE_CHANNELS
            if TABLE_ATTR_PREFIX + c in a
        }
        if any(v.size != int(a.get("n_points", v.size)) for v in channels.values()):
            raise ValueError("the track table's channels do not have its n_points values")
        try:
            return TrackTable(
                float(a["grid_start_m"]), float(a["spacing_m"]), channels, start=start, description=description
            )
        except InputError as exc:
            raise ValueError(str(exc)) from None
    # the layout before: the table over a dimension track_distance
    stored = [c for c in TABLE_CHANNELS if c in ds.data_vars and ds[c].attrs.get("kind") == "track"]
    if not stored:
        return None
    # files written before the designed geometry was stored hold the irregularities only: straight track
    needed = [c for c in IRREGULARITY_CHANNELS if c not in stored]
    needed += [c for c in (TRACK_COORD,) if c not in ds.variables]
    if needed:
        raise ValueError(f"a track table without {', '.join(needed)}")
    s = ds[TRACK_COORD]
    if s.dims != (TRACK_COORD,) or any(ds[c].dims != (TRACK_COORD,) for c in stored):
        raise ValueError(f"the track channels must be variables over {TRACK_COORD}")
    values = np.asarray(s.values, dtype=float)
    if values.size < 2:
        raise ValueError(f"{TRACK_COORD} has fewer than 2 points")
    s0 = float(s.attrs.get("grid_start_m", values[0]))
    ds_m = float(s.attrs.get("spacing_m", (values[-1] - values[0]) / (values.size - 1)))
    if not np.allclose(values, s0 + ds_m * np.arange(values.size), rtol=0.0, atol=1e-9 * max(abs(ds_m), 1.0)):
        raise ValueError(f"{TRACK_COORD} is not the uniform grid of its grid_start_m and spacing_m")
    channels = {c: np.asarray(ds[c].values, dtype=float) for c in stored}
    try:
        return TrackTable(s0, ds_m, channels, start=start, description=description)
    except InputError as exc:
        raise ValueError(str(exc)) from None


def _same_table(a: TrackTable, b: TrackTable) -> bool:
    """Whether two track tables are the same irregularities at the same place (grid, start and values)."""
    return (a.s0, a.ds, a.start, a.n_points) == (b.s0, b.ds, b.start, b.n_points) and all(
        np.array_equal(a.channels[c], b.channels[c]) for c in TABLE_CHANNELS
    )


def _stored_output_info(variable, name: str) -> dict:
    """The ``output_info`` entry of an output channel read from a file."""
    a = variable.attrs
    return {
        "name": name,
        "unit": str(a.get("units", "")),
        "description": str(a.get("long_name", "")),
        **{k: str(a.get(k, "")) for k in ROLE_FIELDS},
    }


def _refined_extreme(y: np.ndarray) -> float:
    """The maximum of a sampled signal, refined by a parabola through the largest sample and its neighbours."""
    k = int(np.argmax(y))
    if 0 < k < y.size - 1:
        a, b, c = float(y[k - 1]), float(y[k]), float(y[k + 1])
        curv = a - 2.0 * b + c
        if curv < 0.0:
            return b - 0.125 * (c - a) ** 2 / curv
    return float(y[k])


#: What a coordinate of a body is (its DOF) and what its rate is, by the DOF's name (modelgen's coordinates).
DOF_WORDS = {
    "x": ("longitudinal displacement", "longitudinal velocity"),
    "y": ("lateral displacement", "lateral velocity"),
    "z": ("vertical displacement", "vertical velocity"),
    "phi": ("roll angle", "roll rate"),
    "beta": ("pitch angle", "pitch rate"),
    "psi": ("yaw angle", "yaw rate"),
}


def _state_description(info: dict, labels: dict[str, str], body_kinds: dict[str, str]) -> str:
    """The ``long_name`` of a state from its role: ``lateral displacement of wheelset 1``, ``yaw rate of car body``.

    ``labels``: the bodies' labels from the model's metadata (none for a loaded result: then the body's kind and
    name, ``wheelset w1``); a spin DOF is the body's spin (rotation about the axle).
    """
    name, kind, body, dof = info["name"], info["kind"], info.get("body", ""), info.get("dof", "")
    label = labels.get(body) or " ".join(w for w in (body_kinds.get(body, "").replace("_", " "), body) if w)
    if kind in ("position", "velocity") and dof in DOF_WORDS:
        word = DOF_WORDS[dof][kind == "velocity"]
        if info.get("spin"):
            word = {"position": "spin (pitch) angle", "velocity": "spin (pitch) rate"}[kind]
        return f"{word} of {label}" if label else word
    if kind == "internal":
        return f"internal displacement of element {dof}" if dof else f"internal state {name}"
    return f"state {name}"


def _kmh(v: float) -> str:
    """A speed ``v`` [m/s] in km/h as printed in descriptions (6 significant digits: 83.3333 m/s -> ``300``)."""
    return f"{kmh(v):.6g}"


def _refuse_clash(data: dict, name: str, what: str) -> None:
    """InputError when ``name`` (of ``what``, e.g. "a parameter") is already a variable of the Dataset ``data``."""
    if name in data:
        raise InputError(f"the result has {what} named {name!r} and another variable of that name")
