"""``railsim critical-speed`` and ``railsim bifurcation``: the nonlinear critical speed and the diagram."""

from __future__ import annotations

from railsim.cli import unsteady as cli_unsteady
from railsim.cli.common import (
    MAX_SPEEDS,
    load_model,
    parse_speeds,
    print_json,
)
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file
from railsim.errors import (
    UsageError,
)
from railsim.limits import check_points
from railsim.model.parameters import aero_phrase
from railsim.units import from_kmh, kmh


def cmd_critical_speed(args) -> int:
    from railsim.stability.critical import METHODS, nonlinear_critical_speed
    from railsim.stability.critical_report import critical_speed_json, critical_speed_lines

    if args.method not in (*METHODS, "all"):
        raise UsageError(f"--method must be path, ramp, shooting or all, got {args.method!r}")
    for name in ("start_kmh", "min_kmh", "step_kmh"):
        v = getattr(args, name)
        if not (v > 0 and v < 2000):
            raise UsageError(f"--{name.replace('_', '-')} must be a speed in (0, 2000) km/h, got {v:g}")
    if not args.min_kmh < args.start_kmh:
        raise UsageError("--min-kmh must be below --start-kmh")
    check_points("--step-kmh", (args.start_kmh - args.min_kmh) / args.step_kmh, "use a larger step", limit=MAX_SPEEDS)
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = load_model(args)
    if args.aero == "unsteady":
        return cli_unsteady.critical_speed(args, model)
    res = nonlinear_critical_speed(
        model,
        method=args.method,
        start=from_kmh(args.start_kmh),
        lowest=from_kmh(args.min_kmh),
        step=from_kmh(args.step_kmh),
        progress=not args.quiet,
    )
    out = critical_speed_json(res, model, aero=args.aero, step=from_kmh(args.step_kmh), plot=args.plot)
    if args.plot is not None:
        from railsim.plots.figures import branch_curves, plot_bifurcation

        curves = []
        for b, results in res.branches:
            curves += branch_curves(results.get("path"), results.get("shooting"), b.name)
        marks = [(res.speed, f"nonlinear {kmh(res.speed):.1f}")] if res.speed else []
        # hunting is looked for from --start-kmh up to where it was found, then followed down to --min-kmh
        searched = (from_kmh(args.min_kmh) if res.branches else from_kmh(args.start_kmh), res.start_speed)
        if res.linear_speed:
            marks.append((res.linear_speed, f"linear {kmh(res.linear_speed):.1f}"))
        plot_bifurcation(
            curves,
            args.plot,
            states=model,
            marks=marks,
            title=f"{out['contact']}, {aero_phrase(args.aero)}",
            speed_range=searched,
        )
    if args.json:
        print_json(out)
        return 0
    for line in critical_speed_lines(out, res):
        print(line)
    return 0


def cmd_bifurcation(args) -> int:
    from railsim.stability.bifurcation import bifurcation_diagram
    from railsim.stability.critical_report import bifurcation_json, bifurcation_lines

    speeds = from_kmh(parse_speeds(args.speeds))
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = load_model(args)
    if args.aero == "unsteady":
        return cli_unsteady.bifurcation(args, model, speeds)
    diag = bifurcation_diagram(model, speeds, shooting_branch=not args.no_shooting, progress=not args.quiet)
    out = bifurcation_json(diag, model, aero=args.aero, plot=args.plot)
    if args.plot is not None:
        from railsim.plots.figures import branch_curves, plot_bifurcation

        curves, marks = [], []
        for (b, path, shoot), br in zip(diag.branches, diag.attractor_branches):
            curves += branch_curves(path, shoot, b.name)
            if br.hopf is not None:
                curves += branch_curves(None, br.hopf, f"{b.name}, from the Hopf point")
            if path is not None and path.speed:
                marks.append((path.speed, f"fold {kmh(path.speed):.1f}"))
        if diag.linear_speed is not None and speeds[0] <= diag.linear_speed <= speeds[-1]:
            marks.append((diag.linear_speed, f"linear {kmh(diag.linear_speed):.1f}"))
        plot_bifurcation(
            curves,
            args.plot,
            states=model,
            equilibrium=(diag.speeds, diag.equilibrium_stable),
            marks=marks,
            title=f"{out['contact']}, {aero_phrase(args.aero)}",
            message=None if curves else "no hunting in the range: every disturbance decays",
            speed_range=(speeds[0], speeds[-1]),
        )
    if args.json:
        print_json(out)
        return 0
    for line in bifurcation_lines(out, diag):
        print(line)
    return 0
