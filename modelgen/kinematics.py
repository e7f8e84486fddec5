"""Small-angle kinematics of the spec's rigid bodies: 3-vectors of SymPy expressions.

In: expressions.  Out: sums, cross products, multiples and unit vectors of the
track axes (x forward, y right, z down), used by the derivation and the force
elements.  A rotation about axis x, y, z is the body coordinate ``phi``,
``beta``, ``psi`` (:data:`ROTATION_OF_AXIS`).
"""

from __future__ import annotations

import sympy as sp

from modelgen.spec_types import AXES

Vector = tuple[sp.Expr, sp.Expr, sp.Expr]
ZERO3: Vector = (sp.S.Zero, sp.S.Zero, sp.S.Zero)
#: The body coordinate of the rotation about each track axis.
ROTATION_OF_AXIS = {"x": "phi", "y": "beta", "z": "psi"}


def cross(a: Vector, b: Vector) -> Vector:
    """Cross product of two 3-vectors of expressions."""
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def add(a: Vector, b: Vector) -> Vector:
    """Sum of two 3-vectors."""
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def scale(k: sp.Expr, a: Vector) -> Vector:
    """Scalar multiple of a 3-vector."""
    return (k * a[0], k * a[1], k * a[2])


def unit(axis: str) -> Vector:
    """Unit vector of a track axis."""
    return tuple(sp.S.One if a == axis else sp.S.Zero for a in AXES)  # type: ignore[return-value]
