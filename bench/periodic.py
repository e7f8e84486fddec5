"""Speed of the periodic-orbit machinery on the vehicle, each figure beside a baseline from the same run.

The case: S1002/60E1 1:40, no aerodynamic loads, 550 km/h, where the front
bogie hunts on a 1 mm, 20.8 Hz wheelset cycle (period 48 ms) whose fold lies
near 349 km/h.

Figures (value | baseline):

1. One monodromy matrix (one period, all 58 non-neutral directions) from the
   variational equations integrated in C with the generated Jacobian
   (``TangentFlow``, RK4 at 1e-4 s) | central finite differences of the same
   C RK4 flow (116 integrations).  A forward-difference count (58
   integrations) is in the note.
2. The same with DOPRI5: variational equations at rtol 1e-12 | central
   differences of the C DOPRI5 flow at rtol 1e-13, the tolerance their
   accuracy needs; the two are compared with each other (agreement check).
3. Nonlinear critical speed by shooting from the simulated cycle (550 →
   fold) | path following with bisection to 0.5 km/h, same cycle.
4. A Fig. 8 diagram by path following, 20 speeds from 550 to 360 km/h |
   the same 20 speeds each simulated 20 s from the equilibrium with the
   bogie-wide disturbance (no continuation from speed to speed).

:func:`bench_periodic` appends :class:`harness.Row` figures and
:class:`harness.Check` checks to the lists it is given.
"""

from __future__ import annotations

import numpy as np
from harness import Check, Row, Settings, log, timed

from railsim.analysis.finite_differences import central_difference_jacobian

V_CASE = 550 / 3.6


def _scaled_error(M, M_ref, scale) -> float:
    S = M / scale[:, None] * scale[None, :]
    S_ref = M_ref / scale[:, None] * scale[None, :]
    return float(np.max(np.abs(S - S_ref)) / np.max(np.abs(S_ref)))


def _central_fd(flow, x0: np.ndarray, T: float, scale: np.ndarray, step: float) -> np.ndarray:
    """Monodromy matrix by central differences of the flow over [0, T], step ``step`` × ``scale``.

    The columns of the neutral directions (``flow.keep`` lacks them) are those of the identity.
    """
    M = np.eye(x0.size)
    M[:, flow.keep] = central_difference_jacobian(
        lambda t, x: flow.final_state(x, t, T), 0.0, x0, step * scale, columns=flow.keep
    )
    return M


def bench_periodic(settings: Settings, rows: list[Row], checks: list[Check]) -> None:
    """Rows and checks of the periodic-orbit benchmarks (see the module docstring)."""
    import railsim
    from railsim.analysis import find_periodic_orbit
    from railsim.analysis.flow import TangentFlow
    from railsim.stability import critical
    from railsim.stability.equilibrium import equilibrium, initial_state

    quick = settings.quick
    log("periodic orbits: the 550 km/h wheelset cycle of S1002/60E1 (no aerodynamic loads)")
    model = railsim.load_vehicle(aero="none", V=V_CASE)
    sim = railsim.simulate(model, t_end=12.0, x0=initial_state(model), dt=1e-4, output_dt=1e-3)
    cycle = sim.x[-1].copy()
    orbit = find_periodic_orbit(model, cycle, period=1 / 20.85, method="rk4", dt=1e-4, tol=1e-7)
    x0, T = orbit.state, orbit.period
    scale = np.maximum(orbit.amplitude, 1e-3 * orbit.amplitude.max())

    # 1. monodromy, RK4
    rk4 = TangentFlow(model, method="rk4", dt=1e-4)
    t_var, fl = timed(lambda: rk4(x0, 0.0, T), 1 if quick else 3)
    t_fd, M_fd = timed(lambda: _central_fd(rk4, x0, T, scale, 1e-6))
    t_fwd = t_fd / 2 * (len(rk4.keep) + 1) / len(rk4.keep)
    err = _scaled_error(fl.M, M_fd, scale)
    rows.append(
        Row(
            figure="Monodromy matrix, 58 directions, RK4 (vehicle)",
            value=t_var,
            unit="s",
            baseline=t_fd,
            baseline_label="central FD of the C RK4 flow (116 integrations)",
            ratio=t_fd / t_var,
            target="≤ 0.3 s and ≥ 20× FD",
            met=bool(t_var <= 0.3 and t_fd / t_var >= 20),
            note=f"one period T = {1e3 * T:.2f} ms, {fl.steps} steps of {1e6 * T / fl.steps:.1f} µs, "
            f"{1e6 * t_var / fl.rhs_calls:.1f} µs per augmented RHS (f, J and J·Y for 58 columns); "
            f"forward FD (59 integrations) ≈ {t_fwd:.3f} s, {t_fwd / t_var:.1f}×",
        )
    )
    checks.append(
        Check(
            name="Monodromy (RK4): variational vs central FD",
            value=err,
            tolerance=1e-5,
            passed=bool(err <= 1e-5),
            detail="max |D⁻¹(M − M_fd)D| / max |D⁻¹ M_fd D|, D the orbit amplitudes",
        )
    )

    # 2. monodromy, DOPRI5
    dp = TangentFlow(model, rtol=1e-12)
    t_var_dp, fl_dp = timed(lambda: dp(x0, 0.0, T))
    fd_dp = TangentFlow(model, rtol=1e-13, atol=1e-17)
    t_fd_dp, M_fd_dp = timed(lambda: _central_fd(fd_dp, x0, T, scale, 1e-4))
    err_dp = _scaled_error(fl_dp.M, M_fd_dp, scale)
    rows.append(
        Row(
            figure="Monodromy matrix, 58 directions, DOPRI5 (vehicle)",
            value=t_var_dp,
            unit="s",
            baseline=t_fd_dp,
            baseline_label="central FD of the C DOPRI5 flow at rtol 1e-13",
            ratio=t_fd_dp / t_var_dp,
            target="≥ 20× FD",
            met=bool(t_fd_dp / t_var_dp >= 20),
            note=f"variational at rtol 1e-12 ({fl_dp.steps} steps); agreement {err_dp:.1e}",
        )
    )
    checks.append(
        Check(
            name="Monodromy (DOPRI5): variational vs central FD",
            value=err_dp,
            tolerance=1e-5,
            passed=bool(err_dp <= 1e-5),
            detail="as above; the tangents cross the dampers' break points at first order, hence rtol 1e-12",
        )
    )

    # 3. nonlinear critical speed by shooting, beside path following
    log("periodic orbits: nonlinear critical speed by shooting and by path following")
    t_shoot, shoot = timed(lambda: critical.shooting(model, cycle, V_CASE, 250 / 3.6, period=T))
    speeds = np.arange(550, 299, -25) / 3.6
    t_path, path = timed(lambda: critical.path_following(model, cycle, speeds))
    rows.append(
        Row(
            figure="Nonlinear critical speed by shooting (vehicle)",
            value=t_shoot,
            unit="s",
            baseline=t_path,
            baseline_label="path following + bisection to 0.5 km/h",
            ratio=t_path / t_shoot,
            target="≤ 30 s",
            met=bool(t_shoot <= 30),
            note=f"fold {3.6 * shoot.speed:.2f} km/h ({len(shoot.branch)} orbits) vs path following "
            f"{3.6 * path.speed:.2f} km/h ({path.details['runs']} runs, {path.details['simulated_s']:.0f} s simulated)",
        )
    )
    checks.append(
        Check(
            name="Fold: shooting vs path following",
            value=abs(shoot.speed / path.speed - 1),
            tolerance=0.01,
            passed=bool(abs(shoot.speed / path.speed - 1) <= 0.01),
            detail="relative difference of the fold speeds",
        )
    )

    # 4. a Fig. 8 diagram by path following
    log("periodic orbits: Fig. 8 by path following, 20 speeds")
    fig8 = np.linspace(550, 360, 20) / 3.6
    t_fig8, diagram = timed(lambda: critical.path_following(model, cycle, fig8, refine=None))

    def independent():
        out = []
        for v in fig8:
            at_v = model.with_params(V=v)
            x = critical.bogie_disturbance(at_v, equilibrium(at_v))
            out.append(railsim.simulate(at_v, t_end=20.0, x0=x, dt=1e-4, output_dt=1e-2))
        return out

    t_indep, _ = timed(independent) if not quick else (None, None)
    rows.append(
        Row(
            figure="Fig. 8 by path following, 20 speeds (vehicle)",
            value=t_fig8,
            unit="s",
            baseline=t_indep,
            baseline_label="20 speeds simulated 20 s each from a disturbance",
            ratio=None if t_indep is None else t_indep / t_fig8,
            target="≤ 60 s",
            met=bool(t_fig8 <= 60),
            note=f"{len(diagram.branch)} cycles, {diagram.details['simulated_s']:.0f} s simulated, RK4 at 1e-4 s"
            + ("; baseline skipped (--quick)" if quick else ""),
        )
    )
