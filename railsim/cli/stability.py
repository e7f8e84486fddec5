"""``railsim stability``: the linear-stability report (eigenvalues over a speed sweep)."""

from __future__ import annotations

import math

from railsim.cli.common import (
    load_model,
    parse_speeds,
    print_json,
)
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file
from railsim.errors import (
    UsageError,
)
from railsim.units import from_kmh


def cmd_stability(args) -> int:
    """``railsim stability``: check the options, analyse (:func:`railsim.stability.report.stability_report`), print.

    The sweep ``--speeds`` is in km/h, ``--smooth-mm`` in mm; the analysis
    takes m/s and m.  ``--json`` prints :meth:`~railsim.stability.report.StabilityReport.as_dict`.
    """
    from railsim.stability.report import stability_report

    speeds = parse_speeds(args.speeds)
    if args.smooth_mm is not None and not (math.isfinite(args.smooth_mm) and 0 < args.smooth_mm <= 5):
        raise UsageError(f"--smooth-mm must lie in (0, 5] mm, got {args.smooth_mm:g}")
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = load_model(args)
    half = None if args.smooth_mm is None else 1e-3 * args.smooth_mm
    report = stability_report(model, from_kmh(speeds), smooth_half_width=half)
    crit = report.critical
    if args.plot is not None:
        from railsim.plots.figures import plot_stability

        plot_stability(report.sweep, args.plot, crit, smoothed=report.smoothed)
    out = report.as_dict(plot=args.plot)
    if args.json:
        print_json(out)
        return 0
    for line in report.lines():
        print(line)
    rows = out["sweep"]
    for r in rows[:: max(1, len(rows) // 12)]:
        near = f"  (near a contact jump: {', '.join(r['near_jump'])})" if r["near_jump"] else ""
        print(f"  {r['speed_kmh']:7.1f} km/h  max Re {r['max_real']:+.4f} 1/s  {r['mode']}{near}")
    return 0
