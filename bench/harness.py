"""The measuring and reporting machinery of the benchmarks: rows, checks, timers, the machine, the table.

Every benchmark group (``calls``, ``integrators``, ``codegen``, ``contact``,
``stability``, ``periodic``, ``unsteady``) appends :class:`Row` figures and
:class:`Check` agreement checks to the lists ``bench/run.py`` hands it;
:func:`report` prints them and :func:`write_json` stores them.  The modules of
``bench/`` are scripts' siblings, not a package: ``bench/run.py`` and
``bench/study.py`` find this one as ``harness`` because Python puts the
script's directory first on ``sys.path``.
"""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import sysconfig
import time
import timeit
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T")

#: States of the vehicle.
N_STATES = 62
#: Where the per-call and RK4 figures are taken, as recorded in the JSON.
START_STATE = "zeros, y_w1 = 3 mm"


@dataclass
class Row:
    """One figure of the table.

    Attributes
    ----------
    figure : str
        What is measured.
    value : float or None
        The measurement (None: skipped).
    unit : str
        Unit of ``value`` and ``baseline``.
    baseline : float or None
        The baseline measured in the same run.
    baseline_label : str
        What the baseline is.
    ratio : float or None
        Baseline ÷ value for times, value ÷ baseline for throughputs.
    target : str
        The target, as text.
    met : bool or None
        Whether the target is met (None: no target, or skipped).
    note : str
        Extra detail (repetitions, breakdowns, why skipped).
    """

    figure: str
    value: float | None
    unit: str
    baseline: float | None = None
    baseline_label: str = ""
    ratio: float | None = None
    target: str = ""
    met: bool | None = None
    note: str = ""


@dataclass
class Check:
    """An agreement check between a figure and its baseline.

    Attributes
    ----------
    name : str
        What is compared.
    value : float
        The measured discrepancy.
    tolerance : float or None
        The largest acceptable discrepancy (None: informational).
    passed : bool or None
        ``value <= tolerance`` (None when informational).
    detail : str
        How the discrepancy is defined.
    """

    name: str
    value: float
    tolerance: float | None
    passed: bool | None
    detail: str = ""


@dataclass
class Timing:
    """Result of :func:`best_time`.

    Attributes
    ----------
    best : float
        Best time of one execution of the statement [s].
    number : int
        Executions per repeat.
    repeats : int
        Number of repeats.
    all : list of float
        Per-execution time of every repeat [s].
    """

    best: float
    number: int
    repeats: int
    all: list[float] = field(default_factory=list)

    def describe(self) -> str:
        """Short text: the repetitions behind ``best``."""
        return f"best of {self.repeats}×{self.number}"


@dataclass
class Settings:
    """Timing settings.

    Attributes
    ----------
    quick : bool
        Short run (fewer repeats, shorter repeats, no cold vehicle build).
    repeats : int
        Repeats per figure; the best is reported.
    min_time : float
        Minimum duration of one repeat [s].
    rk4_steps_c : int
        Steps per call of the C RK4 loop.
    rk4_steps_py : int
        Steps per call of the Python RK4 loop (and of the agreement check).
    """

    quick: bool
    repeats: int
    min_time: float
    rk4_steps_c: int
    rk4_steps_py: int


def log(message: str) -> None:
    """Progress message on stderr."""
    print(f"[bench] {message}", file=sys.stderr, flush=True)


def us(seconds: float) -> float:
    """Seconds to microseconds."""
    return seconds * 1e6


def start_state() -> np.ndarray:
    """The vehicle state of the per-call and RK4 figures (:data:`START_STATE`): at rest, y_w1 = 3 mm."""
    x = np.zeros(N_STATES)
    x[0] = 3e-3
    return x


def best_time(stmt: str, namespace: dict, settings: Settings) -> Timing:
    """Best per-execution time of ``stmt`` (a ``timeit`` statement).

    Parameters
    ----------
    stmt : str
        Statement to time, evaluated in ``namespace``.
    namespace : dict
        Globals of the statement.
    settings : Settings
        Number of repeats and minimum duration of one repeat.

    Returns
    -------
    Timing
        The best time of one execution and the repetitions behind it.
    """
    timer = timeit.Timer(stmt, globals=namespace)
    number = 1
    while True:  # calibration: grow N until one repeat lasts min_time
        elapsed = timer.timeit(number)
        if elapsed >= settings.min_time:
            break
        grow = settings.min_time / max(elapsed, 1e-9) * 1.1
        number = max(number * 2, int(number * min(grow, 100.0)))
    runs = [elapsed / number] + [t / number for t in timer.repeat(settings.repeats - 1, number)]
    return Timing(min(runs), number, settings.repeats, runs)


def timed(fn: Callable[[], T], repeats: int = 1) -> tuple[float, T]:
    """Best wall time of ``repeats`` calls of ``fn`` (for runs too long for :func:`best_time`).

    Returns
    -------
    (float, object)
        The best time of one call [s] and the result of the last call.
    """
    best, out = np.inf, None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


@contextmanager
def cache_dir(path: Path) -> Iterator[Path]:
    """Point ``$RAILSIM_CACHE`` at ``path`` for the duration of the block."""
    old = os.environ.get("RAILSIM_CACHE")
    os.environ["RAILSIM_CACHE"] = str(path)
    try:
        yield path
    finally:
        if old is None:
            os.environ.pop("RAILSIM_CACHE", None)
        else:
            os.environ["RAILSIM_CACHE"] = old


def fresh_process(code: str, args: list[str], cache: Path) -> dict:
    """Run ``code`` in a new interpreter with cache ``cache``; return its JSON output plus the wall time."""
    env = {**os.environ, "RAILSIM_CACHE": str(cache)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-c", code, *args], env=env, capture_output=True, text=True, check=False)
    wall = time.perf_counter() - t0
    if proc.returncode != 0:
        raise RuntimeError(f"fresh-process benchmark failed:\n{proc.stderr}")
    return {**json.loads(proc.stdout.strip().splitlines()[-1]), "wall": wall}


def machine_info() -> dict:
    """Platform, Python, CPU and tool versions of this machine."""
    import Cython
    import scipy
    import sympy

    cpu = platform.processor()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    return {
        "platform": platform.platform(),
        "machine": platform.machine(),
        "cpu": cpu,
        "cpu_count": os.cpu_count(),
        "cpu_usable": usable,
        "python": platform.python_version(),
        "python_implementation": platform.python_implementation(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "sympy": sympy.__version__,
        "cython": Cython.__version__,
        "cc": sysconfig.get_config_var("CC") or "cc",
    }


def write_json(path: Path, result: dict[str, Any]) -> None:
    """Write ``result`` to ``path`` as indented UTF-8 JSON, creating the directory."""
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(result, indent=2, ensure_ascii=False) + "\n")


def fmt(value: float | None, unit: str = "") -> str:
    """A number with three significant digits (and its unit)."""
    if value is None:
        return "—"
    if unit == "s" and abs(value) < 1:
        value, unit = value * 1e3, "ms"
    if unit == "rel" or (value != 0 and (abs(value) < 1e-3 or abs(value) >= 1e6)):
        text = f"{value:.1e}"
    elif abs(value) >= 100:
        text = f"{value:,.0f}"
    else:
        text = f"{value:.3g}"
    return f"{text} {unit}".strip() if unit not in ("", "rel") else text


def table(rows: list[Row]) -> str:
    """The rows as a plain-text table."""
    head = ("figure", "value", "baseline", "ratio", "target", "met?")
    body = []
    for r in rows:
        met = "—" if r.met is None else ("yes" if r.met else "NO")
        ratio = "—" if r.ratio is None else f"{r.ratio:,.0f}×" if r.ratio >= 1000 else f"{r.ratio:.3g}×"
        base = fmt(r.baseline, r.unit) if r.baseline is not None else "—"
        body.append((r.figure, fmt(r.value, r.unit), base, ratio, r.target or "—", met))
    widths = [max(len(line[i]) for line in [head, *body]) for i in range(len(head))]
    sep = "-+-".join("-" * w for w in widths)
    lines = [" | ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)), sep]
    for line in body:
        lines.append(
            " | ".join(
                c.ljust(w) if i in (0, 4) else c.rjust(w) for i, (c, w) in enumerate(zip(line, widths, strict=True))
            )
        )
    return "\n".join(lines)


def report(rows: list[Row], checks: list[Check]) -> str:
    """Table, baselines, notes and checks as text."""
    out = [table(rows), "", "baselines and notes:"]
    for r in rows:
        parts = [p for p in (f"baseline = {r.baseline_label}" if r.baseline_label else "", r.note) if p]
        if parts:
            out.append(f"  {r.figure}: {'; '.join(parts)}")
    out += ["", "checks:"]
    for c in checks:
        verdict = "info" if c.passed is None else ("ok" if c.passed else "FAILED")
        tol = f" (tolerance {c.tolerance:.0e})" if c.tolerance is not None else ""
        out.append(f"  [{verdict}] {c.name}: {c.value:.2e}{tol} — {c.detail}")
    return "\n".join(out)
