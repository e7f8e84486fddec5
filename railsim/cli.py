"""Command line of railsim.

Every command takes ``--param NAME=VALUE`` (repeatable, SI units) and
``--params FILE.toml`` (a table of NAME = VALUE).  ``--json`` prints one
JSON object on stdout and nothing else there; logs go to stderr; errors are
one line and a non-zero exit status (2 usage, 3 bad input, 4 numerical
failure, 5 build failure, 130 interrupted: see :mod:`railsim.errors`);
``--debug`` adds the traceback.
"""

from __future__ import annotations

import argparse
import math
import sys
import tomllib
from pathlib import Path

from modelgen.command import OneLineParser
from railsim.errors import (
    EXIT_BUILD,
    EXIT_INPUT,
    EXIT_INTERRUPTED,
    EXIT_NUMERICAL,
    EXIT_USAGE,
    InputError,
    NumericalError,
    UsageError,
)
from railsim.limits import check_points
from railsim.output_paths import PLOT_SUFFIXES, check_output_dir, check_output_file

__all__ = ["UsageError", "main", "parse_param_overrides", "print_json"]

EPILOG = (
    "Exit status: 0 success, 2 usage error, 3 bad input (file, spec, profile, parameter), "
    "4 numerical failure (no equilibrium, blow-up, flange), 5 build failure, 130 interrupted. "
    "--debug prints the traceback of a failure."
)


def parse_param_overrides(pairs: list[str] | None, files: list[str] | None) -> dict[str, float]:
    """Parameter overrides from ``--params`` files, then ``--param NAME=VALUE`` pairs."""
    out: dict[str, float] = {}
    for f in files or []:
        try:
            data = tomllib.loads(Path(f).read_text(encoding="utf-8"))
        except OSError as exc:
            raise InputError(f"--params {f}: cannot read ({exc.strerror})") from None
        except UnicodeDecodeError:
            raise InputError(f"--params {f}: not a UTF-8 text file") from None
        except tomllib.TOMLDecodeError as exc:
            raise InputError(f"--params {f}: not valid TOML ({exc})") from None
        for k, v in data.items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                raise InputError(
                    f"--params {f}: parameter {k!r} must be a number (the file holds NAME = VALUE lines, SI units)"
                )
            out[k] = float(v)
    for pair in pairs or []:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--param {pair!r}: expected NAME=VALUE")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise UsageError(f"--param {pair!r}: {value!r} is not a number") from None
    return out


def add_debug(p: argparse.ArgumentParser) -> None:
    """``--debug`` on a subcommand (also accepted before the subcommand)."""
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="print the traceback of a failure")


def _common(p: argparse.ArgumentParser) -> None:
    add_debug(p)
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="parameter override (SI units)")
    p.add_argument("--params", action="append", metavar="FILE.toml", help="parameter overrides from a TOML file")
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def _vehicle_options(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "--contact",
        default=None,
        help="WHEEL/RAIL profile pair (names or files), a wheel alone on 60E1 (e.g. flanged-cone:0.05), "
        "or conical:<lambda>",
    )
    p.add_argument("--cant", default="1/40", help="rail inclination of a profile pair, e.g. 1/40")
    p.add_argument("--gauge-mm", type=float, default=1435.0, help="track gauge of a profile pair [mm]")
    p.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing [mm]")


def print_json(obj) -> None:
    """Print one strict JSON object (no NaN or Infinity) on stdout."""
    from railsim.jsonout import dumps

    print(dumps(obj))


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="railsim", description="Simulation and analysis of the paper's vehicle.", epilog=EPILOG)
    p.add_argument("--debug", action="store_true", help="print the traceback of a failure")
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="states, parameters with units and sources, model hash")
    _common(info)
    info.add_argument("--aero", default="steady", choices=["none", "steady", "unsteady"])
    sim = sub.add_parser("simulate", help="simulate the vehicle at one speed")
    _common(sim)
    _vehicle_options(sim)
    sim.add_argument("--speed", type=float, required=True, metavar="KMH", help="speed [km/h]")
    sim.add_argument("--aero", default="steady", help="aerodynamic loads: none, steady or unsteady")
    sim.add_argument("--t-end", type=float, default=10.0, metavar="S", help="simulated time [s]")
    sim.add_argument("--dt", type=float, default=1e-4, metavar="S", help="RK4 step [s]")
    sim.add_argument("--method", default="rk4", help="rk4, dopri5, radau, bdf or lsoda")
    sim.add_argument("--rtol", type=float, default=1e-8, help="tolerance of the adaptive methods")
    sim.add_argument("--output-dt", type=float, default=1e-3, metavar="S", help="output interval [s]")
    sim.add_argument("--disturbance-mm", type=float, default=3.0, help="initial lateral offset of wheelset 1")
    sim.add_argument("--window", type=float, default=None, metavar="S", help="final window of the amplitudes")
    sim.add_argument("--out", metavar="FILE.nc", help="write the result as NetCDF")
    sim.add_argument("--plot", metavar="DIR", help="write time histories, phase plots, sections and spectra")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    st = sub.add_parser("stability", help="eigenvalues versus speed and the linear critical speed")
    _common(st)
    _vehicle_options(st)
    st.add_argument("--aero", default="none", help="aerodynamic loads: none or steady (unsteady: the mean load)")
    st.add_argument("--speeds", default="100:1500:25", metavar="A:B:STEP", help="speed sweep [km/h]")
    st.add_argument("--plot", metavar="FILE", help="root locus, damping ratios and the critical mode shape")
    cs = sub.add_parser("critical-speed", help="nonlinear critical speed: where the hunting cycle disappears")
    _common(cs)
    _vehicle_options(cs)
    cs.add_argument("--aero", default="steady", help="aerodynamic loads: none, steady or unsteady")
    cs.add_argument("--method", default="path", help="path (the paper's), ramp, shooting or all")
    cs.add_argument("--start-kmh", type=float, default=550.0, help="speed where the hunting cycles are looked for")
    cs.add_argument("--min-kmh", type=float, default=150.0, help="lowest speed followed")
    cs.add_argument("--step-kmh", type=float, default=25.0, help="speed step of the path following")
    cs.add_argument("--plot", metavar="FILE", help="amplitudes versus speed of the branches followed")
    cs.add_argument("--quiet", action="store_true", help="no progress on stderr")
    bf = sub.add_parser("bifurcation", help="hunting amplitudes versus speed (Fig. 8), stable and unstable")
    _common(bf)
    _vehicle_options(bf)
    bf.add_argument("--aero", default="steady", help="aerodynamic loads: none, steady or unsteady")
    bf.add_argument("--speeds", default="300:600:20", metavar="A:B:STEP", help="speeds [km/h]")
    bf.add_argument("--no-shooting", action="store_true", help="path following only (no unstable branch)")
    bf.add_argument("--plot", metavar="FILE", help="the diagram: wheelsets, frames, car body")
    bf.add_argument("--quiet", action="store_true", help="no progress on stderr")
    from railsim.cli_unsteady import add_lyapunov_parser

    add_lyapunov_parser(sub, _common, _vehicle_options)
    from railsim.cli_study import add_study_parser

    add_study_parser(sub)
    c = sub.add_parser("contact", help="contact tables and equivalent conicity of a wheel/rail pair")
    _common(c)
    c.add_argument("--wheel", default="S1002", help="S1002, conical:<lambda>, flanged-cone:<lambda> or a profile file")
    c.add_argument("--rail", default="60E1", help="60E1 (UIC60) or a profile file")
    c.add_argument("--cant", default="1/40", help="rail inclination, e.g. 1/40 (0 for a file already canted)")
    c.add_argument("--gauge-mm", type=float, default=1435.0, help="gauge 14 mm below the rail top")
    c.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing")
    c.add_argument("--radius-mm", type=float, default=430.0, help="nominal wheel radius")
    c.add_argument("--load-kn", type=float, default=66.15, help="reference normal load of a, b")
    c.add_argument("--y-max-mm", type=float, default=10.0, help="half range of lateral displacements")
    c.add_argument("--points", type=int, default=2001, help="number of lateral displacements")
    c.add_argument("--plot", metavar="FILE", help="write Δr and contact-angle difference versus y (Fig. 7)")
    return p


def _load(args) -> object:
    """The vehicle for a command: aerodynamic mode, contact and ``--param``/``--params`` overrides."""
    from railsim.parameters import check_parameter
    from railsim.vehicle import AERO_MODES, load_vehicle

    aero = getattr(args, "aero", "steady")
    if aero not in AERO_MODES:
        raise UsageError(f"--aero must be none, steady or unsteady, got {aero!r}")
    overrides = parse_param_overrides(args.param, args.params)
    model = load_vehicle(aero=aero, contact=getattr(args, "contact", None), track=_track(args))
    for k, v in overrides.items():
        if k not in model.params:
            raise UsageError(f"unknown parameter {k!r} (see `railsim info`)")
        check_parameter(k, v, model.parameter_info.get(k, {}).get("unit", ""))
        model.params[k] = v
    return model


#: Plausible ranges of the track and wheel options (mm, kN): from narrow gauge to broad gauge.
OPTION_RANGES = {
    "gauge_mm": (500.0, 2000.0),
    "flange_back_mm": (400.0, 2000.0),
    "radius_mm": (100.0, 1000.0),
    "load_kn": (0.1, 1000.0),
}


def _check_lengths(args, names: tuple[str, ...]) -> None:
    """Refuse track and wheel options outside :data:`OPTION_RANGES`, and a flange-back spacing not below the gauge."""
    for name in names:
        lo, hi = OPTION_RANGES[name]
        value = getattr(args, name)
        if not lo <= value <= hi:
            raise UsageError(f"--{name.replace('_', '-')} must lie in [{lo:g}, {hi:g}], got {value:g}")
    if not args.flange_back_mm < args.gauge_mm:
        raise UsageError(f"--flange-back-mm ({args.flange_back_mm:g}) must be below --gauge-mm ({args.gauge_mm:g})")


def _track(args):
    """The track of a profile pair from --cant, --gauge-mm and --flange-back-mm (None for commands without them)."""
    if not hasattr(args, "gauge_mm") or args.command == "contact":
        return None
    from railsim.contact.geometry import Track
    from railsim.contact.pair import parse_inclination

    _check_lengths(args, ("gauge_mm", "flange_back_mm"))
    return Track(
        gauge=args.gauge_mm / 1e3,
        inclination=parse_inclination(args.cant),
        flange_back_spacing=args.flange_back_mm / 1e3,
    )


def cmd_info(args) -> int:
    model = _load(args)
    info = model.info()
    if args.json:
        print_json(info)
        return 0
    print(f"{info['title']}\nmodel {info['name']} from {info['spec']}, hash {info['model_hash'][:16]}")
    print(f"{info['n_states']} states: {', '.join(info['states'])}")
    print(
        f"contact: {info['contact']}; aerodynamic loads: {info['aero']}; "
        f"Jacobian non-zeros: {info['jacobian_nonzeros']}"
    )
    print("parameters:")
    for p in info["parameters"]:
        print(f"  {p['name']:<10} {p['value']:<14.6g} {p['unit']:<8} {p['description']} [{p['source']}]")
    return 0


def cmd_simulate(args) -> int:
    import numpy as np

    from railsim.equilibrium import initial_state
    from railsim.plots import LATERAL, plot_sections, plot_spectra, plot_time_histories
    from railsim.simulate import METHODS, POINCARE_SECTION, simulate

    _check_speed("--speed", args.speed)
    if args.method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, got {args.method!r}")
    for flag in ("t_end", "dt", "output_dt", "rtol"):
        value = getattr(args, flag)
        if not (np.isfinite(value) and value > 0):
            raise UsageError(f"--{flag.replace('_', '-')} must be positive, got {value:g}")
    if args.out:
        check_output_file("--out", args.out, (".nc",))
    if args.plot:
        check_output_dir("--plot", args.plot)
    check_disturbance(args.disturbance_mm)
    model = _load(args)
    model.params["V"] = args.speed / 3.6
    x0 = initial_state(model, disturbance=args.disturbance_mm * 1e-3)
    events = [POINCARE_SECTION] if args.method == "dopri5" else None
    res = simulate(
        model,
        t_end=args.t_end,
        dt=args.dt if args.method == "rk4" else None,
        x0=x0,
        method=args.method,
        output_dt=max(args.output_dt, args.dt),
        rtol=args.rtol,
        atol=args.rtol * 1e-2,
        events=events,
        progress=not args.quiet and not args.json,
        keep_partial_on_interrupt=True,
    )
    if res.status == "interrupted":
        if args.out and res.t.size > 1:
            res.save(args.out)
        kept = f"; the partial result is in {args.out}" if args.out and res.t.size > 1 else ""
        print(f"railsim simulate: interrupted at t = {res.t[-1]:.4g} s{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.t.size < 2:
        raise NumericalError(f"the run stopped at its first step: {res.message}")
    window = args.window if args.window else min(5.0, 0.5 * (res.t[-1] - res.t[0]))
    if not window > 0:
        raise UsageError(f"--window must be positive, got {window:g}")
    amplitudes = {n: 1e3 * res.amplitude(n, window) for n in LATERAL}
    freq = res.dominant_frequency("y_w1", window) if res.t.size > 8 else float("nan")
    if args.out:
        res.save(args.out)
    plots = []
    if args.plot:
        d = Path(args.plot)
        plots.append(str(plot_time_histories(res, d / "time_histories.png", window=window)))
        plots.append(str(plot_spectra({args.aero: res}, d / "spectrum_y_w1.png", window=window)))
        pairs = [
            ("y_w1", "y_w2"),
            ("y_w1", "y_w3"),
            ("y_w1", "y_w4"),
            ("y_w1", "y_f1"),
            ("y_w1", "y_f2"),
            ("y_w1", "y_c"),
        ]
        if res.event_t.size:
            # on the section y_w1 = 0, so project on the other states; points of the final window only
            late = res.event_t >= res.t[-1] - window
            section_pairs = [
                ("y_w2", "y_w3"),
                ("y_w2", "y_w4"),
                ("y_w2", "y_f1"),
                ("y_w2", "y_f2"),
                ("y_w2", "y_c"),
                ("dy_w1", "y_w2"),
            ]
            plots.append(
                str(
                    plot_sections(
                        res.event_x[late],
                        res.state_names,
                        section_pairs,
                        d / "poincare.png",
                        f"Poincaré section y_w1 = 0, dy_w1 < 0: {int(late.sum())} points in the last {window:g} s",
                    )
                )
            )
        if args.aero == "unsteady":
            _, xs = res.stroboscopic(1.0 / model.params["f_a"], t_start=res.t[-1] - window)
            plots.append(
                str(
                    plot_sections(
                        xs,
                        res.state_names,
                        pairs,
                        d / "stroboscopic.png",
                        f"stroboscopic samples every {1 / model.params['f_a']:g} s",
                    )
                )
            )
            plots += _unsteady_plots(res, model, window, d)
    summary = {
        "status": res.status,
        "message": res.message,
        "speed_kmh": args.speed,
        "aero": args.aero,
        "method": args.method,
        "contact": model.contact_table.description,
        "simulated_s": float(res.t[-1] - res.t[0]),
        "wall_s": res.wall_s,
        "window_s": window,
        "amplitudes_mm": amplitudes,
        "dominant_frequency_hz": freq,
        "poincare_points": int(res.event_t.size),
        "out": args.out,
        "plots": plots,
    }
    if args.json:
        print_json(summary)
    else:
        print(f"{args.speed:g} km/h, {args.aero} aerodynamic loads, {summary['contact']}: {res.status} ({res.message})")
        print(
            f"nominal amplitudes [mm] over the last {window:g} s: "
            + ", ".join(f"{n} {a:.3f}" for n, a in amplitudes.items())
        )
        print(
            f"dominant frequency of y_w1: {freq:.3f} Hz; {summary['simulated_s']:g} s simulated in {res.wall_s:.2f} s"
        )
    if res.status != "ok":
        kept = f" (the result up to then is in {args.out})" if args.out else ""
        print(f"railsim simulate: error: stopped early ({res.status}): {res.message}{kept}", file=sys.stderr)
        return EXIT_NUMERICAL
    return 0


def _unsteady_plots(res, model, window: float, d) -> list[str]:
    """Under unsteady loads: every body's stroboscopic map on (y, dy/dt) and the labelled spectrum of y_w1."""
    from railsim.analysis import combination_peaks
    from railsim.plots import plot_body_sections, plot_combination_spectrum

    period = 1.0 / model.params["f_a"]
    out = [str(plot_body_sections(res, period, d / "stroboscopic_bodies.png", t_start=res.t[-1] - window))]
    sel = res.window(window)
    t, y = res.t[sel], res.dof("y_w1")[sel]
    try:
        peaks = combination_peaks(t, y, model.params["f_a"])
    except ValueError:  # too short or non-uniform: no labelled spectrum
        return out
    out.append(str(plot_combination_spectrum(t, y, peaks, d / "combination_spectrum_y_w1.png", title="y_w1")))
    return out


def _speeds(text: str):
    import numpy as np

    try:
        a, b, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise UsageError(f"--speeds {text!r}: expected A:B:STEP in km/h, e.g. 100:800:25") from None
    if not (0 < a < b and step > 0):
        raise UsageError(f"--speeds {text!r}: need 0 < A < B and STEP > 0")
    _check_speed("--speeds", b)
    check_points(f"--speeds {text}", (b - a) / step + 1, "use a larger STEP or a shorter range", limit=MAX_SPEEDS)
    return np.arange(a, b + 0.5 * step, step)


def check_disturbance(mm: float) -> None:
    """Refuse an initial wheelset offset outside [0, 14] mm (the flange limit)."""
    if not 0.0 <= mm <= 14.0:
        raise UsageError(f"--disturbance-mm must lie in [0, 14] mm (the flange limit), got {mm:g}")


#: Most speeds of a sweep on the command line.
MAX_SPEEDS = 5000


def _check_speed(flag: str, kmh: float) -> None:
    """Refuse a speed that is not positive or above the contact model's range."""
    from railsim.parameters import MAX_SPEED

    if not (math.isfinite(kmh) and kmh > 0):
        raise UsageError(f"{flag} must be positive, got {kmh:g} km/h")
    if not kmh <= 3.6 * MAX_SPEED:
        raise UsageError(f"{flag}: {kmh:g} km/h is above {3.6 * MAX_SPEED:.0f} km/h, beyond the contact model")


def cmd_stability(args) -> int:
    import numpy as np

    from railsim.stability import critical_mode, critical_value, eigen_sweep, label_mode

    speeds = _speeds(args.speeds)
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    sweep = eigen_sweep(model, "V", speeds / 3.6)
    real = sweep.max_real()
    rows = []
    for p, mr in zip(sweep.points, real, strict=True):
        osc = p.frequencies > 0.05
        rows.append(
            {
                "speed_kmh": 3.6 * p.value,
                "max_real": float(mr),
                "damping_ratio": float(np.min(p.damping_ratios[osc])) if osc.any() else None,
                "frequency_hz": float(p.frequencies[0]),
                "mode": label_mode(p, 0),
            }
        )
    crossing = [i for i in range(1, len(real)) if real[i - 1] < 0 <= real[i]]
    crit = None
    if crossing:
        i = crossing[0]
        v = critical_value(model, "V", sweep.values[i - 1], sweep.values[i], n=2, xtol=0.05 / 3.6)
        crit = critical_mode(model, v, 0.1 / 3.6)
    if args.plot:
        from railsim.plots import plot_stability

        plot_stability(sweep, args.plot, crit)
    out = {
        "aero": args.aero,
        "contact": model.contact_table.description,
        "linear_critical_speed_kmh": 3.6 * crit.speed if crit else None,
        "mode": crit.mode if crit else None,
        "frequency_hz": crit.frequency_hz if crit else None,
        "mode_shape": {k: {"amplitude": a, "phase_rad": ph} for k, (a, ph) in crit.shape.items()} if crit else None,
        "neutral_states": sweep.points[0].neutral,
        "note": sweep.note or ("" if crit else "no crossing in the sweep"),
        "sweep": rows,
        "plot": args.plot,
    }
    if args.json:
        print_json(out)
        return 0
    if crit:
        print(
            f"linear critical speed ({args.aero} aerodynamic loads, {out['contact']}): {3.6 * crit.speed:.1f} km/h, "
            f"{crit.frequency_hz:.2f} Hz, mode {crit.mode}"
        )
    else:
        print(
            f"no linear critical speed in {speeds[0]:g}..{speeds[-1]:g} km/h "
            f"(largest real part {real.max():.3g} 1/s). {sweep.note}"
        )
    for r in rows[:: max(1, len(rows) // 12)]:
        print(f"  {r['speed_kmh']:7.1f} km/h  max Re {r['max_real']:+.4f} 1/s  {r['mode']}")
    return 0


#: Most lateral displacements of a contact table on the command line.
MAX_CONTACT_POINTS = 100_001


def cmd_contact(args) -> int:
    import numpy as np

    from railsim.contact.pair import parse_inclination, profile_pair

    overrides = parse_param_overrides(args.param, args.params)
    for k in overrides:
        if k not in ("E_mod", "nu"):
            raise UsageError(f"--param {k}: the contact command takes E_mod and nu")
    if not 11 <= args.points <= MAX_CONTACT_POINTS or not 0 < args.y_max_mm <= 30:
        raise UsageError(f"--points must lie in [11, {MAX_CONTACT_POINTS}] and --y-max-mm in (0, 30]")
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    _check_lengths(args, ("gauge_mm", "flange_back_mm", "radius_mm", "load_kn"))
    pair = profile_pair(
        args.wheel,
        args.rail,
        inclination=parse_inclination(args.cant),
        gauge=args.gauge_mm / 1e3,
        flange_back_spacing=args.flange_back_mm / 1e3,
        nominal_radius=args.radius_mm / 1e3,
        normal_load=args.load_kn * 1e3,
        young_modulus=overrides.get("E_mod", 2.1e11),
        poisson=overrides.get("nu", 0.3),
        half_range=args.y_max_mm / 1e3,
        points=args.points,
    )
    g = pair.geometry
    if args.plot:
        from railsim.plots import plot_contact

        plot_contact(g, args.plot)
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
    if args.plot:
        print(f"plot: {args.plot}")
    return 0


def _kmh(v):
    return None if v is None or not v == v else 3.6 * float(v)


def _mm(amplitudes: dict) -> dict:
    return {k: 1e3 * float(v) for k, v in amplitudes.items()}


def _cycle_json(sample) -> dict:
    """One point of a branch: speed, lateral amplitudes, frequency, stability and the 62 numbers of the state."""
    return {
        "speed_kmh": 3.6 * sample.speed,
        "amplitudes_mm": _mm(sample.amplitudes),
        "frequency_hz": sample.frequency,
        "stable": bool(sample.stable),
        "state": [float(v) for v in sample.state],
    }


def _method_json(result) -> dict:
    return {
        "nonlinear_critical_speed_kmh": _kmh(result.speed),
        "frequency_hz": result.frequency,
        "amplitudes_mm": _mm(result.amplitudes),
        "bracket_kmh": [_kmh(v) for v in result.bracket] if result.bracket else None,
        "points": len(result.branch),
    }


def cmd_critical_speed(args) -> int:
    from railsim.critical import METHODS, nonlinear_critical_speed

    if args.method not in (*METHODS, "all"):
        raise UsageError(f"--method must be path, ramp, shooting or all, got {args.method!r}")
    for name in ("start_kmh", "min_kmh", "step_kmh"):
        v = getattr(args, name)
        if not (v > 0 and v < 2000):
            raise UsageError(f"--{name.replace('_', '-')} must be a speed in (0, 2000) km/h, got {v:g}")
    if not args.min_kmh < args.start_kmh:
        raise UsageError("--min-kmh must be below --start-kmh")
    check_points("--step-kmh", (args.start_kmh - args.min_kmh) / args.step_kmh, "use a larger step", limit=MAX_SPEEDS)
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    if args.aero == "unsteady":
        from railsim import cli_unsteady

        return cli_unsteady.critical_speed(args, model)
    res = nonlinear_critical_speed(
        model,
        method=args.method,
        start=args.start_kmh / 3.6,
        lowest=args.min_kmh / 3.6,
        step=args.step_kmh / 3.6,
        progress=not args.quiet,
    )
    crit = res.critical
    branch_points = []
    if crit is not None:  # the critical branch's points; for the ramp (no points) those of another method
        results = next(r for b, r in res.branches if b is crit[0])
        branch_points = crit[1].branch or next((r.branch for r in results.values() if r.branch), [])
    out = {
        "nonlinear_critical_speed_kmh": _kmh(res.speed),
        "linear_critical_speed_kmh": _kmh(res.linear_speed),
        "method": res.method,
        "contact": model.contact_table.description,
        "aero": args.aero,
        "frequency_hz": crit[1].frequency if crit else None,
        "amplitudes_mm": _mm(crit[1].amplitudes) if crit else None,
        "critical_branch": crit[0].name if crit else None,
        "by_method_kmh": {m: _kmh(v) for m, v in res.by_method.items()},
        "branch": [_cycle_json(s) for s in branch_points],
        "branches": [
            {
                "name": b.name,
                "disturbance": b.disturbance,
                "found_at_kmh": 3.6 * b.cycle.speed,
                "methods": {m: _method_json(r) for m, r in results.items()},
            }
            for b, results in res.branches
        ],
        "start_kmh": 3.6 * res.start_speed,
        "state_names": model.state_names,
        "notes": res.notes,
        "plot": args.plot,
    }
    if args.plot:
        from railsim.plots import branch_curves, plot_bifurcation

        curves = []
        for b, results in res.branches:
            curves += branch_curves(results.get("path"), results.get("shooting"), b.name)
        marks = [(res.speed, "nonlinear")] if res.speed else []
        plot_bifurcation(curves, args.plot, marks=marks, title=f"{out['contact']}, {args.aero} aerodynamic loads")
    if args.json:
        print_json(out)
        return 0
    print(f"{out['contact']}, {args.aero} aerodynamic loads")
    lin = out["linear_critical_speed_kmh"]
    print(f"linear critical speed: {f'{lin:.1f} km/h' if lin else 'none in range'}")
    for b in out["branches"]:
        print(f"branch {b['name']} (from {b['disturbance']} at {b['found_at_kmh']:.0f} km/h):")
        for m, r in b["methods"].items():
            v = r["nonlinear_critical_speed_kmh"]
            print(f"  {m:9s} {f'{v:.1f} km/h' if v else 'no fold found':>14}")
    if res.speed:
        amps = ", ".join(f"{k} {v:.2f}" for k, v in out["amplitudes_mm"].items())
        freq = out["frequency_hz"]
        print(
            f"nonlinear critical speed ({res.method}): {out['nonlinear_critical_speed_kmh']:.1f} km/h, set by the "
            f"{out['critical_branch']}"
            + (f"; at the fold {freq:.2f} Hz, amplitudes [mm] {amps}" if freq == freq else "")
        )
    else:
        print("no nonlinear critical speed found")
    for n in res.notes:
        print(f"note: {n}")
    return 0


def cmd_bifurcation(args) -> int:
    from railsim.critical import bifurcation_diagram

    speeds = _speeds(args.speeds) / 3.6
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    if args.aero == "unsteady":
        from railsim import cli_unsteady

        return cli_unsteady.bifurcation(args, model, speeds)
    diag = bifurcation_diagram(model, speeds, shooting_branch=not args.no_shooting, progress=not args.quiet)
    out = {
        "contact": model.contact_table.description,
        "aero": args.aero,
        "speeds_kmh": [3.6 * v for v in diag.speeds],
        "equilibrium": [
            {"speed_kmh": 3.6 * v, "stable": bool(s)} for v, s in zip(diag.speeds, diag.equilibrium_stable)
        ],
        "linear_critical_speed_kmh": _kmh(diag.linear_speed),
        "branches": [
            {
                "name": b.name,
                "disturbance": b.disturbance,
                "path": None if path is None else _method_json(path),
                "shooting": None if shoot is None else _method_json(shoot),
                "simulated": []
                if path is None
                else [_cycle_json(s) for s in sorted(path.branch, key=lambda s: s.speed)],
                "orbits": [] if shoot is None else [_cycle_json(s) for s in shoot.branch],
            }
            for b, path, shoot in diag.branches
        ],
        "state_names": model.state_names,
        "notes": diag.notes,
        "plot": args.plot,
    }
    if args.plot:
        from railsim.plots import branch_curves, plot_bifurcation

        curves, marks = [], []
        for b, path, shoot in diag.branches:
            curves += branch_curves(path, shoot, b.name)
            if path is not None and path.speed:
                marks.append((path.speed, f"fold {3.6 * path.speed:.0f}"))
        plot_bifurcation(
            curves,
            args.plot,
            equilibrium=(diag.speeds, diag.equilibrium_stable),
            marks=marks,
            title=f"{out['contact']}, {args.aero} aerodynamic loads",
        )
    if args.json:
        print_json(out)
        return 0
    print(f"{out['contact']}, {args.aero} aerodynamic loads, {len(diag.branches)} hunting branch(es)")
    for b in out["branches"]:
        p = b["path"]["nonlinear_critical_speed_kmh"] if b["path"] else None
        sh = b["shooting"]["nonlinear_critical_speed_kmh"] if b["shooting"] else None
        print(
            f"  {b['name']}: collapse by path following {f'{p:.1f} km/h' if p else '-'}, "
            f"fold by shooting {f'{sh:.1f} km/h' if sh else '-'}"
        )
    for n in diag.notes:
        print(f"note: {n}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``railsim`` command."""
    from modelgen.command import run_command

    args = _parser().parse_args(argv)
    commands = {
        "info": cmd_info,
        "contact": cmd_contact,
        "simulate": cmd_simulate,
        "stability": cmd_stability,
        "critical-speed": cmd_critical_speed,
        "bifurcation": cmd_bifurcation,
        "lyapunov": _cmd_lyapunov,
        "study": _cmd_study,
    }
    return run_command(
        "railsim", args.command, lambda: commands[args.command](args), exit_status, debug=getattr(args, "debug", False)
    )


def exit_status(exc: BaseException) -> int | None:
    """Exit status of an expected failure (see :mod:`railsim.errors`); None for a bug."""
    from modelgen.build import BuildError
    from modelgen.spec import SpecError

    if isinstance(exc, UsageError):
        return EXIT_USAGE
    if isinstance(exc, BuildError):
        return EXIT_BUILD
    if isinstance(exc, NumericalError):
        return EXIT_NUMERICAL
    if isinstance(exc, InputError | SpecError | ValueError | KeyError | OSError | MemoryError):
        return EXIT_INPUT
    return None


def _cmd_lyapunov(args) -> int:
    from railsim.cli_unsteady import cmd_lyapunov

    return cmd_lyapunov(args)


def _cmd_study(args) -> int:
    from railsim.cli_study import cmd_study

    return cmd_study(args)


if __name__ == "__main__":
    sys.exit(main())
