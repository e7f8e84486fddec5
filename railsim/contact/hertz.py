"""Hertz elliptical contact between two elastic bodies.

Classical elliptic-integral solution of the non-conforming contact problem
(Hertz 1882; K. L. Johnson, *Contact Mechanics*, 1985, §4.2 and §3.4).

Conventions
-----------
The gap between the undeformed surfaces near the initial point of contact is
``h = A x**2 + B y**2`` where ``x`` is the rolling (longitudinal) direction
and ``y`` the lateral direction.  For a wheel on a rail::

    A = 1/2 * (1/R_wheel_rolling    + 1/R_rail_longitudinal)
    B = 1/2 * (1/R_wheel_transverse + 1/R_rail_transverse)

Curvatures are signed: convex surfaces have positive curvature (positive
radius), concave surfaces negative curvature; a straight/flat direction has
zero curvature (infinite radius).  Non-conforming contact requires
``A > 0`` and ``B > 0``.

With the combined modulus ``E* = 1 / ((1-nu1**2)/E1 + (1-nu2**2)/E2)``
(``E/(2(1-nu**2))`` for two bodies of the same material) the semi-axes are::

    a = m * c,   b = n * c,   c = (3 N / (4 E* (A + B)))**(1/3)

which is the classical ``(3 pi/4 * N (k1 + k2)/(A + B))**(1/3)`` with
``k_i = (1 - nu_i**2)/(pi E_i)``, since ``k1 + k2 = 1/(pi E*)``.  For
``A = B`` this reduces to the circle of radius ``(3 N R*/(4 E*))**(1/3)``
with ``R* = 1/(2A)``.

The Hertz coefficients ``m >= 1 >= n`` belong to the major and minor axis
respectively.  The major axis lies along the direction of the *smaller*
curvature sum: if ``A <= B`` the rolling semi-axis ``a`` takes ``m`` and
the lateral semi-axis ``b`` takes ``n``; if ``A > B`` they are swapped.

Only numpy, scipy and the standard library are used.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq
from scipy.special import ellipe, elliprd

from railsim.contact.defaults import POISSON, YOUNG_MODULUS
from railsim.errors import InputError

__all__ = [
    "combined_modulus",
    "hertz_coefficients",
    "hertz_semi_axes",
    "hertz_semi_axes_array",
]


def combined_modulus(young_modulus: float, poisson: float) -> float:
    """Combined (contact) modulus of two bodies of the same material.

    Parameters
    ----------
    young_modulus : float
        Young's modulus E of both bodies [Pa].
    poisson : float
        Poisson's ratio nu of both bodies [-].

    Returns
    -------
    float
        ``E* = E / (2 (1 - nu**2))`` [Pa].
    """
    return young_modulus / (2.0 * (1.0 - poisson * poisson))


def _one_minus_cos_theta(k: float) -> float:
    """Return ``1 - cos(theta)`` as a function of the axis ratio ``k = b/a``.

    From Johnson (§3.4)::

        A ∝ (K - E) / e**2,   B ∝ (E / k**2 - K) / e**2,   k**2 = 1 - e**2

    so that ``1 - cos(theta) = 2A/(A+B) = 2 k**2 (K - E) / (e**2 E)``.
    With Carlson's integral ``K - E = (e**2/3) R_D(0, k**2, 1)`` this is::

        1 - cos(theta) = 2 k**2 R_D(0, k**2, 1) / (3 E(e))

    which is free of cancellation for both ``k -> 1`` (circle) and
    ``k -> 0`` (very elongated ellipse).  The function increases
    monotonically from 0 (k = 0) to 1 (k = 1).
    """
    k2 = k * k
    if k2 == 0.0:
        return 0.0
    return 2.0 * k2 * float(elliprd(0.0, k2, 1.0)) / (3.0 * float(ellipe(1.0 - k2)))


def _axis_ratio_from_t(t: float) -> float:
    """Solve ``1 - cos(theta) = t`` for the axis ratio ``k = b/a`` in (0, 1]."""
    if t >= 1.0:
        return 1.0

    # Solve in s = ln k so that very elongated ellipses (k << 1) are resolved
    # with full relative precision.  h(s) is monotonically increasing.
    def residual(s: float) -> float:
        return _one_minus_cos_theta(math.exp(s)) - t

    hi = 0.0  # k = 1 -> residual = 1 - t > 0
    lo = -1.0
    while residual(lo) > 0.0:
        lo *= 2.0
        if lo < -700.0:  # pragma: no cover - t below ~1e-600 is impossible
            raise InputError("Hertz contact too elongated to resolve (theta ~ 0)")
    s = brentq(residual, lo, hi, xtol=1e-15, rtol=4.0 * np.finfo(float).eps, maxiter=200)
    return math.exp(s)


def _coefficients_from_t(t: float) -> tuple[float, float]:
    """Hertz ``m, n`` from ``t = 1 - cos(theta) = 2 min(A, B)/(A + B)``."""
    k = _axis_ratio_from_t(t)
    e2 = 1.0 - k * k
    m = (2.0 * float(ellipe(e2)) / (math.pi * k * k)) ** (1.0 / 3.0)
    return m, m * k


def hertz_coefficients(theta: float) -> tuple[float, float]:
    """Classical Hertz coefficients m and n.

    The eccentricity ``e = sqrt(1 - (b/a)**2)`` of the contact ellipse is
    found from the curvature ratio (Johnson §4.2)::

        B/A = ((a/b)**2 E(e) - K(e)) / (K(e) - E(e)),
        cos(theta) = (B - A)/(A + B)

    by a bracketed root search (``brentq``), and then::

        m = (2 E(e) / (pi (1 - e**2)))**(1/3),   n = m sqrt(1 - e**2)

    Parameters
    ----------
    theta : float
        Auxiliary angle theta [rad], ``0 < theta <= pi/2``, defined by
        ``cos(theta) = |B - A| / (A + B)``.  ``theta = pi/2`` is the
        circular contact, ``theta -> 0`` an infinitely elongated ellipse.

    Returns
    -------
    m : float
        Coefficient of the major semi-axis [-], ``m >= 1``.
    n : float
        Coefficient of the minor semi-axis [-], ``n <= 1``.

    Raises
    ------
    ValueError
        If ``theta`` is not in ``(0, pi/2]``.

    Examples
    --------
    >>> m, n = hertz_coefficients(math.radians(30.0))
    >>> round(m, 3), round(n, 3)
    (2.731, 0.493)
    """
    theta = float(theta)
    if not (0.0 < theta <= 0.5 * math.pi * (1.0 + 1e-15)):
        raise InputError(f"theta must lie in (0, pi/2] rad, got {theta!r}")
    theta = min(theta, 0.5 * math.pi)
    t = 2.0 * math.sin(0.5 * theta) ** 2  # = 1 - cos(theta), accurate for small theta
    if theta == 0.5 * math.pi:
        t = 1.0
    return _coefficients_from_t(t)


def hertz_semi_axes(
    normal_force: float,
    curvature_sum_a: float,
    curvature_sum_b: float,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
) -> tuple[float, float]:
    """Semi-axes of the Hertz contact ellipse.

    Both bodies are assumed to be of the same material.

    Parameters
    ----------
    normal_force : float
        Normal contact force N [N], ``N >= 0``.
    curvature_sum_a : float
        Curvature sum A in the rolling direction [1/m],
        ``A = (1/R_wheel_rolling + 1/R_rail_longitudinal)/2``; must be > 0.
    curvature_sum_b : float
        Curvature sum B in the lateral direction [1/m],
        ``B = (1/R_wheel_transverse + 1/R_rail_transverse)/2``; must be > 0.
    young_modulus : float, optional
        Young's modulus E of both bodies [Pa], default 2.1e11 (steel).
    poisson : float, optional
        Poisson's ratio nu of both bodies [-], default 0.3.

    Returns
    -------
    a : float
        Semi-axis in the rolling direction [m].
    b : float
        Semi-axis in the lateral direction [m].

    Raises
    ------
    ValueError
        If a curvature sum is not strictly positive (conforming or concave
        contact, no Hertz ellipse), the force is negative, or the material
        constants are invalid.

    Notes
    -----
    ``a = m c`` and ``b = n c`` if ``A <= B`` (major axis along the rolling
    direction, where the curvature sum is smaller), otherwise ``a = n c``
    and ``b = m c``; ``c = (3 N / (4 E* (A + B)))**(1/3)`` with
    ``E* = E/(2(1 - nu**2))``.  For ``A = B`` the contact is a circle of
    radius ``(3 N R* / (4 E*))**(1/3)``, ``R* = 1/(2A)``.
    """
    n_force = float(normal_force)
    big_a = float(curvature_sum_a)
    big_b = float(curvature_sum_b)
    if not (big_a > 0.0 and big_b > 0.0 and math.isfinite(big_a) and math.isfinite(big_b)):
        raise InputError(f"Hertz contact needs curvature sums A > 0 and B > 0 (got A={big_a!r} 1/m, B={big_b!r} 1/m)")
    if not (n_force >= 0.0 and math.isfinite(n_force)):
        raise InputError(f"normal_force must be finite and >= 0 N, got {n_force!r}")
    if not (young_modulus > 0.0):
        raise InputError(f"young_modulus must be > 0 Pa, got {young_modulus!r}")
    if not (-1.0 < poisson <= 0.5):
        raise InputError(f"poisson must lie in (-1, 0.5], got {poisson!r}")

    e_star = combined_modulus(young_modulus, poisson)
    c = (3.0 * n_force / (4.0 * e_star * (big_a + big_b))) ** (1.0 / 3.0)
    # 1 - cos(theta) = 1 - |B - A|/(A + B) = 2 min(A, B)/(A + B), exact.
    t = 2.0 * min(big_a, big_b) / (big_a + big_b)
    m, n = _coefficients_from_t(t)
    if big_a <= big_b:
        return m * c, n * c
    return n * c, m * c


def hertz_semi_axes_array(
    normal_force: float | np.ndarray,
    curvature_sum_a: float | np.ndarray,
    curvature_sum_b: float | np.ndarray,
    young_modulus: float = YOUNG_MODULUS,
    poisson: float = POISSON,
) -> tuple[np.ndarray, np.ndarray]:
    """Vectorised :func:`hertz_semi_axes`.

    Parameters
    ----------
    normal_force : float or numpy.ndarray
        Normal contact force(s) N [N].
    curvature_sum_a : float or numpy.ndarray
        Curvature sum(s) A in the rolling direction [1/m], > 0.
    curvature_sum_b : float or numpy.ndarray
        Curvature sum(s) B in the lateral direction [1/m], > 0.
    young_modulus : float, optional
        Young's modulus E [Pa], default 2.1e11.
    poisson : float, optional
        Poisson's ratio nu [-], default 0.3.

    Returns
    -------
    a, b : numpy.ndarray
        Semi-axes [m] in the rolling and lateral directions, with the
        broadcast shape of the inputs.

    Raises
    ------
    ValueError
        If any element has a non-positive curvature sum (see
        :func:`hertz_semi_axes`).
    """
    n_arr, a_arr, b_arr = np.broadcast_arrays(
        np.asarray(normal_force, dtype=float),
        np.asarray(curvature_sum_a, dtype=float),
        np.asarray(curvature_sum_b, dtype=float),
    )
    out_a = np.empty(n_arr.shape, dtype=float)
    out_b = np.empty(n_arr.shape, dtype=float)
    # The (m, n) solve depends only on the curvature ratio; loop per element.
    for idx in np.ndindex(n_arr.shape):
        out_a[idx], out_b[idx] = hertz_semi_axes(n_arr[idx], a_arr[idx], b_arr[idx], young_modulus, poisson)
    return out_a, out_b
