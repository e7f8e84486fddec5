"""The vehicle's linear critical speed: equilibrium, speed sweep and Brent refinement | one eigen-analysis."""

from __future__ import annotations

import time

from harness import Row


def bench_stability(rows: list[Row]) -> None:
    """The vehicle's linear critical speed: equilibrium, sweep and Brent refinement."""
    import railsim
    from railsim.stability.linear import eigen_analysis, linear_critical_speed

    model = railsim.load_vehicle(aero="none")
    t0 = time.perf_counter()
    crit = linear_critical_speed(model, v_min=300 / 3.6, v_max=1500 / 3.6)
    elapsed = time.perf_counter() - t0
    t1 = time.perf_counter()
    eigen_analysis(model, crit.point.x_eq)
    one = time.perf_counter() - t1
    rows.append(
        Row(
            "Linear critical speed (sweep + refinement)",
            elapsed,
            "s",
            one,
            "one eigen-analysis",
            None,
            "≤ 2 s",
            elapsed <= 2.0,
            f"{3.6 * crit.speed:.1f} km/h, {crit.frequency_hz:.2f} Hz, {crit.mode}",
        )
    )
