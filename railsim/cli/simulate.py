"""``railsim simulate``: one run, its result file, figures, safety quotients and JSON.

The result file (``--out X.nc``): a complete run replaces ``X.nc``; a partial
one (interrupted, or stopped early: status not ``ok``) replaces it only when
it is missing or partial itself, and otherwise goes beside it, to
``X.partial.nc``, so that a complete result (or a file that is not a readable
result) is never replaced by a partial one; the last line on stderr says where
the partial result is.  A directory created for ``--plot`` is removed again
when writing the figures fails.
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path

from railsim.cli.common import (
    check_disturbance,
    check_speed,
    load_model,
    print_json,
)
from railsim.cli.output_paths import (
    check_output_dir,
    check_output_file,
    new_directory_removed_on_failure,
    partial_path,
)
from railsim.cli.track_options import track_curve, track_record
from railsim.cli.wind_options import resolve_aero, vehicle_in_wind
from railsim.errors import (
    EXIT_INTERRUPTED,
    EXIT_NUMERICAL,
    NumericalError,
    ResultFileError,
    UsageError,
)
from railsim.model.parameters import aero_phrase
from railsim.units import from_kmh


def result_target(out: str, partial: bool) -> tuple[Path, str]:
    """Where the result of a run goes, and what is said of the file kept instead of being replaced.

    Parameters
    ----------
    out : str
        The ``--out`` file.
    partial : bool
        The run stopped before its end (its status is not ``ok``).

    Returns
    -------
    (Path, str)
        ``out`` and ``""``; or, for a partial run when ``out`` holds anything
        but a partial railsim result (a complete one, or a file that is not a
        readable result), :func:`~railsim.cli.output_paths.partial_path` of it
        and ``"<out> (a complete result) is kept"``.
    """
    from railsim.running.result import ResultFileWarning, SimulationResult

    path = Path(out)
    if not partial or not path.exists():
        return path, ""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ResultFileWarning)
            if SimulationResult.load(path).partial:
                return path, ""  # an older partial result is replaced by the newer one
        what = "a complete result"
    except ResultFileError:
        what = "not a readable result"  # not ours to replace
    return partial_path(path), f"{path} ({what}) is kept"


def _partial_note(written: Path, kept: str) -> str:
    """The end of the summary line: where the partial result is, and the file kept."""
    return f"the partial result is in {written}" + (f"; {kept}" if kept else "")


def cmd_simulate(args) -> int:
    import numpy as np

    from railsim.assessment.safety import safety_quotients
    from railsim.model.output_channels import output_info
    from railsim.model.state_roles import lateral_displacements, leading_wheelset_lateral
    from railsim.plots.simulation import poincare_crossings, write_simulation_plots
    from railsim.running.simulate import METHODS, default_output_dt, poincare_section, simulate
    from railsim.stability.equilibrium import initial_state

    check_speed("--speed", args.speed)
    if args.method not in METHODS:
        raise UsageError(f"--method must be one of {', '.join(METHODS)}, got {args.method!r}")
    for flag in ("t_end", "dt", "output_dt", "rtol", "window"):
        value = getattr(args, flag)
        if value is not None and not (np.isfinite(value) and value > 0):
            raise UsageError(f"--{flag.replace('_', '-')} must be positive, got {value:g}")
    output_dt = default_output_dt(args.t_end, args.dt) if args.output_dt is None else max(args.output_dt, args.dt)
    output_dt = min(output_dt, args.t_end)  # at least the end of the run is a row (--output-dt 1e9)
    if (args.float32 or args.compress) and args.out is None:
        raise UsageError("--float32 and --compress describe the --out file: give --out FILE.nc")
    if args.out is not None:  # an empty --out or --plot is refused, not ignored
        check_output_file("--out", args.out, (".nc",))
    if args.plot is not None:
        check_output_dir("--plot", args.plot)
    check_disturbance(args.disturbance_mm)
    resolve_aero(args)
    calm = load_model(args).with_params(V=from_kmh(args.speed))
    model, x_eq, loads = vehicle_in_wind(args, calm, from_kmh(args.speed))
    args.aero = loads or args.aero
    record = track_record(args, from_kmh(args.speed), args.t_end)
    curve = track_curve(args)
    if record is not None or curve is not None:
        model = model.with_track(record, curve=curve)
    x0 = initial_state(model, disturbance=args.disturbance_mm * 1e-3, x_eq=x_eq)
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
    written, kept = result_target(args.out, res.partial) if args.out is not None else (None, "")
    if res.status == "interrupted":
        note = ""
        if written is not None and res.t.size > 1:
            res.save(written, **storage)
            note = "; " + _partial_note(written, kept)
        print(f"railsim simulate: interrupted at t = {res.t[-1]:.4g} s{note}", file=sys.stderr)
        return EXIT_INTERRUPTED
    if res.t.size < 2:
        raise NumericalError(f"the run stopped at its first step: {res.message}")
    window = args.window if args.window is not None else min(5.0, 0.5 * (res.t[-1] - res.t[0]))
    amplitudes = {n: 1e3 * res.amplitude(n, window) for n in lateral_displacements(model)}
    freq = res.dominant_frequency(lead, window) if res.t.size > 8 else float("nan")
    try:  # over the whole run unless a --window is asked for (the largest value and where it was)
        safety = safety_quotients(res, window=args.window)
    except ValueError as exc:  # a vehicle without wheel channels or without a car body on two bogies
        safety, safety_note = None, str(exc)
    if written is not None:
        res.save(written, **storage)
    plots = []
    if args.plot is not None:
        with new_directory_removed_on_failure(args.plot):
            plots = write_simulation_plots(res, model, aero=args.aero, window=window, directory=args.plot)
    summary = {
        "status": res.status,
        "message": res.message,
        "speed_kmh": args.speed,
        "aero": args.aero,
        "method": args.method,
        "contact": model.contact_description,
        "track": model.track.description,
        "simulated_s": float(res.t[-1] - res.t[0]),
        "wall_s": res.wall_s,
        "window_s": window,
        "amplitudes_mm": amplitudes,
        "dominant_frequency_hz": freq,
        "poincare_points": int(res.event_t.size) if res.event_t.size else int(poincare_crossings(res, lead)[0].size),
        "output_dt_s": output_dt,
        "safety": safety.as_dict() if safety else None,
        "out": None if written is None else str(written),
        "plots": plots,
    }
    if args.outputs:
        summary["max_outputs"] = res.max_outputs()
    if args.json:
        print_json(summary)
    else:
        on = "" if model.track.is_ideal else f", track {summary['track']}"
        loads = args.aero if args.aero.startswith("wind") else aero_phrase(args.aero)
        head = f"{args.speed:g} km/h, {loads}, {summary['contact']}{on}"
        print(f"{head}: {res.status} ({res.message})")
        print(
            f"nominal amplitudes [mm] over the last {window:g} s: "
            + ", ".join(f"{n} {a:.3f}" for n, a in amplitudes.items())
        )
        print(
            f"dominant frequency of {lead}: {freq:.3f} Hz; {summary['simulated_s']:g} s simulated in {res.wall_s:.2f} s"
        )
        if safety:
            span = "the whole run" if args.window is None else f"the last {window:g} s"
            print(f"running safety over {span} (2 m sliding mean):")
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
            print(f"largest wheel-rail forces over the run: {', '.join(forces)}; all channels in {written or '--out'}")
    if res.status != "ok":
        note = f" ({_partial_note(written, kept)})" if written is not None else ""
        print(f"railsim simulate: error: stopped early ({res.status}): {res.message}{note}", file=sys.stderr)
        return EXIT_NUMERICAL
    return 0
