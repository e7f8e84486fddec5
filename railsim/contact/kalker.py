"""Kalker's linear-theory creep coefficients.

Tabulated values of Kalker's creepage and spin coefficients C11, C22, C23,
C33 (J. J. Kalker, *Three-dimensional elastic bodies in rolling contact*,
Kluwer 1990, Table E.3) versus the ratio of the contact-ellipse semi-axes
``a/b`` (``a`` along the rolling direction, ``b`` lateral) for Poisson's
ratios nu = 0, 0.25 and 0.5.  The table is embedded as literal numbers; no
file is read.

Interpolation
-------------
* In nu: quadratic Lagrange interpolation through the three tabulated
  columns (exact at nu = 0, 0.25, 0.5; smooth in nu).  Only
  ``0 <= nu <= 0.5`` is accepted, no extrapolation.
* In a/b: the 19 node values (a/b = 0.1 ... 1 ... 10) at the requested nu
  are interpolated by a monotone piecewise-cubic Hermite interpolant
  (PCHIP, continuously differentiable) in the variable ``u = ln(a/b)``, which
  spaces the nodes symmetrically about the circular contact.  PCHIP never
  overshoots: between two adjacent nodes the result lies between the two
  node values.
* Outside the table, ``a/b < 0.1`` or ``a/b > 10``, the values are clamped to
  the end values (and the derivative is zero there).

Creep coefficients (Kalker's linear theory, G the shear modulus)::

    f11 = G a b C11          [N]       longitudinal creepage
    f22 = G a b C22          [N]       lateral creepage
    f23 = G (a b)**1.5 C23   [N m]     lateral/spin coupling
    f33 = G (a b)**2 C33     [N m**2]  spin
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy.interpolate import PchipInterpolator

from railsim.contact.defaults import POISSON
from railsim.errors import InputError

__all__ = [
    "KALKER_A_OVER_B",
    "KALKER_POISSON",
    "creep_coefficients",
    "kalker_coefficients",
    "kalker_coefficients_derivative",
]

FloatOrArray = float | np.ndarray
#: Four coefficients (C11, C22, C23, C33 or f11, f22, f23, f33).
CoefficientTuple = tuple[FloatOrArray, FloatOrArray, FloatOrArray, FloatOrArray]

#: Poisson's ratios of the tabulated columns [-].
KALKER_POISSON: tuple[float, float, float] = (0.0, 0.25, 0.5)

# Kalker (1990) Table E.3.  Each row: (g, C11 at nu = 0, 0.25, 0.5, C22 at the
# same nu, C23 ..., C33 ...).  In _TABLE_A_OVER_B g = a/b (0.1 ... 1), in
# _TABLE_B_OVER_A g = b/a (0.9 ... 0.1, i.e. a/b = 1/g from 1.11 to 10).
# fmt: off
_TABLE_A_OVER_B: tuple[tuple[float, ...], ...] = (
    (0.1, 2.51, 3.31, 4.85, 2.51, 2.52, 2.53, 0.334, 0.473, 0.731, 6.42, 8.28, 11.7),
    (0.2, 2.59, 3.37, 4.81, 2.59, 2.63, 2.66, 0.483, 0.603, 0.809, 3.46, 4.27, 5.66),
    (0.3, 2.68, 3.44, 4.80, 2.68, 2.75, 2.81, 0.607, 0.715, 0.889, 2.49, 2.96, 3.72),
    (0.4, 2.78, 3.53, 4.82, 2.78, 2.88, 2.98, 0.720, 0.823, 0.977, 2.02, 2.32, 2.77),
    (0.5, 2.88, 3.62, 4.83, 2.88, 3.01, 3.14, 0.827, 0.929, 1.07, 1.74, 1.93, 2.22),
    (0.6, 2.98, 3.72, 4.91, 2.98, 3.14, 3.31, 0.930, 1.03, 1.18, 1.56, 1.68, 1.86),
    (0.7, 3.09, 3.81, 4.97, 3.09, 3.28, 3.48, 1.03, 1.14, 1.29, 1.43, 1.50, 1.60),
    (0.8, 3.19, 3.91, 5.05, 3.19, 3.41, 3.65, 1.13, 1.25, 1.40, 1.34, 1.37, 1.42),
    (0.9, 3.29, 4.01, 5.12, 3.29, 3.54, 3.82, 1.23, 1.36, 1.51, 1.27, 1.27, 1.27),
    (1.0, 3.40, 4.12, 5.20, 3.40, 3.67, 3.98, 1.33, 1.47, 1.63, 1.21, 1.19, 1.16),
)
_TABLE_B_OVER_A: tuple[tuple[float, ...], ...] = (
    (0.9, 3.51, 4.22, 5.30, 3.51, 3.81, 4.16, 1.44, 1.59, 1.77, 1.16, 1.11, 1.06),
    (0.8, 3.65, 4.36, 5.42, 3.65, 3.99, 4.39, 1.58, 1.75, 1.94, 1.10, 1.04, 0.954),
    (0.7, 3.82, 4.54, 5.58, 3.82, 4.21, 4.67, 1.76, 1.95, 2.18, 1.05, 0.965, 0.852),
    (0.6, 4.06, 4.78, 5.80, 4.06, 4.50, 5.04, 2.01, 2.23, 2.50, 1.01, 0.892, 0.751),
    (0.5, 4.37, 5.10, 6.11, 4.37, 4.90, 5.56, 2.35, 2.62, 2.96, 0.958, 0.819, 0.650),
    (0.4, 4.84, 5.57, 6.57, 4.84, 5.48, 6.31, 2.88, 3.24, 3.70, 0.912, 0.747, 0.549),
    (0.3, 5.57, 6.34, 7.34, 5.57, 6.40, 7.51, 3.79, 4.32, 5.01, 0.868, 0.674, 0.446),
    (0.2, 6.96, 7.78, 8.82, 6.96, 8.14, 9.79, 5.72, 6.63, 7.89, 0.828, 0.601, 0.341),
    (0.1, 10.7, 11.7, 12.9, 10.7, 12.8, 16.0, 12.2, 14.6, 18.0, 0.795, 0.526, 0.228),
)
# fmt: on

#: Tabulated ellipse ratios a/b [-], increasing from 0.1 to 10 (19 nodes).
KALKER_A_OVER_B: np.ndarray = np.array(
    [row[0] for row in _TABLE_A_OVER_B] + [1.0 / row[0] for row in _TABLE_B_OVER_A],
    dtype=float,
)
KALKER_A_OVER_B.setflags(write=False)

# _VALUES[i, j, k]: node i (a/b), coefficient j (C11, C22, C23, C33), nu column k.
_VALUES: np.ndarray = np.array([row[1:] for row in _TABLE_A_OVER_B + _TABLE_B_OVER_A], dtype=float).reshape(-1, 4, 3)
_VALUES.setflags(write=False)

_U_NODES: np.ndarray = np.log(KALKER_A_OVER_B)
_U_MIN: float = float(_U_NODES[0])
_U_MAX: float = float(_U_NODES[-1])


def _poisson_weights(poisson: float) -> np.ndarray:
    """Quadratic Lagrange weights for the nu = 0, 0.25, 0.5 columns."""
    nu = float(poisson)
    if not (0.0 <= nu <= 0.5):
        raise InputError(f"poisson must lie in the tabulated range [0, 0.5], got {poisson!r}")
    x0, x1, x2 = KALKER_POISSON
    return np.array(
        [
            (nu - x1) * (nu - x2) / ((x0 - x1) * (x0 - x2)),
            (nu - x0) * (nu - x2) / ((x1 - x0) * (x1 - x2)),
            (nu - x0) * (nu - x1) / ((x2 - x0) * (x2 - x1)),
        ]
    )


@lru_cache(maxsize=64)
def _interpolant(poisson: float) -> PchipInterpolator:
    """PCHIP in ln(a/b) of the node values at Poisson's ratio ``poisson``."""
    w = _poisson_weights(poisson)
    nodes = _VALUES @ w  # shape (19, 4)
    # Take the tabulated column verbatim at nu = 0, 0.25, 0.5 (weights 0/1 there).
    if poisson in KALKER_POISSON:
        nodes = _VALUES[:, :, KALKER_POISSON.index(poisson)].copy()
    return PchipInterpolator(_U_NODES, nodes, axis=0, extrapolate=False)


def _prepare_ratio(a_over_b: float | np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate a/b and return it and the clamped ln(a/b) as arrays."""
    x = np.asarray(a_over_b, dtype=float)
    if np.any(x <= 0.0):
        raise InputError("a_over_b must be > 0 (ratio of contact-ellipse semi-axes)")
    with np.errstate(invalid="ignore"):
        u = np.clip(np.log(x), _U_MIN, _U_MAX)
    return x, u


def _split(values: np.ndarray, scalar: bool) -> CoefficientTuple:
    """Split the trailing axis of length 4 into a tuple (floats if scalar)."""
    if scalar:
        return tuple(float(v) for v in values.reshape(4))
    return tuple(np.ascontiguousarray(values[..., j]) for j in range(4))


def kalker_coefficients(a_over_b: float | np.ndarray, poisson: float = POISSON) -> CoefficientTuple:
    """Kalker's creep coefficients C11, C22, C23, C33.

    Parameters
    ----------
    a_over_b : float or numpy.ndarray
        Ratio of the contact-ellipse semi-axes a/b [-], ``a`` in the rolling
        direction, ``b`` lateral; > 0.  Values outside the table range
        [0.1, 10] are clamped to the end of the table.
    poisson : float, optional
        Poisson's ratio nu [-], in [0, 0.5]; default 0.3.

    Returns
    -------
    C11, C22, C23, C33 : float or numpy.ndarray
        Dimensionless Kalker coefficients, elementwise with the shape of
        ``a_over_b`` (Python floats for a scalar input).

    Raises
    ------
    ValueError
        If ``a_over_b <= 0`` or ``poisson`` is outside [0, 0.5].

    Notes
    -----
    Quadratic interpolation in nu through the three tabulated columns, then
    monotone cubic (PCHIP) interpolation in ``ln(a/b)``; exact at the
    tabulated nodes.
    """
    interp = _interpolant(float(poisson))
    x, u = _prepare_ratio(a_over_b)
    values = interp(u)  # shape x.shape + (4,)
    return _split(values, x.ndim == 0)


def kalker_coefficients_derivative(a_over_b: float | np.ndarray, poisson: float = POISSON) -> CoefficientTuple:
    """Derivatives dC11, dC22, dC23, dC33 with respect to a/b.

    Analytic derivative of the interpolant of :func:`kalker_coefficients`:
    ``dC/d(a/b) = (dC/du) / (a/b)`` with ``u = ln(a/b)``.

    Parameters
    ----------
    a_over_b : float or numpy.ndarray
        Ratio of the contact-ellipse semi-axes a/b [-], > 0.
    poisson : float, optional
        Poisson's ratio nu [-], in [0, 0.5]; default 0.3.

    Returns
    -------
    dC11, dC22, dC23, dC33 : float or numpy.ndarray
        ``d C_ij / d(a/b)`` [-], elementwise.  Zero outside the table range
        (where the coefficients are clamped).  PCHIP is C1, so the
        derivative is continuous, also at the nodes.

    Raises
    ------
    ValueError
        If ``a_over_b <= 0`` or ``poisson`` is outside [0, 0.5].
    """
    interp = _interpolant(float(poisson))
    x, u = _prepare_ratio(a_over_b)
    du = interp.derivative()(u)  # shape x.shape + (4,)
    inside = (x >= KALKER_A_OVER_B[0]) & (x <= KALKER_A_OVER_B[-1])
    with np.errstate(invalid="ignore", divide="ignore"):
        values = np.where(inside[..., None], du / x[..., None], 0.0)
    return _split(values, x.ndim == 0)


def creep_coefficients(
    a: float | np.ndarray,
    b: float | np.ndarray,
    shear_modulus: float,
    poisson: float,
) -> CoefficientTuple:
    """Kalker's linear creep coefficients f11, f22, f23, f33.

    Parameters
    ----------
    a : float or numpy.ndarray
        Contact-ellipse semi-axis in the rolling direction [m], > 0.
    b : float or numpy.ndarray
        Contact-ellipse semi-axis in the lateral direction [m], > 0.
    shear_modulus : float
        Shear modulus G [Pa], > 0.
    poisson : float
        Poisson's ratio nu [-], in [0, 0.5].

    Returns
    -------
    f11 : float or numpy.ndarray
        Longitudinal creep coefficient ``G a b C11`` [N].
    f22 : float or numpy.ndarray
        Lateral creep coefficient ``G a b C22`` [N].
    f23 : float or numpy.ndarray
        Lateral/spin creep coefficient ``G (a b)**1.5 C23`` [N m].
    f33 : float or numpy.ndarray
        Spin creep coefficient ``G (a b)**2 C33`` [N m**2].

    Raises
    ------
    ValueError
        If a semi-axis or the shear modulus is not positive, or ``poisson``
        is outside [0, 0.5].
    """
    a_arr = np.asarray(a, dtype=float)
    b_arr = np.asarray(b, dtype=float)
    if np.any(a_arr <= 0.0) or np.any(b_arr <= 0.0):
        raise InputError("semi-axes a and b must be > 0 m")
    if not (shear_modulus > 0.0):
        raise InputError(f"shear_modulus must be > 0 Pa, got {shear_modulus!r}")
    c11, c22, c23, c33 = kalker_coefficients(a_arr / b_arr, poisson)
    ab = a_arr * b_arr
    g = float(shear_modulus)
    f11 = g * ab * c11
    f22 = g * ab * c22
    f23 = g * ab**1.5 * c23
    f33 = g * ab**2 * c33
    if np.ndim(f11) == 0:
        return float(f11), float(f22), float(f23), float(f33)
    return f11, f22, f23, f33
