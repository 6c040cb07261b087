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
