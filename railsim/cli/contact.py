"""``railsim contact``: the contact geometry of a profile pair, its conicity and figure."""

from __future__ import annotations

from railsim.cli.common import (
    check_lengths,
    parse_param_overrides,
    print_json,
)
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file
from railsim.contact.defaults import HALF_GAUGE, POISSON, YOUNG_MODULUS
from railsim.errors import (
    UsageError,
)

#: Most lateral displacements of a contact table on the command line.
MAX_CONTACT_POINTS = 100_001


def cmd_contact(args) -> int:
    import numpy as np

    from railsim.contact.pair import parse_inclination, profile_pair

    if args.contact is not None:
        from railsim.contact.names import parse_contact

        parsed = parse_contact(args.contact)
        if parsed.contact_set is not None:
            return _contact_set(args, parsed.contact_set)
        if parsed.table is not None:
            return _tabulated_contact(args, parsed.table)
        if parsed.analytic:
            raise UsageError(
                f"--contact {args.contact}: the analytic cone has no profiles; give --wheel {args.contact} for the"
                " conical wheel profile on a rail"
            )
        args.wheel, args.rail = parsed.wheel, parsed.rail
    overrides = parse_param_overrides(args.param, args.params)
    for k in overrides:
        if k not in ("E_mod", "nu"):
            raise UsageError(f"--param {k}: the contact command takes E_mod and nu")
    if not 11 <= args.points <= MAX_CONTACT_POINTS or not 0 < args.y_max_mm <= 30:
        raise UsageError(f"--points must lie in [11, {MAX_CONTACT_POINTS}] and --y-max-mm in (0, 30]")
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    check_lengths(args, ("gauge_mm", "flange_back_mm", "radius_mm", "load_kn"))
    if args.radius_left_mm is not None:
        check_lengths(args, ("radius_left_mm",))
    pair = profile_pair(
        args.wheel,
        args.rail,
        inclination=parse_inclination(args.rail_inclination),
        gauge=args.gauge_mm / 1e3,
        flange_back_spacing=args.flange_back_mm / 1e3,
        nominal_radius=args.radius_mm / 1e3,
        normal_load=args.load_kn * 1e3,
        young_modulus=overrides.get("E_mod", YOUNG_MODULUS),
        poisson=overrides.get("nu", POISSON),
        half_range=args.y_max_mm / 1e3,
        points=args.points,
        left_wheel=args.wheel_left,
        left_rail=args.rail_left,
        left_radius=None if args.radius_left_mm is None else args.radius_left_mm / 1e3,
    )
    g = pair.geometry
    if args.plot is not None:
        from railsim.contact.pair import pair_profiles
        from railsim.contact.sections import wheelset_sections
        from railsim.plots.contact import plot_contact_overview

        wheel, rail, track, _own, _note = pair_profiles(
            args.wheel,
            args.rail,
            inclination=parse_inclination(args.rail_inclination),
            gauge=args.gauge_mm / 1e3,
            flange_back_spacing=args.flange_back_mm / 1e3,
            nominal_radius=args.radius_mm / 1e3,
        )
        reach = min(float(g.y[-1]), 0.009)
        shifts = [k * 1e-3 for k in range(0, 10, 3) if k * 1e-3 <= reach + 1e-12]
        plot_contact_overview(g, pair.conicity, args.plot, wheelset_sections(wheel, rail, shifts, track=track))
    conicity = {f"{1e3 * a:g}": v for a, v in pair.conicity.items()}
    if args.json:
        out = {
            "pair": pair.description,
            "y": g.y.tolist(),
            "delta_r": g.delta_r.tolist(),
            "rolling_radius_left": g.left.radius.tolist(),
            "rolling_radius_right": g.right.radius.tolist(),
            "contact_angle_left": g.left.angle.tolist(),
            "contact_angle_right": g.right.angle.tolist(),
            "roll": g.roll.tolist(),
            "height": g.height.tolist(),
            "a": g.a_right.tolist(),
            "b": g.b_right.tolist(),
            "a_left": g.a_left.tolist(),
            "b_left": g.b_left.tolist(),
            "contact_position_left": g.left.Y.tolist(),
            "contact_position_right": g.right.Y.tolist(),
            "second_contact_gap_right": np.where(np.isfinite(g.right.second_gap), g.right.second_gap, -1).tolist(),
            "jumps_right": g.jumps()["right"].tolist(),
            "contact_spacing": g.contact_spacing,
            "normal_load": g.normal_load,
            "equivalent_conicity": conicity,
            "plot": args.plot,
        }
        print_json(out)
        return 0
    k0 = int(np.argmin(np.abs(g.y)))
    print(
        f"{pair.description}: gauge {args.gauge_mm:g} mm, flange-back spacing {args.flange_back_mm:g} mm, "
        f"r0 {args.radius_mm:g} mm, contact spacing 2e = {2e3 * g.contact_spacing:.1f} mm"
    )
    print(
        f"centred: contact angle {g.right.angle[k0]:.4f} rad, a = {1e3 * g.a_right[k0]:.2f} mm, "
        f"b = {1e3 * g.b_right[k0]:.2f} mm at {args.load_kn:g} kN"
    )
    print("contact-point jumps (right wheel) at y = " + ", ".join(f"{1e3 * j:.2f}" for j in g.jumps()["right"]) + " mm")
    print(
        "equivalent conicity (EN 15302, Klingel): "
        + ", ".join(f"{1e3 * a:g} mm: {v:.3f}" for a, v in pair.conicity.items())
    )
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return 0


def _tabulated_contact(args, path: str) -> int:
    """``railsim contact --contact table:FILE``: the tabulated functions, their checks and conicity."""
    import numpy as np

    from railsim.contact.table_file import read_contact_table

    overrides = parse_param_overrides(args.param, args.params)
    for k in overrides:
        if k not in ("E_mod", "nu", "r_0", "a_0", "N_0"):
            raise UsageError(f"--param {k}: the contact command takes E_mod, nu, r_0, a_0 and N_0")
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    c = read_contact_table(
        path,
        nominal_radius=overrides.get("r_0", args.radius_mm / 1e3),
        half_gauge=overrides.get("a_0", HALF_GAUGE),
        normal_load=overrides.get("N_0", args.load_kn * 1e3),
        young_modulus=overrides.get("E_mod", YOUNG_MODULUS),
        poisson=overrides.get("nu", POISSON),
    )
    conicity = c.conicity()
    if args.plot is not None:
        from railsim.plots.contact import plot_contact_overview

        plot_contact_overview(c, conicity, args.plot)
    k0 = int(np.argmin(np.abs(c.y)))
    if args.json:
        print_json(
            {
                "pair": c.description,
                "source": c.source,
                "layout": c.layout,
                "symmetric": c.symmetric,
                "derived": c.derived,
                "radius_shift": c.radius_shift,
                "y": c.y.tolist(),
                "delta_r": c.delta_r.tolist(),
                "rolling_radius_left": c.left["r"].tolist(),
                "rolling_radius_right": c.right["r"].tolist(),
                "contact_angle_left": c.left["delta"].tolist(),
                "contact_angle_right": c.right["delta"].tolist(),
                "roll": c.roll.tolist(),
                "height": c.height.tolist(),
                "a": c.right["a"].tolist(),
                "b": c.right["b"].tolist(),
                "a_left": c.left["a"].tolist(),
                "b_left": c.left["b"].tolist(),
                "contact_spacing": c.half_spacing,
                "normal_load": c.normal_load,
                "equivalent_conicity": {f"{1e3 * a:g}": v for a, v in conicity.items()},
                "plot": args.plot,
            }
        )
        return 0
    kind = "one wheel, mirrored" if c.layout == "dytsi" or c.symmetric else "both wheels, asymmetric"
    print(
        f"{c.description}: {c.layout.upper()} layout, {c.y.size} points over {1e3 * c.y[0]:.3g}..{1e3 * c.y[-1]:.3g}"
        f" mm ({kind}); derived: {', '.join(c.derived) or 'nothing'}"
    )
    spacing = f", contact spacing 2e = {2e3 * c.half_spacing:.1f} mm" if c.half_spacing else ""
    print(
        f"centred: r = {1e3 * c.right['r'][k0]:.2f} mm (shifted {1e3 * c.radius_shift:+.2f} mm), contact angle"
        f" {c.right['delta'][k0]:.4f} rad, a = {1e3 * c.right['a'][k0]:.2f} mm, b = {1e3 * c.right['b'][k0]:.2f} mm"
        f" at {c.normal_load / 1e3:g} kN{spacing}"
    )
    values = ", ".join(f"{1e3 * a:g} mm: {v:.3f}" for a, v in conicity.items())
    print(f"equivalent conicity (EN 15302, Klingel): {values}")
    if args.plot is not None:
        print(f"plot: {args.plot}")
    return 0


def _contact_set(args, path: str) -> int:
    """``railsim contact --contact wheels.toml``: what each wheelset runs on and its equivalent conicity."""
    import numpy as np

    from railsim.contact.conicity import conicity_by_amplitude
    from railsim.model.vehicle import load_vehicle

    if args.plot is not None:
        raise UsageError(f"--plot: give one wheelset's contact of {path} (--contact W/R or table:FILE) to draw it")
    overrides = parse_param_overrides(args.param, args.params)
    model = load_vehicle(aero="none", contact=path, **overrides)
    r0, a0 = model.params["r_0"], model.params["a_0"]
    rows = []
    for table in {id(t): t for t in model.contact_tables.values()}.values():
        dr = table.channels["r_R"] - table.channels["r_L"]
        conicity = conicity_by_amplitude(table.y, dr, r0, a0)
        rows.append(
            {
                "wheelsets": [w for w, t in model.contact_tables.items() if t is table],
                "pair": table.description,
                "delta_r_at_centre": float(dr[int(np.argmin(np.abs(table.y)))]),
                "equivalent_conicity": {f"{1e3 * a:g}": v for a, v in conicity.items()},
            }
        )
    if args.json:
        print_json({"contact": model.contact_description, "wheelsets": rows})
        return 0
    print(model.contact_description)
    for row in rows:
        conicity = ", ".join(f"{a} mm: {v:.3f}" for a, v in row["equivalent_conicity"].items())
        print(
            f"  {', '.join(row['wheelsets'])}: {row['pair']}; Δr(0) = {1e3 * row['delta_r_at_centre']:+.3f} mm;"
            f" equivalent conicity {conicity}"
        )
    return 0
