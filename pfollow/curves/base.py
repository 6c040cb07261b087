"""The curve interface: a smooth 3-D path r(s) parametrised by arc length s [m].

A path frame at s is an orthonormal basis Q(s) = [T, U1, U2] (columns) with T = dr/ds, moving
as dQ/ds = Q Omega(s) with the skew matrix

    Omega = [[0, -k_a, -k_b],
             [k_a, 0, -k_c],
             [k_b, k_c, 0]].

For the Serret-Frenet frame (paper eqs. 7-11) U1 = N, U2 = B and (k_a, k_b, k_c) = (c, 0, tau),
so T' = c N, N' = -c T + tau B, B' = -tau N. (The paper writes eq. 10 as dQ/ds = Q K with K
acting on the stacked rows T, N, B; with Q's columns the matrix is K^T = Omega.)
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from ..exceptions import InvalidParameter


class PathPoint(NamedTuple):
    """The path and its moving frame at one arc length."""

    s: float
    """Arc length [m]."""
    position: np.ndarray
    """r(s) in the world frame [m]."""
    rotation: np.ndarray
    """Q(s) = [T, U1, U2] as columns; [T, N, B] for Serret-Frenet."""
    curvatures: tuple[float, float, float]
    """(k_a, k_b, k_c) of Omega [1/m]; (c, 0, tau) for Serret-Frenet."""
    curvature_rates: tuple[float, float, float]
    """d/ds of ``curvatures`` [1/m^2]."""


class Curve(ABC):
    """A smooth curve r(s) by arc length s on [s_min, s_max] (either end may be infinite)."""

    s_min: float = -math.inf
    s_max: float = math.inf
    projection_window: float = 10.0
    """Half-width [m] of arc length searched around a hint when Newton's method fails."""

    @abstractmethod
    def derivatives(self, s: float, order: int) -> list[np.ndarray]:
        """[r, r', ..., r^(order)] at s, derivatives by arc length (so |r'| = 1)."""

    def projection_terms(self, s: float) -> tuple[tuple, tuple, tuple]:
        """(r, r', r'') at s as tuples of floats, for the projection's Newton iterations.

        Curves with a closed form override this to avoid array allocations in the hot loop.
        """
        r, d1, d2 = self.derivatives(s, 2)
        return tuple(r.tolist()), tuple(d1.tolist()), tuple(d2.tolist())

    def frame_rows(self, s: float) -> tuple[tuple, tuple, tuple, tuple]:
        """(r, rows of Q, curvatures, curvature rates) at s, as floats: :meth:`frame` without
        arrays, for the controller's hot loop. Curves with a closed form override it."""
        pt = self.frame(s)
        rows = tuple(tuple(row) for row in pt.rotation.tolist())
        return tuple(pt.position.tolist()), rows, pt.curvatures, pt.curvature_rates

    def position(self, s: float) -> np.ndarray:
        """r(s) [m]."""
        return self.derivatives(s, 0)[0]

    def frame(self, s: float) -> PathPoint:
        """The Serret-Frenet frame at s (eqs. 7-9), from the first four derivatives.

        c = |r''|, N = r''/c, B = T x N, tau = (T x r'', r''')/c^2 (eq. 9),
        c' = (r'', r''')/c, tau' = (T x r'', r'''')/c^2 - 2 tau c'/c.
        """
        r, d1, d2, d3, d4 = self.derivatives(s, 4)
        c = float(np.linalg.norm(d2))
        if c <= 1e-12:
            raise InvalidParameter(
                f"the Serret-Frenet frame is undefined at s = {s:g} m: the curvature is zero"
            )
        n = d2 / c
        b = np.cross(d1, n)
        txd2 = np.cross(d1, d2)
        tau = float(txd2 @ d3) / c**2
        dc = float(d2 @ d3) / c
        dtau = float(txd2 @ d4) / c**2 - 2.0 * tau * dc / c
        return PathPoint(float(s), r, np.column_stack((d1, n, b)), (c, 0.0, tau), (dc, 0.0, dtau))

    def in_domain(self, s: float) -> bool:
        """Whether s lies on the curve."""
        return self.s_min <= s <= self.s_max
