"""3-vector and 3 × 3 matrix algebra on SymEngine expressions, as plain lists.

Vectors are lists of 3 expressions, matrices lists of 3 rows. Constants come from floats
through :func:`constant`, which keeps exact zeros and ones exact so that products with them
fold away (axis-aligned joints then give sparse rotations: entries 0, ±1, cos q, sin q).
"""

from __future__ import annotations

import numpy as np
import symengine as se

ZERO = se.Integer(0)


def constant(value: float):
    """A float as a SymEngine number; exact zeros and ±1 stay exact so they fold away.

    A SymEngine expression (a parametric model's symbol) is returned as it is.
    """
    if isinstance(value, se.Basic):
        return value
    value = float(value)
    if value == 0.0:
        return se.Integer(0)
    if value == 1.0:
        return se.Integer(1)
    if value == -1.0:
        return se.Integer(-1)
    return se.RealDouble(value)


def matrix(values) -> list[list]:
    """A 3 × 3 array of floats as a matrix of constants (nested lists of expressions kept)."""
    if isinstance(values, list):
        return [[constant(v) for v in row] for row in values]
    return [[constant(v) for v in row] for row in np.asarray(values, dtype=float)]


def vector(values) -> list:
    """A 3-array of floats as a vector of constants (a list of expressions kept)."""
    if isinstance(values, list):
        return [constant(v) for v in values]
    return [constant(v) for v in np.asarray(values, dtype=float)]


def matmul(a, b) -> list[list]:
    """The matrix product a b."""
    return [[sum((a[i][k] * b[k][j] for k in range(3)), ZERO) for j in range(3)]
            for i in range(3)]


def matvec(a, v) -> list:
    """The product a v of a matrix and a vector."""
    return [sum((a[i][k] * v[k] for k in range(3)), ZERO) for i in range(3)]


def transpose_times(a, v) -> list:
    """aᵀ v (for a rotation: v in the rotated frame)."""
    return [sum((a[k][j] * v[k] for k in range(3)), ZERO) for j in range(3)]


def transpose(a) -> list[list]:
    """aᵀ."""
    return [list(row) for row in zip(*a)]


def cross(a, b) -> list:
    """The cross product a × b."""
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def dot(a, b):
    """The dot product a · b."""
    return sum((x * y for x, y in zip(a, b)), ZERO)


def add(a, b) -> list:
    """A + b."""
    return [x + y for x, y in zip(a, b)]


def sub(a, b) -> list:
    """A − b."""
    return [x - y for x, y in zip(a, b)]


def scale(k, a) -> list:
    """K a for a scalar k."""
    return [k * x for x in a]


def skew(v) -> list[list]:
    """[v]×, the matrix with [v]× w = v × w."""
    return [[ZERO, -v[2], v[1]], [v[2], ZERO, -v[0]], [-v[1], v[0], ZERO]]


def axis_rotation(axis: np.ndarray, c, s) -> list[list]:
    """Rodrigues' rotation by the angle with cosine c and sine s about a unit axis.

    R = c 1 + s [z]× + (1 − c) z zᵀ.
    """
    x, y, z = (float(v) for v in axis)
    k = [[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]]
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            outer = (x, y, z)[i] * (x, y, z)[j]
            row.append(constant((1.0 if i == j else 0.0) - outer) * c
                       + constant(k[i][j]) * s + constant(outer))
        out.append(row)
    return out
