"""Orthogonal projection of a point onto a curve: the s with (T(s), p - r(s)) = 0 (eq. 12)."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...exceptions import ProjectionError
from .base import Curve

NEWTON_ITERATIONS = 2
"""Newton steps of the projection per evaluation, from the predicted foot point (s + s_dot dt,
off by O(dt^2)). One step is not enough at larger steps: rtr_spline (dt = 5 ms) then fell
back to the sampled search 147 times in 12 s; with two, never."""
PROJECTION_TOLERANCE = 1e-9
"""Largest last Newton step [m, relative above 1 m] for a converged projection."""


def project(
    curve: Curve,
    p: np.ndarray,
    s_hint: float,
    *,
    tol: float = 1e-14,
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
    if not isinstance(p, (list, tuple)):
        p = np.asarray(p, dtype=float).tolist()
    s = _newton(curve, p, float(s_hint), tol, max_iter)
    if s is not None:
        return s
    lo = s_hint - curve.projection_window
    hi = s_hint + curve.projection_window
    grid = np.linspace(lo, hi, samples)
    dist = [float(np.sum((curve.position(si) - np.array(p)) ** 2)) for si in grid]
    for i in np.argsort(dist)[:3]:
        s = _newton(curve, p, float(grid[i]), tol, max_iter)
        if s is not None:
            return s
    raise ProjectionError(
        f"no orthogonal projection of the point {list(p)} onto the path near "
        f"s = {s_hint:g} m (searched s in [{lo:g}, {hi:g}] m): the point is at or beyond a "
        "centre of curvature of the path"
    )


def _newton(curve: Curve, p: tuple, s: float, tol: float, max_iter: int) -> float | None:
    """Newton's method in floats. Convergence is quadratic, so once a step is below
    sqrt(tol) the error left after it, of order c * step^2, is below tol: accept then."""
    px, py, pz = p
    accept = math.sqrt(tol)
    for _ in range(max_iter):
        (rx, ry, rz), (tx, ty, tz), (nx, ny, nz) = (d.tolist() for d in curve.derivatives(s, 2))
        dx, dy, dz = px - rx, py - ry, pz - rz
        f = tx * dx + ty * dy + tz * dz
        fp = nx * dx + ny * dy + nz * dz - 1.0
        if fp >= -1e-9:  # not a minimum of the distance: the point is past a centre of curvature
            return None
        step = -f / fp
        s += step
        if math.isnan(s):  # (a finite curve extends along its end tangents: any s is valid)
            return None
        if abs(step) <= accept * (abs(s) if abs(s) > 1.0 else 1.0):
            return s
    return None


def foot_point(curve: Curve, p, s_hint) -> tuple:
    """(s, converged): Newton on (T(s), p - r(s)) = 0 from ``s_hint``, a fixed number of
    steps (:data:`NEWTON_ITERATIONS`), so that it traces. Converged: every iterate at a
    minimum of the distance, the last step below :data:`PROJECTION_TOLERANCE`, and s within
    the curve's projection window of the hint (as :func:`project`, which an engine calls
    when this has not converged)."""
    sym = ca.SX.sym("s")
    terms = ca.Function("pfollow_terms", [sym], curve.symbolic_derivatives(sym, 2))
    s, step, minimum = s_hint, ca.SX(0.0), ca.SX(1.0)
    for _ in range(NEWTON_ITERATIONS):
        r, d1, d2 = terms(s)
        f = ca.dot(d1, p - r)
        fp = ca.dot(d2, p - r) - 1.0
        minimum = ca.logic_and(minimum, fp < -1e-9)
        step = -f / fp
        s = s + step
    scale = ca.fmax(1.0, ca.fabs(s))
    converged = ca.logic_and(minimum, ca.fabs(step) <= PROJECTION_TOLERANCE * scale)
    converged = ca.logic_and(converged, ca.fabs(s - s_hint) <= curve.projection_window)
    return s, converged
