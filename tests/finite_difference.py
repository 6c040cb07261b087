"""One central finite-difference harness, reused for every derivative check."""

from collections.abc import Callable

import numpy as np


def derivative(f: Callable[[float], np.ndarray], x: float, h: float = 1e-5) -> np.ndarray:
    """d f / d x at x, fourth-order central difference (error O(h^4))."""
    return (
        -np.asarray(f(x + 2 * h))
        + 8 * np.asarray(f(x + h))
        - 8 * np.asarray(f(x - h))
        + np.asarray(f(x - 2 * h))
    ) / (12 * h)


def frame_equation_errors(curve, s: float, h: float = 1e-4) -> tuple[float, float]:
    """The largest errors of a path frame's equations at s, by :func:`derivative`:
    |dQ/ds - Q Omega| and |d(k_a, k_b, k_c)/ds - curvature_rates|, with Omega the skew matrix
    of the curvatures (pfollow.path.curves.base)."""
    pt = curve.frame(s)
    ka, kb, kc = pt.curvatures
    omega = np.array([[0, -ka, -kb], [ka, 0, -kc], [kb, kc, 0]])
    dQ = derivative(lambda x: curve.frame(x).rotation, s, h)
    dk = derivative(lambda x: np.array(curve.frame(x).curvatures), s, h)
    return float(np.abs(dQ - pt.rotation @ omega).max()), float(
        np.abs(dk - np.array(pt.curvature_rates)).max()
    )
