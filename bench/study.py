"""The paper's L25 study on a local pool (``make bench-study``), each figure beside a baseline from the same run.

Figures:

1. Parallel efficiency from 1 to 2 workers: cases 1–4 of the paper's L25
   (unsteady critical speed each) on one worker (the baseline) and on two,
   each in a fresh directory; efficiency = T1 / (2 T2), target ≥ 85 %.
2. The whole L25 study (25 cases and the nominal vehicle) on 2 workers,
   target ≤ 10 min; the baseline is the serial estimate, 26 × the mean case
   time of run 1.

Prints a table and writes ``bench/results/study.json``.  Run as
``.venv/bin/python bench/study.py [--out DIR]`` (DIR keeps the study's cases;
default a temporary directory).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

from harness import write_json


def main() -> int:
    from railsim.studies.runner import run_study
    from railsim.studies.spec import PAPER_L25, load_study

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=None, help="directory for the study's cases")
    args = ap.parse_args()
    base = Path(args.out or tempfile.mkdtemp(prefix="railsim-bench-study-"))
    spec = load_study(PAPER_L25)
    t = {}
    runs = {}
    for workers in (1, 2):
        start = time.perf_counter()
        runs[workers] = run_study(spec, base / f"subset_{workers}", workers=workers, only=[1, 2, 3, 4])
        t[workers] = time.perf_counter() - start
    efficiency = t[1] / (2 * t[2])
    same = [r["response"] for r in runs[1].records] == [r["response"] for r in runs[2].records]
    start = time.perf_counter()
    full = run_study(spec, base / "l25", workers=2)
    t_full = time.perf_counter() - start
    serial = 26 * t[1] / 4
    ok = [r for r in full.records if r["status"] == "ok"]
    values = [r["response"] for r in ok if r["case"] != 0]
    rows = [
        (
            "parallel efficiency 1 -> 2 workers (cases 1-4)",
            f"{100 * efficiency:.1f} %",
            f"T1 {t[1]:.0f} s, T2 {t[2]:.0f} s",
            "≥ 85 %",
            efficiency >= 0.85,
        ),
        (
            "paper's L25 on 2 workers",
            f"{t_full / 60:.1f} min",
            f"serial estimate {serial / 60:.1f} min",
            "≤ 10 min",
            t_full <= 600,
        ),
    ]
    print(f"{'figure':<50} | {'value':>10} | {'baseline':<32} | {'target':<9} | met?")
    for name, value, baseline, target, met in rows:
        print(f"{name:<50} | {value:>10} | {baseline:<32} | {target:<9} | {'yes' if met else 'NO'}")
    print(f"identical responses on 1 and 2 workers: {same}")
    if values:
        print(
            f"L25: {len(ok)} of {len(full.records)} cases ok; unsteady critical speed {min(values):.1f} to "
            f"{max(values):.1f} km/h, variation range {100 * (max(values) - min(values)) / min(values):.1f} %"
        )
    result = {
        "efficiency": efficiency,
        "t1_s": t[1],
        "t2_s": t[2],
        "identical": same,
        "l25_s": t_full,
        "l25_ok": len(ok),
        "l25_cases": len(full.records),
        "l25_responses": {r["case"]: r["response"] for r in full.records},
        "out": str(base),
    }
    dest = Path(__file__).with_name("results") / "study.json"
    write_json(dest, result)
    print(f"wrote {dest}; cases in {base}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
