"""The parallel-transport (rotation-minimising, Bishop) frame along a curve."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np

from ...exceptions import InvalidParameter
from .base import Curve, PathPoint
from .table import tabulated

UNBOUNDED_RANGE = 50.0
"""On an unbounded side, the frame is tabulated this far [m] from the reference point (and
at least four projection windows); beyond, M1 is held at the table's end value."""
TABLE_STEP = 0.01
"""Spacing [m] of the normal's table (at least the node spacing)."""


class ParallelTransport(Curve):
    """Bishop frame Q = [T, M1, M2] along ``curve``: dT/ds = k1 M1 + k2 M2,
    dM1/ds = -k1 T, dM2/ds = -k2 T, i.e. Omega = [[0, -k1, -k2], [k1, 0, 0], [k2, 0, 0]],
    (k_a, k_b, k_c) = (k1, k2, 0) with k1 = (r'', M1), k2 = (r'', M2) and
    dk1/ds = (r''', M1), dk2/ds = (r''', M2).

    Unlike Serret-Frenet it is defined on straight pieces and through inflection points.
    M1 is carried along the curve by the double reflection method (Wang, Juttler, Zheng, Liu,
    "Computation of rotation minimizing frames", ACM TOG 2008; global error O(h^4)) on nodes
    ``step`` apart from the reference point, once, at construction. The frame's expression
    interpolates those normals (:func:`~pfollow.path.curves.table.tabulated`, every
    :data:`TABLE_STEP`) and makes the result orthonormal to T(s): M1 = (m - (m, T) T) / |.|,
    M2 = T x M1.

    Args:
        curve: the path.
        initial_normal: M1 at the reference point (s_min, or 0 on an unbounded curve); its
            component along T is removed. Default: the Serret-Frenet normal if the curvature
            is non-zero there, else the world axis most orthogonal to T.
        step: node spacing [m] (default min(length / 2000, 5 mm)).
    """

    frenet = False

    def __init__(self, curve: Curve, initial_normal=None, step: float | None = None):
        self.curve = curve
        self.s_min, self.s_max = curve.s_min, curve.s_max
        self.projection_window = curve.projection_window
        self.s_ref = curve.s_min if math.isfinite(curve.s_min) else 0.0
        length = curve.length if math.isfinite(curve.length) else 10.0
        self.step = float(step) if step is not None else min(length / 2000.0, 0.005)
        if not (math.isfinite(self.step) and self.step > 0):
            raise InvalidParameter(f"{step!r} must be a number > 0 [m]", name="step")
        _, t0, k0 = curve.derivatives(self.s_ref, 2)
        if initial_normal is None:
            m = k0 if np.linalg.norm(k0) > 1e-9 else np.eye(3)[int(np.argmin(np.abs(t0)))]
        else:
            m = np.asarray(initial_normal, dtype=float)
            if m.shape != (3,) or not np.all(np.isfinite(m)):
                raise InvalidParameter(
                    f"expected three finite numbers, got {initial_normal!r}", name="initial_normal"
                )
        m = m - (m @ t0) * t0
        if np.linalg.norm(m) < 1e-9:
            raise InvalidParameter("must not be parallel to the tangent", name="initial_normal")
        reach = max(UNBOUNDED_RANGE, 4.0 * self.projection_window)
        lo = curve.s_min if math.isfinite(curve.s_min) else self.s_ref - reach
        hi = curve.s_max if math.isfinite(curve.s_max) else self.s_ref + reach
        self.table_range = (lo, hi)
        """The arc lengths [m] over which M1 is tabulated."""
        s_nodes, normals = self._nodes(m / np.linalg.norm(m), lo, hi)
        every = max(1, round(TABLE_STEP / self.step))
        keep = np.unique(np.r_[np.arange(0, len(s_nodes), every), len(s_nodes) - 1])
        self._normal = tabulated("pfollow_bishop_normal", s_nodes[keep], normals[keep])

    def _nodes(self, m0: np.ndarray, lo: float, hi: float) -> tuple[np.ndarray, np.ndarray]:
        """The normal at nodes ``step`` apart on [lo, hi], carried from the reference point."""
        forward = self.s_ref + self.step * np.arange(0, math.ceil((hi - self.s_ref) / self.step))
        backward = self.s_ref - self.step * np.arange(1, math.ceil((self.s_ref - lo) / self.step))
        parts_s, parts_m = [], []
        for grid in (np.r_[forward, hi], np.r_[self.s_ref, backward, lo]):
            grid = grid[(grid >= lo) & (grid <= hi)]
            r, t = self.curve.derivatives_at(grid, 1)
            carried = [m0]
            for j in range(1, len(grid)):
                carried.append(_reflect(r[j - 1], t[j - 1], carried[-1], r[j], t[j]))
            parts_s.append(grid)
            parts_m.append(np.array(carried))
        s = np.r_[parts_s[1][:0:-1], parts_s[0]]
        normals = np.vstack((parts_m[1][:0:-1], parts_m[0]))
        order = np.argsort(s, kind="stable")
        s, normals = s[order], normals[order]
        unique = np.r_[True, np.diff(s) > 1e-12]
        return s[unique], normals[unique]

    # geometry is the curve's
    def expression(self, s):
        return self.curve.expression(s)

    def symbolic_derivatives(self, s, order: int) -> list:
        return self.curve.symbolic_derivatives(s, order)

    def symbolic_frame(self, s) -> PathPoint:
        """The Bishop frame at s as CasADi expressions (see the class's text); beyond a
        finite end the end's frame, moved along the tangent, with zero curvatures."""
        curve = self.curve
        r, d1, d2, d3 = curve.frame_terms(s)
        T = d1 if curve.unit_speed else d1 / ca.norm_2(d1)
        lo, hi = self.table_range
        m = self._normal(ca.fmin(ca.fmax(self.inside(s), lo), hi))
        m = m - ca.dot(m, T) * T
        M1 = m / ca.norm_2(m)
        M2 = ca.cross(T, M1)
        beyond = ca.logic_or(s < self.s_min, s > self.s_max)

        def held(x):
            return ca.if_else(beyond, 0.0, x)

        k = (held(ca.dot(d2, M1)), held(ca.dot(d2, M2)), ca.SX(0.0))
        dk = (held(ca.dot(d3, M1)), held(ca.dot(d3, M2)), ca.SX(0.0))
        return PathPoint(s, r, ca.horzcat(T, M1, M2), k, dk)

    def normal(self, s: float) -> np.ndarray:
        """M1(s)."""
        return self.frame(s).rotation[:, 1]

    def check_frame(self, samples: int = 400) -> None:
        return None  # defined everywhere

    def __repr__(self) -> str:
        return f"ParallelTransport({self.curve!r})"


def _reflect(r0, t0, m0, r1, t1) -> np.ndarray:
    """M1 at the node (r1, t1) from (r0, t0, m0): the double reflection."""
    v1 = r1 - r0
    c1 = v1 @ v1
    if c1 < 1e-300:
        return m0
    m_l = m0 - (2.0 / c1) * (v1 @ m0) * v1
    t_l = t0 - (2.0 / c1) * (v1 @ t0) * v1
    v2 = t1 - t_l
    c2 = v2 @ v2
    m1 = m_l if c2 < 1e-300 else m_l - (2.0 / c2) * (v2 @ m_l) * v2
    m1 = m1 - (m1 @ t1) * t1  # remove round-off drift
    return m1 / np.linalg.norm(m1)
