"""Generate the shipped vehicle: spec → derivation → ``generated/``.

In: a topology spec (default: :data:`DEFAULT_SPEC`, the paper's vehicle).
Out: the files of ``generated/`` — ``<name>_model.c`` (right-hand side,
Jacobian, sparsity, output channels and the model's ABI record with its
metadata: the one file a model is compiled from), ``<name>.md`` (the
equations document) and ``BUILD_KEY`` (what they were generated from, with
their hashes).

``generate`` skips all work when ``BUILD_KEY`` says the files are current;
``stale_files`` is the check behind ``modelgen check``.  ``compile_spec``
gives the compiled library of any spec, cached by its ``structure_key`` (the
spec without its numbers); the library holds no numbers: ``runtime_values``
reads them from the spec, and ``railsim.model.vehicle`` gives them to the model
at every load.  (This module writes and compiles a spec's sources;
``railsim.model.vehicle`` loads the result.)
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from modelgen.channels import CONTACT_CHANNELS, CUBIC_KINDS, TRACK_CHANNELS, WIND_CHANNELS
from modelgen.errors import SpecError

PACKAGE_DIR = Path(__file__).resolve().parent
DEFAULT_SPEC = PACKAGE_DIR / "vehicles" / "paper.toml"
DEFAULT_OUT = PACKAGE_DIR.parent / "generated"
KEY_FILE = "BUILD_KEY"


@dataclass
class GenerateReport:
    """What :func:`generate` did."""

    out_dir: Path
    files: list[str]
    up_to_date: bool
    seconds: float
    fingerprint: str
    name: str


def spec_bytes(spec_path: Path) -> bytes:
    """The bytes of a spec file, read only when it is a regular file of at most :data:`MAX_SPEC_FILE_BYTES`
    (a FIFO or device would block, a huge file exhaust memory): otherwise the spec reader's one-line error."""
    import stat

    path = Path(spec_path)
    try:
        info = path.stat()
        if stat.S_ISREG(info.st_mode) and info.st_size <= MAX_SPEC_FILE_BYTES:
            return path.read_bytes()
    except OSError:
        pass
    from modelgen.spec import load_spec

    load_spec(path)  # raises the SpecError that names the file and the problem
    raise SpecError(f"{path}: cannot read the spec")


def generation_key(spec_path: Path) -> str:
    """What ``generated/`` was made from (recorded in ``BUILD_KEY``): the spec's bytes and the code
    generator (:func:`modelgen.build.generator_digest`)."""
    from modelgen.build import generator_digest

    h = hashlib.sha256()
    h.update(spec_bytes(spec_path))
    generator_digest(h)
    return h.hexdigest()


#: Fields of a spec that are runtime inputs of the compiled module, not code: parameter values and
#: their documentation, piecewise-linear characteristics, the model's title and description.
RUNTIME_PARAMETER_FIELDS = ("value", "unit", "description", "source")
RUNTIME_TABLE_FIELDS = ("x", "y", "x_unit", "y_unit", "description", "source")
RUNTIME_MODEL_FIELDS = ("title", "description")


#: Largest spec file read without SymPy (the spec reader's own limit, :data:`modelgen.spec_types.MAX_SPEC_BYTES`).
MAX_SPEC_FILE_BYTES = 1 << 20


@dataclass(frozen=True)
class SpecSource:
    """A spec file read once, without SymPy: its path and its raw TOML.

    :func:`structure_key`, :func:`runtime_values` and :func:`compile_spec`
    accept one in place of a path, so that loading a vehicle reads its spec
    a single time.
    """

    path: Path
    raw: dict

    @classmethod
    def read(cls, spec: Path | str | SpecSource) -> SpecSource:
        """``spec`` itself when it is already read, else the file at that path.

        A file that is not valid TOML gets :func:`modelgen.spec.load_spec`'s
        one-line error naming the file and the problem.
        """
        if isinstance(spec, SpecSource):
            return spec
        import tomllib

        path = Path(spec)
        data = spec_bytes(path)  # a regular file of bounded size, or the spec reader's error
        try:
            return cls(path, tomllib.loads(data.decode("utf-8")))
        except (UnicodeDecodeError, tomllib.TOMLDecodeError, RecursionError, ValueError):
            from modelgen.spec import load_spec

            load_spec(path)  # raises the SpecError that names the file and the problem
            raise

    @property
    def name(self) -> str:
        """The model name (validated: one line of :func:`load_spec` when it is not an identifier)."""
        import re

        model = self.raw.get("model")
        name = model.get("name") if isinstance(model, dict) else None
        if not (isinstance(name, str) and re.fullmatch(r"[A-Za-z][A-Za-z0-9_]{0,63}", name)):
            from modelgen.spec import load_spec

            load_spec(self.path)
            raise SpecError(f"{self.path}: [model] name must be an identifier")
        return name


def _structure(raw: dict) -> dict:
    """``raw`` without its runtime inputs (see :data:`RUNTIME_PARAMETER_FIELDS`)."""
    out = json.loads(json.dumps(raw, default=str))
    model = out.get("model")
    if isinstance(model, dict):
        for k in RUNTIME_MODEL_FIELDS:
            model.pop(k, None)
    params = out.get("parameters")
    if isinstance(params, dict):
        for pdef in params.values():
            if isinstance(pdef, dict):
                for k in RUNTIME_PARAMETER_FIELDS:
                    pdef.pop(k, None)
    for t in out.get("table") or []:
        if isinstance(t, dict) and t.get("kind") == "pwl":
            for k in RUNTIME_TABLE_FIELDS:
                t.pop(k, None)
    return out


def structure_key(spec_path: Path | SpecSource) -> str:
    """Cache key (:func:`modelgen.build.cache_key`) of the compiled library of a spec: its structure.

    Everything but the runtime inputs (parameter values, piecewise-linear
    characteristics, descriptions) enters the key, so a spec whose numbers
    alone changed reuses the compiled library: ``modelgen build`` and
    ``railsim.load_vehicle(spec=...)`` share it.  Needs neither SymPy nor
    the derivation (a few milliseconds).
    """
    from modelgen.build import cache_key

    return cache_key("spec " + json.dumps(_structure(SpecSource.read(spec_path).raw), sort_keys=True))


def validate_spec(spec_path: Path | SpecSource) -> None:
    """Check a spec in full, as :func:`modelgen.spec.load_spec` does (types, names, signs, sizes, tables), on
    every path, whatever the cache holds.

    The verdict of a spec's exact bytes (with this code generator) is recorded in the cache
    (``validated/<sha256>``, written only when the spec passed), so that a spec checked once loads again
    without SymPy; an edited byte, or another modelgen, checks it again.  Its warnings are given the first
    time only.

    Raises
    ------
    SpecError
        The one-line error of :func:`modelgen.spec.load_spec`.
    """
    from modelgen.build import cache_root, generator_digest

    source = SpecSource.read(spec_path)
    h = hashlib.sha256(b"modelgen-validated-spec\0" + spec_bytes(source.path))
    generator_digest(h)
    marker = cache_root() / "validated" / h.hexdigest()
    if marker.is_file():
        return
    from modelgen.spec import load_spec

    load_spec(source.path)
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        tmp = marker.with_name(f".{marker.name}.{os.getpid()}")
        tmp.write_text(f"{source.path.name}\n")
        os.replace(tmp, marker)
    except OSError:
        pass  # an unwritable cache only means the spec is checked again next time


def runtime_values(spec_path: Path | SpecSource) -> dict:
    """The runtime inputs of a spec, read without SymPy: title, parameters and piecewise-linear tables.

    Returns
    -------
    dict
        ``spec`` (the file name), ``title``, ``description``; ``parameters``: list of {name, value,
        unit, description, source, signed} in spec order; ``tables``: name ->
        {x, y, x_unit, y_unit, description, source} for the piecewise-linear
        tables.  Values are as written (SI); checking them is the caller's.
    """
    source = SpecSource.read(spec_path)
    raw = source.raw
    model = raw.get("model") if isinstance(raw.get("model"), dict) else {}
    params = []
    for name, pdef in (raw.get("parameters") or {}).items():
        pdef = pdef if isinstance(pdef, dict) else {}
        params.append(
            {
                "name": name,
                "value": pdef.get("value"),
                **{k: str(pdef.get(k, "")) for k in ("unit", "description", "source")},
                "signed": pdef.get("signed") is True,
            }
        )
    tables = {}
    for t in raw.get("table") or []:
        if isinstance(t, dict) and t.get("kind") == "pwl":
            tables[str(t.get("name"))] = {k: t.get(k, [] if k in "xy" else "") for k in RUNTIME_TABLE_FIELDS}
    return {
        "spec": source.path.name,
        "title": str(model.get("title", "")),
        "description": str(model.get("description", "")),
        "parameters": params,
        "tables": tables,
    }


def compile_spec(spec_path: Path | SpecSource, out_dir: Path | None = None, verbose: bool = False):
    """The compiled library of a spec, from the cache (key :func:`structure_key`) or built now.

    Parameters
    ----------
    spec_path : Path or SpecSource
        The topology spec (read once).
    out_dir : Path, optional
        Its generated sources (as written by :func:`generate`); when they are
        current they are compiled as they are, otherwise the spec is derived.
    verbose : bool
        Report compilations on stderr.

    Returns
    -------
    modelgen._runtime.Library
        The loaded library.  It holds the spec's structure, no numbers: read
        the runtime inputs with :func:`runtime_values`.
    """
    from modelgen.build import EmittedModel, build_from_key

    source = SpecSource.read(spec_path)
    spec_path, name, key = source.path, source.name, structure_key(source)

    def emit(directory: Path, module: str) -> EmittedModel:
        if out_dir is not None and not _generated_problem(Path(out_dir), spec_path)[0]:
            c_file = directory / f"{name}_model.c"
            shutil.copy2(Path(out_dir) / c_file.name, c_file)
            return EmittedModel(directory, module, c_file, "", 0.0)
        from modelgen.derive import derive
        from modelgen.spec import load_spec

        spec = load_spec(spec_path)
        return _emit_vehicle(spec, derive(spec).system(), directory, module)

    return build_from_key(key, name, emit, verbose=verbose)[0]


def state_info(spec) -> list[dict]:
    """Role of every state, in state-vector order: name, kind, body, DOF and SI unit.

    ``kind`` is ``position``, ``velocity`` or ``internal`` (a series damper's
    coordinate); positions of translations are in m, of rotations in rad,
    velocities per second; internal states are displacements along the
    element's axis [m] (their ``dof`` is the element).  ``spin`` marks the
    spin angle of a wheelset and its rate (a neutral direction: no
    stiffness acts on it).
    """
    from modelgen.elements import element_kind
    from modelgen.spec_types import COORDINATES

    out: list[dict] = []
    for kind, prefix, per in (("position", "", ""), ("velocity", "d", "/s")):
        for b in spec.bodies.values():
            for c in b.dofs:
                unit = "m" if COORDINATES[c][0] == "translation" else "rad"
                name = f"{prefix}{c}_{b.name}"
                spin = c == b.spin
                out.append({"name": name, "kind": kind, "body": b.name, "dof": c, "unit": unit + per, "spin": spin})
    for el in spec.elements:
        for name, body in element_kind(el).internal_states(el):
            out.append({"name": name, "kind": "internal", "body": body, "dof": el.name, "unit": "m", "spin": False})
    return out


def metadata(spec, system) -> dict:
    """What the compiled library says about a derived vehicle besides what every model says
    (:func:`modelgen.build.model_metadata`): the roles of the states, the runtime tables by slot, the
    contact channels, the wheelsets of the contacts and the contact table each reads (``contact_tables``, in
    the order of ``wheelsets``) and the declared bodies (``bodies``: name, label,
    role, bogie, in state order).

    Structure only: the numbers, units and descriptions are the spec's runtime inputs
    (:func:`runtime_values`), given at every load, so that specs differing only in them share a library.
    """
    from modelgen.elements import WheelRailContact, element_kind

    info = state_info(spec)
    if [i["name"] for i in info] != system.state_names:
        raise AssertionError("state_info does not follow the derivation's state order")
    if list(spec.parameters) != system.param_names:
        raise AssertionError("the spec's parameters are not in the derivation's parameter order")
    return {
        "state_info": info,
        "tables": [{"name": t.name, "kind": t.kind, "slot": t.slot} for t in spec.tables.values()],
        "contact_channels": list(CONTACT_CHANNELS),
        "track_channels": list(TRACK_CHANNELS),
        "wind_channels": list(WIND_CHANNELS),
        "curve": spec.curve is not None,
        "wheelsets": [el.fields["wheelset"] for el in spec.elements if isinstance(element_kind(el), WheelRailContact)],
        "contact_tables": [
            el.fields["table"] for el in spec.elements if isinstance(element_kind(el), WheelRailContact)
        ],
        "bodies": [
            {"name": b.name, "label": b.label, "role": b.role, "bogie": b.bogie}
            for b in spec.bodies.values()
            if b.dofs
        ],
    }


def _emit_vehicle(spec, system, directory: Path, module: str):
    """Write the C file of a derived vehicle (with its metadata) into ``directory``."""
    from modelgen.build import emit_sources

    info = state_info(spec)
    units = {i["name"]: i["unit"] for i in info}
    units.update({p.name: p.unit for p in spec.parameters.values()})
    n_cubic = sum(1 for t in spec.tables.values() if t.kind in CUBIC_KINDS)
    n_pwl = sum(1 for t in spec.tables.values() if t.kind == "pwl")
    return emit_sources(
        system,
        directory,
        module,
        n_tables=(n_cubic, n_pwl),
        metadata=metadata(spec, system),
        header=f"/* Model {spec.name!s} from {spec.path.name}; fingerprint {system.fingerprint()} */",
        units=units,
    )


def render(spec_path: Path = DEFAULT_SPEC) -> tuple[dict[str, str], str]:
    """Derive and emit a spec; return {file name: text} and the fingerprint."""
    from modelgen.derive import derive
    from modelgen.document import document
    from modelgen.spec import load_spec

    spec = load_spec(spec_path)
    d = derive(spec)
    system = d.system()
    with tempfile.TemporaryDirectory() as tmp:
        _emit_vehicle(spec, system, Path(tmp), spec.name)
        files = {p.name: p.read_text() for p in sorted(Path(tmp).iterdir()) if p.is_file()}
    files[f"{spec.name}.md"] = document(d)
    return files, system.fingerprint()


def _model_name(files) -> str:
    """The model name of a set of generated file names (the one ``<name>_model.c``)."""
    return next(n[: -len("_model.c")] for n in files if n.endswith("_model.c"))


def _key_text(key: str, files: dict[str, str], fingerprint: str, spec_path: Path) -> str:
    spec_digest = hashlib.sha256(spec_bytes(spec_path)).hexdigest()
    lines = [
        f"key {key}",
        f"fingerprint {fingerprint}",
        f"name {_model_name(files)}",
        f"spec {Path(spec_path).name} {spec_digest}",
    ]
    lines += [f"file {name} {hashlib.sha256(text.encode()).hexdigest()}" for name, text in sorted(files.items())]
    return "\n".join(lines) + "\n"


@dataclass(frozen=True)
class KeyFile:
    """``BUILD_KEY`` of a generated directory, read: what it was made from and the SHA-256 of each file."""

    key: str
    fingerprint: str
    name: str
    spec: tuple[str, str] | None  # (file name, SHA-256) of the spec
    files: tuple[tuple[str, str], ...]  # (file name, SHA-256)

    def changed_file(self, out_dir: Path) -> str:
        """The first listed file of ``out_dir`` that is missing, unreadable or edited ("" when none)."""
        for name, _ in self.files:
            problem = self.changed_file_of(out_dir, name)
            if problem:
                return problem
        return ""

    def changed_file_of(self, out_dir: Path, name: str) -> str:
        """What is wrong with listed file ``name`` of ``out_dir``: missing, unreadable or edited ("" when none)."""
        digest = dict(self.files)[name]
        path = out_dir / name
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return f"{path} is missing"
        except OSError as exc:
            return f"{path} cannot be read ({exc.strerror or exc})"
        if hashlib.sha256(data).hexdigest() != digest:
            return f"{path} differs from what was generated (edited by hand?)"
        return ""


def read_key_file(out_dir: Path) -> tuple[KeyFile | None, str]:
    """``BUILD_KEY`` of ``out_dir`` and "", or None and what is wrong with it (the one parser of the file)."""
    kf = Path(out_dir) / KEY_FILE
    try:
        lines = kf.read_text().splitlines()
    except FileNotFoundError:
        return None, f"{kf} is missing"
    except (OSError, UnicodeDecodeError) as exc:
        return None, f"{kf} is unreadable ({exc})"
    fields = {"key": "", "fingerprint": "", "name": ""}
    spec: tuple[str, str] | None = None
    files: list[tuple[str, str]] = []
    for line in lines:
        parts = line.split()
        if len(parts) == 2 and parts[0] in fields:
            fields[parts[0]] = parts[1]
        elif len(parts) == 3 and parts[0] == "spec":
            spec = (parts[1], parts[2])
        elif len(parts) == 3 and parts[0] == "file":
            files.append((parts[1], parts[2]))
    if not fields["fingerprint"] or not files:
        return None, f"{kf} is incomplete (no fingerprint or no files)"
    return KeyFile(fields["key"], fields["fingerprint"], fields["name"], spec, tuple(files)), ""


def _current(out_dir: Path, key: str) -> KeyFile | None:
    """``BUILD_KEY`` of ``out_dir`` when the directory holds the untouched files of ``key``, else None."""
    kf, _ = read_key_file(out_dir)
    if kf is None or kf.key != key or kf.changed_file(out_dir):
        return None
    return kf


def check_generated(out_dir: Path = DEFAULT_OUT, spec_path: Path = DEFAULT_SPEC) -> str:
    """Check that ``out_dir`` holds the files generated from ``spec_path``, untouched.

    Cheap (SHA-256 of the files and the spec against ``BUILD_KEY``, a few
    milliseconds; no SymPy): the check behind loading the shipped vehicle.
    Unlike :func:`stale_files` it ignores modelgen's own sources, so an edit
    to modelgen does not stop generated code from loading.

    Parameters
    ----------
    out_dir : Path
        The generated directory (default: ``generated/``).
    spec_path : Path
        The spec it must have been generated from (default: paper.toml).

    Returns
    -------
    str
        The model fingerprint recorded in ``BUILD_KEY``.

    Raises
    ------
    modelgen.build.StaleModelError
        A generated file, the spec or ``BUILD_KEY`` itself does not match;
        the one-line message names it and says to run ``make generate``.
    """
    out_dir, spec_path = Path(out_dir), Path(spec_path)
    problem, fingerprint = _generated_problem(out_dir, spec_path)
    if problem:
        from modelgen.errors import StaleModelError

        raise StaleModelError(f"{problem}; run `make generate` (or `modelgen build`) to regenerate {out_dir}")
    return fingerprint


def _generated_problem(out_dir: Path, spec_path: Path) -> tuple[str, str]:
    """What makes ``out_dir`` stale for ``spec_path`` ("" when nothing) and its recorded fingerprint."""
    kf, problem = read_key_file(out_dir)
    if kf is None:
        return problem, ""
    if kf.spec is None:
        return f"{out_dir / KEY_FILE} does not record the spec's SHA-256", ""
    spec_name, spec_digest = kf.spec
    if spec_name != spec_path.name:
        return f"{out_dir} was generated from {spec_name}, not {spec_path.name}", ""
    try:
        spec_data = spec_bytes(spec_path)
    except SpecError as exc:
        return str(exc), ""
    if hashlib.sha256(spec_data).hexdigest() != spec_digest:
        return f"{spec_path} has changed since {out_dir} was generated from it", ""
    changed = kf.changed_file(out_dir)
    return (changed, "") if changed else ("", kf.fingerprint)


def generate(spec_path: Path = DEFAULT_SPEC, out_dir: Path = DEFAULT_OUT, *, force: bool = False) -> GenerateReport:
    """Write the generated files of ``spec_path`` into ``out_dir`` (skipped when current).

    Files that the previous ``BUILD_KEY`` listed and that are no longer
    generated are removed.
    """
    import time

    t0 = time.perf_counter()
    spec_path, out_dir = Path(spec_path), Path(out_dir)
    key = generation_key(spec_path)
    current = _current(out_dir, key)
    if current is not None and not force:
        names = sorted([*(n for n, _ in current.files), KEY_FILE])
        return GenerateReport(out_dir, names, True, time.perf_counter() - t0, current.fingerprint, current.name)
    previous, _ = read_key_file(out_dir)
    files, fingerprint = render(spec_path)
    out_dir.mkdir(parents=True, exist_ok=True)
    staging = Path(tempfile.mkdtemp(prefix=".generated-", dir=out_dir.parent))
    try:
        for name, text in files.items():
            (staging / name).write_text(text)
        (staging / KEY_FILE).write_text(_key_text(key, files, fingerprint, spec_path))
        for name in [*files, KEY_FILE]:
            (staging / name).replace(out_dir / name)
    finally:
        shutil.rmtree(staging, ignore_errors=True)
    for name, _ in previous.files if previous is not None else ():
        if name not in files and "/" not in name:
            (out_dir / name).unlink(missing_ok=True)
    return GenerateReport(
        out_dir, sorted([*files, KEY_FILE]), False, time.perf_counter() - t0, fingerprint, _model_name(files)
    )


def stale_files(spec_path: Path = DEFAULT_SPEC, out_dir: Path = DEFAULT_OUT, *, full: bool = False) -> list[str]:
    """Files of ``out_dir`` that differ from what :func:`generate` would write (empty: in sync).

    A directory whose ``BUILD_KEY`` is of this spec and code generator is
    checked by the SHA-256 it records of each file (milliseconds, no
    derivation); otherwise, and always with ``full``, the files are
    regenerated and compared.
    """
    spec_path, out_dir = Path(spec_path), Path(out_dir)
    key = generation_key(spec_path)
    if not full:
        kf, _ = read_key_file(out_dir)
        if kf is not None and kf.key == key:  # made from this spec and generator: the recorded hashes say
            return sorted(name for name, _ in kf.files if kf.changed_file_of(out_dir, name))
    files, fingerprint = render(spec_path)
    stale = [n for n, text in files.items() if not (out_dir / n).exists() or (out_dir / n).read_text() != text]
    kf = out_dir / KEY_FILE
    if not kf.exists() or kf.read_text() != _key_text(key, files, fingerprint, spec_path):
        stale.append(KEY_FILE)
    return sorted(stale)


def compile_generated(
    out_dir: Path = DEFAULT_OUT, name: str = "paper_vehicle", verbose: bool = False, spec_path: Path = DEFAULT_SPEC
):
    """Compile the generated sources of ``out_dir`` into the cache; return the loaded library.

    Needs a C compiler but not SymPy.  ``out_dir`` must be current for
    ``spec_path`` (else :class:`modelgen.build.StaleModelError`); the cache key
    is the spec's :func:`structure_key`, the one ``load_vehicle(spec=...)``
    uses.
    """
    out_dir = Path(out_dir)
    check_generated(out_dir, Path(spec_path))
    source = SpecSource.read(spec_path)
    if source.name != name:
        raise SpecError(f"{spec_path} is the spec of model {source.name!r}, not {name!r}")
    return compile_spec(source, out_dir, verbose=verbose)
