"""The circular helix, the paper's path (eq. 60)."""

from __future__ import annotations

import math
from typing import Literal

import casadi as ca
from pydantic import Field

from ...exceptions import InvalidParameter
from ...schema import PathSection, register
from .base import Curve, check_lengths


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
            raise InvalidParameter(f"{radius:g} must be a finite number > 0", name="radius")
        check_lengths("radius", radius)
        check_lengths("pitch", pitch)
        self.radius = radius
        self.pitch = pitch
        self._b = pitch / (2.0 * math.pi)
        self._L = math.hypot(radius, self._b)
        self.curvature = radius / self._L**2
        self.torsion = self._b / self._L**2
        self.projection_window = math.pi * self._L  # half a turn

    def expression(self, s):
        phi = s / self._L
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
