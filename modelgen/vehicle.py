"""Generate the shipped vehicle: spec → derivation → ``generated/``.

In: a topology spec (default: :data:`DEFAULT_SPEC`, the paper's vehicle).
Out: the files of ``generated/`` — ``<name>_model.c`` (right-hand side,
Jacobian, sparsity), ``<name>.pyx`` (Cython wrapper with the model's
metadata), ``rt.h`` (the runtime), ``<name>.md`` (the equations document)
and ``BUILD_KEY`` (what they were generated from, with their hashes).

``generate`` skips all work when ``BUILD_KEY`` says the files are current;
``stale_files`` is the check behind ``modelgen check``.
"""

from __future__ import annotations

import hashlib
import json
import platform
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

from modelgen.channels import CONTACT_CHANNELS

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


def generation_key(spec_path: Path) -> str:
    """Hash of everything generated code depends on: spec, modelgen sources, SymPy, Python."""
    import sympy

    h = hashlib.sha256()
    h.update(Path(spec_path).read_bytes())
    for src in sorted(PACKAGE_DIR.glob("*.py")) + [PACKAGE_DIR / "runtime" / "rt.h"]:
        h.update(src.name.encode() + b"\0" + src.read_bytes())
    h.update(f"sympy={sympy.__version__} python={platform.python_version_tuple()[:2]}".encode())
    return h.hexdigest()


def metadata(spec, system) -> dict:
    """The model's metadata stored in the compiled module (no SymPy needed to read)."""
    return {
        "name": spec.name,
        "title": spec.title,
        "spec": spec.path.name,
        "fingerprint": system.fingerprint(),
        "states": system.state_names,
        "parameters": [
            {"name": p.name, "value": p.value, "unit": p.unit, "description": p.description, "source": p.source}
            for p in spec.parameters.values()
        ],
        "tables": [
            {
                "name": t.name,
                "kind": t.kind,
                "slot": t.slot,
                "x": list(t.x),
                "y": list(t.y),
                "x_unit": t.x_unit,
                "y_unit": t.y_unit,
                "description": t.description,
                "source": t.source,
            }
            for t in spec.tables.values()
        ],
        "contact_channels": list(CONTACT_CHANNELS),
        "wheelsets": [el.fields["wheelset"] for el in spec.elements if el.kind == "wheel_rail_contact"],
    }


def render(spec_path: Path = DEFAULT_SPEC) -> tuple[dict[str, str], str]:
    """Derive and emit a spec; return {file name: text} and the fingerprint."""
    from modelgen.build import emit_sources
    from modelgen.derive import derive
    from modelgen.document import document
    from modelgen.spec import load_spec

    spec = load_spec(spec_path)
    d = derive(spec)
    system = d.system()
    n_cubic = sum(1 for t in spec.tables.values() if t.kind == "contact")
    n_pwl = sum(1 for t in spec.tables.values() if t.kind == "pwl")
    meta = json.dumps(metadata(spec, system), indent=None, sort_keys=True)
    with tempfile.TemporaryDirectory() as tmp:
        emit_sources(
            system,
            Path(tmp),
            spec.name,
            n_tables=(n_cubic, n_pwl),
            metadata=meta,
            header=f"/* Model {spec.name!s} from {spec.path.name}; fingerprint {system.fingerprint()} */",
        )
        files = {p.name: p.read_text() for p in sorted(Path(tmp).iterdir()) if p.is_file()}
    files[f"{spec.name}.md"] = document(d)
    return files, system.fingerprint()


def _key_text(key: str, files: dict[str, str], fingerprint: str, spec_path: Path) -> str:
    name = next(n[: -len(".pyx")] for n in files if n.endswith(".pyx"))
    spec_digest = hashlib.sha256(Path(spec_path).read_bytes()).hexdigest()
    lines = [f"key {key}", f"fingerprint {fingerprint}", f"name {name}", f"spec {Path(spec_path).name} {spec_digest}"]
    lines += [f"file {name} {hashlib.sha256(text.encode()).hexdigest()}" for name, text in sorted(files.items())]
    return "\n".join(lines) + "\n"


def _current(out_dir: Path, key: str) -> tuple[bool, str, str]:
    """Whether ``out_dir`` holds the files of ``key`` untouched; their fingerprint and model name."""
    kf = out_dir / KEY_FILE
    if not kf.exists():
        return False, "", ""
    lines = kf.read_text().splitlines()
    if not lines or lines[0] != f"key {key}":
        return False, "", ""
    info = {"fingerprint": "", "name": ""}
    for ln in lines[1:]:
        kind, *rest = ln.split()
        if kind in info:
            info[kind] = rest[0]
        elif kind == "file":
            fname, digest = rest
            p = out_dir / fname
            if not p.exists() or hashlib.sha256(p.read_bytes()).hexdigest() != digest:
                return False, "", ""
    return True, info["fingerprint"], info["name"]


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
        from modelgen.build import StaleModelError  # imported only here: modelgen.build imports SymPy

        raise StaleModelError(f"{problem}; run `make generate` (or `modelgen build`) to regenerate {out_dir}")
    return fingerprint


def _generated_problem(out_dir: Path, spec_path: Path) -> tuple[str, str]:
    """What makes ``out_dir`` stale for ``spec_path`` ("" when nothing) and its recorded fingerprint."""
    kf = out_dir / KEY_FILE
    try:
        lines = kf.read_text().splitlines()
    except FileNotFoundError:
        return f"{kf} is missing", ""
    except (OSError, UnicodeDecodeError) as exc:
        return f"{kf} is unreadable ({exc})", ""
    fingerprint = ""
    spec_line: list[str] | None = None
    files: list[list[str]] = []
    for line in lines:
        parts = line.split()
        if len(parts) == 2 and parts[0] == "fingerprint":
            fingerprint = parts[1]
        elif len(parts) == 3 and parts[0] == "spec":
            spec_line = parts[1:]
        elif len(parts) == 3 and parts[0] == "file":
            files.append(parts[1:])
    if not fingerprint or not files:
        return f"{kf} is incomplete (no fingerprint or no files)", ""
    if spec_line is None:
        return f"{kf} does not record the spec's SHA-256 (written by an older modelgen)", ""
    spec_name, spec_digest = spec_line
    if spec_name != spec_path.name:
        return f"{out_dir} was generated from {spec_name}, not {spec_path.name}", ""
    try:
        spec_bytes = spec_path.read_bytes()
    except OSError as exc:
        return f"{spec_path} cannot be read ({exc.strerror or exc})", ""
    if hashlib.sha256(spec_bytes).hexdigest() != spec_digest:
        return f"{spec_path} has changed since {out_dir} was generated from it", ""
    for name, digest in files:
        path = out_dir / name
        try:
            data = path.read_bytes()
        except FileNotFoundError:
            return f"{path} is missing", ""
        except OSError as exc:
            return f"{path} cannot be read ({exc.strerror or exc})", ""
        if hashlib.sha256(data).hexdigest() != digest:
            return f"{path} differs from what was generated (edited by hand?)", ""
    return "", fingerprint


def generate(spec_path: Path = DEFAULT_SPEC, out_dir: Path = DEFAULT_OUT, *, force: bool = False) -> GenerateReport:
    """Write the generated files of ``spec_path`` into ``out_dir`` (skipped when current)."""
    import time

    t0 = time.perf_counter()
    spec_path, out_dir = Path(spec_path), Path(out_dir)
    key = generation_key(spec_path)
    ok, fingerprint, name = _current(out_dir, key)
    if ok and not force:
        names = sorted(p.name for p in out_dir.iterdir() if p.is_file())
        return GenerateReport(out_dir, names, True, time.perf_counter() - t0, fingerprint, name)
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
    name = next(n[: -len(".pyx")] for n in files if n.endswith(".pyx"))
    return GenerateReport(out_dir, sorted([*files, KEY_FILE]), False, time.perf_counter() - t0, fingerprint, name)


def stale_files(spec_path: Path = DEFAULT_SPEC, out_dir: Path = DEFAULT_OUT, *, full: bool = False) -> list[str]:
    """Files of ``out_dir`` that differ from what :func:`generate` would write (empty: in sync).

    With ``full`` the files are always regenerated and compared, even when
    ``BUILD_KEY`` says they are current.
    """
    spec_path, out_dir = Path(spec_path), Path(out_dir)
    key = generation_key(spec_path)
    if not full and _current(out_dir, key)[0]:
        return []
    files, fingerprint = render(spec_path)
    stale = [n for n, text in files.items() if not (out_dir / n).exists() or (out_dir / n).read_text() != text]
    kf = out_dir / KEY_FILE
    if not kf.exists() or kf.read_text() != _key_text(key, files, fingerprint, spec_path):
        stale.append(KEY_FILE)
    return sorted(stale)


def compile_generated(out_dir: Path = DEFAULT_OUT, name: str = "paper_vehicle", verbose: bool = False):
    """Compile the generated sources of ``out_dir`` into the cache; return the loaded module.

    Needs Cython and a C compiler but not SymPy.  The cache key is the hash
    of the generated text, the compiler flags and the tool versions.
    """
    from modelgen.build import COMPILE_ARGS, EmittedModel, build_from_key, tool_versions

    out_dir = Path(out_dir)
    c_file = out_dir / f"{name}_model.c"
    pyx = out_dir / f"{name}.pyx"
    rt = out_dir / "rt.h"
    for p in (c_file, pyx, rt):
        if not p.exists():
            raise FileNotFoundError(f"{p}: missing; run `modelgen build` first")
    h = hashlib.sha256()
    for p in (c_file, pyx, rt):
        h.update(p.read_bytes())
    h.update(" ".join(COMPILE_ARGS).encode() + tool_versions().encode())
    key = h.hexdigest()

    def emit(directory: Path, module: str) -> EmittedModel:
        shutil.copy2(c_file, directory / c_file.name)
        shutil.copy2(rt, directory / "rt.h")
        target = directory / f"{module}.pyx"
        shutil.copy2(pyx, target)
        return EmittedModel(directory, module, directory / c_file.name, target, "", 0.0)

    return build_from_key(key, name, emit, verbose=verbose)[0]
