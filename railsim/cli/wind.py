"""``railsim wind cwc``: the characteristic wind curve of the vehicle (EN 14067-6 wheel unloading).

For each vehicle speed of ``--speeds`` the wind speed at which ΔQ/Q0 of the
windward wheels of a bogie reaches 0.9, quasi-statically: the vehicle's
static equilibrium under a steady wind on straight ideal track
(:mod:`railsim.assessment.crosswind`), with the aerodynamic coefficients
against the relative-wind yaw angle from ``--coefficients FILE`` (default:
the paper's constant coefficients, with a note), the wind at
``--wind-angle`` degrees to the direction of travel (default 90).
"""

from __future__ import annotations

import math
import sys

from railsim.cli.common import load_model, parse_speeds, print_json
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file
from railsim.errors import UsageError
from railsim.units import from_kmh


def add_wind_parser(sub, add_vehicle_options, epilog: str) -> None:
    """Add ``railsim wind cwc``."""
    p = sub.add_parser("wind", help="crosswind safety: characteristic wind curves (EN 14067-6)", epilog=epilog)
    kinds = p.add_subparsers(dest="wind_command", required=True, metavar="{cwc}")
    c = kinds.add_parser(
        "cwc",
        help="characteristic wind curve: the wind speed of dQ/Q0 = 0.9 at each vehicle speed (quasi-static)",
        epilog=epilog,
    )
    add_vehicle_options(c)
    c.add_argument("--speeds", default="200:550:50", metavar="A:B:STEP", help="vehicle speeds [km/h]")
    c.add_argument(
        "--coefficients",
        metavar="FILE.csv",
        help="aerodynamic coefficients against the yaw angle: beta_deg, drag, lateral, lift, roll, pitch, yaw "
        "(default: the paper's constant coefficients)",
    )
    c.add_argument(
        "--wind-angle", type=float, default=90.0, metavar="DEG", help="wind direction to the track [deg] (90)"
    )
    c.add_argument(
        "--gust",
        metavar="ramp|FILE",
        help="dynamic: the vehicle's response to a gust, its shape scaled to each peak: 'ramp' (a half-cosine "
        "rise from 60 %% of the peak over 1.5 s, held 1 s) or a wind history t_s, wind_ms (CSV); default "
        "quasi-static (steady wind)",
    )
    c.add_argument(
        "--curve",
        metavar="R=..,cant=..|cant=..,deficiency=..",
        help="in a steady curve of radius R [m] and cant (mm), or at each speed in the curve of one cant "
        "deficiency (mm) with that cant; the wind blowing outwards (the curve is taken to the left of the wind's "
        "direction, the unfavourable case); default straight track",
    )
    c.add_argument("--workers", type=int, default=None, metavar="N", help="speeds side by side (default: the cores)")
    c.add_argument("--plot", metavar="FILE", help="wind speed against vehicle speed")
    c.add_argument("--quiet", action="store_true", help="no progress on stderr")


def cmd_wind(args) -> int:
    """``railsim wind cwc``: check the options, compute the curve, print or write JSON, draw it."""
    from railsim.assessment.crosswind import characteristic_wind_curve
    from railsim.wind import read_coefficients

    speeds = from_kmh(parse_speeds(args.speeds))
    if args.workers is not None and not 1 <= args.workers <= 64:
        raise UsageError(f"--workers must lie in [1, 64], got {args.workers}")
    if not (math.isfinite(args.wind_angle) and 0 < args.wind_angle < 180):
        raise UsageError(f"--wind-angle must lie in (0, 180) degrees, got {args.wind_angle:g}")
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    coefficients = read_coefficients(args.coefficients) if args.coefficients is not None else None
    gust = _gust(args.gust, math.radians(args.wind_angle)) if args.gust is not None else None
    args.aero = "steady"
    model = load_model(args)
    say = None if args.quiet or args.json else (lambda line: print(f"railsim wind: {line}", file=sys.stderr))
    deficiency = _deficiency(args.curve)
    curve = None if deficiency is not None else _steady_curve(args.curve)
    if curve is not None:
        model = model.in_steady_curve(*curve)
    if gust is None:
        result = characteristic_wind_curve(
            model,
            speeds,
            coefficients,
            angle=math.radians(args.wind_angle),
            progress=say,
            workers=args.workers,
            deficiency=deficiency,
        )
    else:
        from railsim.assessment.crosswind import gust_characteristic_wind_curve

        result = gust_characteristic_wind_curve(
            model, speeds, gust, coefficients, progress=say, workers=args.workers, deficiency=deficiency
        )
    out = {"contact": model.contact_description, **result.as_dict()}
    where = "straight track"
    if deficiency is not None:
        out["curve"] = {"cant_mm": 1e3 * deficiency[0], "cant_deficiency_mm": 1e3 * deficiency[1]}
        where = (
            f"curves of cant {1e3 * deficiency[0]:g} mm and cant deficiency {1e3 * deficiency[1]:g} mm (the radius "
            "of each speed), the wind blowing outwards"
        )
    if curve is not None:
        out["curve"] = {"radius_m": curve[0], "cant_mm": 1e3 * curve[1]}
        where = f"a curve of R = {abs(curve[0]):g} m, cant {1e3 * curve[1]:g} mm, the wind blowing outwards"
    if args.plot is not None:
        from railsim.plots.assessment import plot_characteristic_wind_curve

        plot_characteristic_wind_curve(result, args.plot)
        out["plot"] = args.plot
    if args.json:
        print_json(out)
        return 0
    print(
        f"railsim wind cwc: {out['contact']}, coefficients {result.coefficients}, wind at {args.wind_angle:g} deg, "
        f"{where}; EN 14067-6 wheel unloading dQ/Q0 = {out['limit']:g} over the windward wheels of a bogie "
        f"({result.method})"
    )
    for line in result.lines():
        print(f"  {line}")
    return 0


def _deficiency(text: str | None) -> tuple[float, float] | None:
    """(cant, cant deficiency) [m] of ``--curve cant=150mm,deficiency=100mm``; None for a radius or no curve."""
    if text is None or "deficiency" not in text.lower():
        return None
    from railsim.track.design import parse_deficiency

    return parse_deficiency(text)


def _steady_curve(text: str | None) -> tuple[float, float] | None:
    """(radius [m], cant [m]) of ``--curve`` for a characteristic wind curve: one circle, taken to the left.

    The wind of the model blows towards +y (from the left of the direction of travel); in a curve to the left
    it blows outwards, adding to the cant deficiency's unloading of the inner (windward) wheels.
    """
    if text is None:
        return None
    from railsim.track.design import parse_circle

    radius, cant = parse_circle(text)
    return -abs(radius), cant


#: The shape of ``--gust ramp`` (scaled to each peak): mean wind 60 % of the peak (a gust factor of 1.67).
RAMP_SHAPE = {"mean": 0.6, "peak": 1.0, "start": 1.0, "rise": 1.5, "hold": 1.0}


def _gust(text: str, angle: float):
    """The gust shape of ``--gust``: ``ramp`` or a wind-history file; ``chinese-hat`` is refused with why."""
    import dataclasses
    from pathlib import Path

    from railsim.wind import ramp_gust, read_wind_history

    value = text.strip()
    if value.lower() == "ramp":
        shape = ramp_gust(angle=angle, **RAMP_SHAPE)
        return dataclasses.replace(
            shape, description="a ramp gust (mean 60 % of the peak, half-cosine rise over 1.5 s, held 1 s)"
        )
    if value.lower() == "chinese-hat":
        raise UsageError(
            "--gust chinese-hat: the EN 14067-6 gust is defined by the standard's coherence functions, which this "
            "railsim does not hold (a look-alike would claim a conformity it lacks): give its history as "
            "--gust FILE (t_s, wind_ms), or --gust ramp"
        )
    if not value or not Path(value).expanduser().exists():
        raise UsageError(f"--gust {text!r}: no such file, and not 'ramp'")
    return read_wind_history(Path(value).expanduser(), angle)
