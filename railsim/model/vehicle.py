"""The paper's vehicle as a compiled model with its runtime inputs.

In: the compiled vehicle library (installed beside this module as
``_paper_vehicle.model.so``, or compiled on demand from ``generated/`` when
that was regenerated, or built from a user's spec), the spec's runtime
values, parameter overrides, an aerodynamic mode and a contact table.
Out: :class:`VehicleModel` — a :class:`modelgen.model.CompiledODE` whose
parameters carry units and sources (Appendix B and the documented
defaults) and whose runtime tables (dampers, bump stops, wheel–rail
contact) are installed.
"""

from __future__ import annotations

import copy
import json
from collections.abc import Mapping
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from modelgen.model import CompiledODE
from railsim.contact.contact_set import ContactSet, WheelsetContact, contact_set
from railsim.contact.geometry import Track
from railsim.contact.names import parse_contact
from railsim.contact.tables import ContactTable, conical_table
from railsim.errors import InputError
from railsim.model.output_channels import OUTPUT_FIELDS
from railsim.model.track_input import TRACK_CHANNELS, TrackTable
from railsim.model.wind_input import WIND_CHANNELS, WindTable

if TYPE_CHECKING:
    from modelgen._runtime import Library
    from modelgen.generated import SpecSource

AERO_MODES = {"none": (0.0, 0.0), "steady": (1.0, 0.0), "unsteady": (1.0, 1.0)}
REPO_GENERATED = Path(__file__).resolve().parents[2] / "generated"
VEHICLE_NAME = "paper_vehicle"
#: The shipped vehicle's library, compiled from ``generated/`` when the package is built (see setup.py).
INSTALLED_LIBRARY = Path(__file__).resolve().parents[1] / "_paper_vehicle.model.so"
#: Its SHA-256, written beside it by the build (setup.py) and checked on every load.
INSTALLED_DIGEST = INSTALLED_LIBRARY.with_name(INSTALLED_LIBRARY.name + ".sha256")


class VehicleModel(CompiledODE):
    """A compiled vehicle with units, sources and runtime tables.

    Attributes
    ----------
    metadata : dict
        Spec name, states, parameters (value, unit, description, source),
        tables.
    contact_table : ContactTable
        The wheel–rail contact table in use (the first wheelset's, when they differ).
    contact_tables : dict of str to ContactTable
        The table of each wheelset (wheelset body name -> table).
    contact_description : str
        What the wheels run on (a pair, a table, or a contact set's summary).
    aero : str
        Aerodynamic mode: ``none``, ``steady`` or ``unsteady``.
    """

    def __init__(self, library: Library, values: Mapping) -> None:
        self.metadata: dict = _with_runtime_values(library.metadata, values)
        defaults = {p["name"]: p["value"] for p in self.metadata["parameters"]}
        super().__init__(library, defaults)
        self.parameter_info = {p["name"]: p for p in self.metadata["parameters"]}
        self._install_pwl()
        self._contact: ContactTable | ContactSet | None = None
        self.track: TrackTable = TrackTable.ideal()
        self._install_track(self.track)
        self.wind: WindTable = WindTable.none()
        self._install_wind(self.wind)
        self.aero = "steady" if self.has_aero else "none"

    # -- runtime inputs: each a new model value -------------------------------
    def _contact_by_table(self, contact: ContactTable | ContactSet) -> dict[str, ContactTable]:
        """The table each of the spec's contact tables (by name) is filled with.

        A :class:`ContactTable` serves every wheelset; a :class:`ContactSet` gives each its own, which
        needs a spec with a contact table per wheelset (``table = "contact{i}"``).
        """
        wheelsets = list(self.metadata.get("wheelsets", []))
        names = list(self.metadata.get("contact_tables") or [])
        slots = [t["name"] for t in self.metadata["tables"] if t["kind"] == "contact"]
        if len(names) != len(wheelsets):  # a library from before per-wheelset tables: one shared table
            names = slots[:1] * len(wheelsets)
        if isinstance(contact, ContactSet):
            missing = [w for w in wheelsets if w not in contact.tables]
            if missing:
                raise InputError(f"contact {contact.description}: no contact for wheelset(s) {', '.join(missing)}")
        per_table: dict[str, ContactTable] = {}
        for w, name in zip(wheelsets, names, strict=True):
            table = contact.tables[w] if isinstance(contact, ContactSet) else contact
            if per_table.setdefault(name, table) is not table:
                sharing = [v for v, n in zip(wheelsets, names, strict=True) if n == name]
                raise InputError(
                    f"contact {contact.description}: wheelsets {', '.join(sharing)} share the spec's contact table"
                    f" {name!r}; to give them different contacts, declare a [[table]] of kind 'contact' per wheelset"
                    " (table = \"contact{i}\")"
                )
        return per_table

    def _install_contact(self, contact: ContactTable | ContactSet) -> None:
        """Install the contact tables into this model's compiled object (:meth:`_contact_by_table`); N_0
        follows the first wheelset's table."""
        slots = {t["name"]: t["slot"] for t in self.metadata["tables"] if t["kind"] == "contact"}
        for name, table in self._contact_by_table(contact).items():  # coefficients memoised on the table
            self.core.set_cubic_table(slots[name], float(table.y[0]), table.dy, table.cubic_coefficients())
        self._contact = contact
        if "N_0" in self.params:
            self._set_vector(self._overridden(self.p, {"N_0": self.contact_table.normal_load}))

    @property
    def half_gauge(self) -> float:
        """a_0 [m]: half the distance of the rail contact points (0.75 m for a vehicle without it)."""
        return float(self.params["a_0"]) if "a_0" in self.params else 0.75

    @property
    def contact_tables(self) -> dict[str, ContactTable]:
        """The table of each wheelset (wheelset body name -> table); empty before a contact is installed."""
        c = self._contact
        if c is None:
            return {}
        return {w: c.tables[w] if isinstance(c, ContactSet) else c for w in self.metadata.get("wheelsets", [])}

    @property
    def contact_table(self) -> ContactTable | None:
        """The wheel–rail contact table in use (the first wheelset's, when they differ)."""
        c = self._contact
        return next(iter(self.contact_tables.values()), None) if isinstance(c, ContactSet) else c

    @property
    def contact_description(self) -> str | None:
        """What the wheels run on (a pair, a table, or a contact set's summary)."""
        return None if self._contact is None else self._contact.description

    def with_contact(self, contact: ContactTable | ContactSet) -> VehicleModel:
        """A new vehicle with another contact table, or a table per wheelset (a new compiled object with its
        tables; this one unchanged); N_0 follows the (first) table's load."""
        return self._with_tables(contact, self.track)

    def _with_tables(
        self, contact: ContactTable | None, track: TrackTable, wind: WindTable | None = None
    ) -> VehicleModel:
        """A copy on a new compiled object holding the characteristics, ``track``, ``wind`` (default this
        model's) and ``contact`` (if any)."""
        other = copy.copy(self)
        other.core = self.library.new()
        other._install_pwl()
        other._install_track(track)
        other._install_wind(self.wind if wind is None else wind)
        if contact is not None:
            other._install_contact(contact)
        return other

    @property
    def has_wind_input(self) -> bool:
        """Whether the spec's aerodynamic loads read a wind table (a time-dependent wind)."""
        return any(t["kind"] == "wind" for t in self.metadata["tables"])

    def _install_wind(self, wind: WindTable) -> None:
        for t in self.metadata["tables"]:
            if t["kind"] == "wind":
                if list(self.metadata.get("wind_channels", ())) != list(WIND_CHANNELS):
                    raise InputError(f"model {self.name!r}: its wind table has channels this railsim does not know")
                self.core.set_cubic_table(t["slot"], wind.t0, wind.dt, wind.cubic_coefficients())
        self.wind = wind

    def with_wind(self, wind: WindTable | None) -> VehicleModel:
        """A new vehicle under the time-dependent wind loads ``wind`` (None: none); this one unchanged.

        The table's loads are added to the model's own (Eq. 4); a gust from
        :mod:`railsim.wind.gusts` comes with the steady loads to switch off
        (``k_steady = 0``), which the caller sets.
        """
        wind = WindTable.none() if wind is None else wind
        if not self.has_wind_input and not wind.is_none:
            raise InputError(f"model {self.name!r} has no wind input (no table of kind 'wind')")
        return self._with_tables(self._contact, self.track, wind)

    @property
    def has_track_inputs(self) -> bool:
        """Whether the spec's wheelsets read a track table (run on track irregularities)."""
        return any(t["kind"] == "track" for t in self.metadata["tables"])

    def _install_track(self, track: TrackTable) -> None:
        for t in self.metadata["tables"]:
            if t["kind"] == "track":
                if list(self.metadata.get("track_channels", ())) != list(TRACK_CHANNELS):
                    raise InputError(f"model {self.name!r}: its track table has channels this railsim does not know")
                self.core.set_cubic_table(t["slot"], track.s0 - track.start, track.ds, track.cubic_coefficients())
        self.track = track

    def wheelset_positions(self) -> dict[str, float]:
        """Longitudinal position x_i of every wheelset on a track table ahead of the car body's centre [m].

        Wheelset i is at s = V t + x_i on the track (from the spec's geometry; the outputs ``s_i`` at t = 0).
        """
        rows = [(i["name"], i["body"]) for i in self.output_info if i.get("quantity") == "track position"]
        if not rows:
            return {}
        values = self.outputs(0.0, np.zeros(self.n_states))  # s_i = V t + x_i at t = 0
        return {body: float(values[name]) for name, body in rows}

    @property
    def has_curve_inputs(self) -> bool:
        """Whether the spec's bodies follow a designed curve (a ``[curve]`` block)."""
        return bool(self.metadata.get("curve"))

    def with_track(self, track, *, start: float | None = None, curve=None) -> VehicleModel:
        """A new vehicle running on ``track`` (None: the ideal track), on a designed ``curve``; this one unchanged.

        Parameters
        ----------
        track : TrackTable, railsim.track.TrackIrregularity or None
            The irregularities: a runtime table, a record (converted with
            :meth:`TrackTable.from_irregularity`, b = ``a_0``), or None.
        start : float, optional
            For a record: the track distance of the car body's centre at t = 0
            [m]; by default the rearmost wheelset starts at the record's start.
            Without a record (a curve alone) the car body's centre starts at s = 0.
        curve : railsim.track.design.TrackDesign, optional
            The designed geometry (straight, transition and circular sections from s = 0 of the track
            distance; :mod:`railsim.track.design`).

        The analyses that need an autonomous system (equilibrium, eigenvalues,
        continuation) use :meth:`on_ideal_track`.
        """
        b = self.half_gauge
        if track is not None and not isinstance(track, TrackTable):
            if start is None:
                rear = min(self.wheelset_positions().values(), default=0.0)
                start = float(track.s[0]) - rear
            track = TrackTable.from_irregularity(track, half_gauge=b, start=start)
        track = TrackTable.ideal() if track is None else track
        if curve is not None:
            track = track.with_geometry(curve, half_gauge=b)
        if not self.has_curve_inputs and not track.is_straight:
            raise InputError(f"model {self.name!r} does not follow curves (its spec has no [curve] block)")
        if not self.has_track_inputs and not track.is_ideal:
            raise InputError(f"model {self.name!r} has no track inputs (no contact element with a 'track' table)")
        return self._with_tables(self._contact, track)

    def in_steady_curve(self, radius: float, cant: float) -> VehicleModel:
        """This vehicle in a circle of ``radius`` [m] (+ right) with ``cant`` [m] everywhere, no irregularities:
        an autonomous system whose equilibrium is the quasi-static curving state."""
        from railsim.track.design import steady_curve

        return self.with_track(None, curve=steady_curve(radius, cant))

    def cubic_tables(self) -> list[tuple[float, float, np.ndarray]]:
        """The cubic runtime tables as installed, by slot: (first abscissa, spacing, coefficients).

        The contact table (over the lateral displacement) and the track table
        (over the distance, shifted by the track's start), for a reference
        evaluator such as :class:`modelgen.numeric.RuntimeTables`.
        """
        tables = {}
        for t in self.metadata["tables"]:
            if t["kind"] == "contact" and self._contact is not None:
                c = self._contact_by_table(self._contact).get(t["name"], self.contact_table)
                tables[t["slot"]] = (float(c.y[0]), c.dy, c.cubic_coefficients())
            elif t["kind"] == "track":
                k = self.track
                tables[t["slot"]] = (k.s0 - k.start, k.ds, k.cubic_coefficients())
            elif t["kind"] == "wind":
                w = self.wind
                tables[t["slot"]] = (w.t0, w.dt, w.cubic_coefficients())
        return [tables[slot] for slot in sorted(tables)]

    def on_ideal_track(self) -> VehicleModel:
        """This vehicle without track inputs that depend on time (itself when it has none): an autonomous system.

        The ideal straight track, except that a steady curve (constant curvature and cant, no
        irregularities: :meth:`in_steady_curve`) is kept: equilibrium, eigenvalues and continuation are
        then those in the curve.
        """
        return self if self.track.is_ideal or self.track.is_steady else self.with_track(None)

    def _install_pwl(self) -> None:
        for t in self.metadata["tables"]:
            if t["kind"] == "pwl":
                self.core.set_pwl_table(t["slot"], np.array(t["x"]), np.array(t["y"]))

    @property
    def has_aero(self) -> bool:
        """Whether the spec has the aerodynamic switches ``k_steady`` and ``k_unsteady`` (the paper's vehicle)."""
        return "k_steady" in self.params and "k_unsteady" in self.params

    def with_aero(self, mode: str) -> VehicleModel:
        """A new vehicle with the aerodynamic loads ``none``, ``steady`` or ``unsteady`` (this one unchanged).

        A vehicle whose spec has no aerodynamic loads (no ``k_steady`` and
        ``k_unsteady``) accepts ``none`` only.
        """
        if mode not in AERO_MODES:
            raise InputError(f"unknown aerodynamic mode {mode!r} (use none, steady or unsteady)")
        if not self.has_aero:
            if mode != "none":
                raise InputError(
                    f"model {self.name!r} has no aerodynamic loads (no parameters k_steady, k_unsteady): use aero none"
                )
            other = copy.copy(self)
        else:
            k_steady, k_unsteady = AERO_MODES[mode]
            other = self.with_params(k_steady=k_steady, k_unsteady=k_unsteady)
        other.aero = mode
        return other

    def info(self) -> dict:
        """States, parameters with units and sources, tables, output channels and the model hash."""
        return {
            "name": self.name,
            "title": self.metadata.get("title", ""),
            "spec": self.metadata.get("spec", ""),
            "model_hash": self.fingerprint,
            "n_states": self.n_states,
            "states": self.state_names,
            "parameters": [{**self.parameter_info[n], "value": self.params[n]} for n in self.param_names],
            "tables": [{k: t[k] for k in ("name", "kind", "source", "description")} for t in self.metadata["tables"]],
            "outputs": [{k: o.get(k, "") for k in OUTPUT_FIELDS} for o in self.output_info],
            "contact": self.contact_description,
            "aero": self.aero,
            "jacobian_nonzeros": int(self.jacobian_sparsity().nnz),
        }


def _generated_fingerprint(directory: Path, spec_path: Path | None = None) -> str | None:
    """Fingerprint of the model in ``directory`` after checking it is not stale; None without ``directory``.

    Parameters
    ----------
    directory : Path
        The generated sources (``generated/`` of a checkout).
    spec_path : Path, optional
        The spec they must come from (default: modelgen's paper.toml).

    Raises
    ------
    modelgen.build.StaleModelError
        A generated file or the spec was edited after generation
        (see :func:`modelgen.generated.check_generated`).
    """
    if not directory.is_dir():
        return None
    from modelgen.generated import DEFAULT_SPEC, check_generated

    return check_generated(directory, DEFAULT_SPEC if spec_path is None else spec_path)


def vehicle_library(spec: str | Path | SpecSource | None = None, verbose: bool = False) -> Library:
    """The compiled vehicle library, never stale.

    Without ``spec``: the installed library (:data:`INSTALLED_LIBRARY`) when
    it matches ``generated/`` (or when there is no ``generated/``, as in an
    installed wheel); otherwise ``generated/`` is compiled into the cache.  A
    ``generated/`` whose files or spec (paper.toml) changed after generation
    raises :class:`modelgen.build.StaleModelError` ("run `make generate`")
    instead of loading stale code.  With ``spec`` (a TOML path, or a spec
    already read, :class:`modelgen.generated.SpecSource`): the spec is
    derived and compiled into the cache, unless its structure is the shipped
    vehicle's (only numbers edited: parameter values, characteristics,
    descriptions), which loads the shipped library.
    """
    if spec is not None:
        from modelgen.generated import SpecSource, compile_spec, structure_key, validate_spec

        source = SpecSource.read(spec)
        validate_spec(source)  # every path: a cached structure does not excuse the spec's numbers
        if structure_key(source) == structure_key(_default_spec()):
            return vehicle_library(verbose=verbose)  # the shipped structure with other numbers: no compile
        return compile_spec(source, verbose=verbose)
    wanted = _generated_fingerprint(REPO_GENERATED)
    installed = _installed_library()
    if installed is not None and (wanted is None or installed.metadata["fingerprint"] == wanted):
        return installed
    if wanted is None:
        raise ImportError("the compiled vehicle is not installed and generated/ is missing: run `make build`")
    from modelgen.generated import compile_generated

    return compile_generated(REPO_GENERATED, VEHICLE_NAME, verbose=verbose, spec_path=_default_spec())


_INSTALLED: dict[Path, Library] = {}


def _installed_library() -> Library | None:
    """The library built with the package (loaded once), or None when there is none or it does not load."""
    if INSTALLED_LIBRARY in _INSTALLED:
        return _INSTALLED[INSTALLED_LIBRARY]
    if not INSTALLED_LIBRARY.is_file():
        return None
    from modelgen.build import load_library, notice

    try:
        library = load_library(INSTALLED_LIBRARY, sha256=_installed_digest())
    except OSError as exc:  # damaged, unrecorded or of another ABI
        notice(
            f"railsim: the installed vehicle library is not used ({str(exc).splitlines()[0]}); "
            "generated/ is compiled into the cache instead (`make build` reinstalls it)",
            once=True,
        )
        return None
    _INSTALLED[INSTALLED_LIBRARY] = library
    return library


def _installed_digest() -> str:
    """The SHA-256 the build recorded for the installed library (``INSTALLED_DIGEST``)."""
    from modelgen.library_file import LibraryFileError

    try:
        words = INSTALLED_DIGEST.read_text(encoding="ascii", errors="replace").split()
    except OSError as exc:
        raise LibraryFileError(f"{INSTALLED_DIGEST}: cannot be read ({exc.strerror or exc})") from exc
    if not words or len(words[0]) != 64:
        raise LibraryFileError(f"{INSTALLED_DIGEST}: records no SHA-256")
    return words[0]


def _default_spec() -> Path:
    """The shipped vehicle's spec (modelgen's ``vehicles/paper.toml``)."""
    from modelgen.generated import DEFAULT_SPEC

    return DEFAULT_SPEC


def _with_runtime_values(compiled: dict, values: Mapping) -> dict:
    """The metadata of a vehicle: its library's (structure) with the spec's runtime inputs, checked.

    ``values`` are :func:`modelgen.generated.runtime_values` of the spec being
    loaded: the library holds no numbers (specs differing only in them share
    it), so parameter values, units, descriptions and the piecewise-linear
    characteristics always come from the spec.
    """
    from railsim.errors import InputError
    from railsim.model.parameters import check_parameter

    meta = json.loads(json.dumps(compiled))  # a deep copy: the library's metadata is shared
    spec = values.get("spec") or "spec"
    given = {p["name"]: p for p in values["parameters"]}
    if sorted(given) != sorted(meta["parameters"]):
        raise InputError(f"{spec}: its parameters do not match the compiled model's (rebuild with modelgen build)")
    parameters = []
    for name in meta["parameters"]:
        v = given[name]
        value = v["value"]
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise InputError(f"{spec}: parameter {name!r}, field 'value': must be a finite number, got {value!r}")
        check_parameter(name, float(value), "" if v["signed"] else v["unit"], where=f"{spec}: parameter")
        parameters.append({"name": name, "value": float(value), **{k: v[k] for k in ("unit", "description", "source")}})
    meta["parameters"] = parameters
    for t in meta["tables"]:
        t.update(x=[], y=[], x_unit="", y_unit="", description="", source="")
        if t["kind"] == "pwl":
            if t["name"] not in values["tables"]:
                raise InputError(f"{spec}: table {t['name']!r} is missing (rebuild with modelgen build)")
            t.update(values["tables"][t["name"]])
    meta.update(spec=spec, title=values.get("title", ""), description=values.get("description", ""))
    return meta


def load_vehicle(
    aero: str = "steady",
    *,
    contact: ContactTable | str | None = None,
    spec: str | Path | None = None,
    params: Mapping[str, float] | None = None,
    track: Track | None = None,
    **overrides: float,
) -> VehicleModel:
    """The paper's vehicle with default parameters (Appendix B and documented defaults).

    Parameters
    ----------
    aero : {"none", "steady", "unsteady"}
        Aerodynamic loads (Eq. 4, Table 2).
    contact : ContactTable or str, optional
        Wheel–rail contact table, or a profile-pair name ``WHEEL/RAIL``;
        ``conical:<lambda>`` selects conical wheels of conicity lambda.
        Default: S1002 wheels on 60E1 rails inclined 1:40 (the paper's
        LMA/CHN60 profiles are not public).
    spec : path, optional
        A user's topology spec to build instead of the shipped vehicle.
    params : mapping, optional
        Parameter overrides (SI units), applied before ``overrides``.
    track : railsim.contact.geometry.Track, optional
        Gauge, rail inclination and flange-back spacing of a profile pair
        (default: 1435 mm, 1:40, 1360 mm).
    **overrides : float
        Parameter overrides by name, e.g. ``V=150.0``.

    Returns
    -------
    VehicleModel
    """
    from modelgen.generated import SpecSource, runtime_values

    if spec is None:
        model = VehicleModel(vehicle_library(), runtime_values(_default_spec()))
    else:
        source = SpecSource.read(spec)  # read once: the structure key and the runtime values come from it
        model = VehicleModel(vehicle_library(source), runtime_values(source))
    model = model.with_aero(aero).with_params({**dict(params or {}), **overrides})
    model._install_contact(resolve_contact(contact, model, track))  # the new model's own, still being made
    return model


def resolve_contact(
    contact: ContactTable | ContactSet | str | tuple[str, str] | None, model: CompiledODE, track: Track | None = None
) -> ContactTable | ContactSet:
    """A contact table from a table, a pair name, a (wheel, rail) pair, or the default pair.

    Names are parsed by :func:`railsim.contact.names.parse_contact`:
    ``conical:<lambda>`` alone is the analytic cone
    (:func:`railsim.contact.tables.conical_table`); every other name
    (``S1002/60E1``, ``flanged-cone:0.05/60E1``, ``conical:0.05/60E1``,
    ``WHEEL::RAIL`` for any file paths, a wheel alone on 60E1) and a tuple
    ``(wheel, rail)`` (the command line's ``--wheel``/``--rail``) are
    profile pairs, solved by :func:`railsim.contact.pair.profile_pair`
    (whose table description names the pair, e.g. ``flanged-cone:0.05/60E1
    1:40``; a rail file already inclined in its own coordinates is not
    inclined again).  The nominal radius, reference load and elastic
    constants are the model's parameters ``r_0``, ``N_0``, ``E_mod`` and
    ``nu``.  ``table:FILE`` reads contact functions tabulated by another tool
    (:func:`railsim.contact.table_file.read_contact_table`); ``FILE.toml``
    a contact per wheelset and wheel (:mod:`railsim.contact.contact_set`),
    returned as a :class:`ContactSet`.
    """
    if isinstance(contact, ContactTable | ContactSet):
        return contact
    p = model.params
    from railsim.contact.pair import DEFAULT_PAIR

    if contact is None:
        wheel, rail = DEFAULT_PAIR
    elif isinstance(contact, tuple):
        if len(contact) != 2 or not all(isinstance(c, str) and c.strip() for c in contact):
            raise InputError(f"contact {contact!r}: expected a (wheel, rail) pair of profile names or files")
        wheel, rail = (c.strip() for c in contact)
    else:
        parsed = parse_contact(contact)
        if parsed.contact_set is not None:
            wheelsets = list(getattr(model, "metadata", {}).get("wheelsets", []))
            return contact_set(parsed.contact_set, wheelsets, lambda c: _wheelset_table(c, model, track))
        if parsed.table is not None:
            from railsim.contact.table_file import read_contact_table

            return read_contact_table(
                parsed.table, nominal_radius=p["r_0"], half_gauge=p["a_0"], **_contact_constants(model)
            ).table()
        if parsed.analytic:
            return conical_table(parsed.conicity, r0=p["r_0"], a0=p["a_0"], **_contact_constants(model))
        wheel, rail = parsed.wheel, parsed.rail
    return _pair_table(wheel, rail, model, track)


def _contact_constants(model: CompiledODE) -> dict[str, float]:
    """The model's reference load and elastic constants as the contact functions take them."""
    p = model.params
    return {"normal_load": p["N_0"], "young_modulus": p["E_mod"], "poisson": p["nu"]}


def _pair_table(wheel: str, rail: str, model: CompiledODE, track: Track | None, **left) -> ContactTable:
    """The runtime table of a profile pair on ``track`` (default :class:`Track`) with the model's r_0 and
    constants; ``left``: :func:`railsim.contact.pair.profile_pair`'s ``left_wheel``, ``left_rail``,
    ``left_radius``."""
    from railsim.contact.pair import profile_pair

    t = Track() if track is None else track
    return profile_pair(
        wheel,
        rail,
        inclination=t.inclination,
        gauge=t.gauge,
        flange_back_spacing=t.flange_back_spacing,
        nominal_radius=model.params["r_0"],
        **_contact_constants(model),
        **left,
    ).table


def _wheelset_table(c: WheelsetContact, model: CompiledODE, track: Track | None) -> ContactTable:
    """The runtime table of one wheelset of a contact set: its contact name, or its profiles per side.

    The wheels' radii enter through their difference: the table is centred on the model's r_0
    (:func:`railsim.contact.geometry.geometry_table`), the left wheel larger by radius_left - radius_right.
    """
    if c.contact is not None:
        table = resolve_contact(c.contact, model, track)
        if isinstance(table, ContactSet):
            raise InputError(f"contact {c.contact}: a contact set cannot name another contact set")
        return table
    r0 = model.params["r_0"]
    left_radius = r0 + ((c.radius_left or r0) - (c.radius_right or r0))
    left = {"left_wheel": c.wheel_left, "left_rail": c.rail_left, "left_radius": left_radius}
    return _pair_table(c.wheel_right, c.rail_right, model, track, **left)
