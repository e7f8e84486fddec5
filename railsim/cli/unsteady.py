"""The command line of the unsteady-load analyses: ``critical-speed``/``bifurcation --aero unsteady`` and ``lyapunov``.

In: parsed arguments (see :func:`railsim.cli.main._parser`) and the vehicle built from them.
Out: text on stdout, or one strict JSON object with ``--json``; plots with ``--plot``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from railsim.cli.common import AERO_HELP, check_disturbance, check_speed, load_model, print_json
from railsim.cli.output_paths import PLOT_SUFFIXES, check_output_file
from railsim.errors import UsageError
from railsim.limits import check_steps
from railsim.model.parameters import aero_phrase
from railsim.model.state_roles import lateral_displacements
from railsim.stability.critical_report import _mm, cycle_json
from railsim.units import from_kmh, kmh, kmh_or_none


def _response_json(cls, names) -> dict | None:
    """A classification of :func:`railsim.stability.unsteady.response_at` whose columns are the lateral DOFs
    ``names``."""
    if cls is None:
        return None
    return {
        "verdict": cls.verdict,
        "ratio": cls.ratio,
        "self_excited_mm": {n: 1e3 * float(a) for n, a in zip(names, cls.self_excited, strict=True)},
        "strobe_spread_mm": {n: 1e3 * float(a) for n, a in zip(names, cls.strobe_spread, strict=True)},
        "self_frequency_hz": cls.self_frequency,
        "periods": cls.periods,
    }


def critical_speed(args, model) -> int:
    """``railsim critical-speed --aero unsteady``: the unsteady critical speed beside the steady one (Sect. 3.4)."""
    from railsim.stability.unsteady import unsteady_critical_speed

    if args.method != "path":
        raise UsageError(
            f"--method {args.method}: under unsteady loads the response is not an autonomous cycle, "
            "so only path following (--method path) applies"
        )
    res = unsteady_critical_speed(
        model,
        start=from_kmh(args.start_kmh),
        lowest=from_kmh(args.min_kmh),
        step=from_kmh(args.step_kmh),
        progress=not args.quiet,
    )
    branch = sorted(res.path.branch, key=lambda s: s.speed) if res.path else []
    lateral = lateral_displacements(model)
    out = {
        "unsteady_critical_speed_kmh": kmh_or_none(res.speed),
        "steady_critical_speed_kmh": kmh_or_none(res.steady_speed),
        "bracket_kmh": [kmh_or_none(v) for v in res.bracket] if res.bracket else None,
        "state_above": None if res.state_above is None else [float(v) for v in res.state_above],
        "nonlinear_critical_speed_kmh": kmh_or_none(res.speed),
        "linear_critical_speed_kmh": None,
        "method": "path",
        "contact": model.contact_description,
        "aero": "unsteady",
        "f_a_hz": float(model.params["f_a"]),
        "Cu_ratio": float(model.params["Cu_ratio"]),
        "frequency_hz": res.frequency,
        "amplitudes_mm": _mm(res.amplitudes),
        "below": _response_json(res.below, lateral),
        "above": _response_json(res.above, lateral),
        "branch": [cycle_json(s) for s in branch],
        "start_kmh": kmh(res.start_speed),
        "state_names": model.state_names,
        "notes": [
            *res.notes,
            "amplitudes are those of the self-excited component (the residual of the synchronous average); "
            "the linear critical speed is not defined for the periodically forced vehicle (see --aero steady)",
        ],
        "wall_s": res.wall_s,
        "plot": args.plot,
    }
    if args.plot is not None:
        from railsim.plots.figures import branch_curves, plot_bifurcation

        marks = [(res.speed, f"unsteady {kmh(res.speed):.1f}")] if res.speed else []
        if res.steady_speed:
            marks.append((res.steady_speed, f"steady {kmh(res.steady_speed):.1f}"))
        plot_bifurcation(
            branch_curves(res.path, None, "self-excited component"),
            args.plot,
            states=model,
            marks=marks,
            title=f"{out['contact']}, unsteady loads (f_a = {out['f_a_hz']:g} Hz): self-excited amplitudes",
            speed_range=(from_kmh(args.min_kmh), from_kmh(args.start_kmh)),
        )
    if args.json:
        print_json(out)
        return 0
    print(f"{out['contact']}, unsteady aerodynamic loads (f_a = {out['f_a_hz']:g} Hz, C_u/C_s = {out['Cu_ratio']:g})")
    u, s = out["unsteady_critical_speed_kmh"], out["steady_critical_speed_kmh"]
    print(f"unsteady critical speed: {f'{u:.1f} km/h' if u else 'not found'}", end="")
    if res.bracket:
        lo, hi = out["bracket_kmh"]
        print(f" (forced-periodic at {lo:.2f}, quasi-periodic at {hi:.2f} km/h)")
    else:
        print()
    print(f"steady-load nonlinear critical speed: {f'{s:.1f} km/h' if s else 'not computed or not found'}")
    if u:
        amps = ", ".join(f"{k} {v:.3f}" for k, v in out["amplitudes_mm"].items())
        print(f"just above: self-excited f_u = {out['frequency_hz']:.2f} Hz, amplitudes [mm] {amps}")
    for n in out["notes"]:
        print(f"note: {n}")
    return 0


def bifurcation(args, model, speeds) -> int:
    """``railsim bifurcation --aero unsteady``: self-excited amplitudes and stroboscopic samples against speed."""
    from railsim.stability.unsteady import unsteady_bifurcation

    diag = unsteady_bifurcation(model, speeds, progress=not args.quiet)
    out = {
        "contact": model.contact_description,
        "aero": "unsteady",
        "f_a_hz": float(model.params["f_a"]),
        "branch": diag.branch,
        "points": [
            {
                "speed_kmh": kmh(p.speed),
                "verdict": p.response.verdict,
                "self_excited_mm": _mm(p.amplitudes),
                "amplitude_mm": {n: 1e3 * float(a) for n, a in zip(p.names, p.response.total, strict=True)},
                "frequency_hz": p.response.self_frequency,
                "strobe_mm": {n: [1e3 * float(v) for v in p.strobe[:, j]] for j, n in enumerate(p.names)},
            }
            for p in diag.points
        ],
        "notes": diag.notes,
        "plot": args.plot,
    }
    if args.plot and diag.points:
        from railsim.plots.figures import plot_bifurcation, plot_stroboscopic_speeds

        pts = sorted(diag.points, key=lambda p: p.speed)
        curve = {
            "label": "self-excited component",
            "kind": "simulation",
            "speed": [p.speed for p in pts],
            "amplitudes": {n: [p.amplitudes[n] for p in pts] for n in lateral_displacements(model)},
            "stable": [True] * len(pts),
        }
        title = f"{out['contact']}, unsteady loads (f_a = {out['f_a_hz']:g} Hz)"
        plot_bifurcation([curve], args.plot, states=model, title=f"{title}: self-excited amplitudes (Fig. 24)")
        strobe_path = Path(args.plot).with_name(Path(args.plot).stem + "_strobe.png")
        plot_stroboscopic_speeds(
            [p.speed for p in pts], [p.strobe for p in pts], strobe_path, states=model, title=title
        )
        out["plot_strobe"] = str(strobe_path)
    if args.json:
        print_json(out)
        return 0
    print(f"{out['contact']}, unsteady aerodynamic loads (f_a = {out['f_a_hz']:g} Hz), from the {diag.branch}")
    for p in out["points"]:
        print(
            f"  {p['speed_kmh']:7.1f} km/h  {p['verdict']:15s} self-excited y_w1 {p['self_excited_mm']['y_w1']:.3f} mm"
        )
    for n in diag.notes:
        print(f"note: {n}")
    return 0


def add_lyapunov_parser(sub, vehicle_options, epilog: str | None = None) -> None:
    """The ``lyapunov`` subcommand's options; ``vehicle_options`` is :func:`railsim.cli.main.add_vehicle_options`."""
    ly = sub.add_parser("lyapunov", help="Lyapunov exponents (Benettin on the variational equations)", epilog=epilog)
    vehicle_options(ly)
    ly.add_argument("--speed", type=float, required=True, metavar="KMH", help="speed [km/h]")
    ly.add_argument("--aero", help=AERO_HELP.format("unsteady"))
    ly.add_argument("--k", default="3", help="number of exponents, or 'full' for the whole spectrum")
    ly.add_argument("--t-end", type=float, default=40.0, metavar="S", help="end time of the run [s]")
    ly.add_argument("--t-transient", type=float, default=10.0, metavar="S", help="transient not averaged [s]")
    ly.add_argument(
        "--dt",
        type=float,
        default=5e-5,
        metavar="S",
        help="RK4 step [s]; 5e-5 by default: at 1e-4 s, whole steps per 1 s forcing period, the RK4 map "
        "phase-locks the hunting on the 10 µm contact table (top exponent -0.08 instead of 0)",
    )
    ly.add_argument("--disturbance-mm", type=float, default=3.0, help="initial lateral offset of wheelset 1")
    ly.add_argument(
        "--forcing-phase", action="store_true", help="count the phase of the unsteady loads as a state (one more 0)"
    )
    ly.add_argument("--series", metavar="DOF", help="also estimate from the time series of DOF (delay embedding)")
    ly.add_argument("--series-dim", type=int, default=4, help="embedding dimension of --series")
    ly.add_argument("--plot", metavar="FILE", help="convergence of the exponents (and of the series estimate)")
    ly.add_argument("--quiet", action="store_true", help="no progress on stderr")


def cmd_lyapunov(args) -> int:
    """``railsim lyapunov``: the largest Lyapunov exponents of the vehicle at one speed."""
    from railsim.analysis.lyapunov import lyapunov_spectrum
    from railsim.stability.equilibrium import initial_state

    check_speed("--speed", args.speed)

    for flag in ("t_end", "dt"):
        value = getattr(args, flag)
        if not (np.isfinite(value) and value > 0):
            raise UsageError(f"--{flag.replace('_', '-')} must be positive, got {value:g}")
    if not 0 <= args.t_transient < args.t_end:
        raise UsageError(f"--t-transient must be in [0, --t-end), got {args.t_transient:g}")
    check_steps(args.t_end / args.dt, "shorten --t-end or lengthen --dt")
    check_disturbance(args.disturbance_mm)
    if not 1 <= args.series_dim <= 20:
        raise UsageError(f"--series-dim must lie in [1, 20], got {args.series_dim}")
    if args.plot is not None:
        check_output_file("--plot", args.plot, PLOT_SUFFIXES)
    if args.k == "full":
        k = None
    else:
        try:
            k = int(args.k)
        except ValueError:
            raise UsageError(f"--k must be a whole number or 'full', got {args.k!r}") from None
    model = load_model(args).with_params(V=from_kmh(args.speed))
    if args.series is not None and args.series not in model.state_names:
        raise UsageError(f"--series {args.series!r}: not a state (see `railsim info`)")
    forcing = args.forcing_phase and bool(model.params["k_unsteady"])
    x0 = initial_state(model, disturbance=args.disturbance_mm * 1e-3)
    res = lyapunov_spectrum(
        model,
        x0,
        t_end=args.t_end,
        dt=args.dt,
        k=k,
        t_transient=args.t_transient,
        forcing_phase=forcing,
        progress=not args.quiet,
    )
    averaged = args.t_end - args.t_transient
    out = {
        "exponents": [float(v) for v in res.exponents],
        "history": {"t_s": [float(v) for v in res.history_t], "exponents": res.history.tolist()},
        "speed_kmh": args.speed,
        "aero": args.aero,
        "contact": model.contact_description,
        "k": int(res.exponents.size),
        "dt_s": res.dt,
        "t_end_s": res.t_end,
        "t_transient_s": res.t_transient,
        "renormalise_s": res.renormalise,
        "sum": res.sum,
        "kaplan_yorke_dimension": res.kaplan_yorke_dimension,
        "neutral": res.neutral,
        "forcing_phase": res.forcing_phase,
        "wall_s": res.wall_s,
        "simulated_per_wall_s": averaged / res.wall_s if res.wall_s > 0 else None,
        "notes": [
            f"the {len(res.neutral)} neutral states ({', '.join(res.neutral)}) add one exponent 0 each (not listed)",
            "the forcing phase is counted as a state (one exponent 0)"
            if res.forcing_phase
            else "the phase of time-dependent loads is not a state (no exponent for it)",
        ],
        "plot": args.plot,
    }
    series = None
    if args.series is not None:
        series = _series_estimate(model, x0, args)
        out["series"] = series
    if args.plot is not None:
        from railsim.plots.figures import plot_lyapunov_convergence

        plot_lyapunov_convergence(
            res.history_t,
            res.history,
            args.plot,
            title=f"Benettin, {args.speed:g} km/h, {args.aero} loads: running estimates",
        )
        if series is not None:
            p = Path(args.plot).with_name(Path(args.plot).stem + "_series.png")
            plot_lyapunov_convergence(
                series["lengths_s"],
                series["convergence"],
                p,
                title=f"time series of {args.series} (dim {series['dim']}), {args.speed:g} km/h (Fig. 15)",
                reference=out["exponents"][: len(series["exponents"])],
            )
            out["plot_series"] = str(p)
    if args.json:
        print_json(out)
        return 0
    print(f"{out['contact']}, {aero_phrase(args.aero)}, {args.speed:g} km/h")
    print(
        f"Lyapunov exponents [1/s] (Benettin, RK4 dt {res.dt:g} s, averaged {averaged:g} s after "
        f"{res.t_transient:g} s): " + ", ".join(f"{v:.4f}" for v in res.exponents)
    )
    if series is not None:
        print(
            f"from the time series of {args.series} (dim {series['dim']}): "
            + ", ".join(f"{v:.4f}" for v in series["exponents"])
        )
    for n in out["notes"]:
        print(f"note: {n}")
    return 0


def _series_estimate(model, x0, args) -> dict:
    """The time-series estimate of ``--series`` on the same run, with its convergence against length."""
    from railsim.analysis.timeseries_lyapunov import convergence, lyapunov_from_series
    from railsim.running.simulate import simulate

    # the analysis' starts (kicks of several mm) unload a wheel for an instant: not a stop here
    r = simulate(model, t_end=args.t_end, dt=args.dt, x0=x0, output_dt=1e-3, stop_at_wheel_lift=False)
    if not r.ok:
        raise UsageError(f"the run for --series stopped: {r.message}")
    keep = r.t >= args.t_transient
    t, y = r.t[keep], r.dof(args.series)[keep]
    est = lyapunov_from_series(t, y, dim=args.series_dim)
    span = t[-1] - t[0]
    lengths = [span / 8, span / 4, span / 2, span]
    used, conv = convergence(t, y, lengths, dim=args.series_dim, lag=est.lag)
    return {
        "dof": args.series,
        "dim": est.dim,
        "lag_samples": est.lag,
        "exponents": [float(v) for v in est.exponents],
        "lengths_s": [float(v) for v in used],
        "convergence": np.asarray(conv).tolist(),
    }
