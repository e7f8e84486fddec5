"""``railsim export RUN.nc --csv FILE``: a result file as CSV, one row per time step.

Columns: ``time [s]`` first, then the states, the output channels (when the
run was saved with ``--outputs``) and, for a run on a stored track table, the
track under the car body's centre (``track_distance``, ``alignment``, ...),
each headed ``name [unit]`` (SI).  Values are printed exactly (the shortest
text that reads back as the same float64).  ``--csv -`` writes to standard
output; a file is written atomically.  ``--columns y_w1,Q_L1`` selects columns
(time stays first).  See :mod:`railsim.running.export`.
"""

from __future__ import annotations

import argparse

from railsim.cli.common import add_common, print_json
from railsim.cli.output_paths import check_output_file
from railsim.errors import InputError, UsageError


def add_export_parser(sub, epilog: str) -> None:
    """Add ``railsim export``."""
    p = sub.add_parser(
        "export",
        help="a result file (railsim simulate --out) as CSV, one row per time step",
        epilog=epilog,
        description="Write the time series of a result file as CSV: time, states, output channels, track.",
    )
    add_common(p)
    p.add_argument("run", metavar="RUN.nc", help="a result file written by railsim simulate --out")
    p.add_argument(
        "--csv", required=True, metavar="FILE", help="the CSV file to write (.csv), or - for standard output"
    )
    p.add_argument(
        "--columns",
        metavar="A,B,...",
        default=None,
        help="only these columns, in this order, after time (default: all; see the header of a full export)",
    )


def cmd_export(args: argparse.Namespace) -> int:
    """``railsim export``: read the run, write its CSV; ``--json``: ``csv``, ``run``, ``rows``, ``columns``."""
    from railsim.running.export import time_series, write_table
    from railsim.running.result import SimulationResult

    if args.param or args.params:
        raise UsageError("--param/--params: export writes the run as it was computed; its parameters are in the file")
    to_stdout = args.csv == "-"
    if to_stdout and args.json:
        raise UsageError("--json and --csv - both write to standard output: give --csv FILE")
    if not to_stdout:
        check_output_file("--csv", args.csv, (".csv",))
    columns = None
    if args.columns is not None:
        columns = [c.strip() for c in args.columns.split(",")]
        if not all(columns):
            raise UsageError(f"--columns {args.columns!r}: an empty column name")
    result = SimulationResult.load(args.run)
    try:
        table = time_series(result, columns)  # an unknown column fails here, before anything is written
    except InputError as exc:
        raise type(exc)(f"{args.run}: {exc}") from None
    rows = write_table(table, args.csv)
    if args.json:
        print_json({"csv": args.csv, "run": args.run, "rows": rows, "columns": [c.header for c in table]})
    elif not to_stdout:
        print(f"{args.csv}: {rows} rows (one per time step) x {len(table)} columns: time, {_kinds(table)}")
    return 0


def _kinds(table) -> str:
    """``62 states, 144 outputs`` — how many columns of each kind besides time."""
    counts: dict[str, int] = {}
    for c in table[1:]:
        counts[c.kind] = counts.get(c.kind, 0) + 1
    plural = {"state": "states", "output": "outputs", "track": "track channels"}
    return ", ".join(f"{n} {plural.get(k, k)}" for k, n in counts.items()) or "no other columns"
