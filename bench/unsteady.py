"""Speed of the unsteady-load analyses on the vehicle, each figure beside a baseline from the same run.

The case: S1002/60E1 1:40, unsteady aerodynamic loads (f_a = 1 Hz,
C_u/C_s = 0.2), 550 km/h, from the 3 mm disturbance of wheelset 1 settled
for 5 s.

Figures (value | baseline):

1. Lyapunov exponents, k = 3 (Benettin, RK4 at 1e-4 s with the tangent
   vectors, QR every 22.5 ms): simulated seconds per wall second | the plain
   C RK4 simulation of the state alone, same step.
2. The full spectrum (58 non-neutral directions): the same | the same.
3. The unsteady critical speed (path following of the self-excited
   component from 550 km/h, bisection to 0.5 km/h, both ends confirmed):
   wall seconds | the steady-load nonlinear critical speed by path following
   from the same speed.

Check: the full spectrum's sum against the time mean of tr J (Liouville).

:func:`bench_unsteady` appends :class:`harness.Row` figures and :class:`harness.Check` checks to the lists
it is given.
"""

from __future__ import annotations

import time

from harness import Check, Row, Settings, log

V_CASE = 550 / 3.6


def _rate_row(figure: str, rate: float, plain: float, target: float, note: str) -> Row:
    """A row of simulated seconds per wall second beside the plain C RK4 of the state."""
    return Row(
        figure=figure,
        value=rate,
        unit="sim s / wall s",
        baseline=plain,
        baseline_label="C RK4 of the state alone, same step",
        ratio=rate / plain,
        target=f"≥ {target:g} sim s / wall s",
        met=bool(rate >= target),
        note=note,
    )


def bench_unsteady(settings: Settings, rows: list[Row], checks: list[Check]) -> None:
    """Rows and checks of the unsteady-load benchmarks (see the module docstring)."""
    import railsim
    from railsim.analysis.lyapunov import lyapunov_spectrum, trace_mean
    from railsim.stability.critical import nonlinear_critical_speed
    from railsim.stability.equilibrium import initial_state
    from railsim.stability.unsteady import unsteady_critical_speed

    quick = settings.quick
    log("unsteady loads: Lyapunov exponents and the unsteady critical speed at 550 km/h")
    model = railsim.load_vehicle(aero="unsteady", V=V_CASE)
    _, X, _ = model.core.rk4(0.0, initial_state(model), 1e-4, 50_000, 50_000, p=model.p)
    x = X[-1].copy()
    span = 2.0 if quick else 5.0
    t0 = time.perf_counter()
    model.core.rk4(0.0, x, 1e-4, round(span / 1e-4), round(span / 1e-4), p=model.p)
    plain = span / (time.perf_counter() - t0)

    three = lyapunov_spectrum(model, x, t_end=span, dt=1e-4, k=3)
    rows.append(
        _rate_row(
            "Lyapunov exponents k = 3 (vehicle, unsteady loads)",
            span / three.wall_s,
            plain,
            10.0,
            f"RK4 dt 1e-4 s, QR every {1e3 * three.renormalise:.1f} ms; each stage evaluates the sparse "
            "Jacobian (553 entries, about 5× the RHS), which sets the floor. Under steady loads 1e-4 s is accurate "
            "(2e-4 s moves the top exponent by 0.05 1/s); under the 1 Hz unsteady loads the exponents need 5e-5 s "
            "(1e-4 s, whole steps per forcing period, phase-locks the hunting: top exponent -0.08), which halves "
            "these rates",
        )
    )
    full_span = 0.3 if quick else 1.0
    full = lyapunov_spectrum(model, x, t_end=full_span, dt=1e-4)
    rows.append(
        _rate_row(
            "Lyapunov spectrum, all 58 directions (vehicle, unsteady loads)",
            full_span / full.wall_s,
            plain,
            0.5,
            f"{full.exponents.size} exponents, QR every {1e3 * full.renormalise:.1f} ms",
        )
    )
    expected = trace_mean(model, x, t0=0.0, t1=full_span, dt=1e-4)
    rel = abs(full.sum - expected) / abs(expected)
    checks.append(
        Check(
            name="Lyapunov: full spectrum sum vs time mean of tr J (Liouville)",
            value=rel,
            tolerance=1e-3,
            passed=bool(rel <= 1e-3),
            detail=f"sum {full.sum:.6g} 1/s, mean trace {expected:.6g} 1/s over {full_span:g} s",
        )
    )

    t0 = time.perf_counter()
    crit = unsteady_critical_speed(model, steady=False)
    t_crit = time.perf_counter() - t0
    steady = railsim.load_vehicle(aero="steady")
    t0 = time.perf_counter()
    st = nonlinear_critical_speed(steady, method="path", linear=False)
    t_steady = time.perf_counter() - t0
    u = "–" if crit.speed is None else f"{3.6 * crit.speed:.1f}"
    s = "–" if st.speed is None else f"{3.6 * st.speed:.1f}"
    rows.append(
        Row(
            figure="Unsteady critical speed (vehicle)",
            value=t_crit,
            unit="s",
            baseline=t_steady,
            baseline_label="steady-load nonlinear critical speed, path following",
            ratio=t_steady / t_crit,
            target="≤ 180 s",
            met=bool(t_crit <= 180),
            note=f"unsteady {u} km/h (bracket 0.5 km/h, both ends confirmed), steady {s} km/h",
        )
    )
