"""Central finite differences of a function f(t, x): the Jacobian ∂f/∂x and, on request, second differences.

The one difference quotient of the project's checks and baselines: the tests
compare the generated (exact) Jacobian with it, and the benchmarks
(``bench/``) time the generated Jacobian against it and differentiate the C
flow with it to check the monodromy matrices.  Column j costs two calls,
f(t, x + h_j e_j) and f(t, x - h_j e_j), with the state perturbed in place in
one copy of x (so x + h_j e_j is exactly x with x_j + h_j in entry j).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np
from numpy.typing import ArrayLike

from railsim.errors import InputError


def central_difference_jacobian(
    f: Callable[[float, np.ndarray], np.ndarray],
    t: float,
    x: ArrayLike,
    steps: ArrayLike,
    *,
    columns: Sequence[int] | np.ndarray | None = None,
    second_differences: bool = False,
) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
    """Central-difference Jacobian of ``f`` with respect to ``x`` at (t, x).

    Column j is (f(t, x + h_j e_j) - f(t, x - h_j e_j)) / (2 h_j), exact to
    O(h_j²) for a smooth f; the rounding error grows like eps |f| / h_j, so a
    step of about eps^(1/3) (6e-6) times the size of x_j balances the two.

    Parameters
    ----------
    f : callable
        ``f(t, x) -> ndarray`` of shape (m,), e.g. a model's ``rhs`` [state units / s],
        or a flow map ``lambda t, x: flow.final_state(x, 0.0, T)`` [state units].
        It must not keep or modify its ``x`` argument.
    t : float
        Time at which f is differentiated [s] (passed through to f).
    x : array_like
        The state, shape (n,), in the units of f's argument (not modified).
    steps : array_like
        Absolute step h_j of each column, a scalar or shape (n,), in the units
        of x_j; all positive.
    columns : sequence of int, optional
        The columns j to difference (default: all n).  The result then has
        one column per entry, in that order.
    second_differences : bool, optional
        Also return the second differences f(t, x + h_j e_j) + f(t, x - h_j e_j)
        - 2 f(t, x), h_j² ∂²f/∂x_j² for a smooth f and otherwise the rounding
        noise of f; costs one more call, f(t, x).

    Returns
    -------
    jacobian : numpy.ndarray
        ∂f/∂x_j for the requested columns, shape (m, len(columns)) or (m, n)
        [units of f / units of x_j].
    second : numpy.ndarray
        Only with ``second_differences=True``: the second differences, same
        shape as ``jacobian`` [units of f].

    Raises
    ------
    ValueError
        If x is not one-dimensional or a step is not positive and finite.
    """
    xp = np.array(x, dtype=float)
    if xp.ndim != 1:
        raise InputError(f"x must be one-dimensional, got shape {xp.shape}")
    h = np.asarray(steps, dtype=float)
    # Python floats: the same sums as NumPy's, with less overhead per column (the benchmarks time this loop)
    h_list = h.tolist() if h.shape == xp.shape else np.broadcast_to(h, xp.shape).tolist()
    if not all(0.0 < hj < math.inf for hj in h_list):
        raise InputError("every finite-difference step must be positive and finite")
    x_list = xp.tolist()
    cols = range(xp.size) if columns is None else [int(j) for j in columns]
    f0 = np.asarray(f(t, xp), dtype=float) if second_differences or not cols else None
    jac: np.ndarray | None = None if f0 is None else np.empty((f0.size, len(cols)))
    second = None if f0 is None else np.empty_like(jac)
    for k, j in enumerate(cols):
        xj, hj = x_list[j], h_list[j]
        xp[j] = xj + hj
        fp = f(t, xp)
        xp[j] = xj - hj
        fm = f(t, xp)
        xp[j] = xj
        if jac is None:
            jac = np.empty((np.size(fp), len(cols)))
        jac[:, k] = (fp - fm) / (2.0 * hj)
        if second is not None:
            second[:, k] = fp + fm - 2.0 * f0
    if second_differences:
        return jac, second
    return jac


def richardson_jacobian(
    f: Callable[[float, np.ndarray], np.ndarray], t: float, x: ArrayLike, steps: ArrayLike
) -> np.ndarray:
    """Fourth-order Jacobian of ``f`` at (t, x): Richardson's (4 J(h) − J(2h)) / 3 of two central differences.

    The O(h²) terms of :func:`central_difference_jacobian` cancel, leaving
    O(h⁴); four calls per column.  Parameters as there (``steps`` h_j in the
    units of x_j); returns ∂f/∂x, shape (m, n).
    """
    h = np.asarray(steps, dtype=float)
    return (4.0 * central_difference_jacobian(f, t, x, h) - central_difference_jacobian(f, t, x, 2.0 * h)) / 3.0
