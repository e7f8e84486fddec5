"""What ``railsim critical-speed`` prints, without the printing: the JSON object and the text lines.

In: a :class:`railsim.critical.NonlinearCriticalSpeed` and the vehicle it was computed for.
Out: :func:`critical_speed_json` (the JSON object of ``railsim critical-speed
--json``: the contract keys of ``DESIGN.md``, km/h, mm, Hz) and
:func:`critical_speed_lines` (the text).  The demo prints the same lines, so
the command and the demo say the same thing.
"""

from __future__ import annotations


def _kmh(v: float | None) -> float | None:
    return None if v is None or not v == v else 3.6 * float(v)


def _mm(amplitudes: dict) -> dict:
    return {k: 1e3 * float(v) for k, v in amplitudes.items()}


def cycle_json(sample) -> dict:
    """One point of a branch: speed, lateral amplitudes, frequency, stability and the numbers of the state."""
    return {
        "speed_kmh": 3.6 * sample.speed,
        "amplitudes_mm": _mm(sample.amplitudes),
        "frequency_hz": sample.frequency,
        "stable": bool(sample.stable),
        "state": [float(v) for v in sample.state],
    }


def method_json(result) -> dict:
    """A method's result on one branch (km/h, Hz, mm)."""
    return {
        "nonlinear_critical_speed_kmh": _kmh(result.speed),
        "frequency_hz": result.frequency,
        "amplitudes_mm": _mm(result.amplitudes),
        "bracket_kmh": [_kmh(v) for v in result.bracket] if result.bracket else None,
        "points": len(result.branch),
    }


def attractor_json(a) -> dict | None:
    """An :class:`railsim.attractors.Attractor` in km/h-free units: mm and Hz."""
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
                "step_kmh": 3.6 * step * (2 if m.group == 1 else 1),
                "branch": m.branch,
                "lowest_hunting_kmh": _kmh(min(m.hunted)) if m.hunted else None,
                "critical_kmh": _kmh(m.critical) if m.closed else None,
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
        "nonlinear_critical_speed_kmh": _kmh(res.speed),
        "linear_critical_speed_kmh": _kmh(res.linear_speed),
        "linear_critical_speed_smoothed_kmh": _kmh(res.smoothed_linear_speed),
        "linear_warnings": [w.as_dict() for w in rep.warnings] if rep is not None else [],
        "bifurcation_type": res.bifurcation_type,
        "method": res.method,
        "contact": model.contact_table.description,
        "aero": aero,
        "frequency_hz": crit[1].frequency if crit else None,
        "amplitudes_mm": _mm(crit[1].amplitudes) if crit else None,
        "bracket_kmh": [_kmh(v) for v in ens.bracket] if ens is not None and ens.bracket else None,
        "spread_kmh": [_kmh(v) for v in res.spread] if res.spread else None,
        "attractor": attractor.kind if attractor is not None else None,
        "attractor_details": attractor_json(attractor),
        "members": members_json(ens, step),
        "critical_branch": crit[0].name if crit else None,
        "by_method_kmh": {m: _kmh(v) for m, v in res.by_method.items()},
        "branch": [cycle_json(s) for s in branch_points],
        "branches": [
            {
                "name": b.name,
                "disturbance": b.disturbance,
                "found_at_kmh": 3.6 * b.cycle.speed,
                "methods": {m: method_json(r) for m, r in results.items()},
            }
            for b, results in res.branches
        ],
        "start_kmh": 3.6 * res.start_speed,
        "ensemble": None
        if ens is None
        else {"runs": ens.runs, "simulated_s": ens.simulated, "wall_s": ens.wall_s, "members": len(ens.members)},
        "state_names": model.state_names,
        "notes": res.notes,
        "plot": plot,
    }


def critical_speed_lines(out: dict, res) -> list[str]:
    """The text of ``railsim critical-speed`` from its JSON object ``out`` and the result ``res``."""
    lines = [f"{out['contact']}, {out['aero']} aerodynamic loads"]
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
