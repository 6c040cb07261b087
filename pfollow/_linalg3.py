"""Small-vector algebra on Python floats, for the simulator's hot loop.

At 3x3 sizes a numpy call costs 0.4-1 us of overhead, a Python float operation about 0.03 us,
and a list comprehension over three items about 0.5 us (see docs/performance.md). So the hot
loop passes joint-space vectors between stages as lists of floats, and these helpers are
unrolled for length 3 (every arm of a position task) with a generic fallback for other
lengths (the 6-D task). Matrices are lists of rows.
"""

from __future__ import annotations

import math
from operator import mul, sub


def inverse_hadamard(J) -> tuple[tuple[float, ...], float]:
    """(J^-1 as 9 floats row by row, |det J| / prod_i |J e_i|) for a 3x3 matrix given as rows.

    The second value, the Hadamard ratio, is in [0, 1]: 1 for orthogonal columns, 0 at a
    singularity, whatever the units of the columns. The inverse holds NaN where det J = 0;
    the caller checks the ratio first.
    """
    (a, b, c), (d, e, f), (g, h, i) = J
    c00, c01, c02 = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * c00 + b * c01 + c * c02
    norms = (
        math.sqrt(a * a + d * d + g * g)
        * math.sqrt(b * b + e * e + h * h)
        * math.sqrt(c * c + f * f + i * i)
    )
    ratio = abs(det) / norms if norms > 0.0 else 0.0
    k = 1.0 / det if det != 0.0 else math.nan
    return (
        c00 * k,
        (c * h - b * i) * k,
        (b * f - c * e) * k,
        c01 * k,
        (a * i - c * g) * k,
        (c * d - a * f) * k,
        c02 * k,
        (b * g - a * h) * k,
        (a * e - b * d) * k,
    ), ratio


def difference(x, y) -> list[float]:
    """x - y."""
    if len(x) == 3:
        return [x[0] - y[0], x[1] - y[1], x[2] - y[2]]
    return list(map(sub, x, y))


def matvec(A, x) -> list[float]:
    """A x, A as rows."""
    if len(x) == 3 and len(A) == 3:
        (a, b, c), (d, e, f), (g, h, i) = A
        x0, x1, x2 = x
        return [a * x0 + b * x1 + c * x2, d * x0 + e * x1 + f * x2, g * x0 + h * x1 + i * x2]
    return [sum(map(mul, row, x)) for row in A]


def finite(*vectors) -> bool:
    """Whether every entry is finite: a sum is NaN or infinite if any term is (or when it
    overflows, which for a state is divergence too)."""
    return math.isfinite(sum(map(sum, vectors)))


def dot(x, y) -> float:
    """(x, y)."""
    if len(x) == 3:
        return x[0] * y[0] + x[1] * y[1] + x[2] * y[2]
    return sum(map(mul, x, y))


def axpy(a: float, x, y) -> list[float]:
    """a x + y."""
    if len(x) == 3:
        return [a * x[0] + y[0], a * x[1] + y[1], a * x[2] + y[2]]
    return [a * xi + yi for xi, yi in zip(x, y, strict=True)]


def rk4_weights(k1, k2, k3, k4) -> list[float]:
    """k1 + 2 k2 + 2 k3 + k4, the classical Runge-Kutta combination of stage slopes."""
    if len(k1) == 3:
        return [
            k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0],
            k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1],
            k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2],
        ]
    return [a + 2 * b + 2 * c + d for a, b, c, d in zip(k1, k2, k3, k4, strict=True)]


def cross(a, b) -> tuple[float, float, float]:
    """a x b for 3-vectors (np.cross costs about 15 us a call here)."""
    a0, a1, a2 = a
    b0, b1, b2 = b
    return (a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0)
