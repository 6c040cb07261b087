"""A curve placed in the world by a rigid transform."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...exceptions import InvalidParameter
from .base import Curve, PathPoint, check_lengths


def rotation_matrix(rotation) -> np.ndarray:
    """A 3x3 rotation from roll-pitch-yaw angles [rad] (R = Rz(yaw) Ry(pitch) Rx(roll)) or from
    a 3x3 matrix, checked to be orthonormal with determinant 1."""
    R = np.asarray(rotation, dtype=float)
    if R.shape == (3,):
        cr, sr = np.cos(R[0]), np.sin(R[0])
        cp, sp = np.cos(R[1]), np.sin(R[1])
        cy, sy = np.cos(R[2]), np.sin(R[2])
        Rx = np.array([[1, 0, 0], [0, cr, -sr], [0, sr, cr]])
        Ry = np.array([[cp, 0, sp], [0, 1, 0], [-sp, 0, cp]])
        Rz = np.array([[cy, -sy, 0], [sy, cy, 0], [0, 0, 1]])
        return Rz @ Ry @ Rx
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise InvalidParameter(
            f"expected [roll, pitch, yaw] in rad or a 3x3 matrix, got {rotation!r}", name="rotation"
        )
    if not (np.allclose(R.T @ R, np.eye(3), atol=1e-9) and np.linalg.det(R) > 0):
        raise InvalidParameter(
            "the matrix is not a rotation (R^T R = I, det R = 1)", name="rotation"
        )
    return R


class Placed(Curve):
    """``curve`` moved by r -> R r + origin: frames rotate, curvatures are unchanged.

    Args:
        curve: the curve in its own frame.
        origin: translation [m].
        rotation: roll-pitch-yaw [rad] or a 3x3 rotation matrix.
    """

    def __init__(self, curve: Curve, origin: Sequence[float] = (0.0, 0.0, 0.0), rotation=(0, 0, 0)):
        self.curve = curve
        self.origin = np.asarray(origin, dtype=float)
        if self.origin.shape != (3,):
            raise InvalidParameter(f"expected three coordinates, got {origin!r}", name="origin")
        check_lengths("origin", self.origin)
        self.R = rotation_matrix(rotation)
        self.s_min, self.s_max = curve.s_min, curve.s_max
        self.projection_window = curve.projection_window
        self.frenet, self.unit_speed = curve.frenet, curve.unit_speed

    def expression(self, s):
        return ca.DM(self.R) @ self.curve.expression(s) + ca.DM(self.origin)

    def symbolic_frame(self, s) -> PathPoint:
        pt = self.curve.symbolic_frame(s)
        R = ca.DM(self.R)
        position = R @ pt.position + ca.DM(self.origin)
        return PathPoint(s, position, R @ pt.rotation, pt.curvatures, pt.curvature_rates)

    def __repr__(self) -> str:
        return f"Placed({self.curve!r}, origin={self.origin.tolist()})"
