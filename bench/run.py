"""Speed figures of the compiled vehicle, each beside a baseline measured in the same run.

Run as ``.venv/bin/python bench/run.py [--quick] [--out bench/results/latest.json]``.

Figures (value | baseline):

1. Vehicle right-hand side, µs/call: ``model.core.rhs`` and ``model.rhs`` |
   the same equations through ``sympy.lambdify`` (:class:`modelgen.numeric.LambdifiedSystem`).
2. Vehicle Jacobian, µs/call: ``model.core.jacobian`` | central finite
   differences of the compiled RHS in Python/NumPy (2 calls per column).
3. RK4, µs/step and simulated seconds per wall second at dt = 1e-4 s:
   ``model.core.rk4`` (the C loop) | a Python RK4 loop calling ``model.core.rhs``.
4. Code generation: cold regeneration of the vehicle (derive, emit, compile
   into an empty cache) | the derive + lambdify set-up of the baseline; the
   unchanged second ``generate`` + ``compile_generated`` (BUILD_KEY fast path
   and cache hit, in this process and in a fresh one) | the cold run;
   ``build_ode`` of Lorenz-63 cached | cold.
5. Python call overhead for context: ``np.empty(62)``.

Every time is the best of several repeats of N calls, N chosen so that one
repeat lasts at least ``min_time`` (0.2 s; 0.1 s with ``--quick``).  The
ratio column is baseline ÷ value for times (above 1: faster than the
baseline) and value ÷ baseline for throughputs.  ``--quick`` skips the cold
vehicle regeneration and the warm path that depends on it.

The model is loaded with the cache of ``$RAILSIM_CACHE`` (as ``make bench``
sets it); the cold builds use fresh temporary cache directories.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys
import sysconfig
import tempfile
import time
import timeit
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "bench" / "results" / "latest.json"
N_STATES = 62
DT = 1e-4
LORENZ = (
    "lorenz",
    ["x", "y", "z"],
    ["sigma*(y - x)", "x*(rho - z) - y", "x*y - beta*z"],
    {"sigma": 10.0, "rho": 28.0, "beta": 8.0 / 3.0},
)

# Timed inside a fresh interpreter: the second run of a user's session.
FRESH_VEHICLE = """
import json, sys, time
t0 = time.perf_counter()
from modelgen.vehicle import DEFAULT_SPEC, compile_generated, generate
t1 = time.perf_counter()
report = generate(DEFAULT_SPEC, sys.argv[1])
compile_generated(sys.argv[1], "paper_vehicle")
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "calls": t2 - t1, "up_to_date": report.up_to_date}))
"""

FRESH_EDITED_SPEC = """
import json, sys, time
t0 = time.perf_counter()
from modelgen.vehicle import runtime_values
from railsim.vehicle import VehicleModel, vehicle_extension
t1 = time.perf_counter()
model = VehicleModel(vehicle_extension(sys.argv[1]), runtime_values(sys.argv[1]))
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "calls": t2 - t1, "K_px": model.params["K_px"],
                  "sympy": "sympy" in sys.modules}))
"""

FRESH_LORENZ = """
import json, sys, time
t0 = time.perf_counter()
from modelgen.ode import build_ode
t1 = time.perf_counter()
build_ode(*json.loads(sys.argv[1]))
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "calls": t2 - t1}))
"""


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


def max_rel_diff(a: np.ndarray, ref: np.ndarray, floor: float = 1e-9) -> tuple[float, float]:
    """Largest relative difference of ``a`` from ``ref``.

    Returns
    -------
    elementwise : float
        max |a - ref| / |ref| over the entries with |ref| > floor · max|ref|
        (smaller entries are round-off of cancelling terms).
    normwise : float
        max |a - ref| / max |ref|.
    """
    scale = float(np.max(np.abs(ref))) or 1.0
    diff = np.abs(a - ref)
    big = np.abs(ref) > floor * scale
    elementwise = float(np.max(diff[big] / np.abs(ref[big]))) if big.any() else 0.0
    return elementwise, float(np.max(diff)) / scale


def fd_jacobian(rhs: Callable, t: float, x: np.ndarray, rel_step: float = 6e-6) -> np.ndarray:
    """Central finite-difference Jacobian of ``rhs`` at (t, x): two RHS calls per column.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> ndarray``.
    t : float
        Time.
    x : numpy.ndarray
        State (not modified).
    rel_step : float
        Step relative to max(1, |x_j|) (about the cube root of the machine epsilon).

    Returns
    -------
    numpy.ndarray
        df/dx, shape (n, n).
    """
    n = x.shape[0]
    jac = np.empty((n, n))
    xp = np.array(x, dtype=float)
    for j in range(n):
        xj = xp[j]
        h = rel_step * max(1.0, abs(xj))
        xp[j] = xj + h
        fp = rhs(t, xp)
        xp[j] = xj - h
        fm = rhs(t, xp)
        xp[j] = xj
        jac[:, j] = (fp - fm) / (2.0 * h)
    return jac


def python_rk4(rhs: Callable, t0: float, x0: np.ndarray, dt: float, nsteps: int) -> np.ndarray:
    """Classical RK4 in a Python loop, with the arithmetic of the C loop ``rt_rk4``.

    Parameters
    ----------
    rhs : callable
        ``rhs(t, x) -> ndarray``.
    t0 : float
        Initial time [s].
    x0 : numpy.ndarray
        Initial state.
    dt : float
        Step [s].
    nsteps : int
        Number of steps.

    Returns
    -------
    numpy.ndarray
        The state after ``nsteps`` steps.
    """
    x = np.array(x0, dtype=float)
    half = 0.5 * dt
    sixth = dt / 6.0
    for step in range(nsteps):
        t = t0 + step * dt
        k1 = rhs(t, x)
        k2 = rhs(t + half, x + half * k1)
        k3 = rhs(t + half, x + half * k2)
        k4 = rhs(t + dt, x + dt * k3)
        x = x + sixth * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
    return x


def us(seconds: float) -> float:
    """Seconds to microseconds."""
    return seconds * 1e6


def bench_calls(model, lam, settings: Settings, rows: list[Row], checks: list[Check]) -> tuple[float, float]:
    """Figures 1, 2 and 5: RHS and Jacobian per call, and the Python call overhead.

    Returns
    -------
    (float, float)
        Best time of one compiled and of one lambdified RHS call [s].
    """
    x = np.zeros(N_STATES)
    x[0] = 3e-3
    p = model.core.p
    f = model.rhs(0.0, x)
    f_ref = lam.rhs(0.0, x, p)
    scale = float(np.max(np.abs(f_ref)))
    close = bool(np.allclose(f, f_ref, rtol=1e-9, atol=1e-12 * scale))
    elem, norm = max_rel_diff(f, f_ref)
    checks.append(
        Check(
            "RHS: model.rhs vs lambdify (max rel diff)",
            elem,
            1e-9,
            close,
            f"elementwise over |ref| > 1e-9·max|ref|; normwise {norm:.1e}; "
            f"allclose(rtol=1e-9, atol=1e-12·max|ref|) = {close}",
        )
    )
    assert close, f"compiled RHS disagrees with lambdify: max rel diff {elem:.3e}"

    ns = {
        "np": np,
        "core": model.core,
        "model": model,
        "lam": lam,
        "x": x,
        "p": p,
        "fd_jacobian": fd_jacobian,
        "n": N_STATES,
    }
    log("timing np.empty, RHS (compiled, wrapper, lambdify), Jacobian (exact, FD)")
    t_empty = best_time("np.empty(n)", ns, settings)
    t_core = best_time("core.rhs(0.0, x)", ns, settings)
    t_wrap = best_time("model.rhs(0.0, x)", ns, settings)
    t_lam = best_time("lam.rhs(0.0, x, p)", ns, settings)
    t_jac = best_time("core.jacobian(0.0, x)", ns, settings)
    t_fd = best_time("fd_jacobian(core.rhs, 0.0, x)", ns, settings)

    rows.append(
        Row("Python call overhead: np.empty(62)", us(t_empty.best), "µs", note=f"context only; {t_empty.describe()}")
    )
    speed_core = t_lam.best / t_core.best
    rows.append(
        Row(
            "RHS model.core.rhs (Cython)",
            us(t_core.best),
            "µs",
            us(t_lam.best),
            "sympy.lambdify (LambdifiedSystem)",
            speed_core,
            "≤ 2 µs and ≥ 50×",
            t_core.best <= 2e-6 and speed_core >= 50,
            f"{t_core.describe()}; baseline {t_lam.describe()}",
        )
    )
    speed_wrap = t_lam.best / t_wrap.best
    rows.append(
        Row(
            "RHS model.rhs (Python wrapper)",
            us(t_wrap.best),
            "µs",
            us(t_lam.best),
            "sympy.lambdify (LambdifiedSystem)",
            speed_wrap,
            "≥ 50×",
            speed_wrap >= 50,
            t_wrap.describe(),
        )
    )
    rows.append(
        Row(
            "Jacobian model.core.jacobian",
            us(t_jac.best),
            "µs",
            us(t_fd.best),
            "central FD of core.rhs (124 calls)",
            t_fd.best / t_jac.best,
            "≤ 20 µs",
            t_jac.best <= 20e-6,
            f"{t_jac.describe()}; baseline {t_fd.describe()}",
        )
    )

    jac = model.core.jacobian(0.0, x)
    jac_fd = fd_jacobian(model.core.rhs, 0.0, x)
    checks.append(
        Check(
            "Jacobian: exact vs central FD (normwise rel diff)",
            max_rel_diff(jac_fd, jac)[1],
            None,
            None,
            "max|J_fd - J| / max|J|; informational (FD truncation and round-off)",
        )
    )
    return t_core.best, t_lam.best


def bench_rk4(model, rhs_call: float, settings: Settings, rows: list[Row], checks: list[Check]) -> None:
    """Figure 3: the C RK4 loop against a Python RK4 loop, same initial state.

    ``rhs_call`` (one ``core.rhs`` call from Python [s]) splits the figures
    into RHS work and call overhead in the notes.
    """
    x0 = np.zeros(N_STATES)
    x0[0] = 3e-3
    core = model.core
    n_c, n_py = settings.rk4_steps_c, settings.rk4_steps_py

    _, xs, taken = core.rk4(0.0, x0, DT, n_py, n_py)
    x_py = python_rk4(core.rhs, 0.0, x0, DT, n_py)
    if taken != n_py:
        raise RuntimeError(f"C RK4 stopped after {taken} of {n_py} steps (non-finite state)")
    elem, norm = max_rel_diff(xs[-1], x_py)
    checks.append(
        Check(
            f"RK4: C loop vs Python loop, final state after {n_py} steps (max rel diff)",
            elem,
            1e-9,
            elem <= 1e-9,
            f"elementwise over |ref| > 1e-9·max|ref|; normwise {norm:.1e}",
        )
    )

    log(f"timing RK4: C loop ({n_c} steps/call), Python loop ({n_py} steps/call)")
    ns = {"core": core, "x0": x0, "dt": DT, "n_c": n_c, "n_py": n_py, "python_rk4": python_rk4}
    t_c = best_time("core.rk4(0.0, x0, dt, n_c, n_c)", ns, settings)
    t_py = best_time("python_rk4(core.rhs, 0.0, x0, dt, n_py)", ns, settings)
    step_c, step_py = t_c.best / n_c, t_py.best / n_py
    speed = step_py / step_c
    rows.append(
        Row(
            "RK4 core.rk4 (C loop), per step",
            us(step_c),
            "µs",
            us(step_py),
            "Python RK4 loop calling core.rhs",
            speed,
            "≤ 10 µs and ≥ 5×",
            step_c <= 10e-6 and speed >= 5,
            f"{n_c} steps/call, output every {n_c}; {t_c.describe()} calls; "
            f"baseline {n_py} steps/call, {t_py.describe()}; a C step is 4 RHS evaluations, "
            f"≤ {us(step_c) / 4:.2f} µs each, vs {us(rhs_call):.2f} µs per core.rhs call from Python, "
            f"so the Python loop's extra cost is {us(step_py - 4 * rhs_call):.2f} µs/step of NumPy "
            f"arithmetic plus {us(4 * rhs_call - step_c):.2f} µs/step of call overhead",
        )
    )
    rows.append(
        Row(
            "RK4 simulated s per wall s (dt = 1e-4 s)",
            DT / step_c,
            "s/s",
            DT / step_py,
            "Python RK4 loop calling core.rhs",
            speed,
            "≥ 10 (≡ 10 µs/step)",
            DT / step_c >= 10,
        )
    )
    rows.append(
        Row(
            "RK4 agreement C vs Python (final state)",
            elem,
            "rel",
            target="≤ 1e-9",
            met=elem <= 1e-9,
            note=f"{n_py} steps from y_w1 = 3 mm; normwise {norm:.1e}",
        )
    )


def bench_vehicle_codegen(
    model, lam_setup: float, rhs_times: tuple[float, float], settings: Settings, rows: list[Row]
) -> None:
    """Figure 4 (vehicle): cold regeneration and the unchanged second run.

    ``rhs_times`` (compiled, lambdified RHS call [s]) gives the number of RHS
    calls after which the cold build has paid for itself against lambdify.
    """
    if settings.quick:
        note = "skipped (--quick)"
        rows.append(
            Row(
                "Vehicle cold regeneration (generate + compile)",
                None,
                "s",
                lam_setup,
                "derive + lambdify set-up",
                target="≤ 90 s",
                note=note,
            )
        )
        rows.append(Row("Vehicle unchanged rerun, same process", None, "s", target="≤ 2 s", note=note))
        rows.append(Row("Vehicle unchanged rerun, fresh process", None, "s", target="≤ 2 s", note=note))
        rows.append(Row("Numbers-only spec edit, fresh process", None, "s", target="< 1 s", note=note))
        return
    from modelgen.vehicle import DEFAULT_SPEC, compile_generated, generate

    with tempfile.TemporaryDirectory(prefix="railsim-bench-") as tmp, cache_dir(Path(tmp) / "cache") as cache:
        cache.mkdir()
        out_dir = Path(tmp) / "generated"
        log("cold vehicle regeneration: generate(force=True) + compile_generated into an empty cache")
        t0 = time.perf_counter()
        report = generate(DEFAULT_SPEC, out_dir, force=True)
        t1 = time.perf_counter()
        ext = compile_generated(out_dir, "paper_vehicle")
        t2 = time.perf_counter()
        cold = t2 - t0
        if report.up_to_date:
            raise RuntimeError("generate(force=True) took the fast path")
        same = ext.FINGERPRINT == model.fingerprint
        break_even = (cold - lam_setup) / (rhs_times[1] - rhs_times[0])
        rows.append(
            Row(
                "Vehicle cold regeneration (generate + compile)",
                cold,
                "s",
                lam_setup,
                "derive + lambdify set-up",
                lam_setup / cold,
                "≤ 90 s",
                cold <= 90,
                f"generate {t1 - t0:.1f} s, compile {t2 - t1:.1f} s; "
                f"pays for itself against lambdify after {break_even:,.0f} RHS calls; "
                f"fingerprint {'matches' if same else 'DIFFERS from'} the loaded model",
            )
        )

        log("unchanged rerun: generate (BUILD_KEY fast path) + compile_generated (cache hit)")
        t3 = time.perf_counter()
        again = generate(DEFAULT_SPEC, out_dir)
        t4 = time.perf_counter()
        compile_generated(out_dir, "paper_vehicle")
        t5 = time.perf_counter()
        warm = t5 - t3
        if not again.up_to_date:
            raise RuntimeError("second generate() did not take the BUILD_KEY fast path")
        rows.append(
            Row(
                "Vehicle unchanged rerun, same process",
                warm,
                "s",
                cold,
                "cold regeneration",
                cold / warm,
                "≤ 2 s",
                warm <= 2,
                f"generate {t4 - t3:.3f} s (up to date), compile_generated {t5 - t4:.3f} s (in-process module memo)",
            )
        )

        log("unchanged rerun in a fresh interpreter")
        fresh = fresh_process(FRESH_VEHICLE, [str(out_dir)], cache)
        if not fresh["up_to_date"]:
            raise RuntimeError("fresh-process generate() did not take the BUILD_KEY fast path")
        rows.append(
            Row(
                "Vehicle unchanged rerun, fresh process",
                fresh["calls"],
                "s",
                cold,
                "cold regeneration",
                cold / fresh["calls"],
                "≤ 2 s",
                fresh["calls"] <= 2,
                f"the two calls incl. SymPy import and .so load; import modelgen.vehicle "
                f"{fresh['import']:.2f} s; whole process {fresh['wall']:.2f} s",
            )
        )

        log("numbers-only spec edit (K_px doubled) loaded in a fresh interpreter: the compiled module is reused")
        edited = Path(tmp) / "edited.toml"
        edited.write_text(DEFAULT_SPEC.read_text().replace("K_px = { value = 1.068e7", "K_px = { value = 2.136e7", 1))
        fresh = fresh_process(FRESH_EDITED_SPEC, [str(edited)], cache)
        if fresh["K_px"] != 2.136e7:
            raise RuntimeError("the edited spec's K_px did not reach the model")
        rows.append(
            Row(
                "Numbers-only spec edit, fresh process",
                fresh["calls"],
                "s",
                cold,
                "cold regeneration",
                cold / fresh["calls"],
                "< 1 s",
                fresh["calls"] < 1,
                f"load_vehicle(spec=...) without the contact table: structure key, cache hit, values from the spec "
                f"({'SymPy imported' if fresh['sympy'] else 'no SymPy'}); imports {fresh['import']:.2f} s",
            )
        )


def bench_lorenz(settings: Settings, rows: list[Row]) -> None:
    """Figure 4 (Lorenz-63): ``build_ode`` cold and cached."""
    from modelgen.ode import build_ode

    with tempfile.TemporaryDirectory(prefix="railsim-bench-") as tmp, cache_dir(Path(tmp) / "cache") as cache:
        cache.mkdir()
        log("build_ode Lorenz-63 into an empty cache")
        t0 = time.perf_counter()
        build_ode(*LORENZ)
        t1 = time.perf_counter()
        build_ode(*LORENZ)
        t2 = time.perf_counter()
        cold, warm = t1 - t0, t2 - t1
        fresh = fresh_process(FRESH_LORENZ, [json.dumps(LORENZ)], cache)
    rows.append(
        Row(
            "build_ode Lorenz-63, cold (empty cache)",
            cold,
            "s",
            warm,
            "cached, same process",
            warm / cold,
            "",
            None,
            "derive, emit, Cython + C compile",
        )
    )
    rows.append(
        Row(
            "build_ode Lorenz-63, cached, same process",
            warm,
            "s",
            cold,
            "cold",
            cold / warm,
            note="in-process module memo",
        )
    )
    rows.append(
        Row(
            "build_ode Lorenz-63, cached, fresh process",
            fresh["calls"],
            "s",
            cold,
            "cold",
            cold / fresh["calls"],
            note=f"disk cache hit, .so load; import modelgen.ode {fresh['import']:.2f} s; "
            f"whole process {fresh['wall']:.2f} s",
        )
    )


def bench_dopri5(model, settings: Settings, rows: list[Row]) -> None:
    """DOPRI5 on the vehicle with and without the Poincaré event (y_w1 = 0, falling)."""
    from railsim.equilibrium import initial_state

    x0 = initial_state(model)
    k = model.state_names.index("y_w1")
    t_end = 1.0 if settings.quick else 3.0
    best = {}
    for label, events in (("plain", ()), ("event", ((k, 0.0, -1),))):
        times = []
        for _ in range(3):
            t0 = time.perf_counter()
            r = model.core.dopri5(0.0, x0, t_end, rtol=1e-7, atol=1e-10, out_dt=1e-3, events=events)
            times.append(time.perf_counter() - t0)
        best[label] = (min(times), r)
    plain, event = best["plain"], best["event"]
    rows.append(
        Row(
            "DOPRI5 with the Poincaré event (vehicle)",
            event[0],
            "s",
            plain[0],
            "plain DOPRI5, same run",
            event[0] / plain[0],
            "≤ 2× plain",
            event[0] <= 2 * plain[0],
            f"{t_end:g} s simulated, rtol 1e-7; {event[1]['event_t'].size} crossings; RHS calls "
            f"{event[1]['rhs_calls']} vs {plain[1]['rhs_calls']}; {plain[1]['steps']} steps",
        )
    )


def bench_stability(rows: list[Row]) -> None:
    """The vehicle's linear critical speed: equilibrium, sweep and Brent refinement."""
    import railsim
    from railsim.stability import eigen_analysis, linear_critical_speed

    model = railsim.load_vehicle(aero="none")
    t0 = time.perf_counter()
    crit = linear_critical_speed(model, v_min=300 / 3.6, v_max=1500 / 3.6)
    elapsed = time.perf_counter() - t0
    t1 = time.perf_counter()
    eigen_analysis(model, crit.point.x_eq)
    one = time.perf_counter() - t1
    rows.append(
        Row(
            "Linear critical speed (sweep + refinement)",
            elapsed,
            "s",
            one,
            "one eigen-analysis",
            None,
            "≤ 2 s",
            elapsed <= 2.0,
            f"{3.6 * crit.speed:.1f} km/h, {crit.frequency_hz:.2f} Hz, {crit.mode}",
        )
    )


def bench_contact(settings: Settings, rows: list[Row]) -> None:
    """Contact tables: building them from profiles, and the cost of their look-ups in an RHS call."""
    import sympy as sp

    from modelgen.build import cached_build
    from modelgen.channels import CONTACT_CHANNELS, RHS_CHANNELS
    from modelgen.runtime_functions import table_channel
    from modelgen.system import ExplicitSystem
    from railsim.contact.geometry import contact_geometry, geometry_table
    from railsim.contact.profiles import rail_60e1, s1002
    from railsim.contact.tables import conical_table

    log("contact tables: S1002/60E1 1:40 over 2001 lateral positions")
    y = np.linspace(-0.01, 0.01, 2001)
    wheel, rail = s1002(0.43), rail_60e1()
    contact_geometry(wheel, rail, y[:11])  # imports and caches outside the timing
    best, best_conical = np.inf, np.inf
    for _ in range(2 if settings.quick else 3):
        t0 = time.perf_counter()
        geometry_table(contact_geometry(wheel, rail, y)).cubic_coefficients()
        t1 = time.perf_counter()
        conical_table(0.05, y_max=0.01, n=2001).cubic_coefficients()
        t2 = time.perf_counter()
        best, best_conical = min(best, t1 - t0), min(best_conical, t2 - t1)
    rows.append(
        Row(
            "Contact table, 2001 positions (S1002/60E1)",
            best,
            "s",
            best_conical,
            "analytic conical table, same grid",
            None,
            "≤ 2 s",
            best <= 2.0,
            "profiles → contact points, roll, curvatures, Hertz, Kalker → cubic coefficients",
        )
    )
    from railsim.contact import equivalent_conicity

    g = contact_geometry(wheel, rail, y)
    best_eq = np.inf
    for _ in range(20):
        t0 = time.perf_counter()
        lam = equivalent_conicity(g.y, g.delta_r, 0.003, g.nominal_radius, g.contact_spacing)
        best_eq = min(best_eq, time.perf_counter() - t0)
    rows.append(
        Row(
            "EN 15302 equivalent conicity, one call on 2001 points",
            best_eq,
            "s",
            best,
            "the contact table it is read from",
            None,
            "≤ 5 ms",
            best_eq <= 5e-3,
            f"S1002/60E1 1:40 Δr(y), amplitude 3 mm: λ = {lam:.3f}; best of 20 (was a timed test)",
        )
    )
    # look-up cost: one model reading every channel (and the two first derivatives) of four wheelsets,
    # beside the same model without look-ups
    ys = sp.symbols("y1:5", real=True)
    lookups = []
    for q in ys:
        e = sum(table_channel(0, CONTACT_CHANNELS.index(c), 0, c)(q) for c in (*RHS_CHANNELS, "phi_w", "z_w"))
        e += table_channel(0, CONTACT_CHANNELS.index("phi_w"), 1, "phi_w")(q)
        e += table_channel(0, CONTACT_CHANNELS.index("z_w"), 1, "z_w")(q)
        lookups.append(e)
    with_tables, _ = cached_build(ExplicitSystem("bench_lookups", list(ys), [], lookups))
    without, _ = cached_build(ExplicitSystem("bench_no_lookups", list(ys), [], [2 * q for q in ys]))
    m1 = with_tables.CompiledModel()
    tab = geometry_table(contact_geometry(wheel, rail, y))
    m1.set_cubic_table(0, float(tab.y[0]), tab.dy, tab.cubic_coefficients())
    m0 = without.CompiledModel()
    x = np.array([1e-3, -2e-3, 3e-4, 2.5e-3])
    t_with = best_time("m.rhs(0.0, x)", {"m": m1, "x": x}, settings)
    t_without = best_time("m.rhs(0.0, x)", {"m": m0, "x": x}, settings)
    added = t_with.best - t_without.best
    rows.append(
        Row(
            "Contact look-ups added to an RHS call",
            us(added),
            "µs",
            us(t_without.best),
            "the same call without look-ups",
            None,
            "≤ 1 µs",
            added <= 1e-6,
            f"4 wheelsets x {len(RHS_CHANNELS) + 2} channels + 2 derivatives (what the vehicle RHS reads); "
            f"{t_with.describe()}",
        )
    )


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


def parse_args(argv: list[str] | None) -> argparse.Namespace:
    """Command-line options."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--quick", action="store_true", help="short run: 3 repeats of ≥ 0.1 s, no cold vehicle regeneration"
    )
    ap.add_argument("--strict", action="store_true", help="exit with status 1 when a target is not met")
    ap.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"JSON output (default {DEFAULT_OUT})")
    return ap.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark, print the table and write the JSON file.

    Returns
    -------
    int
        1 when an agreement check fails (with ``--strict``, also when a target
        is not met), 0 otherwise.
    """
    args = parse_args(argv)
    start = time.perf_counter()
    settings = Settings(True, 3, 0.1, 2000, 500) if args.quick else Settings(False, 5, 0.2, 5000, 2000)

    import railsim
    from modelgen.derive import derive
    from modelgen.numeric import LambdifiedSystem, RuntimeTables
    from modelgen.spec import load_spec
    from modelgen.vehicle import DEFAULT_SPEC

    log("loading the vehicle")
    model = railsim.load_vehicle(aero="steady")
    log("baseline set-up: derive + lambdify")
    t0 = time.perf_counter()
    spec = load_spec(DEFAULT_SPEC)
    system = derive(spec).system()
    tab = model.contact_table
    tables = RuntimeTables(
        [(tab.y[0], tab.dy, tab.cubic_coefficients())],
        [(np.array(t.x), np.array(t.y)) for t in spec.tables.values() if t.kind == "pwl"],
    )
    lam = LambdifiedSystem(system, tables)
    lam_setup = time.perf_counter() - t0

    rows: list[Row] = []
    checks: list[Check] = []
    rhs_times = bench_calls(model, lam, settings, rows, checks)
    bench_rk4(model, rhs_times[0], settings, rows, checks)
    bench_vehicle_codegen(model, lam_setup, rhs_times, settings, rows)
    bench_lorenz(settings, rows)
    bench_contact(settings, rows)
    bench_dopri5(model, settings, rows)
    bench_stability(rows)
    from periodic import bench_periodic  # bench/periodic.py, beside this script
    from unsteady import bench_unsteady  # bench/unsteady.py

    for bench in (bench_periodic, bench_unsteady):
        more_rows, more_checks = bench(settings.quick, log)
        rows += [Row(**r) for r in more_rows]
        checks += [Check(**c) for c in more_checks]
    total = time.perf_counter() - start

    text = report(rows, checks)
    print(text)
    print(
        f"\ntotal {total:.1f} s{' (--quick)' if args.quick else ''}; model {model.name} "
        f"from {model.core.__class__.__module__}, fingerprint {model.fingerprint[:12]}"
    )

    result = {
        "machine": machine_info(),
        "settings": {
            **asdict(settings),
            "dt": DT,
            "rk4_every": "nsteps (2 output rows)",
            "initial_state": "zeros, y_w1 = 3 mm",
            "ratio": "baseline/value for times, value/baseline for throughputs",
        },
        "model": {
            "name": model.name,
            "module": model.core.__class__.__module__,
            "fingerprint": model.fingerprint,
            "n_states": model.n_states,
            "aero": model.aero,
            "lambdify_setup_s": lam_setup,
        },
        "rows": [asdict(r) for r in rows],
        "checks": [asdict(c) for c in checks],
        "table": text,
        "total_seconds": total,
        "timestamp": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(result, indent=2, ensure_ascii=False) + "\n")
    print(f"wrote {args.out}")
    failed = any(c.passed is False for c in checks) or (args.strict and any(r.met is False for r in rows))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
