"""The command line of parameter studies: ``railsim study run | l25 | report``.

In: parsed arguments (see :func:`add_study_parser`).
Out: progress on stderr, the report on stdout (or one strict JSON object with
``--json``), and the analysis files in the output directory.
"""

from __future__ import annotations

import sys
from collections.abc import Collection, Mapping
from pathlib import Path

from railsim.cli.common import add_debug, add_vehicle_options, print_json
from railsim.cli.output_paths import check_output_dir
from railsim.errors import EXIT_INTERRUPTED, UsageError, unknown_parameter

VEHICLE_NOTE = (
    "The vehicle options override the study file's vehicle: --contact/--wheel/--rail its contact, "
    "--rail-inclination/--gauge-mm/--flange-back-mm the track, --spec the vehicle spec, and --param/--params add fixed "
    "parameters to its [parameters] (a name there, or a factor's, given again is an error). "
)


def add_study_parser(sub, vehicle_options=add_vehicle_options, epilog: str = "") -> None:
    """The ``study`` subcommand and its three actions; ``run`` and ``l25`` take the vehicle options."""
    st = sub.add_parser("study", help="parameter studies (orthogonal arrays, full factorials) on a pool or Dask")
    acts = st.add_subparsers(dest="action", required=True)
    for name, text in (("run", "run a study file"), ("l25", "run the paper's L25 study (Sect. 3.5)")):
        a = acts.add_parser(name, help=text, epilog=VEHICLE_NOTE + epilog)
        vehicle_options(a)
        if name == "run":
            a.add_argument("study", metavar="STUDY.toml", help="the study file")
        a.add_argument("--out", required=True, metavar="DIR", help="output directory (a rerun resumes it)")
        where = a.add_mutually_exclusive_group()
        where.add_argument("--workers", type=int, default=None, help="local worker processes (default: cores)")
        where.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler, e.g. tcp://host:8786")
        a.add_argument("--retry-failed", action="store_true", help="recompute the cases stored as failed")
        a.add_argument("--cases", metavar="LIST", help="compute only these cases, e.g. 1,2,5 (0: the nominal vehicle)")
        a.add_argument("--quiet", action="store_true", help="no progress on stderr")
    r = acts.add_parser("report", help="re-render the analysis of a study directory (computes nothing)")
    add_debug(r)
    r.add_argument("out", metavar="DIR", help="the study directory")
    r.add_argument("--json", action="store_true", help="print one JSON object on stdout")


def cmd_study(args) -> int:
    """``railsim study``: run (resuming) or report a study."""
    import railsim
    from railsim.studies.report import render_report
    from railsim.studies.runner import run_study
    from railsim.studies.spec import PAPER_L25, load_study
    from railsim.studies.store import StudyStore

    if args.action == "report":
        store = StudyStore(args.out)
        records = sorted(store.records().values(), key=lambda r: r["case"])
        out = render_report(args.out, store.meta, records)
        out.update({"computed": 0, "reused": len(records)})
    else:
        path = PAPER_L25 if args.action == "l25" else args.study
        check_output_dir("--out", args.out)
        vehicle_spec = str(Path(args.spec).resolve()) if args.spec else None
        model = railsim.load_vehicle(aero="none", **({"spec": vehicle_spec} if vehicle_spec else {}))
        units = {k: model.parameter_info.get(k, {}).get("unit", "") for k in model.param_names}
        signals = ["t", *model.state_names, *model.output_names]  # what an expression response may use
        spec = load_study(path, known_params=units, known_signals=signals)  # every name and value checked first
        _override_vehicle(spec, args, units, vehicle_spec, read_profiles=True)
        if args.workers is not None and args.workers < 1:
            raise UsageError(f"--workers must be at least 1, got {args.workers}")
        only = None
        if args.cases is not None:
            try:
                only = [int(v) for v in args.cases.split(",") if len(v.strip()) <= 12]
            except ValueError:
                only = []
            if not only or len(only) != len(args.cases.split(",")):
                raise UsageError(f"--cases must be case numbers separated by commas, got {args.cases[:40]!r}")
        try:
            run = run_study(
                spec,
                args.out,
                workers=args.workers,
                scheduler=args.scheduler,
                retry_failed=args.retry_failed,
                only=only,
                progress=not args.quiet,
            )
        except KeyboardInterrupt:
            kept = len(StudyStore(args.out).records()) if Path(args.out, "study.json").exists() else 0
            print(
                f"railsim study: interrupted; {kept} finished case(s) are stored in {args.out} "
                "(the same command resumes)",
                file=sys.stderr,
            )
            return EXIT_INTERRUPTED
        store = StudyStore(args.out)
        records = sorted(store.records().values(), key=lambda r: r["case"])
        out = render_report(args.out, store.meta, records)
        out.update({"computed": run.computed, "reused": run.reused, "wall_s": run.wall_s, "executor": run.executor})
    if args.json:
        print_json(out)
        return 0
    print(out["text"])
    if "computed" in out:
        print(f"{out['computed']} case(s) computed, {out['reused']} reused; files in {args.out}/")
    return 0


def _override_vehicle(
    spec, args, known: Collection[str] | Mapping[str, str], vehicle_spec: str | None, *, read_profiles: bool = False
) -> None:
    """Apply the command line's vehicle options to the study ``spec`` (see :data:`VEHICLE_NOTE`), each checked.

    ``known`` holds the vehicle's parameter names, or names to units (then
    every ``--param`` value is checked as a study file's are).  A contact
    name is parsed, and with ``read_profiles`` its profile files are read too
    (:func:`~railsim.studies.spec.check_contact`).
    """
    from railsim.cli.common import check_lengths, contact_option, parse_param_sources
    from railsim.contact.pair import parse_inclination
    from railsim.studies.spec import SPEED, check_contact, check_value

    contact = contact_option(args)
    if isinstance(contact, tuple):
        contact = "::".join(contact)  # the unambiguous pair separator (railsim.contact.names)
    if contact is not None:
        check_contact(contact, "--contact" if args.contact is not None else "--wheel/--rail", profiles=read_profiles)
        spec.contact = contact
    check_lengths(args, ("gauge_mm", "flange_back_mm"))
    track = {
        "inclination": parse_inclination(args.rail_inclination),
        "gauge": args.gauge_mm / 1e3,
        "flange_back_spacing": args.flange_back_mm / 1e3,
    }
    if track != {"inclination": 1.0 / 40.0, "gauge": 1.435, "flange_back_spacing": 1.360}:
        spec.track = track
    spec.vehicle_spec = vehicle_spec
    factors = {f.param for f in spec.factors}
    for name, (value, source) in parse_param_sources(args.param, args.params).items():
        if name not in known:
            raise UsageError(f"{source}: {unknown_parameter(name, known)}")
        if name == SPEED:
            how = (
                f"runs at the speed_kmh of its table in {spec.source}"
                if spec.response_spec.info.simulated
                else f"searches the speed itself (set its range in [study.options] of {spec.source})"
            )
            raise UsageError(
                f"{source}: the speed {SPEED} cannot be fixed in a study: its response ({spec.response}) {how}"
            )
        if name in factors:
            raise UsageError(f"{source}: {name} is a factor of the study {spec.source}; a factor's levels set it")
        if name in spec.parameters:
            raise UsageError(
                f"parameter {name} is given twice, by [parameters] of {spec.source} and by {source}: give it once"
            )
        unit = known.get(name, "") if isinstance(known, Mapping) else ""
        check_value(name, value, unit, "--param" if source.startswith("--param ") else f"{source}:")
        spec.parameters[name] = value
