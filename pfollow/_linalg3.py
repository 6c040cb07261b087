"""3x3 linear algebra on Python floats.

At this size a numpy call costs about a microsecond of overhead, more than the arithmetic
itself (see docs/performance.md); the hot loop uses these instead.
"""

from __future__ import annotations

import math


def inverse_hadamard(J: list[list[float]]) -> tuple[list[list[float]], float]:
    """(J^-1, |det J| / prod_i |J e_i|) for a 3x3 matrix given as rows.

    The second value, the Hadamard ratio, is in [0, 1]: 1 for orthogonal columns, 0 at a
    singularity, whatever the units of the columns. J^-1 is None-free only when det != 0; the
    caller checks the ratio first.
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
    if det == 0.0:
        return [[math.nan] * 3 for _ in range(3)], ratio
    k = 1.0 / det
    inv = [
        [c00 * k, (c * h - b * i) * k, (b * f - c * e) * k],
        [c01 * k, (a * i - c * g) * k, (c * d - a * f) * k],
        [c02 * k, (b * g - a * h) * k, (a * e - b * d) * k],
    ]
    return inv, ratio


def matvec(A, x) -> tuple[float, float, float]:
    """A x for a 3x3 A (rows) and a 3-vector x."""
    x0, x1, x2 = x
    return (
        A[0][0] * x0 + A[0][1] * x1 + A[0][2] * x2,
        A[1][0] * x0 + A[1][1] * x1 + A[1][2] * x2,
        A[2][0] * x0 + A[2][1] * x1 + A[2][2] * x2,
    )


def rmatvec(A, x) -> tuple[float, float, float]:
    """A^T x for a 3x3 A (rows) and a 3-vector x."""
    x0, x1, x2 = x
    return (
        A[0][0] * x0 + A[1][0] * x1 + A[2][0] * x2,
        A[0][1] * x0 + A[1][1] * x1 + A[2][1] * x2,
        A[0][2] * x0 + A[1][2] * x1 + A[2][2] * x2,
    )


def skew_apply(k, x) -> tuple[float, float, float]:
    """Omega(k) x with Omega = [[0, -ka, -kb], [ka, 0, -kc], [kb, kc, 0]]."""
    ka, kb, kc = k
    x0, x1, x2 = x
    return (-ka * x1 - kb * x2, ka * x0 - kc * x2, kb * x0 + kc * x1)
