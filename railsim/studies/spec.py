"""A parameter study as data: the TOML study file, its cases and its fingerprint.

In: a study file (or the paper's, :data:`PAPER_L25`)::

    [study]
    name = "paper L25"                        # optional
    design = "L25"                             # an orthogonal array L{p²}, or "full"
    response = "unsteady_critical_speed"       # | "nonlinear_critical_speed" | "linear_critical_speed"
    aero = "unsteady"                          # none | steady | unsteady
    contact = "S1002/60E1"                     # any --contact name (optional)
    [study.options]                            # optional, per response (see railsim.studies.responses)
    start_kmh = 550.0
    [parameters]                               # optional fixed overrides for every case (SI)
    V = 150.0
    [[factor]]
    param = "K_px"
    levels = [8.544e6, 9.612e6, 1.068e7, 1.1748e7, 1.2816e7]

Out: :class:`StudySpec` with its :meth:`~StudySpec.cases` (case number,
1-based level indices, parameter values) and a fingerprint that tells a
rerun whether an output directory holds the same study.  Every error is one
line naming the file, the element and the field.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from railsim.errors import InputError
from railsim.studies.analysis import Factor

#: The paper's study (Sect. 3.5, Tables 3–4), shipped with the package.
PAPER_L25 = Path(__file__).with_name("paper_l25.toml")

RESPONSES = ("unsteady_critical_speed", "nonlinear_critical_speed", "linear_critical_speed")
AERO = ("none", "steady", "unsteady")


class StudyError(InputError):
    """A study file that cannot be used (one line: file, element, field)."""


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

    def as_dict(self) -> dict:
        """The study's content (what the fingerprint covers; ``source`` and ``name`` excluded).

        ``track`` and ``vehicle_spec`` appear only when set, so that the
        fingerprint of a study without them is unchanged.
        """
        out = {
            "design": self.design,
            "response": self.response,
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
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise StudyError(f"{where}: expected a finite number, got {value!r}")
    return float(value)


def _table(data: dict, key: str, where: str) -> dict:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise StudyError(f"{where}: [{key}] must be a table, got {type(value).__name__}")
    return value


def parse_study(data: dict, source: str = "<study>", *, known_params=None) -> StudySpec:
    """A :class:`StudySpec` from the parsed TOML ``data``; ``known_params`` (names) checks every parameter name."""
    top_keys = set(data) - {"study", "parameters", "factor"}
    if top_keys:
        raise StudyError(
            f"{source}: unknown table(s) {', '.join(sorted(top_keys))} (use [study], [parameters], [[factor]])"
        )
    study = _table(data, "study", source)
    unknown = set(study) - {"name", "design", "response", "aero", "contact", "options"}
    if unknown:
        raise StudyError(f"{source}: [study] has unknown field(s) {', '.join(sorted(unknown))}")
    for key in ("design", "response"):
        if not isinstance(study.get(key), str):
            raise StudyError(f"{source}: [study] {key}: expected a string, got {study.get(key)!r}")
    if study["response"] not in RESPONSES:
        raise StudyError(f"{source}: [study] response: {study['response']!r} is not one of {', '.join(RESPONSES)}")
    aero = study.get("aero", "steady")
    if aero not in AERO:
        raise StudyError(f"{source}: [study] aero: {aero!r} is not one of {', '.join(AERO)}")
    if study["response"] == "unsteady_critical_speed" and aero != "unsteady":
        raise StudyError(f'{source}: [study] aero: the unsteady critical speed needs aero = "unsteady", got {aero!r}')
    contact = study.get("contact")
    if contact is not None and not isinstance(contact, str):
        raise StudyError(f"{source}: [study] contact: expected a string, got {contact!r}")
    options = {k: _number(v, f"{source}: [study.options] {k}") for k, v in _table(study, "options", source).items()}
    parameters = {k: _number(v, f"{source}: [parameters] {k}") for k, v in _table(data, "parameters", source).items()}
    raw = data.get("factor", [])
    if not isinstance(raw, list) or not raw:
        raise StudyError(f"{source}: needs at least one [[factor]] with param and levels")
    factors = []
    for i, f in enumerate(raw, start=1):
        where = f"{source}: factor {i}"
        if not isinstance(f, dict) or set(f) - {"param", "levels", "label", "unit"}:
            raise StudyError(f"{where}: expected a table with param, levels (and optionally label, unit)")
        if not isinstance(f.get("param"), str):
            raise StudyError(f"{where}: param: expected a parameter name, got {f.get('param')!r}")
        levels = f.get("levels")
        if not isinstance(levels, list) or len(levels) < 2:
            raise StudyError(f"{where} ({f['param']}): levels: expected a list of at least two numbers")
        values = [_number(v, f"{where} ({f['param']}) levels[{k}]") for k, v in enumerate(levels)]
        factors.append(Factor(param=f["param"], levels=values, label=f.get("label"), unit=f.get("unit")))
    names = [f.param for f in factors]
    if len(set(names)) != len(names):
        raise StudyError(f"{source}: a parameter appears in two factors: {names}")
    if known_params is not None:
        for name in [*names, *parameters]:
            if name not in known_params:
                raise StudyError(f"{source}: unknown parameter {name!r} (see `railsim info`)")
    spec = StudySpec(
        design=study["design"],
        response=study["response"],
        aero=aero,
        factors=factors,
        contact=contact,
        name=str(study.get("name", "")),
        parameters=parameters,
        options=options,
        source=source,
    )
    try:
        spec.cases()
    except ValueError as exc:
        raise StudyError(f"{source}: [study] design: {exc}") from None
    return spec


def load_study(path: str | Path, *, known_params=None) -> StudySpec:
    """Read a study file (see the module docstring); :class:`StudyError` with one line on any problem."""
    p = Path(path)
    if not p.is_file():
        raise StudyError(f"{p}: no such study file")
    try:
        data = tomllib.loads(p.read_text())
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise StudyError(f"{p}: not a valid TOML file: {exc}") from None
    return parse_study(data, str(p), known_params=known_params)
