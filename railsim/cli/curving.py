"""``railsim curving``: the quasi-static curving table of the vehicle (EN 14363 quasi-static running safety).

For each radius of ``--radii`` (m, negative: a curve to the left) with the
cant ``--cant-mm`` (superelevation), at one cant deficiency
``--deficiency-mm`` (the speed follows from it) or one ``--speed``: the
vehicle's steady state in the circle (:mod:`railsim.assessment.curving`):
per wheelset its shift, angle of attack and ΣY, per wheel Y, Q, Y/Q and
whether it runs on its flange, beside the limits Y/Q <= 0.8 (1.2 below
R = 250 m) and ΣY <= 10 kN + P/3.
"""

from __future__ import annotations

import math

import numpy as np

from railsim.cli.common import load_model, print_json
from railsim.errors import UsageError
from railsim.units import from_kmh


def add_curving_parser(sub, add_vehicle_options, epilog: str) -> None:
    """Add ``railsim curving``."""
    p = sub.add_parser(
        "curving",
        help="quasi-static curving table: Y, Q, Y/Q, sum Y and angle of attack against the curve radius",
        epilog=epilog,
    )
    add_vehicle_options(p)
    p.add_argument("--radii", default="7000,2500", metavar="R1,R2,...", help="curve radii [m] (negative: left)")
    p.add_argument("--cant-mm", type=float, default=150.0, metavar="MM", help="cant (superelevation) [mm] (150)")
    p.add_argument(
        "--deficiency-mm",
        type=float,
        default=None,
        metavar="MM",
        help="cant deficiency [mm]: each radius at its own speed (default 100 without --speed)",
    )
    p.add_argument("--speed", type=float, default=None, metavar="KMH", help="one speed for every radius [km/h]")
    p.add_argument("--aero", choices=["none", "steady"], default="none", help="aerodynamic loads (default none)")
    p.add_argument("--plot", metavar="FILE", help="shift, angle of attack, Y/Q and sum Y against the radius")


def _radii(text: str) -> list[float]:
    """``R1,R2,...`` or ``A:B:STEP`` [m]."""
    if text.count(":") == 2:
        try:
            a, b, step = (float(v) for v in text.split(":"))
        except ValueError:
            raise UsageError(f"--radii {text!r}: expected A:B:STEP in metres, e.g. 500:8000:500") from None
        if not (150.0 <= a < b < math.inf and 0 < step and (b - a) / step <= 200):
            raise UsageError(f"--radii {text!r}: need 150 <= A < B and at most 200 steps")
        return [float(r) for r in np.arange(a, b + 0.5 * step, step)]
    out = []
    for part in text.split(","):
        try:
            value = float(part)
        except ValueError:
            raise UsageError(f"--radii {text!r}: expected radii in metres, e.g. 7000,2500") from None
        if not math.isfinite(value) or abs(value) < 150.0:
            raise UsageError(f"--radii: {part.strip()} m is not a radius of at least 150 m")
        out.append(value)
    return out


def cmd_curving(args) -> int:
    """``railsim curving``: the table for people, or ``--json`` (``rows``: one per radius, SI units)."""
    from railsim.assessment.curving import curving_table, table_lines

    radii = _radii(args.radii)
    if args.plot is not None:
        from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file

        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    if args.speed is not None and args.deficiency_mm is not None:
        raise UsageError("give --speed or --deficiency-mm, not both")
    if not (math.isfinite(args.cant_mm) and 0 <= args.cant_mm <= 200):
        raise UsageError(f"--cant-mm must lie in [0, 200], got {args.cant_mm:g}")
    model = load_model(args)
    cant = args.cant_mm * 1e-3
    if args.speed is not None:
        if not (math.isfinite(args.speed) and args.speed > 0):
            raise UsageError(f"--speed must be positive, got {args.speed:g}")
        rows = curving_table(model, radii, cant, speed=from_kmh(args.speed))
    else:
        deficiency = 100.0 if args.deficiency_mm is None else args.deficiency_mm
        if not math.isfinite(deficiency):
            raise UsageError("--deficiency-mm must be finite")
        rows = curving_table(model, radii, cant, deficiency=deficiency * 1e-3)
    out = {"contact": model.contact_description, "rows": [r.as_dict() for r in rows]}
    if args.plot is not None:
        from railsim.plots.assessment import plot_curving

        plot_curving(rows, args.plot)
        out["plot"] = args.plot
    if args.json:
        print_json(out)
    else:
        print("\n".join(table_lines(rows)))
    return 0
