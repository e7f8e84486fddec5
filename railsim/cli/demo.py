"""The paper's 550 km/h case under steady and unsteady aerodynamic loads (``make demo``).

For each load case: the static equilibrium under the (mean) aerodynamic
loads, the first wheelset displaced 3 mm from it, RK4 at dt = 1e-4 s (the
paper's method).  Prints the nominal amplitudes (half the peak-to-peak over
the final 5 s) of every wheelset, frame and the car body beside the paper's
(Sect. 3.1–3.2) and the dominant frequencies, and writes time histories and
phase trajectories, spectra, stroboscopic samples, the NetCDF results (with
the output channels) and a JSON summary into ``out/demo/``, and the running
safety of both cases: Y/Q, the track-shifting force sum Y and the wheel
unloading against their limits, and the bump stops' engagement
(:mod:`railsim.assessment.safety`).

Then the nonlinear critical speed under steady loads (Sect. 3.1, Fig. 8) by
path following, beside the paper's 524 km/h: for the default pair and for
the low-conicity flanged cone ``flanged-cone:0.03`` (the stand-in whose
critical speed comes closest), with the branch diagram of each.

Then the unsteady-load analyses of Sect. 3.2–3.4, each beside the paper's
value: the unsteady critical speed against the steady one, the self-excited
frequency f_u against f_s, the largest combination peaks of the spectrum of
y_w1, the vibration forms compared (amplitude change and phase difference),
and the three largest Lyapunov exponents at the demo's speed (Benettin with
the forcing phase counted, as a time-series reconstruction sees it, and the
time-series estimate).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import railsim
from railsim.jsonout import dumps
from railsim.model.parameters import MAX_SPEED, aero_phrase
from railsim.model.state_roles import lateral_displacements
from railsim.plots.figures import plot_sections, plot_spectra, plot_time_histories, state_units
from railsim.stability.equilibrium import initial_state
from railsim.units import from_kmh, kmh

#: The paper's nonlinear critical speed under steady aerodynamic loads [km/h] (Sect. 3.1).
PAPER_CRITICAL_KMH = 524.0
#: The contacts whose nonlinear critical speed the demo computes.
CRITICAL_CONTACTS = ("S1002/60E1", "flanged-cone:0.03")

#: Nominal amplitudes of the paper at 550 km/h [mm] (Sect. 3.1 and 3.2) and frequencies [Hz].
PAPER = {
    "steady": {"amplitudes_mm": [8.38, 8.15, 3.80, 4.56, 8.63, 4.70, 2.32], "frequency_hz": 2.33},
    "unsteady": {"amplitudes_mm": [8.61, 8.45, 4.95, 6.33, 8.96, 6.27, 3.31], "frequency_hz": 2.29},
}


def run_case(aero: str, speed_kmh: float, t_end: float, dt: float, window: float):
    """Equilibrium, disturbance, RK4; returns (summary, result, model)."""
    from railsim.assessment.safety import safety_quotients

    model = railsim.load_vehicle(aero=aero, V=from_kmh(speed_kmh))
    x0 = initial_state(model, disturbance=3e-3)
    res = railsim.simulate(model, t_end=t_end, dt=dt, x0=x0, output_dt=1e-3)
    safety = safety_quotients(res, window=window)
    summary = {
        "aero": aero,
        "status": res.status,
        "message": res.message,
        "simulated_s": float(res.t[-1]),
        "wall_s": res.wall_s,
        "amplitudes_mm": {n: 1e3 * res.amplitude(n, window) for n in lateral_displacements(model)},
        "dominant_frequency_hz": res.dominant_frequency("y_w1", window),
        "contact": model.contact_description,
        "equilibrium_y_c_mm": 1e3 * x0[model.state_index("y_c")],
        "safety": safety.as_dict(),
        "safety_lines": safety.lines(),
        "max_outputs": res.max_outputs(window),
    }
    return summary, res, model


def main(argv: list[str] | None = None) -> int:
    """Run both load cases, print the comparison table, write plots and results."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--speed", type=float, default=550.0, help="speed [km/h]")
    p.add_argument("--t-end", type=float, default=30.0, help="simulated time [s]")
    p.add_argument("--dt", type=float, default=1e-4, help="RK4 step [s]")
    p.add_argument("--out", default="out/demo", help="output directory")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    window = min(5.0, args.t_end / 2)
    summary = {"speed_kmh": args.speed, "t_end_s": args.t_end, "dt_s": args.dt, "window_s": window, "cases": {}}
    results = {}
    for aero in ("steady", "unsteady"):
        print(f"railsim demo: {aero_phrase(aero)}, {args.speed:g} km/h ...", file=sys.stderr)
        case, res, model = run_case(aero, args.speed, args.t_end, args.dt, window)
        plot_time_histories(res, out / f"time_histories_{aero}.png", window=window)
        res.save(out / f"result_{aero}.nc", outputs=True, precision="float32")
        results[aero] = res
        summary["cases"][aero] = case
    plot_spectra(results, out / "spectrum_y_w1.png", window=window)
    unsteady = results["unsteady"]
    _, xs = unsteady.stroboscopic(1.0 / model.params["f_a"], t_start=args.t_end / 2)
    pairs = [
        ("y_w1", "y_w2"),
        ("y_w2", "y_w3"),
        ("y_w3", "y_w4"),
        ("y_w4", "y_f1"),
        ("phi_f2", "psi_f2"),
        ("phi_c", "psi_c"),
    ]
    plot_sections(
        xs,
        unsteady.state_names,
        pairs,
        out / "stroboscopic_unsteady.png",
        f"stroboscopic samples every 1/f_a, unsteady loads, {args.speed:g} km/h",
        state_units(unsteady),
    )
    summary["critical_speed"] = [critical_case(c, out) for c in CRITICAL_CONTACTS]
    summary["unsteady"] = unsteady_case(results, args.speed, window, out)
    print(f"railsim demo: on perfect and on irregular track, {args.speed:g} km/h ...", file=sys.stderr)
    summary["track"] = track_case(args.speed, args.dt, out)
    summary["crosswind"] = crosswind_case()
    (out / "summary.json").write_text(dumps(summary, indent=2))

    s, u = summary["cases"]["steady"], summary["cases"]["unsteady"]
    print(
        f"Profile pair: {s['contact']} (stands in for the paper's LMA/CHN60, which are not public; "
        "give profile files with load_vehicle(contact='WHEEL_FILE/RAIL_FILE'))"
    )
    print(f"Equilibrium lateral offset of the car body under the mean crosswind: {s['equilibrium_y_c_mm']:.2f} mm")
    print(f"Nominal amplitudes at {args.speed:g} km/h [mm], last {window:g} s of {args.t_end:g} s:")
    print(f"{'DOF':<6} {'steady':>9} {'paper':>7} {'unsteady':>9} {'paper':>7}")
    for k, n in enumerate(s["amplitudes_mm"]):  # the lateral DOFs, in the order of the paper's lists
        print(
            f"{n:<6} {s['amplitudes_mm'][n]:>9.3f} {PAPER['steady']['amplitudes_mm'][k]:>7.2f} "
            f"{u['amplitudes_mm'][n]:>9.3f} {PAPER['unsteady']['amplitudes_mm'][k]:>7.2f}"
        )
    print(
        f"{'f [Hz]':<6} {s['dominant_frequency_hz']:>9.2f} {PAPER['steady']['frequency_hz']:>7.2f} "
        f"{u['dominant_frequency_hz']:>9.2f} {PAPER['unsteady']['frequency_hz']:>7.2f}"
    )
    print(
        f"status: {s['status']} / {u['status']}; wall time {s['wall_s']:.2f} s + {u['wall_s']:.2f} s "
        f"for {2 * args.t_end:g} s simulated"
    )
    print(
        f"Running safety at {args.speed:g} km/h over the last {window:g} s (2 m sliding mean; limits: Y/Q 0.8 "
        "EN 14363, sum Y 10 + P/3 kN Prud'homme, dQ/Q0 0.9 EN 14067-6):"
    )
    for aero in ("steady", "unsteady"):
        for line in summary["cases"][aero]["safety_lines"]:
            print(f"  {aero:<8} {line}")
    print(
        f"Nonlinear critical speed under steady loads (ensemble path following, as `railsim critical-speed`), "
        f"paper {PAPER_CRITICAL_KMH:g} km/h:"
    )
    for c in summary["critical_speed"]:
        nl, lin = c["nonlinear_critical_speed_kmh"], c["linear_critical_speed_kmh"]
        nl_text = f"{nl:7.1f} km/h" if nl else "   none found"
        lin_text = f"{lin:.1f} km/h" if lin else f"none up to {kmh(MAX_SPEED):.0f} km/h"
        spread = f", spread {c['spread_kmh'][0]:.1f}-{c['spread_kmh'][1]:.1f}" if c["spread_kmh"] else ""
        print(
            f"  {c['contact']:<26} {nl_text}{spread} (paper {PAPER_CRITICAL_KMH:g}); linear {lin_text}; "
            f"{c['bifurcation_type'] or '-'}; {c['attractor'] or 'no hunting'} ({c['branch_name'] or '-'}); "
            f"{c['wall_s']:.0f} s"
        )
    print_unsteady(summary["unsteady"], args.speed)
    print_track(summary["track"], args.speed)
    print_crosswind(summary["crosswind"])
    print(f"plots, results and summary in {out}/")
    return 0


#: The irregular track of the demo: spectrum, seed, simulated time [s].
TRACK_SPECTRUM, TRACK_SEED, TRACK_SECONDS = "german-low", 1, 20.0


def track_case(speed_kmh: float, dt: float, out: Path) -> dict:
    """The vehicle under steady crosswind on perfect track and on a German low-interference track.

    Running safety over the whole run (with wheel lift), EN 14363 stability on
    irregular track with f0 the hunting frequency of the perfect-track run, and
    ride comfort at the floor over each bogie and at the centre.
    """
    from railsim.assessment.comfort import ride_comfort
    from railsim.assessment.safety import safety_quotients
    from railsim.assessment.track_stability import track_stability
    from railsim.plots.track import plot_track
    from railsim.track import spectrum_by_name, synthetic_track

    model = railsim.load_vehicle(aero="steady", V=from_kmh(speed_kmh))
    record = synthetic_track(TRACK_SPECTRUM, from_kmh(speed_kmh) * TRACK_SECONDS + 100.0, seed=TRACK_SEED)
    plot_track(record, out / "track.png", spectrum=spectrum_by_name(TRACK_SPECTRUM))
    cases, f0 = {}, None
    for label, vehicle in (("perfect", model), (TRACK_SPECTRUM, model.with_track(record))):
        res = railsim.simulate(vehicle, t_end=TRACK_SECONDS, dt=dt, x0=initial_state(vehicle), output_dt=1e-3)
        safety = safety_quotients(res)
        stability = track_stability(res, f0=f0)
        f0 = stability.f0 if f0 is None else f0
        comfort = ride_comfort(res)
        cases[label] = {
            "status": res.status,
            "message": res.message,
            "track": vehicle.track.description,
            "safety": safety.as_dict(),
            "stability": stability.as_dict(),
            "comfort": comfort.as_dict(),
            "row": {
                "distance run [m]": from_kmh(speed_kmh) * float(res.t[-1] - res.t[0]),
                "Y/Q": safety.criteria["Y/Q"].value,
                "sum Y [kN]": 1e-3 * safety.criteria["sumY"].value,
                "dQ/Q0": safety.criteria["dQ/Q0"].value,
                "wheel lift": len(safety.wheel_lift),
                "EN 14363 sum Y rms / limit": max(r.ratio for r in stability.sum_y.values()),
                "EN 14363 frame acc. rms / limit": max(r.ratio for r in stability.frame.values()),
                "N_MV (largest point)": max(p.mean.value for p in comfort.points.values()),
            },
        }
    return {"seconds": TRACK_SECONDS, "f0_hz": f0, "cases": cases}


def print_track(t: dict, speed_kmh: float) -> None:
    """The perfect-track and irregular-track assessments side by side."""
    labels = list(t["cases"])
    print(
        f"\nOn track, {speed_kmh:g} km/h, steady crosswind, {t['seconds']:g} s "
        f"({t['cases'][labels[1]]['track']}); EN 14363 band {t['f0_hz']:.2f} +- 2 Hz (the hunting frequency):"
    )
    print(f"  {'':34} " + " ".join(f"{label:>12}" for label in labels))
    for key in t["cases"][labels[0]]["row"]:
        values = [t["cases"][label]["row"][key] for label in labels]
        form = "12.0f" if key.startswith("distance") else "12.3g"
        print(f"  {key:34} " + " ".join(f"{v:{form}}" if isinstance(v, float) else f"{v:12d}" for v in values))
    for label in labels:
        case = t["cases"][label]
        if case["status"] != "ok":
            print(f"  {label}: the run stopped early ({case['status']}): {case['message']}")
    print("  (limits: Y/Q 0.8, sum Y 54.1 kN, dQ/Q0 0.9, EN 14363 ratios 1; N_MV < 1 very comfortable,")
    print("   1-2 comfortable, 2-4 medium; 20 s is shorter than EN 12299's 5 min and EN 14363's test zones)")


#: The vehicle speeds of the demo's characteristic wind speeds [km/h].
CROSSWIND_SPEEDS_KMH = (350.0, 550.0)
#: The demo's curve for a characteristic wind curve: R [m] (to the left: the wind blows outwards) and cant [m].
CROSSWIND_CURVE = (-9000.0, 0.15)


def crosswind_case() -> dict:
    """The characteristic wind speed (EN 14067-6 wheel unloading, quasi-static) at 350 and 550 km/h with the
    paper's constant coefficients on straight track and in :data:`CROSSWIND_CURVE`, as ``railsim wind cwc
    [--curve R=9000,cant=150mm]`` computes it."""
    from railsim.assessment.crosswind import characteristic_wind_curve

    print("railsim demo: characteristic wind speeds ...", file=sys.stderr)
    model = railsim.load_vehicle(aero="steady")
    speeds = [from_kmh(v) for v in CROSSWIND_SPEEDS_KMH]
    straight = characteristic_wind_curve(model, speeds)
    curve = characteristic_wind_curve(model.in_steady_curve(*CROSSWIND_CURVE), speeds)
    return {
        **straight.as_dict(),
        "lines": straight.lines(),
        "curve": {
            "radius_m": CROSSWIND_CURVE[0],
            "cant_mm": 1e3 * CROSSWIND_CURVE[1],
            **curve.as_dict(),
            "lines": curve.lines(),
        },
    }


def print_crosswind(c: dict) -> None:
    """The demo's characteristic wind speeds, with what they mean."""
    print("\nCharacteristic wind speed (dQ/Q0 = 0.9 over a bogie's windward wheels, quasi-static), straight track:")
    for line in c["lines"]:
        print(f"  {line}")
    curve = c["curve"]
    print(
        f"In a curve of R = {abs(curve['radius_m']):.0f} m, cant {curve['cant_mm']:.0f} mm, the wind blowing outwards "
        "(railsim wind cwc --curve R=9000,cant=150mm):"
    )
    for line in curve["lines"]:
        print(f"  {line}")
    print("  (with coefficients against the yaw angle and a gust: railsim wind cwc --coefficients F --gust ramp)")


def critical_case(contact: str, out: Path) -> dict:
    """The nonlinear critical speed under steady loads as ``railsim critical-speed --contact CONTACT`` computes
    it (the same function, the same defaults), with its text lines and the branch diagram."""
    from railsim.plots.figures import branch_curves, plot_bifurcation
    from railsim.stability.critical import nonlinear_critical_speed
    from railsim.stability.critical_report import critical_speed_json, critical_speed_lines

    print(f"railsim demo: nonlinear critical speed, {contact}, steady loads ...", file=sys.stderr)
    t0 = time.perf_counter()
    model = railsim.load_vehicle(aero="steady", contact=contact)
    res = nonlinear_critical_speed(model)
    crit = res.critical
    name = contact.replace("/", "_").replace(":", "_")
    if crit is not None:
        marks = [(res.speed, f"{kmh(res.speed):.1f} km/h"), (from_kmh(PAPER_CRITICAL_KMH), "paper 524")]
        if res.linear_speed:
            marks.append((res.linear_speed, f"linear {kmh(res.linear_speed):.1f}"))
        plot_bifurcation(
            branch_curves(crit[1], None, crit[0].name),
            out / f"bifurcation_{name}.png",
            states=model,
            marks=marks,
            title=f"{model.contact_description}, steady loads: ensemble path following",
        )
    summary = critical_speed_json(res, model, aero="steady", step=from_kmh(25))
    summary.pop("state_names")
    summary["lines"] = critical_speed_lines(summary, res)
    summary["branch_name"] = crit[0].name if crit else None
    summary["wall_s"] = time.perf_counter() - t0
    return summary


#: The paper's figures under unsteady loads (Sect. 3.2–3.4).
PAPER_UNSTEADY = {
    "unsteady_critical_kmh": (538.0, 539.0),
    "f_s_hz": 2.33,
    "f_u_hz": 2.29,
    "combinations": "f_u - 2f_a, f_u - f_a, 2f_u - f_a, f_u + f_a, f_u + 2f_a, 2f_u + f_a",
    "amplitude_change_pct": 159.0,
    "phase_difference_deg": 173.0,
    "lyapunov": "lambda_1, lambda_2 -> 0, lambda_3 < 0 (time series, Fig. 15)",
}


def unsteady_case(results: dict, speed_kmh: float, window: float, out: Path) -> dict:
    """Sect. 3.2–3.4 at the demo's speed and the unsteady critical speed; writes the figures."""
    from railsim.analysis import combination_peaks, format_comparison, lyapunov_spectrum, steady_unsteady_forms
    from railsim.analysis.timeseries_lyapunov import lyapunov_from_series
    from railsim.plots.figures import (
        plot_body_sections,
        plot_combination_spectrum,
        plot_normalised_forms,
        plot_vibration_forms,
    )
    from railsim.stability.unsteady import unsteady_critical_speed

    steady, unsteady = results["steady"], results["unsteady"]
    f_a = float(unsteady.params["f_a"])
    sel = unsteady.window(window)
    t, y = unsteady.t[sel], unsteady.dof("y_w1")[sel]
    peaks = combination_peaks(t, y, f_a)
    ref = steady.window(window)
    plot_combination_spectrum(
        t,
        y,
        peaks,
        out / "combination_spectrum_y_w1.png",
        title=f"y_w1 at {speed_kmh:g} km/h: unsteady (blue) and steady (grey) loads (Figs. 11, 23)",
        reference=(steady.t[ref], steady.dof("y_w1")[ref], "steady loads"),
        si_unit=state_units(unsteady).get("y_w1"),
        name="y_w1",
    )
    forms = steady_unsteady_forms(steady, unsteady, window=window)
    plot_vibration_forms(forms.forms, out / "vibration_forms.png", title="Vibration forms (Figs. 17, 19)")
    plot_normalised_forms(forms.forms, out / "vibration_forms_normalised.png", title="Figs. 18, 20")
    plot_body_sections(unsteady, 1.0 / f_a, out / "stroboscopic_bodies.png", title="(y, dy/dt) every 1/f_a")
    (out / "vibration_forms.txt").write_text(
        f"f_s = {forms.f_s:.4f} Hz (steady) against f_u = {forms.f_u:.4f} Hz (unsteady), Figs. 17-18\n"
        + format_comparison(forms.self_vs_steady)
        + f"\n\nf_u = {forms.f_u:.4f} Hz against f_a = {forms.f_a:g} Hz (unsteady), Figs. 19-20\n"
        + format_comparison(forms.forced_vs_self)
        + "\n"
    )
    print("railsim demo: Lyapunov exponents (Benettin) ...", file=sys.stderr)
    model = railsim.load_vehicle(aero="unsteady", V=from_kmh(speed_kmh))
    x0 = initial_state(model, disturbance=3e-3)
    # dt 5e-5 s: at 1e-4 s (whole steps per forcing period) the RK4 map phase-locks the hunting (see README)
    lyap = lyapunov_spectrum(model, x0, t_end=30.0, dt=5e-5, k=3, t_transient=10.0, forcing_phase=True)
    series = lyapunov_from_series(t, y, dim=4)
    print("railsim demo: unsteady critical speed ...", file=sys.stderr)
    crit = unsteady_critical_speed(model)
    strongest = forms.self_vs_steady.extreme("change_pct")
    turned = forms.forced_vs_self.extreme("phase_difference_deg")
    return {
        "paper": PAPER_UNSTEADY,
        "unsteady_critical_speed_kmh": None if crit.speed is None else kmh(crit.speed),
        "steady_critical_speed_kmh": None if crit.steady_speed is None else kmh(crit.steady_speed),
        "bracket_kmh": None if crit.bracket is None else [kmh(v) for v in crit.bracket],
        "critical_wall_s": crit.wall_s,
        "f_s_hz": forms.f_s,
        "f_u_hz": forms.f_u,
        "f_a_hz": f_a,
        "combination_peaks": [p.as_dict() for p in peaks[:8]],
        "largest_amplitude_change": {"dof": strongest.name, "change_pct": strongest.change_pct},
        "largest_phase_difference_f_u_f_a": {"dof": turned.name, "deg": turned.phase_difference_deg},
        "mac_f_s_f_u": {
            "translation": forms.self_vs_steady.mac_translation,
            "rotation": forms.self_vs_steady.mac_rotation,
        },
        "lyapunov_benettin": [float(v) for v in lyap.exponents[:3]],
        "lyapunov_benettin_all": [float(v) for v in lyap.exponents],
        "lyapunov_wall_s": lyap.wall_s,
        "lyapunov_series_y_w1": [float(v) for v in series.exponents],
    }


def print_unsteady(u: dict, speed_kmh: float) -> None:
    """The unsteady-load figures beside the paper's."""
    p = u["paper"]
    uc, sc = u["unsteady_critical_speed_kmh"], u["steady_critical_speed_kmh"]
    lo, hi = p["unsteady_critical_kmh"]
    print("Unsteady aerodynamic loads (f_a = 1 Hz, C_u/C_s = 0.2):")
    print(
        f"  unsteady critical speed {uc:.1f} km/h against steady {sc:.1f} km/h "
        f"(paper: between {lo:g} and {hi:g}, against {PAPER_CRITICAL_KMH:g}); {u['critical_wall_s']:.0f} s"
        if uc and sc
        else "  unsteady critical speed: not found"
    )
    print(
        f"  self-excited frequency f_u {u['f_u_hz']:.3f} Hz against f_s {u['f_s_hz']:.3f} Hz "
        f"(paper {p['f_u_hz']:g} against {p['f_s_hz']:g}); vibration forms MAC "
        f"{u['mac_f_s_f_u']['translation']:.3f} (translations)"
    )
    peaks = ", ".join(
        f"{r['label']} {r['frequency']:.2f} Hz {1e3 * r['amplitude']:.3f} mm" for r in u["combination_peaks"][:6]
    )
    print(f"  largest peaks of y_w1: {peaks}")
    print(f"  (paper: {p['combinations']})")
    a, ph = u["largest_amplitude_change"], u["largest_phase_difference_f_u_f_a"]
    print(
        f"  largest amplitude change f_s -> f_u {a['change_pct']:+.0f} % ({a['dof']}), largest phase difference "
        f"f_u -> f_a {ph['deg']:+.0f} deg ({ph['dof']}) (paper: +{p['amplitude_change_pct']:g} %, "
        f"{p['phase_difference_deg']:g} deg)"
    )
    lb = ", ".join(f"{v:.3f}" for v in u["lyapunov_benettin"])
    ls = ", ".join(f"{v:.3f}" for v in u["lyapunov_series_y_w1"])
    print(
        f"  three largest Lyapunov exponents at {speed_kmh:g} km/h [1/s]: Benettin {lb} (forcing phase counted, "
        f"{u['lyapunov_wall_s']:.0f} s); time series of y_w1 {ls} (paper: {p['lyapunov']})"
    )


if __name__ == "__main__":
    sys.exit(main())
