"""The circular helix, the paper's path (eq. 60)."""

from __future__ import annotations

import math
from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..exceptions import InvalidParameter
from ..schema import PathSection, register
from .base import Curve, PathPoint, check_lengths


class Helix(Curve):
    """r(s) = (a cos(s/L), a sin(s/L), b s/L), L = sqrt(a^2 + b^2), about the world z axis.

    Curvature c = a / L^2, torsion tau = b / L^2 (constant). Serret-Frenet frame (paper
    section 9): T = (-a sin, a cos, b)/L, N = (-cos, -sin, 0) (towards the axis),
    B = T x N = (b sin, -b cos, a)/L.

    Args:
        radius: a [m], > 0.
        pitch: rise per turn 2 pi b [m]; negative for a left-handed helix.

    The paper's helix (eq. 60) is ``Helix(radius=1, pitch=2*pi)``: c = tau = 1/2.
    """

    def __init__(self, radius: float = 1.0, pitch: float = 2.0 * math.pi):
        radius, pitch = float(radius), float(pitch)
        if not (math.isfinite(radius) and radius > 0.0):
            raise InvalidParameter(f"radius: {radius:g} must be a finite number > 0")
        check_lengths("radius", radius)
        check_lengths("pitch", pitch)
        self.radius = radius
        self.pitch = pitch
        self._b = pitch / (2.0 * math.pi)
        self._L = math.hypot(radius, self._b)
        self.curvature = radius / self._L**2
        self.torsion = self._b / self._L**2
        self.projection_window = math.pi * self._L  # half a turn
        self._inv_L = 1.0 / self._L
        self._a_L, self._a_L2, self._b_L = radius / self._L, radius / self._L**2, self._b / self._L
        self._k, self._dk = (self.curvature, 0.0, self.torsion), (0.0, 0.0, 0.0)

    def _derivatives(self, s: float, order: int) -> list[np.ndarray]:
        a, b, L = self.radius, self._b, self._L
        phi = s / L
        cs, sn = math.cos(phi), math.sin(phi)
        out = [np.array([a * cs, a * sn, b * phi])]
        # d^k/ds^k of (a cos, a sin) cycles through (-sin, cos), (-cos, -sin), (sin, -cos), ...
        cyc = ((-sn, cs), (-cs, -sn), (sn, -cs), (cs, sn))
        for k in range(1, order + 1):
            x, y = cyc[(k - 1) % 4]
            scale = a / L**k
            out.append(np.array([scale * x, scale * y, b / L if k == 1 else 0.0]))
        return out

    def projection_terms(self, s: float) -> tuple[tuple, tuple, tuple]:
        phi = s * self._inv_L
        cs, sn = math.cos(phi), math.sin(phi)
        a, aL, aL2 = self.radius, self._a_L, self._a_L2
        return (
            (a * cs, a * sn, self._b * phi),
            (-aL * sn, aL * cs, self._b_L),
            (-aL2 * cs, -aL2 * sn, 0.0),
        )

    def frame_rows(self, s: float) -> tuple[tuple, tuple, tuple, tuple]:
        phi = s * self._inv_L
        cs, sn = math.cos(phi), math.sin(phi)
        a, aL, bL = self.radius, self._a_L, self._b_L
        rows = ((-aL * sn, -cs, bL * sn), (aL * cs, -sn, -bL * cs), (bL, 0.0, aL))
        return (a * cs, a * sn, self._b * phi), rows, self._k, self._dk

    def _frame(self, s: float) -> PathPoint:
        r, rows, k, dk = self.frame_rows(s)
        return PathPoint(float(s), np.array(r), np.array(rows), k, dk)

    def expression(self, s):
        phi = s * self._inv_L
        return ca.vertcat(self.radius * ca.cos(phi), self.radius * ca.sin(phi), self._b * phi)

    def __repr__(self) -> str:
        return f"Helix(radius={self.radius:g}, pitch={self.pitch:g})"


class HelixPath(PathSection):
    """``path.kind: helix``: a circular helix about the z axis of its placement (eq. 60:
    radius 1, pitch 2 pi)."""

    kind: Literal["helix"]
    radius: float = Field(1.0, gt=0)
    pitch: float = 2.0 * math.pi


register("path", HelixPath, lambda c, ctx: Helix(radius=c.radius, pitch=c.pitch))
