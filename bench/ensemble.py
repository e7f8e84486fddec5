"""Ensembles in C and the nonlinear critical speed from them, each figure beside a baseline from the same run.

The case: S1002/60E1 1:40 under steady aerodynamic loads; 16 trajectories of
1 s at 550 km/h from the 3 mm disturbance (each its own speed, 550 to 475 km/h).

Figures (value | baseline):

1. 16 trajectories in one ensemble call on every CPU (threads over the
   members), simulated seconds per wall second | 16 sequential single RK4
   calls (``CompiledModel.rk4``, the same trajectories) — the issue's target
   is ≥ 1.8× on 2 cores.
2. The same ensemble on one thread | the same sequential calls: what the
   batch layout alone gains on one core (the members run one after another,
   each with the model's scalar code; a lane-vectorised right-hand side is
   not generated, see the README).
3. The nonlinear critical speed by ensemble path following
   (``nonlinear_critical_speed``, 8 members, 25 km/h steps, two step sizes,
   bisection to 0.25 km/h, the attractor characterised) | the
   single-trajectory path following it replaces (one trajectory per branch,
   windows until settled, bisection to 0.5 km/h,
   :func:`baselines.single_trajectory_critical_speed`) — target ≤ 2×.

:func:`bench_ensemble` appends :class:`harness.Row` figures and
:class:`harness.Check` checks to the lists it is given.
"""

from __future__ import annotations

import numpy as np
from baselines import single_trajectory_critical_speed
from harness import Check, Row, Settings, log, timed

MEMBERS = 16
SECONDS = 1.0


def bench_ensemble(settings: Settings, rows: list[Row], checks: list[Check]) -> None:
    """Rows and checks of the ensemble benchmarks (see the module docstring)."""
    import railsim
    from railsim.running.ensemble import default_threads, integrate_ensemble
    from railsim.stability import critical
    from railsim.stability.equilibrium import initial_state

    log("ensembles: 16 trajectories of S1002/60E1 under steady loads")
    model = railsim.load_vehicle(aero="steady", V=550 / 3.6)
    x0 = initial_state(model, disturbance=3e-3)
    speeds = np.linspace(550, 475, MEMBERS) / 3.6
    X0 = np.array([x0] * MEMBERS)
    params = [{"V": v} for v in speeds]
    steps = int(round(SECONDS / 1e-4))
    repeats = 1 if settings.quick else 3
    threads = default_threads(MEMBERS)

    def sequential():
        out = [model.core.rk4(0.0, X0[k], 1e-4, steps, steps, model.vector({"V": v}))[1][-1]
               for k, v in enumerate(speeds)]
        return np.array(out)

    t_seq, ref = timed(sequential, repeats)
    t_par, ens = timed(lambda: integrate_ensemble(model, X0, t_end=SECONDS, params=params, threads=threads), repeats)
    t_one, one = timed(lambda: integrate_ensemble(model, X0, t_end=SECONDS, params=params, threads=1), repeats)
    simulated = MEMBERS * SECONDS
    rows.append(
        Row(
            figure=f"Ensemble of {MEMBERS} trajectories, one call, {threads} threads (vehicle)",
            value=simulated / t_par,
            unit="sim s/s",
            baseline=simulated / t_seq,
            baseline_label=f"{MEMBERS} sequential single RK4 calls",
            ratio=t_seq / t_par,
            target="≥ 1.8× on 2 cores",
            met=bool(t_seq / t_par >= 1.8) if threads >= 2 else None,
            note=f"{SECONDS:g} s each at 550-475 km/h, RK4 at 1e-4 s; {1e6 * t_par / (MEMBERS * steps):.2f} µs per "
            f"member step (wall)",
        )
    )
    rows.append(
        Row(
            figure=f"Ensemble of {MEMBERS} trajectories, one call, 1 thread (vehicle)",
            value=simulated / t_one,
            unit="sim s/s",
            baseline=simulated / t_seq,
            baseline_label=f"{MEMBERS} sequential single RK4 calls",
            ratio=t_seq / t_one,
            target="",
            note="the single-core gain of the batch layout: members one after another, the model's scalar code",
        )
    )
    same = all(np.array_equal(ens.x[k], ref[k]) and np.array_equal(one.x[k], ref[k]) for k in range(MEMBERS))
    checks.append(
        Check(
            name="Ensemble members equal the single runs",
            value=0.0 if same else 1.0,
            tolerance=0.0,
            passed=same,
            detail="bit for bit, on 1 and on every thread",
        )
    )

    log("ensembles: the nonlinear critical speed, ensemble against the single trajectory it replaces")
    t_old, v_old = timed(
        lambda: single_trajectory_critical_speed(model, start=550 / 3.6, lowest=150 / 3.6, step=25 / 3.6)
    )
    t_new, res = timed(lambda: critical.nonlinear_critical_speed(model))
    rows.append(
        Row(
            figure="Nonlinear critical speed, ensemble path following (S1002/60E1 steady)",
            value=t_new,
            unit="s",
            baseline=t_old,
            baseline_label="single-trajectory path following (before)",
            ratio=t_old / t_new,
            target="≤ 2× the single trajectory",
            met=bool(t_new <= 2 * t_old),
            note=f"{3.6 * res.speed:.2f} km/h, spread {3.6 * res.spread[0]:.2f}-{3.6 * res.spread[1]:.2f}, "
            f"{len(res.ensemble.members)} members, {res.ensemble.runs} ensemble calls, "
            f"{res.ensemble.simulated:.0f} s simulated, the linear analysis and the attractor's long record "
            f"included; single trajectory {3.6 * v_old:.2f} km/h",
        )
    )
