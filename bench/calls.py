"""Per-call figures of the compiled vehicle: the right-hand side and the Jacobian, and Python's call overhead.

Figures (value | baseline):

1. Vehicle right-hand side, µs/call: ``model.core.rhs`` and ``model.rhs`` |
   the same equations through ``sympy.lambdify`` (:func:`baselines.lambdify_baseline`).
2. Vehicle Jacobian, µs/call: ``model.core.jacobian`` | central finite
   differences of the compiled RHS in Python/NumPy (:func:`baselines.fd_jacobian`).
3. Python call overhead for context: ``np.empty(62)``.

Checks: the compiled RHS against lambdify (rtol 1e-9), and, for
information, the exact Jacobian against finite differences.
"""

from __future__ import annotations

import functools

import numpy as np
from baselines import fd_jacobian, max_rel_diff
from harness import N_STATES, Check, Row, Settings, best_time, log, start_state, us


def bench_calls(model, lam, settings: Settings, rows: list[Row], checks: list[Check]) -> tuple[float, float]:
    """RHS and Jacobian per call, and the Python call overhead (see the module docstring).

    Returns
    -------
    (float, float)
        Best time of one compiled and of one lambdified RHS call [s].
    """
    x = start_state()
    p = model.p
    f = model.rhs(0.0, x)
    f_ref = lam.rhs(0.0, x, p)
    scale = float(np.max(np.abs(f_ref)))
    close = bool(np.allclose(f, f_ref, rtol=1e-9, atol=1e-12 * scale))
    elem, norm = max_rel_diff(f, f_ref)
    checks.append(
        Check(
            "RHS: model.rhs vs lambdify (max rel diff)",
            elem,
            1e-9,
            close,
            f"elementwise over |ref| > 1e-9·max|ref|; normwise {norm:.1e}; "
            f"allclose(rtol=1e-9, atol=1e-12·max|ref|) = {close}",
        )
    )
    assert close, f"compiled RHS disagrees with lambdify: max rel diff {elem:.3e}"

    ns = {
        "np": np,
        "core": model.core,
        "model": model,
        "lam": lam,
        "x": x,
        "p": p,
        "rhs": functools.partial(model.core.rhs, p=p),
        "fd_jacobian": fd_jacobian,
        "n": N_STATES,
    }
    log("timing np.empty, RHS (compiled, wrapper, lambdify), Jacobian (exact, FD)")
    t_empty = best_time("np.empty(n)", ns, settings)
    t_core = best_time("core.rhs(0.0, x, p=p)", ns, settings)
    t_wrap = best_time("model.rhs(0.0, x)", ns, settings)
    t_lam = best_time("lam.rhs(0.0, x, p)", ns, settings)
    t_jac = best_time("core.jacobian(0.0, x, p=p)", ns, settings)
    t_fd = best_time("fd_jacobian(rhs, 0.0, x)", ns, settings)

    rows.append(
        Row("Python call overhead: np.empty(62)", us(t_empty.best), "µs", note=f"context only; {t_empty.describe()}")
    )
    speed_core = t_lam.best / t_core.best
    rows.append(
        Row(
            "RHS model.core.rhs (Cython)",
            us(t_core.best),
            "µs",
            us(t_lam.best),
            "sympy.lambdify (LambdifiedSystem)",
            speed_core,
            "≤ 2 µs and ≥ 50×",
            t_core.best <= 2e-6 and speed_core >= 50,
            f"{t_core.describe()}; baseline {t_lam.describe()}",
        )
    )
    speed_wrap = t_lam.best / t_wrap.best
    rows.append(
        Row(
            "RHS model.rhs (Python wrapper)",
            us(t_wrap.best),
            "µs",
            us(t_lam.best),
            "sympy.lambdify (LambdifiedSystem)",
            speed_wrap,
            "≥ 50×",
            speed_wrap >= 50,
            t_wrap.describe(),
        )
    )
    rows.append(
        Row(
            "Jacobian model.core.jacobian",
            us(t_jac.best),
            "µs",
            us(t_fd.best),
            "central FD of core.rhs (124 calls)",
            t_fd.best / t_jac.best,
            "≤ 20 µs",
            t_jac.best <= 20e-6,
            f"{t_jac.describe()}; baseline {t_fd.describe()}",
        )
    )

    jac = model.core.jacobian(0.0, x, p=model.p)
    jac_fd = fd_jacobian(model.rhs, 0.0, x)
    checks.append(
        Check(
            "Jacobian: exact vs central FD (normwise rel diff)",
            max_rel_diff(jac_fd, jac)[1],
            None,
            None,
            "max|J_fd - J| / max|J|; informational (FD truncation and round-off)",
        )
    )
    return t_core.best, t_lam.best
