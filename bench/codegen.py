"""Code generation: the vehicle cold and unchanged, a numbers-only spec edit, and ``build_ode`` of Lorenz-63.

Figures (value | baseline):

1. Cold regeneration of the vehicle (derive, emit, compile into an empty
   cache) | the derive + lambdify set-up of the RHS baseline.
2. The unchanged second ``generate`` + ``compile_generated`` (BUILD_KEY fast
   path and cache hit), in this process and in a fresh one | the cold run.
3. A numbers-only spec edit (K_px doubled) loaded in a fresh process, the
   compiled module reused | the cold run.
4. ``build_ode`` of Lorenz-63 cached, in this process and in a fresh one | cold.

``--quick`` skips 1–3 (rows marked skipped).  The cold builds use fresh
temporary cache and output directories.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path

from harness import Row, Settings, cache_dir, fresh_process, log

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
from modelgen.generated import DEFAULT_SPEC, compile_generated, generate
t1 = time.perf_counter()
report = generate(DEFAULT_SPEC, sys.argv[1])
compile_generated(sys.argv[1], "paper_vehicle")
t2 = time.perf_counter()
print(json.dumps({"import": t1 - t0, "calls": t2 - t1, "up_to_date": report.up_to_date}))
"""

FRESH_EDITED_SPEC = """
import json, sys, time
t0 = time.perf_counter()
from modelgen.generated import runtime_values
from railsim.model.vehicle import VehicleModel, vehicle_library
t1 = time.perf_counter()
model = VehicleModel(vehicle_library(sys.argv[1]), runtime_values(sys.argv[1]))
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


def bench_vehicle_codegen(
    model, lam_setup: float, rhs_times: tuple[float, float], settings: Settings, rows: list[Row]
) -> None:
    """Cold regeneration of the vehicle, the unchanged second run and the numbers-only spec edit.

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
    from modelgen.generated import DEFAULT_SPEC, compile_generated, generate

    with tempfile.TemporaryDirectory(prefix="railsim-bench-") as tmp, cache_dir(Path(tmp) / "cache") as cache:
        cache.mkdir()
        out_dir = Path(tmp) / "generated"
        log("cold vehicle regeneration: generate(force=True) + compile_generated into an empty cache")
        t0 = time.perf_counter()
        report = generate(DEFAULT_SPEC, out_dir, force=True)
        t1 = time.perf_counter()
        library = compile_generated(out_dir, "paper_vehicle")
        t2 = time.perf_counter()
        cold = t2 - t0
        if report.up_to_date:
            raise RuntimeError("generate(force=True) took the fast path")
        same = library.metadata["fingerprint"] == model.fingerprint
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
                f"generate {t4 - t3:.3f} s (up to date), compile_generated {t5 - t4:.3f} s (in-process library memo)",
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
                f"the two calls incl. SymPy import and library load; import modelgen.generated "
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
    """``build_ode`` of Lorenz-63 cold and cached (same and fresh process).

    The cold build compiles the model's C file alone (the runtime is
    precompiled).  Its baseline is the previous design, which compiled the
    runtime's Cython wrapper with every model: this cold build plus one
    cythonize + C compile of ``modelgen/runtime/_runtime.pyx``, timed here.
    """
    from baselines import runtime_compile_seconds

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
        log("baseline: the runtime's Cython wrapper compiled once more, as the previous design did per model")
        runtime = runtime_compile_seconds(Path(tmp) / "runtime")
    before = cold + runtime
    rows.append(
        Row(
            "build_ode Lorenz-63, cold (empty cache)",
            cold,
            "s",
            before,
            "+ the runtime compiled per model (previous design)",
            before / cold,
            "≤ 3 s",
            cold <= 3,
            f"derive, emit, C compile of the model file alone; the runtime's cythonize + compile {runtime:.1f} s",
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
            note="in-process library memo",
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
            note=f"disk cache hit, library load; import modelgen.ode {fresh['import']:.2f} s; "
            f"whole process {fresh['wall']:.2f} s",
        )
    )
