"""A parameter study as data: the TOML study file, its cases and its fingerprint.

In: a study file (or the paper's, :data:`PAPER_L25`)::

    [study]
    name = "paper L25"                        # optional
    design = "L25"                             # an orthogonal array L{p²}, or "full"
    response = "unsteady_critical_speed"       # | "nonlinear_critical_speed" | "linear_critical_speed"
    # or a scalar of one run (railsim.studies.responses.KINDS), a table:
    # response = { kind = "yq_max", speed_kmh = 300, track = "german-low", track_seed = 1, t_end = 20 }
    # response = { kind = "expression", expr = "max(abs(Y_L1))/mean(Q_L1)", unit = "1", best = "min",
    #              speed_kmh = 300, t_end = 2 }
    aero = "unsteady"                          # none | steady | unsteady
    contact = "S1002/60E1"                     # any --contact name (optional)
    [study.options]                            # optional, per response (see railsim.studies.responses)
    start_kmh = 550.0
    [parameters]                               # optional fixed overrides for every case (SI; not the speed V)
    C_px = 0.0
    [[factor]]
    param = "K_px"
    levels = [8.544e6, 9.612e6, 1.068e7, 1.1748e7, 1.2816e7]

Out: :class:`StudySpec` with its :meth:`~StudySpec.cases` (case number,
1-based level indices, parameter values) and a fingerprint that tells a
rerun whether an output directory holds the same study.  Every error is one
line naming the file, the element and the field, raised before any case runs
(:func:`check_study`): an unknown name, a non-physical level, a bad contact,
speed range or design size.
"""

from __future__ import annotations

import hashlib
import json
import math
import stat
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

from railsim.contact.names import anchored
from railsim.errors import InputError, UnknownNameError, did_you_mean, unknown_parameter
from railsim.model.parameters import MAX_SPEED, check_parameter
from railsim.running.vehicle_checks import FLANGE_LIMIT
from railsim.studies.analysis import Factor
from railsim.studies.design import count_cases
from railsim.studies.responses import (
    BEST,
    CRITICAL_SPEEDS,
    EXPRESSION_REQUIRED,
    KINDS,
    OPTIONS,
    ResponseSpec,
)
from railsim.units import from_kmh, kmh

#: The paper's study (Sect. 3.5, Tables 3–4), shipped with the package.
PAPER_L25 = Path(__file__).with_name("paper_l25.toml")

RESPONSES = tuple(KINDS)
AERO = ("none", "steady", "unsteady")
#: The tables of a study file, the fields of its [study] and of each [[factor]].
TOP_LEVEL = ("study", "parameters", "factor")
STUDY_FIELDS = ("name", "design", "response", "aero", "contact", "options")
FACTOR_FIELDS = ("param", "levels", "label", "unit")
#: The fields of a study's content in ``study.json`` (:meth:`StudySpec.as_dict`) and of its track.
META_FIELDS = ("design", "response", "aero", "contact", "parameters", "options", "factors", "track", "vehicle_spec")
TRACK_FIELDS = ("inclination", "gauge", "flange_back_spacing")
#: The speed [m/s]: every response searches it itself, so it is neither a factor nor a fixed parameter.
SPEED = "V"
#: Largest magnitude of a factor level or fixed parameter in SI units (the largest of the vehicle, Young's
#: modulus, is 2.1e11 Pa): beyond it a value is a typing error, and overflows in the model.
MAX_PARAMETER = 1e15
#: Most speed steps of a path following, (start_kmh - min_kmh) / step_kmh (as ``railsim critical-speed``).
MAX_SPEED_STEPS = 5000
#: Range of the unsteady response's RK4 step ``dt`` [s].
DT_RANGE = (1e-6, 1e-2)
#: Largest study file [bytes].
MAX_STUDY_BYTES = 16 << 20


class StudyError(InputError):
    """A study file that cannot be used (one line: file, element, field)."""


class UnknownStudyNameError(StudyError, UnknownNameError):
    """An unknown table, field, option or parameter name in a study (also an ``UnknownNameError``)."""


@dataclass(frozen=True)
class Case:
    """One parameter combination: ``number`` (1-based), ``levels`` (1-based per factor), ``params`` (SI)."""

    number: int
    levels: tuple[int, ...]
    params: dict[str, float]

    def as_dict(self) -> dict:
        return {"case": self.number, "levels": list(self.levels), "params": dict(self.params)}


@dataclass
class StudySpec:
    """A parameter study: design, response, vehicle options and factors (see the module docstring)."""

    design: str
    response: str
    aero: str
    factors: list[Factor]
    contact: str | None = None
    name: str = ""
    parameters: dict[str, float] = field(default_factory=dict)
    options: dict[str, float] = field(default_factory=dict)
    source: str = ""
    track: dict[str, float] | None = None  # inclination [-], gauge and flange_back_spacing [m]; None: the default
    vehicle_spec: str | None = None  # a modelgen spec to build instead of the paper's vehicle
    #: The fields of a run response's table (speed, track, ..., with their defaults); None for a critical speed.
    response_fields: dict | None = None

    @property
    def response_spec(self) -> ResponseSpec:
        """The response: kind, name, unit, what "best" means and its fields (or options)."""
        return ResponseSpec(self.response, dict(self.response_fields or self.options))

    def as_dict(self) -> dict:
        """The study's content (what the fingerprint covers; ``source`` and ``name`` excluded).

        ``track`` and ``vehicle_spec`` appear only when set, so that the
        fingerprint of a study without them is unchanged.
        """
        out = {
            "design": self.design,
            "response": self.response_spec.study_value(),
            "aero": self.aero,
            "contact": self.contact,
            "parameters": dict(sorted(self.parameters.items())),
            "options": dict(sorted(self.options.items())),
            "factors": [{"param": f.param, "levels": list(f.levels)} for f in self.factors],
        }
        if self.track is not None:
            out["track"] = dict(sorted(self.track.items()))
        if self.vehicle_spec is not None:
            out["vehicle_spec"] = self.vehicle_spec
        return out

    @property
    def fingerprint(self) -> str:
        """SHA-256 of :meth:`as_dict` (canonical JSON): equal for equal studies."""
        text = json.dumps(self.as_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def nominal_case(self) -> Case:
        """Case 0: the vehicle with every factor at its default value (the paper's nominal value)."""
        return Case(0, (), {})

    def cases(self) -> list[Case]:
        """Every case of the design, in the design's row order (numbered from 1)."""
        from railsim.studies.design import design_matrix

        rows = design_matrix(self.design, len(self.factors), [len(f.levels) for f in self.factors])
        out = []
        for i, row in enumerate(rows, start=1):
            levels = tuple(int(v) for v in row)
            params = {f.param: float(f.levels[k - 1]) for f, k in zip(self.factors, levels)}
            out.append(Case(i, levels, params))
        return out


def _number(value, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise StudyError(f"{where}: expected a finite number, got {value!r}")
    try:
        number = float(value)
    except OverflowError:  # an integer of hundreds of digits
        raise StudyError(f"{where}: {str(value)[:20]}...: too large for a finite number") from None
    if not math.isfinite(number):
        raise StudyError(f"{where}: expected a finite number, got {value!r}")
    return number


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise StudyError(f"{where}: [{key}] must be a table, got {type(value).__name__}")
    return value


def _unknown(keys, valid, where: str, what: str = "field") -> None:
    """Refuse the first of ``keys`` not in ``valid``, naming it and listing the valid ones."""
    unknown = sorted(set(keys) - set(valid))
    if unknown:
        raise UnknownStudyNameError(f"{where} {unknown[0]}: unknown {what} (valid: {', '.join(valid)})")


def parse_study(data: dict, source: str = "<study>", *, known_params=None, known_signals=None) -> StudySpec:
    """A :class:`StudySpec` from the parsed TOML ``data``, checked by :func:`check_study` before any case runs.

    Parameters
    ----------
    data : dict
        The parsed study file.
    source : str
        The file's name, first in every message.
    known_params : collection of str, or mapping of str to str, optional
        The vehicle's parameter names, or names to units (``"kg"``, ``"N/m"``):
        every name is checked, and with units every value too
        (:func:`railsim.model.parameters.check_parameter`); with units, a
        factor without its own ``unit`` takes the parameter's.
    known_signals : collection of str, optional
        The time series a run holds (output channels, states, ``t``): every
        name of an expression response is checked against them (and
        ``known_params``) before any case runs; None: when the case runs.

    Raises
    ------
    StudyError
        One line naming the file, the table or factor and the field;
        :class:`UnknownStudyNameError` (also an ``UnknownNameError``) for an
        unknown table, field, option or parameter.
    """
    if not isinstance(data, dict):
        raise StudyError(f"{source}: expected a table of [study], [parameters], [[factor]]")
    _unknown(data, TOP_LEVEL, f"{source}:", "table")
    study = _table(data, "study", source)
    _unknown(study, STUDY_FIELDS, f"{source}: [study]")
    if not isinstance(study.get("design"), str):
        raise StudyError(f"{source}: [study] design: expected a string, got {study.get('design')!r}")
    kind, table = _response_table(study.get("response"), source)
    aero = study.get("aero", "steady")
    if aero not in AERO:
        raise StudyError(f"{source}: [study] aero: {aero!r} is not one of {', '.join(AERO)}")
    if kind == "unsteady_critical_speed" and aero != "unsteady":
        raise StudyError(f'{source}: [study] aero: the unsteady critical speed needs aero = "unsteady", got {aero!r}')
    for key in ("contact", "name"):
        if key in study and not isinstance(study[key], str):
            raise StudyError(f"{source}: [study] {key}: expected a string, got {study[key]!r}")
    options = {k: _number(v, f"{source}: [study.options] {k}") for k, v in _table(study, "options", source).items()}
    fields = None
    if KINDS[kind].simulated:
        if options:
            raise StudyError(
                f"{source}: [study.options]: the response {kind} takes its fields in its table "
                f"(response = {{ kind = {kind!r}, speed_kmh = ..., ... }}), not in [study.options]"
            )
        scalars = () if known_params is None else list(known_params)
        base = Path(source).parent if source and not source.startswith("<") else Path.cwd()
        fields = response_fields(kind, table, f"{source}: [study] response", base, known_signals, scalars)
    elif table:
        if options:
            raise StudyError(
                f"{source}: [study.options]: the options of {kind} are in its response table already: give them once"
            )
        options = {k: _number(v, f"{source}: [study] response {k}") for k, v in table.items()}
    parameters = {k: _number(v, f"{source}: [parameters] {k}") for k, v in _table(data, "parameters", source).items()}
    # files the study names (its contact's, a measured track) are read from the study file's folder
    study_folder = Path(source).parent if source and not source.startswith("<") else Path.cwd()
    raw = data.get("factor", [])
    if not isinstance(raw, list) or not raw:
        raise StudyError(f"{source}: needs at least one [[factor]] with param and levels")
    factors = []
    for i, f in enumerate(raw, start=1):
        where = f"{source}: factor {i}"
        if not isinstance(f, dict):
            raise StudyError(f"{where}: expected a table with param, levels (and optionally label, unit)")
        _unknown(f, FACTOR_FIELDS, f"{where}:")
        if not isinstance(f.get("param"), str):
            raise StudyError(f"{where}: param: expected a parameter name, got {f.get('param')!r}")
        levels = f.get("levels")
        if not isinstance(levels, list) or len(levels) < 2:
            raise StudyError(f"{where} ({f['param']}): levels: expected a list of at least two numbers")
        values = [_number(v, f"{where} ({f['param']}) levels[{k}]") for k, v in enumerate(levels)]
        for key in ("label", "unit"):
            if key in f and not isinstance(f[key], str):
                raise StudyError(f"{where} ({f['param']}): {key}: expected a string, got {f[key]!r}")
        unit = f.get("unit")
        if unit is None and isinstance(known_params, Mapping):
            unit = known_params.get(f["param"]) or None  # the vehicle's unit of the parameter (N/m, ...)
        factors.append(Factor(param=f["param"], levels=values, label=f.get("label"), unit=unit))
    names = [f.param for f in factors]
    if len(set(names)) != len(names):
        raise StudyError(f"{source}: a parameter appears in two factors: {names}")
    both = sorted(set(names) & set(parameters))
    if both:
        raise StudyError(f"{source}: [parameters] {both[0]}: also a factor, whose levels set it: give it once")
    if known_params is not None:
        named = [(f"factor {i} param", n) for i, n in enumerate(names, start=1)]
        for field_, name in named + [("[parameters]", n) for n in parameters]:
            if name not in known_params:
                raise UnknownStudyNameError(f"{source}: {field_}: {unknown_parameter(name, known_params)}")
    spec = StudySpec(
        design=study["design"],
        response=kind,
        aero=aero,
        factors=factors,
        contact=None if study.get("contact") is None else anchored(study["contact"], study_folder),
        name=study.get("name", ""),
        parameters=parameters,
        options=options,
        source=source,
        response_fields=fields,
    )
    check_study(spec, known_params if isinstance(known_params, Mapping) else None)
    return spec


def _response_table(value, source: str) -> tuple[str, dict]:
    """The kind of ``[study] response`` and the other fields of its table (empty for a name alone)."""
    where = f"{source}: [study] response"
    if isinstance(value, str):
        kind, table = value, {}
    elif isinstance(value, dict):
        kind, table = value.get("kind"), {k: v for k, v in value.items() if k != "kind"}
        where += " kind"
        if not isinstance(kind, str):
            raise StudyError(f"{where}: expected the name of a response ({', '.join(RESPONSES)}), got {kind!r}")
    else:
        raise StudyError(
            f"{where}: expected a response name ({', '.join(CRITICAL_SPEEDS)}) or a table "
            f'such as {{ kind = "yq_max", speed_kmh = 300 }}, got {value!r}'
        )
    if kind not in KINDS:
        hint = did_you_mean(kind, RESPONSES, n=2)
        hint = f"{hint} " if hint else ""
        raise UnknownStudyNameError(f"{where}: {kind!r} is not a response ({hint}valid: {', '.join(RESPONSES)})")
    if KINDS[kind].simulated and isinstance(value, str):
        raise StudyError(
            f"{where}: {kind} is a scalar of one run: give it as a table with its speed, "
            f'response = {{ kind = "{kind}", speed_kmh = 300 }}'
        )
    return kind, table


#: Longest simulated time of a run response [s], and most RK4 steps of it.
MAX_RUN_S = 3600.0
MAX_RUN_STEPS = 50_000_000
#: Largest initial offset of the leading wheelset [mm] (the flange limit, as --disturbance-mm).
MAX_DISTURBANCE_MM = 1e3 * FLANGE_LIMIT
#: Fields of a run response that are text, and the one that is a whole number.
_TEXT_FIELDS = ("track", "track_band", "wb", "expr", "name", "unit", "best")
_INTEGER_FIELDS = ("track_seed",)
#: The EN 12299 vertical weightings a comfort response takes.
WB = ("Wb", "Wb-alt")


def response_fields(
    kind: str,
    table: Mapping,
    where: str,
    base: Path | None = None,
    series=None,
    scalars=(),
) -> dict:
    """The fields of a run response's table, checked, with the defaults filled in (each message one line).

    Parameters
    ----------
    kind : str
        A run response (:data:`railsim.studies.responses.KINDS`, not a critical speed).
    table : mapping
        The fields given (``kind`` left out).
    where : str
        Start of every message (``"s.toml: [study] response"``).
    base : Path, optional
        Folder a relative track file is read from (the study file's).
    series, scalars : collection of str
        Names an expression may use (see :meth:`railsim.studies.expressions.SignalExpression.parse`).

    Returns
    -------
    dict
        Every field of the kind that has a value (SI, speeds in km/h), a
        measured track as an absolute path.

    Raises
    ------
    StudyError
        An unknown or missing field, a value of the wrong type or out of range,
        a track that is neither a spectrum nor a file, a run too short for its
        assessment, or a bad expression.
    """
    from railsim.assessment.comfort import BLOCK_S
    from railsim.assessment.track_stability import WINDOW_M
    from railsim.studies.expressions import SignalExpression
    from railsim.track import resolve_band, spectrum_by_name

    info = KINDS[kind]
    _unknown(table, ("kind", *info.fields), f"{where}")
    out: dict = {}
    required = ("speed_kmh", *(EXPRESSION_REQUIRED if kind == "expression" else ()))
    for name, default in info.fields.items():
        value = table.get(name, default)
        if value is None:
            if name in required:
                raise StudyError(f"{where}: {name}: missing (the {kind} response needs {', '.join(required)})")
            continue
        if name in _TEXT_FIELDS:
            if not isinstance(value, str) or not value.strip() or "\n" in value:
                raise StudyError(f"{where} {name}: expected a one-line text, got {value!r}")
        elif name in _INTEGER_FIELDS:
            if isinstance(value, bool) or not isinstance(value, int) or value < 0:
                raise StudyError(f"{where} {name}: expected a non-negative whole number, got {value!r}")
        else:
            value = _number(value, f"{where} {name}")
        out[name] = value

    def bad(name: str, why: str) -> StudyError:
        return StudyError(f"{where} {name} = {out[name]!r}: {why}")

    top = kmh(MAX_SPEED)
    if not 0 < out["speed_kmh"] <= top:
        raise bad("speed_kmh", f"must be a speed in (0, {top:g}] km/h")
    if not 0 < out["t_end"] <= MAX_RUN_S:
        raise bad("t_end", f"the simulated time must lie in (0, {MAX_RUN_S:g}] s")
    if not DT_RANGE[0] <= out["dt"] <= DT_RANGE[1]:
        raise bad("dt", f"the RK4 step must lie in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s")
    if out["t_end"] / out["dt"] > MAX_RUN_STEPS:
        raise bad(
            "t_end", f"{out['t_end'] / out['dt']:.3g} RK4 steps of dt = {out['dt']:g} s, more than {MAX_RUN_STEPS}"
        )
    if not 0 <= out["disturbance_mm"] <= MAX_DISTURBANCE_MM:
        raise bad("disturbance_mm", f"must lie in [0, {MAX_DISTURBANCE_MM:g}] mm (the flange limit)")
    if "window" in out and not 0 < out["window"] <= out["t_end"]:
        raise bad("window", f"the final window assessed must lie in (0, t_end = {out['t_end']:g}] s")
    if "t_transient" in out and not 0 <= out["t_transient"] < out["t_end"]:
        raise bad("t_transient", f"must lie in [0, t_end = {out['t_end']:g}) s")
    if "f0_hz" in out and not 0 < out["f0_hz"] <= 200:
        raise bad("f0_hz", "the instability frequency must lie in (0, 200] Hz")
    if "wb" in out and out["wb"] not in WB:
        raise bad("wb", f"expected one of {', '.join(WB)}")
    if "best" in out and out["best"] not in BEST:
        raise bad("best", 'expected "min" (a smaller value is better) or "max" (a larger one is)')
    try:
        resolve_band(out["track_band"])
    except InputError as exc:
        raise bad("track_band", str(exc).splitlines()[0]) from None
    track = out["track"].strip()
    if track != "ideal":
        try:
            spectrum_by_name(track)
            out["track"] = track.lower()
        except InputError:
            path = Path(track).expanduser()
            if not path.is_absolute() and base is not None:
                path = base / path
            if not path.is_file():
                raise bad(
                    "track",
                    "not ideal, a spectrum (german-low, german-high, fra:1..6, chinese-ballastless) "
                    "or a measured track file",
                ) from None
            out["track"] = str(path.resolve())
    assessed = out.get("window", out["t_end"])
    if kind == "comfort_nmv" and assessed < BLOCK_S:
        raise bad(
            "window" if "window" in out else "t_end", f"EN 12299 mean comfort needs at least one {BLOCK_S:g} s block"
        )
    if kind in ("sumy_rms", "frame_acc_rms") and from_kmh(out["speed_kmh"]) * assessed < WINDOW_M:
        raise bad(
            "window" if "window" in out else "t_end",
            f"EN 14363 stability needs at least one {WINDOW_M:g} m window: "
            f"{from_kmh(out['speed_kmh']) * assessed:.0f} m run at {out['speed_kmh']:g} km/h",
        )
    if kind == "expression":
        try:
            SignalExpression.parse(out["expr"], series=series, scalars=scalars, where=f"{where} expr")
        except InputError as exc:
            raise StudyError(str(exc)) from None
    return out


def check_study(spec: StudySpec, units: Mapping[str, str] | None = None) -> None:
    """Refuse a study that no case could run: every check that needs no vehicle, before anything is written.

    The design's size (at most :data:`~railsim.studies.design.MAX_CASES`) and
    its fit to the factors; the speed ``V`` as a factor or fixed parameter
    (every response searches the speed itself); each factor level and fixed
    parameter (finite, within :data:`MAX_PARAMETER`, and
    :func:`~railsim.model.parameters.check_parameter` with the unit from
    ``units``); the ``[study.options]`` of the response (names, speed range,
    steps) and the contact name (:func:`check_contact`).

    Parameters
    ----------
    spec : StudySpec
        The study; its ``source`` starts every message.
    units : mapping of str to str, optional
        Parameter name -> unit (``"kg"``): masses and inertias must be
        positive, stiffnesses and dampings not negative.

    Raises
    ------
    StudyError
        One line naming the file, the table or factor and the field.
    """
    src = spec.source or "<study>"
    levels = [len(f.levels) for f in spec.factors]
    try:
        count_cases(spec.design, levels)
        spec.cases()
    except ValueError as exc:  # InputError included
        raise StudyError(f"{src}: [study] design: {exc}") from None
    if KINDS[spec.response].simulated:
        why = f"the response {spec.response} runs at the speed_kmh of its table"
        spec.response_fields = response_fields(spec.response, spec.response_fields or {}, f"{src}: [study] response")
    else:
        searched = ", ".join(k for k in OPTIONS[spec.response] if k.endswith("_kmh"))
        why = f"the response {spec.response} searches the speed itself (set its range in [study.options]: {searched})"
    for i, f in enumerate(spec.factors, start=1):
        if f.param == SPEED:
            raise StudyError(f"{src}: factor {i} param: the speed {SPEED} cannot be a factor: {why}")
    if SPEED in spec.parameters:
        raise StudyError(f"{src}: [parameters] {SPEED}: the speed cannot be fixed: {why}")
    units = units or {}
    for name, value in spec.parameters.items():
        check_value(name, value, units.get(name, ""), f"{src}: [parameters]")
    for i, f in enumerate(spec.factors, start=1):
        for k, value in enumerate(f.levels):
            check_value(f.param, value, units.get(f.param, ""), f"{src}: factor {i} levels[{k}]:")
    if not KINDS[spec.response].simulated:
        _check_options(spec.response, spec.options, src)
    if spec.contact is not None:
        check_contact(spec.contact, f"{src}: [study] contact")


def check_value(name: str, value: float, unit: str, where: str) -> None:
    """Refuse a parameter value that no vehicle has: :func:`~railsim.model.parameters.check_parameter`, and
    ``|value|`` above :data:`MAX_PARAMETER` (SI); ``where`` starts the message."""
    try:
        check_parameter(name, value, unit, where=where)
    except InputError as exc:
        raise StudyError(str(exc)) from None
    if not abs(value) <= MAX_PARAMETER:
        shown = f"{where} {name}={value:g}" + (f" [{unit}]" if unit else "")
        raise StudyError(f"{shown}: larger than {MAX_PARAMETER:g} in SI units, beyond any vehicle")


def _check_options(response: str, options: dict[str, float], src: str) -> None:
    """The ``[study.options]`` of ``response``: known names, speeds in (0, 2000] km/h, a range, the step count."""
    defaults = OPTIONS[response]
    for key in options:
        if key not in defaults:
            raise UnknownStudyNameError(
                f"{src}: [study.options] {key}: not an option of {response} (valid: {', '.join(defaults)})"
            )
    o = {**defaults, **options}

    def shown(key: str) -> str:
        return f"{key} = {o[key]:g}" + ("" if key in options else " (the default)")

    top = kmh(MAX_SPEED)
    for key in o:
        if key.endswith("_kmh") and not 0 < o[key] <= top:
            raise StudyError(f"{src}: [study.options] {shown(key)}: must be a speed in (0, {top:g}] km/h")
    if response == "linear_critical_speed":
        if not o["min_kmh"] < o["max_kmh"]:
            raise StudyError(f"{src}: [study.options] {shown('max_kmh')}: must be above {shown('min_kmh')}")
        if not o["max_kmh"] <= o["limit_kmh"]:
            raise StudyError(f"{src}: [study.options] {shown('limit_kmh')}: must not be below {shown('max_kmh')}")
        return
    if not o["min_kmh"] < o["start_kmh"]:
        raise StudyError(f"{src}: [study.options] {shown('min_kmh')}: must be below {shown('start_kmh')}")
    steps = (o["start_kmh"] - o["min_kmh"]) / o["step_kmh"]
    if steps > MAX_SPEED_STEPS:
        raise StudyError(
            f"{src}: [study.options] {shown('step_kmh')}: {steps:.3g} steps from start_kmh down to min_kmh, "
            f"more than {MAX_SPEED_STEPS}: use a larger step"
        )
    if "dt" in o and not DT_RANGE[0] <= o["dt"] <= DT_RANGE[1]:
        raise StudyError(
            f"{src}: [study.options] {shown('dt')}: the RK4 step must lie in [{DT_RANGE[0]:g}, {DT_RANGE[1]:g}] s"
        )


def check_contact(text: str, where: str, *, profiles: bool = True) -> None:
    """Refuse a contact name that no case could load.

    The name is parsed by :func:`railsim.contact.names.parse_contact`, and
    both profiles of a pair are read (:func:`railsim.contact.profile_io.load_profile`).

    Parameters
    ----------
    text : str
        The contact name (``S1002/60E1``, ``conical:0.05``, ``W.prw::R.prr``).
    where : str
        Where it came from, starting the message (``"s.toml: [study] contact"``, ``"--contact"``).
    profiles : bool
        Also read the profiles of a pair (False: the name alone).
    """
    from railsim.contact.names import CONICAL, parse_contact
    from railsim.contact.profile_io import load_profile

    try:
        name = parse_contact(text)
        if name.contact_set is not None:
            if profiles and not Path(name.contact_set).expanduser().is_file():
                raise InputError(f"{name.contact_set}: no such contact-set file")
            return
        if name.table is not None:
            if profiles:
                from railsim.contact.table_file import read_contact_table

                read_contact_table(name.table)
            return
        if not name.analytic and name.wheel.lower().startswith(CONICAL):
            parse_contact(name.wheel)  # the conical wheel profile's conicity, checked as the cone's
        if not name.analytic and profiles:
            load_profile(name.wheel, "wheel")
            load_profile(name.rail, "rail")
    except InputError as exc:
        reason = (str(exc).splitlines() or [type(exc).__name__])[0].removeprefix(f"contact {text!r}: ")
        raise StudyError(f"{where} {text!r}: {reason}") from None


def spec_from_meta(meta, where: str) -> StudySpec:
    """The study a study directory's ``study.json`` holds, checked as a study file and against its fingerprint.

    Parameters
    ----------
    meta : object
        The parsed ``study.json`` (``fingerprint``, ``name``, ``source``, ``study``, ``display``).
    where : str
        The file's path, first in every message.
    """
    if not isinstance(meta, dict):
        raise StudyError(f"{where}: expected a JSON object (written by railsim study run), got {type(meta).__name__}")
    study = meta.get("study")
    if not isinstance(study, dict):
        raise StudyError(f"{where}: study: missing or not an object (the study's content, by railsim study run)")
    _unknown(study, META_FIELDS, f"{where}: study")
    display = meta.get("display", [])
    if not isinstance(display, list) or not all(
        isinstance(d, dict) and isinstance(d.get("param"), str) for d in display
    ):
        raise StudyError(f"{where}: display: expected a list of objects with param, label, unit")
    shown = {d["param"]: d for d in display}
    factors = study.get("factors")
    if not isinstance(factors, list) or not all(isinstance(f, dict) for f in factors):
        raise StudyError(f"{where}: study.factors: expected a list of objects with param and levels")
    rows = []
    for f in factors:  # the file's factor tables again: param, levels, and label and unit from the display data
        d = shown.get(f.get("param"), {})
        rows.append({**f, **{k: d[k] for k in ("label", "unit") if d.get(k) is not None}})
    fields = ("design", "response", "aero", "contact", "options")
    data = {
        "study": {k: study[k] for k in fields if study.get(k) is not None},
        "parameters": study.get("parameters", {}),
        "factor": rows,
    }
    name = meta.get("name", "")
    if isinstance(name, str) and name:
        data["study"]["name"] = name
    spec = parse_study(data, where)
    track, vehicle_spec = study.get("track"), study.get("vehicle_spec")
    if track is not None:
        if not isinstance(track, dict) or sorted(track) != sorted(TRACK_FIELDS):
            raise StudyError(f"{where}: study.track: expected an object of {', '.join(TRACK_FIELDS)}")
        spec.track = {k: _number(v, f"{where}: study.track.{k}") for k, v in track.items()}
    if vehicle_spec is not None and not isinstance(vehicle_spec, str):
        raise StudyError(f"{where}: study.vehicle_spec: expected a path, got {vehicle_spec!r}")
    spec.vehicle_spec = vehicle_spec
    spec.source = meta["source"] if isinstance(meta.get("source"), str) else where
    if meta.get("fingerprint") != spec.fingerprint:
        raise StudyError(f"{where}: fingerprint: does not match the study it holds (the file was changed)")
    return spec


def load_study(path: str | Path, *, known_params=None, known_signals=None) -> StudySpec:
    """Read a study file (see the module docstring); :class:`StudyError` with one line on any problem.

    ``known_params`` (names, or names to units) checks every parameter name (and value), ``known_signals``
    the names of an expression response: see :func:`parse_study`.
    """
    p = Path(path)
    try:
        info = p.stat()
    except OSError:
        raise StudyError(f"{p}: no such study file") from None
    if not stat.S_ISREG(info.st_mode):
        raise StudyError(f"{p}: not a regular file (a directory, FIFO or device), not a study file")
    if info.st_size > MAX_STUDY_BYTES:
        raise StudyError(f"{p}: larger than {MAX_STUDY_BYTES} bytes ({info.st_size}): not a study file")
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise StudyError(f"{p}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise StudyError(f"{p}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(f"{p}: not a valid TOML file: {exc}") from None
    return parse_study(data, str(p), known_params=known_params, known_signals=known_signals)
