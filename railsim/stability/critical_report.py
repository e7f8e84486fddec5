"""What ``railsim critical-speed`` prints, without the printing: the JSON object and the text lines.

In: a :class:`railsim.stability.critical.NonlinearCriticalSpeed` and the vehicle it was computed for.
Out: :func:`critical_speed_json` (the JSON object of ``railsim critical-speed
--json``: the contract keys of ``DESIGN.md``, km/h, mm, Hz) and
:func:`critical_speed_lines` (the text).  The demo prints the same lines, so
the command and the demo say the same thing.
"""

from __future__ import annotations

from railsim.model.parameters import aero_phrase
from railsim.units import kmh, kmh_or_none


def _mm(amplitudes: dict) -> dict:
    return {k: 1e3 * float(v) for k, v in amplitudes.items()}


def cycle_json(sample) -> dict:
    """One point of a branch: speed, lateral amplitudes, frequency, stability and the numbers of the state."""
    return {
        "speed_kmh": kmh(sample.speed),
        "amplitudes_mm": _mm(sample.amplitudes),
        "frequency_hz": sample.frequency,
        "stable": bool(sample.stable),
        "state": [float(v) for v in sample.state],
    }


def method_json(result) -> dict:
    """A method's result on one branch (km/h, Hz, mm)."""
    return {
        "nonlinear_critical_speed_kmh": kmh_or_none(result.speed),
        "frequency_hz": result.frequency,
        "amplitudes_mm": _mm(result.amplitudes),
        "bracket_kmh": [kmh_or_none(v) for v in result.bracket] if result.bracket else None,
        "points": len(result.branch),
    }


def attractor_json(a) -> dict | None:
    """An :class:`railsim.stability.attractors.Attractor` in km/h-free units: mm and Hz."""
    if a is None:
        return None
    d = a.as_dict()
    d["size_mm"] = 1e3 * d.pop("size")
    d["amplitudes_mm"] = _mm(a.amplitudes)
    return d


def members_json(ensemble, step: float) -> list[dict]:
    """Every member of the ensemble path: how it started, its step, its own critical speed (km/h)."""
    if ensemble is None:
        return []
    out = []
    for m in ensemble.members:
        out.append(
            {
                "member": m.ident,
                "origin": m.origin,
                "step_kmh": kmh(step) * (2 if m.group == 1 else 1),
                "branch": m.branch,
                "lowest_hunting_kmh": kmh_or_none(min(m.hunted)) if m.hunted else None,
                "critical_kmh": kmh_or_none(m.critical) if m.closed else None,
                "hunting_at_end": bool(m.alive),
                "attractor": m.attractor.kind if m.attractor is not None else None,
            }
        )
    return out


def critical_speed_json(res, model, *, aero: str, step: float, plot: str | None = None) -> dict:
    """The JSON object of ``railsim critical-speed --json`` (see the contract in DESIGN.md, section 4).

    Parameters
    ----------
    res : NonlinearCriticalSpeed
    model : VehicleModel
        The vehicle (contact description, state names).
    aero : str
        Its aerodynamic mode.
    step : float
        The path's step [m/s].
    plot : str, optional
        The figure written, echoed.
    """
    crit = res.critical
    branch_points = []
    if crit is not None:  # the critical branch's points; for the ramp (no points) those of another method
        results = next(r for b, r in res.branches if b is crit[0])
        branch_points = crit[1].branch or next((r.branch for r in results.values() if r.branch), [])
    rep = res.linear
    ens = res.ensemble
    attractor = res.attractor
    return {
        "nonlinear_critical_speed_kmh": kmh_or_none(res.speed),
        "linear_critical_speed_kmh": kmh_or_none(res.linear_speed),
        "linear_critical_speed_smoothed_kmh": kmh_or_none(res.smoothed_linear_speed),
        "linear_warnings": [w.as_dict() for w in rep.warnings] if rep is not None else [],
        "bifurcation_type": res.bifurcation_type,
        "method": res.method,
        "contact": model.contact_description,
        "aero": aero,
        "frequency_hz": crit[1].frequency if crit else None,
        "amplitudes_mm": _mm(crit[1].amplitudes) if crit else None,
        "bracket_kmh": [kmh_or_none(v) for v in ens.bracket] if ens is not None and ens.bracket else None,
        "spread_kmh": [kmh_or_none(v) for v in res.spread] if res.spread else None,
        "attractor": attractor.kind if attractor is not None else None,
        "attractor_details": attractor_json(attractor),
        "members": members_json(ens, step),
        "critical_branch": crit[0].name if crit else None,
        "by_method_kmh": {m: kmh_or_none(v) for m, v in res.by_method.items()},
        "branch": [cycle_json(s) for s in branch_points],
        "branches": [
            {
                "name": b.name,
                "disturbance": b.disturbance,
                "found_at_kmh": kmh(b.cycle.speed),
                "methods": {m: method_json(r) for m, r in results.items()},
            }
            for b, results in res.branches
        ],
        "start_kmh": kmh(res.start_speed),
        "ensemble": None
        if ens is None
        else {"runs": ens.runs, "simulated_s": ens.simulated, "wall_s": ens.wall_s, "members": len(ens.members)},
        "state_names": model.state_names,
        "notes": res.notes,
        "plot": plot,
    }


def critical_speed_lines(out: dict, res) -> list[str]:
    """The text of ``railsim critical-speed`` from its JSON object ``out`` and the result ``res``."""
    lines = [f"{out['contact']}, {aero_phrase(out['aero'])}"]
    if res.linear is not None:
        lines += [ln for ln in res.linear.lines() if not ln.startswith("note: ")]
    elif out["linear_critical_speed_kmh"] is None:
        lines.append("linear critical speed: not computed")
    for b in out["branches"]:
        lines.append(f"branch {b['name']} (from {b['disturbance']} at {b['found_at_kmh']:.0f} km/h):")
        for m, r in b["methods"].items():
            v = r["nonlinear_critical_speed_kmh"]
            lines.append(f"  {m:9s} {f'{v:.1f} km/h' if v else 'no fold found':>14}")
    if out["nonlinear_critical_speed_kmh"] is not None:
        text = f"nonlinear critical speed ({out['method']}): {out['nonlinear_critical_speed_kmh']:.1f} km/h"
        if out["bracket_kmh"]:
            lo, hi = out["bracket_kmh"]
            text += f" (bracket {lo:.2f}-{hi:.2f}"
            if out["spread_kmh"]:
                a, b = out["spread_kmh"]
                text += f", spread over {len(out['members'])} members and two step sizes {a:.2f}-{b:.2f}"
            text += " km/h)"
        if out["bifurcation_type"]:
            text += f", {out['bifurcation_type']}"
        lines.append(text)
        if out["attractor"]:
            d = out["attractor_details"]
            amps = ", ".join(f"{k} {v:.2f}" for k, v in out["amplitudes_mm"].items()) if out["amplitudes_mm"] else ""
            head = f"  at the critical speed: {out['attractor']} motion, {d['frequency_hz']:.2f} Hz"
            lines.append(f"{head}; amplitudes [mm] {amps}")
    else:
        lines.append("no nonlinear critical speed found")
    lines += [f"note: {n}" for n in out["notes"]]
    return lines


def bifurcation_json(diag, model, *, aero: str, plot: str | None = None) -> dict:
    """The JSON object of ``railsim bifurcation --json`` (km/h, mm, Hz)."""
    crit = diag.critical
    ens = crit.ensemble if crit is not None else None
    low = crit.points[0].attractor if crit is not None else None
    rep = diag.linear
    branches = []
    for (b, path, shoot), br in zip(diag.branches, diag.attractor_branches):
        orbits = [] if shoot is None else shoot.branch
        unstable = [s for s in orbits if not s.stable]
        branches.append(
            {
                "name": b.name,
                "found_by": b.disturbance,
                "kinds": sorted({p.attractor.kind for p in br.points}),
                "path": None if path is None else method_json(path),
                "shooting": None if shoot is None else method_json(shoot),
                "ends_above_kmh": None if not br.end_above else kmh(br.points[-1].speed),
                "unstable_orbits": len(unstable),
                "unstable_range_kmh": [
                    kmh_or_none(min(s.speed for s in unstable)),
                    kmh_or_none(max(s.speed for s in unstable)),
                ]
                if unstable
                else None,
                "simulated": [cycle_json(s) for s in sorted(path.branch, key=lambda s: s.speed)] if path else [],
                "orbits": [cycle_json(s) for s in orbits],
                "hopf_orbits": [] if br.hopf is None else [cycle_json(s) for s in br.hopf.branch],
                "attractors": [
                    {"speed_kmh": kmh(p.speed), **attractor_json(p.attractor), "found_by": sorted(p.found_by)}
                    for p in br.points
                ],
                "notes": br.notes,
            }
        )
    return {
        "contact": model.contact_description,
        "aero": aero,
        "speeds_kmh": [kmh(v) for v in diag.speeds],
        "equilibrium": [
            {"speed_kmh": kmh(v), "stable": bool(st)} for v, st in zip(diag.speeds, diag.equilibrium_stable)
        ],
        "linear_critical_speed_kmh": kmh_or_none(diag.linear_speed),
        "linear_critical_speed_smoothed_kmh": kmh_or_none(rep.smoothed.speed)
        if rep is not None and rep.smoothed
        else None,
        "linear_warnings": [w.as_dict() for w in rep.warnings] if rep is not None else [],
        "nonlinear_critical_speed_kmh": kmh_or_none(diag.critical_speed),
        "bifurcation_type": diag.bifurcation_type,
        "spread_kmh": [kmh_or_none(v) for v in ens.spread] if ens is not None and ens.spread else None,
        "members": members_json(ens, (ens.start_speed - ens.bracket[0]) if ens is not None and ens.bracket else 0.0),
        "attractor": low.kind if low is not None else None,
        "branches": branches,
        "state_names": model.state_names,
        "notes": diag.notes,
        "plot": plot,
    }


def bifurcation_lines(out: dict, diag) -> list[str]:
    """The text of ``railsim bifurcation`` from its JSON object ``out``."""
    lo, hi = out["speeds_kmh"][0], out["speeds_kmh"][-1]
    lines = [
        f"{out['contact']}, {aero_phrase(out['aero'])}, {lo:g}-{hi:g} km/h: {len(out['branches'])} hunting "
        "branch(es)"
    ]
    if diag.linear is not None:
        lines += [ln for ln in diag.linear.lines() if not ln.startswith("note: ")]
    for b in out["branches"]:
        p = b["path"]["nonlinear_critical_speed_kmh"] if b["path"] else None
        sh = b["shooting"]["nonlinear_critical_speed_kmh"] if b["shooting"] else None
        text = f"  {b['name']} ({', '.join(b['kinds'])}): fold by simulation {f'{p:.1f} km/h' if p else '-'}"
        if b["path"] and b["path"]["bracket_kmh"]:
            a, c = b["path"]["bracket_kmh"]
            text += f" ({a:.2f}-{c:.2f})"
        text += f", by shooting {f'{sh:.1f} km/h' if sh else '-'}"
        if b["unstable_orbits"]:
            u0, u1 = b["unstable_range_kmh"]
            text += f"; unstable branch: {b['unstable_orbits']} orbits over {u0:.1f}-{u1:.1f} km/h"
        if b["ends_above_kmh"]:
            text += f"; ends above {b['ends_above_kmh']:.1f} km/h"
        lines.append(text)
    if out["nonlinear_critical_speed_kmh"] is not None:
        spread = out["spread_kmh"]
        lines.append(
            f"lowest fold in the range: {out['nonlinear_critical_speed_kmh']:.1f} km/h"
            + (f" (spread {spread[0]:.2f}-{spread[1]:.2f})" if spread else "")
            + (f", {out['bifurcation_type']}" if out["bifurcation_type"] else "")
            + (f", {out['attractor']}" if out["attractor"] else "")
        )
    lines += [f"note: {n}" for n in out["notes"]]
    return lines
