"""Contact tables: building them from profiles, the equivalent conicity read from them, and their look-up cost.

Figures (value | baseline):

1. The S1002/60E1 1:40 contact table over 2001 lateral positions, profiles
   to cubic coefficients | the analytic conical table on the same grid.
2. One EN 15302 equivalent conicity on those 2001 points | the table it is read from.
3. The contact look-ups added to an RHS call (four wheelsets reading what
   the vehicle RHS reads) | the same compiled call without look-ups.
"""

from __future__ import annotations

import time

import numpy as np
from harness import Row, Settings, best_time, log, timed, us


def bench_contact(settings: Settings, rows: list[Row]) -> None:
    """Contact tables: building them from profiles, and the cost of their look-ups in an RHS call."""
    import sympy as sp

    from modelgen.build import cached_build
    from modelgen.channels import CONTACT_CHANNELS, RHS_CHANNELS
    from modelgen.runtime_functions import table_channel
    from modelgen.system import ExplicitSystem
    from railsim.contact.geometry import contact_geometry, geometry_table
    from railsim.contact.standard_profiles import rail_60e1, s1002
    from railsim.contact.tables import conical_table

    log("contact tables: S1002/60E1 1:40 over 2001 lateral positions")
    y = np.linspace(-0.01, 0.01, 2001)
    wheel, rail = s1002(0.43), rail_60e1()
    contact_geometry(wheel, rail, y[:11])  # imports and caches outside the timing
    best, best_conical = np.inf, np.inf
    for _ in range(2 if settings.quick else 3):
        t0 = time.perf_counter()
        geometry_table(contact_geometry(wheel, rail, y)).cubic_coefficients()
        t1 = time.perf_counter()
        conical_table(0.05, y_max=0.01, n=2001).cubic_coefficients()
        t2 = time.perf_counter()
        best, best_conical = min(best, t1 - t0), min(best_conical, t2 - t1)
    rows.append(
        Row(
            "Contact table, 2001 positions (S1002/60E1)",
            best,
            "s",
            best_conical,
            "analytic conical table, same grid",
            None,
            "≤ 2 s",
            best <= 2.0,
            "profiles → contact points, roll, curvatures, Hertz, Kalker → cubic coefficients",
        )
    )
    from railsim.contact import equivalent_conicity

    g = contact_geometry(wheel, rail, y)
    best_eq, lam = timed(lambda: equivalent_conicity(g.y, g.delta_r, 0.003, g.nominal_radius, g.contact_spacing), 20)
    rows.append(
        Row(
            "EN 15302 equivalent conicity, one call on 2001 points",
            best_eq,
            "s",
            best,
            "the contact table it is read from",
            None,
            "≤ 5 ms",
            best_eq <= 5e-3,
            f"S1002/60E1 1:40 Δr(y), amplitude 3 mm: λ = {lam:.3f}; best of 20 (was a timed test)",
        )
    )
    # look-up cost: one model reading every channel (and the two first derivatives) of four wheelsets,
    # beside the same model without look-ups
    ys = sp.symbols("y1:5", real=True)
    lookups = []
    for q in ys:
        e = sum(table_channel(0, CONTACT_CHANNELS.index(c), 0, c)(q) for c in (*RHS_CHANNELS, "phi_w", "z_w"))
        e += table_channel(0, CONTACT_CHANNELS.index("phi_w"), 1, "phi_w")(q)
        e += table_channel(0, CONTACT_CHANNELS.index("z_w"), 1, "z_w")(q)
        lookups.append(e)
    with_tables, _ = cached_build(ExplicitSystem("bench_lookups", list(ys), [], lookups))
    without, _ = cached_build(ExplicitSystem("bench_no_lookups", list(ys), [], [2 * q for q in ys]))
    m1 = with_tables.new()
    tab = geometry_table(contact_geometry(wheel, rail, y))
    m1.set_cubic_table(0, float(tab.y[0]), tab.dy, tab.cubic_coefficients())
    m0 = without.new()
    x = np.array([1e-3, -2e-3, 3e-4, 2.5e-3])
    t_with = best_time("m.rhs(0.0, x)", {"m": m1, "x": x}, settings)
    t_without = best_time("m.rhs(0.0, x)", {"m": m0, "x": x}, settings)
    added = t_with.best - t_without.best
    rows.append(
        Row(
            "Contact look-ups added to an RHS call",
            us(added),
            "µs",
            us(t_without.best),
            "the same call without look-ups",
            None,
            "≤ 1 µs",
            added <= 1e-6,
            f"4 wheelsets x {len(RHS_CHANNELS) + 2} channels + 2 derivatives (what the vehicle RHS reads); "
            f"{t_with.describe()}",
        )
    )
