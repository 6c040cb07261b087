"""The parallel-transport (rotation-minimising, Bishop) frame along a curve."""

from __future__ import annotations

import math

import numpy as np

from .._linalg3 import cross
from ..exceptions import InvalidParameter
from .base import Curve, PathPoint


class ParallelTransport(Curve):
    """Bishop frame Q = [T, M1, M2] along ``curve``: dT/ds = k1 M1 + k2 M2,
    dM1/ds = -k1 T, dM2/ds = -k2 T, i.e. Omega = [[0, -k1, -k2], [k1, 0, 0], [k2, 0, 0]],
    (k_a, k_b, k_c) = (k1, k2, 0) with k1 = (r'', M1), k2 = (r'', M2) and
    dk1/ds = (r''', M1), dk2/ds = (r''', M2).

    Unlike Serret-Frenet it is defined on straight pieces and through inflection points.
    M1 is carried along the curve by the double reflection method (Wang, Juttler, Zheng, Liu,
    "Computation of rotation minimizing frames", ACM TOG 2008; global error O(h^4)) on nodes
    ``step`` apart, computed lazily from the reference point, and from the nearest node to s.

    Args:
        curve: the path.
        initial_normal: M1 at the reference point (s_min, or 0 on an unbounded curve); its
            component along T is removed. Default: the Serret-Frenet normal if the curvature
            is non-zero there, else the world axis most orthogonal to T.
        step: node spacing [m] (default min(length / 2000, 5 mm)).
    """

    def __init__(self, curve: Curve, initial_normal=None, step: float | None = None):
        self.curve = curve
        self.s_min, self.s_max = curve.s_min, curve.s_max
        self.projection_window = curve.projection_window
        self.s_ref = curve.s_min if math.isfinite(curve.s_min) else 0.0
        length = curve.length if math.isfinite(curve.length) else 10.0
        self.step = float(step) if step is not None else min(length / 2000.0, 0.005)
        if not self.step > 0:
            raise InvalidParameter(f"step: {step!r} must be > 0")
        _, t0, k0 = curve.derivatives(self.s_ref, 2)
        if initial_normal is None:
            m = k0 if np.linalg.norm(k0) > 1e-9 else np.eye(3)[int(np.argmin(np.abs(t0)))]
        else:
            m = np.asarray(initial_normal, dtype=float)
        m = m - (m @ t0) * t0
        if np.linalg.norm(m) < 1e-9:
            raise InvalidParameter("initial_normal: must not be parallel to the tangent")
        self._nodes = {0: m / np.linalg.norm(m)}

    # geometry is the curve's
    def _derivatives(self, s, order):
        return self.curve._derivatives(s, order)

    def derivatives(self, s, order):
        return self.curve.derivatives(s, order)

    def projection_terms(self, s):
        return self.curve.projection_terms(s)

    def _reflect(self, s0: float, m0: np.ndarray, s1: float) -> np.ndarray:
        r0, t0 = self.curve.derivatives(s0, 1)
        r1, t1 = self.curve.derivatives(s1, 1)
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

    def _node(self, k: int) -> np.ndarray:
        nodes = self._nodes
        if k in nodes:
            return nodes[k]
        j = max((i for i in nodes if i * k > 0 and abs(i) < abs(k)), key=abs, default=0)
        sign = 1 if k > j else -1
        m = nodes[j]
        for i in range(j + sign, k + sign, sign):
            m = self._reflect(self.s_ref + (i - sign) * self.step, m, self.s_ref + i * self.step)
            nodes[i] = m
        return m

    def normal(self, s: float) -> np.ndarray:
        """M1(s)."""
        k = round((s - self.s_ref) / self.step)
        s_k = self.s_ref + k * self.step
        m = self._node(k)
        return m if s == s_k else self._reflect(s_k, m, s)

    def _frame(self, s: float) -> PathPoint:
        r, t, d2, d3 = self.curve._derivatives(s, 3)
        m1 = self.normal(s)
        m2 = np.array(cross(t.tolist(), m1.tolist()))
        k = (float(d2 @ m1), float(d2 @ m2), 0.0)
        dk = (float(d3 @ m1), float(d3 @ m2), 0.0)
        return PathPoint(float(s), r, np.column_stack((t, m1, m2)), k, dk)

    def check_frame(self, samples: int = 400) -> None:
        return None  # defined everywhere

    def __repr__(self) -> str:
        return f"ParallelTransport({self.curve!r})"
