"""A joint trajectory in place of the path: the reference of an excitation run.

The identification of an arm's parameters needs a motion that excites them
(:func:`pfollow.model.excitation_design.design_excitation`), and that motion is a joint
trajectory q_d(t), not a path with a timing law. This stage gives the dynamic laws what the
kinematic stage of eq. (27) gives them, from q_d(t) instead of the path:

    theta_dot_ref = q_d' + Kp (q_d - q),    theta_ddot_ref = q_d'' + Kp (q_d' - v),

Slotine and Li's joint-space reference (1987), so that every law of the cascade (eqs. 32,
36-37, 49) tracks the trajectory unchanged: with e = q - q_d, e_dot = v - theta_dot_ref =
e' + Kp e, the same error dynamics the laws give the path coordinates. The task error is e
[rad, m] with the identity as its Jacobian (the backstepping term -(P J)^T e_xi becomes -e).

There is no path: the path quantities of the stage's output (xi, xi_d, the foot point and
its frame) are NaN, the foot point's arc length s stays where it starts, and there is no
singularity (both margins 1). The tool position p is the arm's.
"""

from __future__ import annotations

import math
from typing import Any

import casadi as ca

from ..constants import constant
from ..exceptions import InvalidParameter, literal
from ..interface import Arm, ReferenceExpressions
from ..model.fourier_trajectory import FourierTrajectory
from ..model.robot import Robot
from ..path.timing import TimingLaw, TimingSample
from .kinematic import KinematicStage

__all__ = ["JointTrajectoryController"]


class Untimed(TimingLaw):
    """The timing law of a run without a path: s_d = 0 (the trajectory has its own clock)."""

    def expression(self, t: Any) -> Any:
        return 0.0 * t


def _nan(*shape: int) -> ca.DM:
    return ca.DM.nan(*shape)


class JointTrajectoryController(KinematicStage):
    """theta_dot_ref = q_d'(t) + Kp (q_d(t) - q) and its time derivative along the motion,
    theta_ddot_ref = q_d''(t) + Kp (q_d'(t) - v), for the joint trajectory ``trajectory``.

    Args:
        robot: the controller's model of the arm (one angle or length per joint).
        trajectory: q_d(t) (:class:`~pfollow.model.fourier_trajectory.FourierTrajectory`).
        Kp: positive definite gain, nv square (scalar, nv-vector or matrix) [1/s].
    """

    margin_order = ()

    def __init__(self, robot: Robot, trajectory: FourierTrajectory, Kp=1.0):
        if robot.nq != robot.nv:
            raise InvalidParameter(
                f"{literal(robot.name)} has continuous joints: a joint trajectory needs one "
                "angle per joint",
                name="robot",
            )
        if trajectory.nv != robot.nv:
            raise InvalidParameter(
                f"{trajectory.nv} joints, but {literal(robot.name)} has {robot.nv}",
                name="trajectory",
            )
        self.task_dimension = robot.nv
        super().__init__(robot, None, Untimed(), Kp, (0.0, 0.0), 0.0)  # type: ignore[arg-type]
        self.trajectory = trajectory

    @property
    def projection_window(self) -> float:
        """No foot point moves: unbounded."""
        return math.inf

    def symbolic_foot_point(self, p, s_hint) -> tuple:
        """(s_hint, 1): there is no path; s stays where it starts."""
        return s_hint, ca.SX(1.0)

    def search_foot_point(self, p, s_hint: float) -> float:
        return float(s_hint)

    def symbolic_desired_arc_length(self, t) -> TimingSample:
        """s_d = 0 and its rates (no path)."""
        return TimingSample(ca.SX(0.0), ca.SX(0.0), ca.SX(0.0))

    symbolic_planned_arc_length = symbolic_desired_arc_length

    def symbolic(self, arm: Arm, t, q, v, s) -> ReferenceExpressions:
        """The reference as CasADi expressions of the symbols t, q, v (s is unused)."""
        q_d, v_d, a_d = self.trajectory.symbolic(t)
        Kp = constant(self.Kp, "Kp")
        p, _, _ = arm.tool_jacobian(q, v)
        e = q - q_d
        return ReferenceExpressions(
            s=s,
            s_dot=ca.SX(0.0),
            xi=_nan(3),
            xi_d=_nan(3),
            xi_dot_d=ca.DM.zeros(3),
            theta_dot_ref=v_d - Kp @ e,
            theta_ddot_ref=a_d - Kp @ (v - v_d),
            p=p,
            r=_nan(3),
            rotation=_nan(3, 3),
            curvatures=_nan(3),
            curvature_rates=_nan(3),
            task_error=e,
            task_jacobian=ca.DM.eye(self.robot.nv),
            margin_jacobian=ca.SX(1.0),
            margin_path=ca.SX(1.0),
        )
