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
import sys

from modelgen.command import OneLineParser
from railsim.cli.assess import add_assess_parser, cmd_assess
from railsim.cli.common import (
    AERO_HELP,
    EPILOG,
    LINEAR_SWEEP,
    add_common,
    add_vehicle_options,
    exit_status,
    notices_as_lines,
    refuse_cant,
)
from railsim.cli.contact import cmd_contact
from railsim.cli.critical import cmd_bifurcation, cmd_critical_speed
from railsim.cli.curving import add_curving_parser, cmd_curving
from railsim.cli.export import add_export_parser, cmd_export
from railsim.cli.info import cmd_info
from railsim.cli.simulate import cmd_simulate
from railsim.cli.stability import cmd_stability
from railsim.cli.study import add_study_parser, cmd_study
from railsim.cli.track_options import add_track_options
from railsim.cli.unsteady import add_lyapunov_parser, cmd_lyapunov
from railsim.cli.wind import add_wind_parser, cmd_wind
from railsim.cli.wind_options import add_wind_options

__all__ = ["main"]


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
    add_track_options(sim)
    add_wind_options(sim)
    sim.add_argument("--disturbance-mm", type=float, default=3.0, help="initial lateral offset of wheelset 1")
    sim.add_argument(
        "--window",
        type=float,
        default=None,
        metavar="S",
        help="final window of the amplitudes (default: the last 5 s, at most half the run) and of the running "
        "safety (default: the whole run)",
    )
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
    st.add_argument("--speeds", default=LINEAR_SWEEP, metavar="A:B:STEP", help="speed sweep [km/h]")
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
    add_lyapunov_parser(sub, add_vehicle_options, epilog=EPILOG)
    add_study_parser(sub, add_vehicle_options, epilog=EPILOG)
    add_assess_parser(sub, add_vehicle_options, epilog=EPILOG)
    add_wind_parser(sub, add_vehicle_options, epilog=EPILOG)
    add_curving_parser(sub, add_vehicle_options, epilog=EPILOG)
    add_export_parser(sub, epilog=EPILOG)
    c = sub.add_parser("contact", help="contact tables and equivalent conicity of a wheel/rail pair", epilog=EPILOG)
    add_common(c)
    c.add_argument(
        "--contact",
        metavar="C",
        help="a pair WHEEL/RAIL, or table:FILE (contact functions tabulated by another tool: CSV with named columns"
        " and units, or the DYTSI/RSGEO layout); instead of --wheel/--rail",
    )
    c.add_argument("--wheel", default="S1002", help="S1002, conical:<lambda>, flanged-cone:<lambda> or a profile file")
    c.add_argument("--rail", default="60E1", help="60E1 (UIC60) or a profile file")
    c.add_argument("--wheel-left", metavar="W", help="the left wheel when it differs (right-hand convention, mirrored)")
    c.add_argument("--rail-left", metavar="R", help="the left rail when it differs (right-hand convention, mirrored)")
    c.add_argument("--radius-left-mm", type=float, help="the left wheel's radius if it differs (default: --radius-mm)")
    c.add_argument(
        "--rail-inclination",
        default="1/40",
        help="rail inclination, e.g. 1/40 (a rail file already canted is not canted again)",
    )
    c.add_argument("--gauge-mm", type=float, default=1435.0, help="gauge 14 mm below the rail top")
    c.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing")
    c.add_argument("--radius-mm", type=float, default=430.0, help="nominal wheel radius")
    c.add_argument("--load-kn", type=float, default=66.15, help="reference normal load of a, b")
    c.add_argument("--y-max-mm", type=float, default=10.0, help="half range of lateral displacements")
    c.add_argument("--points", type=int, default=2001, help="number of lateral displacements")
    c.add_argument(
        "--plot",
        metavar="FILE",
        help="write the contact functions (Fig. 7), the equivalent conicity against the amplitude and the profiles"
        " at lateral shifts of 0, 3, 6 and 9 mm with their contact points",
    )
    refuse_cant(p)  # on every command: the rail's inclination or the track's superelevation, never guessed
    return p


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``railsim`` command."""
    from modelgen.command import run_command

    args = _parser().parse_args(argv)
    notices_as_lines(f"railsim {args.command}")
    commands = {
        "info": cmd_info,
        "contact": cmd_contact,
        "simulate": cmd_simulate,
        "stability": cmd_stability,
        "critical-speed": cmd_critical_speed,
        "bifurcation": cmd_bifurcation,
        "lyapunov": cmd_lyapunov,
        "study": cmd_study,
        "assess": cmd_assess,
        "wind": cmd_wind,
        "curving": cmd_curving,
        "export": cmd_export,
    }
    return run_command(
        "railsim", args.command, lambda: commands[args.command](args), exit_status, debug=getattr(args, "debug", False)
    )


if __name__ == "__main__":
    sys.exit(main())
