"""Orthogonal projection of a point onto a curve: the s with (T(s), p - r(s)) = 0 (eq. 12)."""

from __future__ import annotations

import math

import numpy as np

from ..exceptions import ProjectionError
from .base import Curve


def project(
    curve: Curve,
    p: np.ndarray,
    s_hint: float,
    *,
    tol: float = 1e-13,
    max_iter: int = 25,
    samples: int = 256,
) -> float:
    """The arc length s of the foot point of ``p`` on ``curve``, near ``s_hint``.

    Newton's method on f(s) = (r'(s), p - r(s)), f'(s) = (r'', p - r) - 1, warm-started at
    ``s_hint``; it converges quadratically while the point is nearer to the curve than the
    local centre of curvature (f' < 0, a local minimum of the distance). If it does not, the
    curve is sampled over ``s_hint +- curve.projection_window`` and Newton restarts from the
    nearest sample. Raises :class:`ProjectionError` if no foot point is found on the curve.
    """
    p = np.asarray(p, dtype=float)
    s = _newton(curve, p, float(s_hint), tol, max_iter)
    if s is not None:
        return s
    lo = max(curve.s_min, s_hint - curve.projection_window)
    hi = min(curve.s_max, s_hint + curve.projection_window)
    grid = np.linspace(lo, hi, samples)
    dist = [float(np.sum((curve.position(si) - p) ** 2)) for si in grid]
    for i in np.argsort(dist)[:3]:
        s = _newton(curve, p, float(grid[i]), tol, max_iter)
        if s is not None:
            return s
    raise ProjectionError(
        f"no orthogonal projection of the point {p.tolist()} onto the path near "
        f"s = {s_hint:g} m (searched s in [{lo:g}, {hi:g}] m): the point is beyond an end of "
        "the path or at a centre of curvature"
    )


def _newton(curve: Curve, p: np.ndarray, s: float, tol: float, max_iter: int) -> float | None:
    for _ in range(max_iter):
        r, d1, d2 = curve.derivatives(s, 2)
        d = p - r
        f = float(d1 @ d)
        fp = float(d2 @ d) - 1.0
        if fp >= -1e-9:  # not a minimum of the distance: the point is past a centre of curvature
            return None
        step = -f / fp
        s += step
        if not curve.in_domain(s) or not math.isfinite(s):
            return None
        if abs(step) <= tol * max(1.0, abs(s)):
            return s
    return None
