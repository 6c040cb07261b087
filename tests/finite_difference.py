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
