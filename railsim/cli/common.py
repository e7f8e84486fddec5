"""What every railsim command shares: the vehicle options, parameter sources, loading, checks, JSON, exit statuses."""

from __future__ import annotations

import argparse
import math
import stat
import sys
import tomllib
from pathlib import Path

from modelgen.errors import BuildError, ModelInputError
from railsim.errors import (
    EXIT_BUILD,
    EXIT_INPUT,
    EXIT_NUMERICAL,
    EXIT_USAGE,
    InputError,
    NumericalError,
    UsageError,
    unknown_parameter,
)
from railsim.limits import check_points
from railsim.model.parameters import LINEAR_SWEEP_KMH
from railsim.units import kmh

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


#: Largest ``--params`` file [bytes].
MAX_PARAMS_BYTES = 1 << 20


def _params_file(f: str) -> dict:
    """The NAME = VALUE table of a ``--params`` file (top level, or its one ``[parameters]`` table)."""
    try:
        info = Path(f).stat()
        if not stat.S_ISREG(info.st_mode):
            raise InputError(f"--params {f}: not a regular file (a directory, FIFO or device)")
        if info.st_size > MAX_PARAMS_BYTES:
            raise InputError(
                f"--params {f}: larger than {MAX_PARAMS_BYTES} bytes ({info.st_size}): not a parameter file"
            )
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
            try:
                number = float(v)
            except OverflowError:  # an integer of hundreds of digits
                raise InputError(f"--params {f}: {k} = {str(v)[:20]}...: too large for a finite number") from None
            put(k, number, f"--params {f}")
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


def add_common(p: argparse.ArgumentParser) -> None:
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

    ``--debug``, ``--param``, ``--params``, ``--json`` (:func:`add_common`), the
    contact (``--contact`` or ``--wheel``/``--rail``), the track
    (``--rail-inclination``, ``--gauge-mm``, ``--flange-back-mm``) and ``--spec``; read
    by :func:`load_model`.
    """
    add_common(p)
    p.add_argument(
        "--contact",
        default=None,
        help="WHEEL/RAIL profile pair (names or files; WHEEL::RAIL or WHEEL,RAIL for any paths), a wheel alone on "
        "60E1 (e.g. flanged-cone:0.05), or conical:<lambda>",
    )
    p.add_argument(
        "--wheel",
        metavar="FILE|NAME",
        type=file_name,
        help="wheel profile (S1002, flanged-cone:<lambda>, a file); not with --contact",
    )
    p.add_argument(
        "--rail", metavar="FILE|NAME", type=file_name, help="rail profile (60E1, UIC60, a file); not with --contact"
    )
    p.add_argument(
        "--rail-inclination",
        default="1/40",
        help="rail inclination of a profile pair, e.g. 1/40 (a rail file's own inclination is not applied twice)",
    )
    p.add_argument("--gauge-mm", type=float, default=1435.0, help="track gauge of a profile pair [mm]")
    p.add_argument("--flange-back-mm", type=float, default=1360.0, help="wheelset flange-back spacing [mm]")
    p.add_argument(
        "--spec",
        metavar="FILE.toml",
        type=file_name,
        help="a vehicle spec (modelgen format) to build instead of the paper's",
    )


#: The one line that refuses ``--cant``: in railway use the word names the track's superelevation, here it named
#: the rail's inclination (now ``--rail-inclination``), so neither meaning is guessed.
CANT_REFUSED = (
    "--cant is ambiguous: the rail's inclination is --rail-inclination 1/40; "
    "the track's superelevation is --curve R=...,cant=150mm"
)


class _Refused(argparse.Action):
    """An option refused whatever its value (``--cant``, ``--cant V``, ``--cant=V``): a usage error of one line."""

    def __init__(self, option_strings, dest, message: str = "", **kwargs):
        kwargs.update(nargs="?", default=argparse.SUPPRESS, help=argparse.SUPPRESS)
        super().__init__(option_strings, dest, **kwargs)
        self.message = message

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(self.message)


def refuse_cant(p: argparse.ArgumentParser) -> None:
    """Refuse ``--cant`` (:data:`CANT_REFUSED`) on ``p`` and on every subcommand's parser below it.

    The option is defined on each parser, hidden from the help, so that an
    exact ``--cant`` or ``--cant=VALUE`` never reaches argparse's prefix
    matching (which would map it to a longer option starting with ``--cant``)
    nor reads as an unknown argument.
    """
    seen: set[int] = set()

    def refuse(parser: argparse.ArgumentParser) -> None:
        if id(parser) in seen:  # a subcommand's aliases share its parser
            return
        seen.add(id(parser))
        parser.add_argument("--cant", action=_Refused, dest="refused_cant", message=CANT_REFUSED)
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for child in action.choices.values():
                    refuse(child)

    refuse(p)


def file_name(text: str) -> str:
    """An argparse type: a file name that is not empty (``--spec ''`` is a mistake, not the default)."""
    if not text.strip():
        raise argparse.ArgumentTypeError("an empty file name (leave the option out for the default)")
    return text


#: The speed options of the commands that set the parameter V themselves.
SPEED_OPTIONS = {
    "simulate": "--speed",
    "lyapunov": "--speed",
    "stability": "--speeds",
    "bifurcation": "--speeds",
    "critical-speed": "--start-kmh/--min-kmh",
    "assess": "--speed/--speeds",
    "wind": "--speeds",
}


def print_json(obj) -> None:
    """Print one strict JSON object (no NaN or Infinity) on stdout."""
    from railsim.jsonout import dumps

    print(dumps(obj))


def contact_option(args):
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
LINEAR_SWEEP = ":".join(f"{v:g}" for v in LINEAR_SWEEP_KMH)


#: Aerodynamic loads of each command when ``--aero`` is not given (a vehicle without them runs with none): the
#: paper's steady crosswind on every command, so that "the linear critical speed" is one figure everywhere.
DEFAULT_AERO = {
    "info": "steady",
    "simulate": "steady",
    "stability": "steady",
    "critical-speed": "steady",
    "bifurcation": "steady",
    "lyapunov": "unsteady",
    "assess": "steady",
    "wind": "steady",
}


#: Help of every ``--aero`` option, with the command's default.
AERO_HELP = "aerodynamic loads: none, steady or unsteady (default {}; none for a vehicle without them)"


def load_model(args) -> object:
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
    contact = contact_option(args)
    track = track_option(args)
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
    if spec:  # a user's vehicle: say which, before anything is computed (stderr; stdout stays the command's)
        print(
            f"railsim {args.command}: vehicle {model.name!r} from {spec} ({model.n_states} states),"
            f" contact {model.contact_description}",
            file=sys.stderr,
        )
    for k, (v, source) in sources.items():
        if k not in model.params:
            raise UsageError(f"{source}: {unknown_parameter(k, model.params)}")
        where = f"{source}:" if source.startswith("--params ") else "--param"  # the file, or the option
        check_parameter(k, v, model.parameter_info.get(k, {}).get("unit", ""), where=where)
    return model.with_params({k: v for k, (v, _source) in sources.items()})


#: Plausible ranges of the track and wheel options (mm, kN): from narrow gauge to broad gauge.
OPTION_RANGES = {
    "gauge_mm": (500.0, 2000.0),
    "flange_back_mm": (400.0, 2000.0),
    "radius_mm": (100.0, 1000.0),
    "radius_left_mm": (100.0, 1000.0),
    "load_kn": (0.1, 1000.0),
}


def check_lengths(args, names: tuple[str, ...]) -> None:
    """Refuse track and wheel options outside :data:`OPTION_RANGES`, and a flange-back spacing not below the gauge."""
    for name in names:
        lo, hi = OPTION_RANGES[name]
        value = getattr(args, name)
        if not lo <= value <= hi:
            raise UsageError(f"--{name.replace('_', '-')} must lie in [{lo:g}, {hi:g}], got {value:g}")
    if not args.flange_back_mm < args.gauge_mm:
        raise UsageError(f"--flange-back-mm ({args.flange_back_mm:g}) must be below --gauge-mm ({args.gauge_mm:g})")


def track_option(args):
    """The track of a profile pair from --rail-inclination, --gauge-mm and --flange-back-mm.

    None for commands without them.
    """
    if not hasattr(args, "gauge_mm") or args.command == "contact":
        return None
    from railsim.contact.geometry import Track
    from railsim.contact.pair import parse_inclination

    check_lengths(args, ("gauge_mm", "flange_back_mm"))
    return Track(
        gauge=args.gauge_mm / 1e3,
        inclination=parse_inclination(args.rail_inclination),
        flange_back_spacing=args.flange_back_mm / 1e3,
    )


def parse_speeds(text: str):
    import numpy as np

    try:
        a, b, step = (float(v) for v in text.split(":"))
    except ValueError:
        raise UsageError(f"--speeds {text!r}: expected A:B:STEP in km/h, e.g. 100:800:25") from None
    if not (0 < a < b and 0 < step < math.inf):
        raise UsageError(f"--speeds {text!r}: need 0 < A < B and a finite STEP > 0")
    check_speed("--speeds", b)
    check_points(f"--speeds {text}", (b - a) / step + 1, "use a larger STEP or a shorter range", limit=MAX_SPEEDS)
    return np.arange(a, b + 0.5 * step, step)


def check_disturbance(mm: float) -> None:
    """Refuse an initial wheelset offset outside [0, 14] mm (the flange limit)."""
    if not 0.0 <= mm <= 14.0:
        raise UsageError(f"--disturbance-mm must lie in [0, 14] mm (the flange limit), got {mm:g}")


#: Most speeds of a sweep on the command line.
MAX_SPEEDS = 5000


def check_speed(flag: str, speed_kmh: float) -> None:
    """Refuse a speed [km/h] that is not positive or above the contact model's range."""
    from railsim.model.parameters import MAX_SPEED

    if not (math.isfinite(speed_kmh) and speed_kmh > 0):
        raise UsageError(f"{flag} must be positive, got {speed_kmh:g} km/h")
    if not speed_kmh <= kmh(MAX_SPEED):
        raise UsageError(f"{flag}: {speed_kmh:g} km/h is above {kmh(MAX_SPEED):.0f} km/h, beyond the contact model")


def notices_as_lines(where: str) -> None:
    """Print railsim's notices (:class:`railsim.contact.pair.ContactNotice`, and
    :class:`modelgen.build.CompileNotice`: a model compiled for its first use) as one ``note:`` line on stderr,
    and the spec's warnings (:class:`modelgen.spec_types.SpecWarning`: a parameter or table nothing uses) as
    one ``warning:`` line each, once per process however often the spec is read (no Python source line)."""
    import warnings

    from modelgen.build import CompileNotice
    from modelgen.spec_types import SpecWarning
    from railsim.contact.pair import ContactNotice

    previous = warnings.showwarning
    if getattr(previous, "_railsim", False):
        previous = previous._previous  # type: ignore[attr-defined]
    shown: set[str] = set()

    def show(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, ContactNotice | CompileNotice):
            print(f"{where}: note: {message}", file=sys.stderr)
        elif issubclass(category, SpecWarning):
            text = " ".join(str(message).split())
            if text not in shown:
                shown.add(text)
                print(f"{where}: warning: {text}", file=sys.stderr)
        else:
            previous(message, category, filename, lineno, file, line)

    show._railsim = True  # type: ignore[attr-defined]
    show._previous = previous  # type: ignore[attr-defined]
    warnings.showwarning = show
    warnings.simplefilter("always", ContactNotice)
    warnings.simplefilter("always", CompileNotice)
    warnings.simplefilter("always", SpecWarning)  # every one reaches show(), which prints each text once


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
