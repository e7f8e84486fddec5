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
from modelgen.errors import BuildError, ModelInputError
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_dir, check_output_file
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
from railsim.model.parameters import LINEAR_SWEEP_KMH
from railsim.units import from_kmh, kmh

__all__ = ["UsageError", "main", "parse_param_overrides", "print_json"]

EPILOG = (
    "Parameters: --param NAME=VALUE (repeatable) and --params FILE.toml take SI values of the parameters "
    "listed by `railsim info` (e.g. K_px in N/m, V in m/s). A --params file holds NAME = VALUE lines "
    "(TOML: '# comment' lines, numbers such as 1.068e7), at the top level or under one [parameters] table, "
    "e.g. 'K_px = 1.068e7'. A name may be given once only: twice in --param, in two --params files, in "
    "--params and --param, or as --param V beside a command's own speed option (--speed, --speeds, "
    "--start-kmh) is an error naming both. "
    "Contact: --contact WHEEL/RAIL (names S1002, 60E1, UIC60, conical:<lambda>, flanged-cone:<lambda>, or "
    "profile files), WHEEL::RAIL or WHEEL,RAIL for any file paths, or --wheel FILE|NAME --rail FILE|NAME; "
    "a rail file already inclined in its own coordinates (declared by a '# cant 1/40' line or measured from "
    "its head) is not canted again. "
    "Exit status: 0 success, 2 usage error, 3 bad input (file, spec, profile, parameter), "
    "4 numerical failure (no equilibrium, blow-up, flange), 5 build failure, 130 interrupted. "
    "--debug prints the traceback of a failure."
)

#: Where a parameter value came from, e.g. ``--param V=150`` or ``--params over.toml``.
ParamSources = dict[str, tuple[float, str]]


def _params_file(f: str) -> dict:
    """The NAME = VALUE table of a ``--params`` file (top level, or its one ``[parameters]`` table)."""
    try:
        data = tomllib.loads(Path(f).read_text(encoding="utf-8"))
    except OSError as exc:
        raise InputError(f"--params {f}: cannot read ({exc.strerror})") from None
    except UnicodeDecodeError:
        raise InputError(f"--params {f}: not a UTF-8 text file") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"--params {f}: not valid TOML ({exc})") from None
    if isinstance(data.get("parameters"), dict):
        others = sorted(k for k in data if k != "parameters")
        if others:
            raise InputError(
                f"--params {f}: {', '.join(others)} beside the [parameters] table: put every NAME = VALUE line"
                " in [parameters] (or none at all)"
            )
        data = data["parameters"]
    return data


def parse_param_sources(pairs: list[str] | None, files: list[str] | None) -> ParamSources:
    """Parameter overrides with their sources, from ``--params`` files and ``--param NAME=VALUE`` pairs.

    Parameters
    ----------
    pairs : list of str
        ``--param`` values, ``NAME=VALUE`` (SI units).
    files : list of str
        ``--params`` files: TOML with ``NAME = VALUE`` lines, at the top level
        or in one ``[parameters]`` table.

    Returns
    -------
    dict
        NAME -> (value, source), the source as the user wrote it
        (``--param V=150`` or ``--params over.toml``).

    Raises
    ------
    UsageError
        A malformed ``--param``, or a name given twice (twice in ``--param``,
        in two files, or in a file and in ``--param``): the message names both.
    InputError
        An unreadable or malformed ``--params`` file, or a value that is not a number.
    """
    out: ParamSources = {}

    def put(name: str, value: float, source: str) -> None:
        if name in out:
            raise UsageError(
                f"parameter {name} is given twice, by {out[name][1]} and by {source}: give each parameter once"
            )
        out[name] = (value, source)

    for f in files or []:
        for k, v in _params_file(f).items():
            if isinstance(v, bool) or not isinstance(v, int | float):
                kind = "a table" if isinstance(v, dict) else type(v).__name__
                raise InputError(
                    f"--params {f}: parameter {k!r} must be a number, got {kind} (the file holds NAME = VALUE lines,"
                    " SI units, at the top level or under one [parameters] table)"
                )
            put(k, float(v), f"--params {f}")
    for pair in pairs or []:
        name, sep, value = pair.partition("=")
        if not sep or not name.strip():
            raise UsageError(f"--param {pair!r}: expected NAME=VALUE")
        try:
            number = float(value)
        except ValueError:
            raise UsageError(f"--param {pair!r}: {value!r} is not a number") from None
        put(name.strip(), number, f"--param {pair.strip()}")
    return out


def parse_param_overrides(pairs: list[str] | None, files: list[str] | None) -> dict[str, float]:
    """Parameter overrides from ``--params`` files and ``--param NAME=VALUE`` pairs.

    See :func:`parse_param_sources` (the same, with where each value came from).
    """
    return {k: v for k, (v, _) in parse_param_sources(pairs, files).items()}


def add_debug(p: argparse.ArgumentParser) -> None:
    """``--debug`` on a subcommand (also accepted before the subcommand)."""
    p.add_argument("--debug", action="store_true", default=argparse.SUPPRESS, help="print the traceback of a failure")


def _common(p: argparse.ArgumentParser) -> None:
    """``--debug``, ``--param``, ``--params`` and ``--json``: every command's."""
    add_debug(p)
    p.add_argument("--param", action="append", metavar="NAME=VALUE", help="parameter override (SI units)")
    p.add_argument(
        "--params",
        action="append",
        metavar="FILE.toml",
        help="parameter overrides from a TOML file of NAME = VALUE lines (SI units; see below)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def add_vehicle_options(p: argparse.ArgumentParser) -> None:
    """The options of every command that builds the vehicle (one helper for all of them).

    ``--debug``, ``--param``, ``--params``, ``--json`` (:func:`_common`), the
    contact (``--contact`` or ``--wheel``/``--rail``), the track
    (``--cant``, ``--gauge-mm``, ``--flange-back-mm``) and ``--spec``; read
    by :func:`_load`.
    """
    _common(p)
    p.add_argument(
        "--contact",
        default=None,
        help="WHEEL/RAIL profile pair (names or files; WHEEL::RAIL or WHEEL,RAIL for any paths), a wheel alone on "
        "60E1 (e.g. flanged-cone:0.05), or conical:<lambda>",
    )
    p.add_argument(
        "--wheel", metavar="FILE|NAME", help="wheel profile (S1002, flanged-cone:<lambda>, a file); not with --contact"
    )
    p.add_argument("--rail", metavar="FILE|NAME", help="rail profile (60E1, UIC60, a file); not with --contact")
    p.add_argument(
        "--cant",
        default="1/40",
        help="rail inclination of a profile pair, e.g. 1/40 (a rail file's own inclination is not applied twice)",
    )
    p.add_argument("--gauge-mm", type=float, default=1435.0, help="track gauge of a profile pair [mm]")
    p.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing [mm]")
    p.add_argument(
        "--spec", metavar="FILE.toml", help="a vehicle spec (modelgen format) to build instead of the paper's"
    )


#: The speed options of the commands that set the parameter V themselves.
SPEED_OPTIONS = {
    "simulate": "--speed",
    "lyapunov": "--speed",
    "stability": "--speeds",
    "bifurcation": "--speeds",
    "critical-speed": "--start-kmh/--min-kmh",
}


def print_json(obj) -> None:
    """Print one strict JSON object (no NaN or Infinity) on stdout."""
    from railsim.jsonout import dumps

    print(dumps(obj))


def _parser() -> argparse.ArgumentParser:
    p = OneLineParser(prog="railsim", description="Simulation and analysis of the paper's vehicle.", epilog=EPILOG)
    p.add_argument("--debug", action="store_true", help="print the traceback of a failure")
    sub = p.add_subparsers(dest="command", required=True)
    info = sub.add_parser("info", help="states, parameters with units and sources, model hash", epilog=EPILOG)
    add_vehicle_options(info)
    info.add_argument("--aero", choices=["none", "steady", "unsteady"], help=AERO_HELP.format("steady"))
    sim = sub.add_parser("simulate", help="simulate the vehicle at one speed", epilog=EPILOG)
    add_vehicle_options(sim)
    sim.add_argument("--speed", type=float, required=True, metavar="KMH", help="speed [km/h]")
    sim.add_argument("--aero", help=AERO_HELP.format("steady"))
    sim.add_argument("--t-end", type=float, default=10.0, metavar="S", help="simulated time [s]")
    sim.add_argument("--dt", type=float, default=1e-4, metavar="S", help="RK4 step [s]")
    sim.add_argument("--method", default="rk4", help="rk4, dopri5, radau, bdf or lsoda")
    sim.add_argument("--rtol", type=float, default=1e-8, help="tolerance of the adaptive methods")
    sim.add_argument(
        "--output-dt",
        type=float,
        default=None,
        metavar="S",
        help="output interval [s] (default 1 ms, coarser beyond 80 s: at most 80 000 rows, so 300 s stay below 50 MB)",
    )
    sim.add_argument("--disturbance-mm", type=float, default=3.0, help="initial lateral offset of wheelset 1")
    sim.add_argument("--window", type=float, default=None, metavar="S", help="final window of the amplitudes")
    sim.add_argument("--out", metavar="FILE.nc", help="write the result as NetCDF (each state once, with units)")
    sim.add_argument(
        "--outputs",
        action="store_true",
        help="also write the output channels (Q, Y, N, Y/Q, sum Y, element forces, accelerations) into --out, "
        "and report their maxima (--json: max_outputs)",
    )
    sim.add_argument("--float32", action="store_true", help="store states and outputs in single precision")
    sim.add_argument("--compress", action="store_true", help="NetCDF-4 with zlib compression (h5netcdf)")
    sim.add_argument("--plot", metavar="DIR", help="write time histories, phase plots, sections and spectra")
    sim.add_argument("--quiet", action="store_true", help="no progress bar")
    st = sub.add_parser("stability", help="eigenvalues versus speed and the linear critical speed", epilog=EPILOG)
    add_vehicle_options(st)
    st.add_argument("--aero", help=AERO_HELP.format("none") + " (unsteady: the mean load)")
    st.add_argument("--speeds", default=_LINEAR_SWEEP, metavar="A:B:STEP", help="speed sweep [km/h]")
    st.add_argument("--plot", metavar="FILE", help="root locus, damping ratios and the critical mode shape")
    st.add_argument(
        "--smooth-mm",
        type=float,
        default=None,
        metavar="MM",
        help="also linearise on the contact table smoothed by a moving average over +-MM (default: 0.5, and only "
        "when an equilibrium sits within one table interval of a contact-geometry jump)",
    )
    cs = sub.add_parser(
        "critical-speed", help="nonlinear critical speed: where the hunting cycle disappears", epilog=EPILOG
    )
    add_vehicle_options(cs)
    cs.add_argument("--aero", help=AERO_HELP.format("steady"))
    cs.add_argument("--method", default="path", help="path (the paper's), ramp, shooting or all")
    cs.add_argument("--start-kmh", type=float, default=550.0, help="speed where the hunting cycles are looked for")
    cs.add_argument("--min-kmh", type=float, default=150.0, help="lowest speed followed")
    cs.add_argument("--step-kmh", type=float, default=25.0, help="speed step of the path following")
    cs.add_argument("--plot", metavar="FILE", help="amplitudes versus speed of the branches followed")
    cs.add_argument("--quiet", action="store_true", help="no progress on stderr")
    bf = sub.add_parser(
        "bifurcation", help="hunting amplitudes versus speed (Fig. 8), stable and unstable", epilog=EPILOG
    )
    add_vehicle_options(bf)
    bf.add_argument("--aero", help=AERO_HELP.format("steady"))
    bf.add_argument("--speeds", default="300:600:20", metavar="A:B:STEP", help="speeds [km/h]")
    bf.add_argument("--no-shooting", action="store_true", help="path following only (no unstable branch)")
    bf.add_argument("--plot", metavar="FILE", help="the diagram: wheelsets, frames, car body")
    bf.add_argument("--quiet", action="store_true", help="no progress on stderr")
    from railsim.cli.unsteady import add_lyapunov_parser

    add_lyapunov_parser(sub, add_vehicle_options, epilog=EPILOG)
    from railsim.cli.study import add_study_parser

    add_study_parser(sub, add_vehicle_options, epilog=EPILOG)
    c = sub.add_parser("contact", help="contact tables and equivalent conicity of a wheel/rail pair", epilog=EPILOG)
    _common(c)
    c.add_argument("--wheel", default="S1002", help="S1002, conical:<lambda>, flanged-cone:<lambda> or a profile file")
    c.add_argument("--rail", default="60E1", help="60E1 (UIC60) or a profile file")
    c.add_argument(
        "--cant", default="1/40", help="rail inclination, e.g. 1/40 (a rail file already canted is not canted again)"
    )
    c.add_argument("--gauge-mm", type=float, default=1435.0, help="gauge 14 mm below the rail top")
    c.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing")
    c.add_argument("--radius-mm", type=float, default=430.0, help="nominal wheel radius")
    c.add_argument("--load-kn", type=float, default=66.15, help="reference normal load of a, b")
    c.add_argument("--y-max-mm", type=float, default=10.0, help="half range of lateral displacements")
    c.add_argument("--points", type=int, default=2001, help="number of lateral displacements")
    c.add_argument("--plot", metavar="FILE", help="write Δr and contact-angle difference versus y (Fig. 7)")
    return p


def _contact(args):
    """The contact of a vehicle command: ``--contact``, or ``(--wheel, --rail)`` (defaults S1002 and 60E1)."""
    wheel, rail = getattr(args, "wheel", None), getattr(args, "rail", None)
    contact = getattr(args, "contact", None)
    if wheel is None and rail is None:
        return contact
    if contact is not None:
        given = " and ".join(f for f, v in (("--wheel", wheel), ("--rail", rail)) if v is not None)
        raise UsageError(f"--contact and {given} both name the contact: give --contact WHEEL/RAIL or --wheel/--rail")
    from railsim.contact.pair import DEFAULT_PAIR

    return (wheel or DEFAULT_PAIR[0], rail or DEFAULT_PAIR[1])


#: The default sweep of ``railsim stability`` [km/h].
_LINEAR_SWEEP = ":".join(f"{v:g}" for v in LINEAR_SWEEP_KMH)

#: Aerodynamic loads of each command when ``--aero`` is not given (a vehicle without them runs with none): the
#: paper's steady crosswind on every command, so that "the linear critical speed" is one figure everywhere.
DEFAULT_AERO = {
    "info": "steady",
    "simulate": "steady",
    "stability": "steady",
    "critical-speed": "steady",
    "bifurcation": "steady",
    "lyapunov": "unsteady",
}
#: Help of every ``--aero`` option, with the command's default.
AERO_HELP = "aerodynamic loads: none, steady or unsteady (default {}; none for a vehicle without them)"


def _load(args) -> object:
    """The vehicle for a command: aerodynamic mode, spec, contact, track and ``--param``/``--params`` overrides.

    A ``--param V`` (or ``V`` in a ``--params`` file) beside a command's own
    speed option (:data:`SPEED_OPTIONS`) is refused: the speed would be given twice.
    """
    from railsim.model.parameters import check_parameter
    from railsim.model.vehicle import AERO_MODES, load_vehicle

    given = getattr(args, "aero", None)
    aero = DEFAULT_AERO.get(args.command, "steady") if given is None else given
    if aero not in AERO_MODES:
        raise UsageError(f"--aero must be none, steady or unsteady, got {aero!r}")
    sources = parse_param_sources(args.param, args.params)
    speed_option = SPEED_OPTIONS.get(args.command)
    if "V" in sources and speed_option:
        raise UsageError(
            f"the speed is given twice, by {speed_option} and by {sources['V'][1]} (V is the speed in m/s):"
            f" give it once, with {speed_option.split('/')[0]} (km/h)"
        )
    contact = _contact(args)
    track = _track(args)
    spec = getattr(args, "spec", None)
    model = load_vehicle(aero="none", contact=contact, track=track, **({"spec": spec} if spec else {}))
    if model.has_aero:
        model = model.with_aero(aero)
    elif given not in (None, "none"):
        raise UsageError(
            f"--aero {given}: the vehicle {model.name!r} has no aerodynamic loads (no parameters k_steady, "
            "k_unsteady); use --aero none"
        )
    args.aero = model.aero  # what the command prints and reports
    for k, (v, source) in sources.items():
        if k not in model.params:
            raise UsageError(f"{source}: unknown parameter {k!r} (see `railsim info`)")
        check_parameter(k, v, model.parameter_info.get(k, {}).get("unit", ""))
    return model.with_params({k: v for k, (v, _source) in sources.items()})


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
    print(f"{len(info['outputs'])} output channels (railsim simulate --outputs):")
    for o in info["outputs"]:
        print(f"  {o['name']:<18} {o['unit']:<6} {o['description']}")
    return 0


def cmd_simulate(args) -> int:
    import numpy as np

    from railsim.assessment.safety import safety_quotients
    from railsim.model.output_channels import output_info
    from railsim.model.state_roles import lateral_displacements, leading_wheelset_lateral
    from railsim.plots.simulation import poincare_crossings, write_simulation_plots
    from railsim.running.simulate import METHODS, default_output_dt, poincare_section, simulate
    from railsim.stability.equilibrium import initial_state

    _check_speed("--speed", args.speed)
    if args.method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, got {args.method!r}")
    for flag in ("t_end", "dt", "output_dt", "rtol"):
        value = getattr(args, flag)
        if value is not None and not (np.isfinite(value) and value > 0):
            raise UsageError(f"--{flag.replace('_', '-')} must be positive, got {value:g}")
    output_dt = default_output_dt(args.t_end, args.dt) if args.output_dt is None else max(args.output_dt, args.dt)
    if (args.float32 or args.compress) and not args.out:
        raise UsageError("--float32 and --compress describe the --out file: give --out FILE.nc")
    if args.out:
        check_output_file("--out", args.out, (".nc",))
    if args.plot:
        check_output_dir("--plot", args.plot)
    check_disturbance(args.disturbance_mm)
    model = _load(args).with_params(V=from_kmh(args.speed))
    x0 = initial_state(model, disturbance=args.disturbance_mm * 1e-3)
    lead = leading_wheelset_lateral(model)  # y_w1 of the paper vehicle
    events = [poincare_section(model)] if args.method == "dopri5" else None
    res = simulate(
        model,
        t_end=args.t_end,
        dt=args.dt if args.method == "rk4" else None,
        x0=x0,
        method=args.method,
        output_dt=output_dt,
        rtol=args.rtol,
        atol=args.rtol * 1e-2,
        events=events,
        progress=not args.quiet and not args.json,
        keep_partial_on_interrupt=True,
    )
    storage = {
        "outputs": args.outputs,
        "precision": "float32" if args.float32 else "float64",
        "compress": args.compress,
    }
    if res.status == "interrupted":
        if args.out and res.t.size > 1:
            res.save(args.out, **storage)
        kept = f"; the partial result is in {args.out}" if args.out and res.t.size > 1 else ""
        print(f"railsim simulate: interrupted at t = {res.t[-1]:.4g} s{kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.t.size < 2:
        raise NumericalError(f"the run stopped at its first step: {res.message}")
    window = args.window if args.window else min(5.0, 0.5 * (res.t[-1] - res.t[0]))
    if not window > 0:
        raise UsageError(f"--window must be positive, got {window:g}")
    amplitudes = {n: 1e3 * res.amplitude(n, window) for n in lateral_displacements(model)}
    freq = res.dominant_frequency(lead, window) if res.t.size > 8 else float("nan")
    try:
        safety = safety_quotients(res, window=window)
    except ValueError as exc:  # a vehicle without wheel channels or without a car body on two bogies
        safety, safety_note = None, str(exc)
    if args.out:
        res.save(args.out, **storage)
    plots = write_simulation_plots(res, model, aero=args.aero, window=window, directory=args.plot) if args.plot else []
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
        "poincare_points": int(res.event_t.size) if res.event_t.size else int(poincare_crossings(res, lead)[0].size),
        "output_dt_s": output_dt,
        "safety": safety.as_dict() if safety else None,
        "out": args.out,
        "plots": plots,
    }
    if args.outputs:
        summary["max_outputs"] = res.max_outputs()
    if args.json:
        print_json(summary)
    else:
        print(f"{args.speed:g} km/h, {args.aero} aerodynamic loads, {summary['contact']}: {res.status} ({res.message})")
        print(
            f"nominal amplitudes [mm] over the last {window:g} s: "
            + ", ".join(f"{n} {a:.3f}" for n, a in amplitudes.items())
        )
        print(
            f"dominant frequency of {lead}: {freq:.3f} Hz; {summary['simulated_s']:g} s simulated in {res.wall_s:.2f} s"
        )
        if safety:
            print(f"running safety over the last {window:g} s (2 m sliding mean):")
            for line in safety.lines():
                print(f"  {line}")
        else:
            print(f"running safety: not assessed ({safety_note})")
        if args.outputs:
            wheel_rail = {
                i["name"]
                for i in output_info(res)
                if i["quantity"] in ("wheel load", "lateral wheel force", "track-shifting force")
            }
            top = sorted(summary["max_outputs"].items(), key=lambda kv: -(kv[1] or 0.0))
            forces = [f"{k} {v / 1e3:.2f} kN" for k, v in top if k in wheel_rail][:4]
            print(f"largest wheel-rail forces over the run: {', '.join(forces)}; all channels in {args.out or '--out'}")
    if res.status != "ok":
        kept = f" (the result up to then is in {args.out})" if args.out else ""
        print(f"railsim simulate: error: stopped early ({res.status}): {res.message}{kept}", file=sys.stderr)
        return EXIT_NUMERICAL
    return 0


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


def _check_speed(flag: str, speed_kmh: float) -> None:
    """Refuse a speed [km/h] that is not positive or above the contact model's range."""
    from railsim.model.parameters import MAX_SPEED

    if not (math.isfinite(speed_kmh) and speed_kmh > 0):
        raise UsageError(f"{flag} must be positive, got {speed_kmh:g} km/h")
    if not speed_kmh <= kmh(MAX_SPEED):
        raise UsageError(f"{flag}: {speed_kmh:g} km/h is above {kmh(MAX_SPEED):.0f} km/h, beyond the contact model")


def cmd_stability(args) -> int:
    """``railsim stability``: check the options, analyse (:func:`railsim.stability.report.stability_report`), print.

    The sweep ``--speeds`` is in km/h, ``--smooth-mm`` in mm; the analysis
    takes m/s and m.  ``--json`` prints :meth:`~railsim.stability.report.StabilityReport.as_dict`.
    """
    from railsim.stability.report import stability_report

    speeds = _speeds(args.speeds)
    if args.smooth_mm is not None and not (math.isfinite(args.smooth_mm) and 0 < args.smooth_mm <= 5):
        raise UsageError(f"--smooth-mm must lie in (0, 5] mm, got {args.smooth_mm:g}")
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    half = None if args.smooth_mm is None else 1e-3 * args.smooth_mm
    report = stability_report(model, from_kmh(speeds), smooth_half_width=half)
    crit = report.critical
    if args.plot:
        from railsim.plots.figures import plot_stability

        plot_stability(report.sweep, args.plot, crit)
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
        from railsim.plots.figures import plot_contact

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
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    if args.aero == "unsteady":
        from railsim.cli import unsteady as cli_unsteady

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
    if args.plot:
        from railsim.plots.figures import branch_curves, plot_bifurcation

        curves = []
        for b, results in res.branches:
            curves += branch_curves(results.get("path"), results.get("shooting"), b.name)
        marks = [(res.speed, f"nonlinear {kmh(res.speed):.1f}")] if res.speed else []
        if res.linear_speed:
            marks.append((res.linear_speed, f"linear {kmh(res.linear_speed):.1f}"))
        plot_bifurcation(
            curves, args.plot, states=model, marks=marks, title=f"{out['contact']}, {args.aero} aerodynamic loads"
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

    speeds = from_kmh(_speeds(args.speeds))
    if args.plot:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    model = _load(args)
    if args.aero == "unsteady":
        from railsim.cli import unsteady as cli_unsteady

        return cli_unsteady.bifurcation(args, model, speeds)
    diag = bifurcation_diagram(model, speeds, shooting_branch=not args.no_shooting, progress=not args.quiet)
    out = bifurcation_json(diag, model, aero=args.aero, plot=args.plot)
    if args.plot:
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
            title=f"{out['contact']}, {args.aero} aerodynamic loads",
            message=None if curves else "no hunting in the range: every disturbance decays",
        )
    if args.json:
        print_json(out)
        return 0
    for line in bifurcation_lines(out, diag):
        print(line)
    return 0


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``railsim`` command."""
    from modelgen.command import run_command

    args = _parser().parse_args(argv)
    _notices_as_lines(f"railsim {args.command}")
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


def _notices_as_lines(where: str) -> None:
    """Print railsim's notices (:class:`railsim.contact.pair.ContactNotice`) as one ``note:`` line on stderr."""
    import warnings

    from railsim.contact.pair import ContactNotice

    previous = warnings.showwarning
    if getattr(previous, "_railsim", False):
        previous = previous._previous  # type: ignore[attr-defined]

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ContactNotice):
            print(f"{where}: note: {message}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    show._railsim = True  # type: ignore[attr-defined]
    show._previous = previous  # type: ignore[attr-defined]
    warnings.showwarning = show
    warnings.simplefilter("always", ContactNotice)


def exit_status(exc: BaseException) -> int | None:
    """Exit status of an expected failure (:mod:`railsim.errors`, :mod:`modelgen.errors`; an unreadable or
    unwritable file, memory); None for a bug (any other exception, a bare ``ValueError`` included)."""
    if isinstance(exc, UsageError):
        return EXIT_USAGE
    if isinstance(exc, BuildError):
        return EXIT_BUILD
    if isinstance(exc, NumericalError):
        return EXIT_NUMERICAL
    if isinstance(exc, InputError | ModelInputError | OSError | MemoryError):
        return EXIT_INPUT
    return None


def _cmd_lyapunov(args) -> int:
    from railsim.cli.unsteady import cmd_lyapunov

    return cmd_lyapunov(args)


def _cmd_study(args) -> int:
    from railsim.cli.study import cmd_study

    return cmd_study(args)


if __name__ == "__main__":
    sys.exit(main())
