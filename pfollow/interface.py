"""What the kinematic stage gives the dynamic stage and the engines: its output as CasADi
expressions (:class:`ReferenceExpressions`, what the stages are written in) and as numbers at
one instant (:class:`KinematicReference`, what the pinocchio engine records). Below both
:mod:`pfollow.control` and :mod:`pfollow.engines`, which both read these records."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from .path.curves import PathPoint

__all__ = ["KinematicReference", "ReferenceExpressions"]


class ReferenceExpressions(NamedTuple):
    """The kinematic stage's output as CasADi expressions (see ``symbolic``)."""

    v_ref: Any
    """theta_dot_ref (nv) [rad/s, m/s]."""
    a_ref: Any
    """theta_ddot_ref (nv), d theta_dot_ref / dt along the actual motion."""
    xi: Any
    """(s, q2, q3) [m]."""
    xi_d: Any
    """(s_d, q2d, q3d) [m]."""
    s_dot: Any
    """The foot point's actual rate [m/s]."""
    position: Any
    """The tool position p [m]."""
    point: PathPoint
    """The path and its frame at s."""
    task_error: Any
    """e_xi, followed by the orientation error for a 6-D task."""
    task_jacobian: Any
    """d(task)/dt = task_jacobian v (P J for the position task)."""
    orientation_error: Any
    """log3(R_d^T R) [rad] of a 6-D task, zeros for a position task."""
    margins: dict
    """Scale-free distances from each singularity, by name (0 at it); the controller
    refuses a state where one is below ``singular_tolerance``."""


@dataclass(frozen=True)
class KinematicReference:
    """The kinematic stage's output at one instant (:meth:`KinematicStage.reference`)."""

    s: float
    """The foot point's arc length [m]."""
    s_dot: float
    """Its actual rate [m/s]."""
    xi: np.ndarray
    """(s, q2, q3) [m]."""
    xi_d: np.ndarray
    """(s_d(t), q2d, q3d) [m]."""
    xi_dot_d: np.ndarray
    """d xi_d / dt = (s_d', 0, 0) [m/s]."""
    theta_dot_ref: np.ndarray
    """theta_dot_ref, eq. (27) [rad/s, m/s]."""
    theta_ddot_ref: np.ndarray
    """d theta_dot_ref / dt along the actual motion [rad/s^2, m/s^2]."""
    position: np.ndarray
    """The tool position p [m]."""
    point: PathPoint
    """The path and its frame at the foot point."""
    task_error: np.ndarray
    """e_xi, followed by the orientation error log3(R_d^T R) [rad] for a 6-D task."""
    task_jacobian: np.ndarray
    """d(task)/dt = task_jacobian v: P J = G^-1 Q^T J (eq. 25), 6 x nv for a 6-D task."""
    orientation_error: np.ndarray | None
    """log3(R_d^T R) [rad] of a 6-D task, None for a position task."""
    margins: dict[str, float]
    """The scale-free singularity margins, by name (0 at a singularity)."""

    @property
    def e_xi(self) -> np.ndarray:
        """xi - xi_d [m]."""
        return self.xi - self.xi_d
