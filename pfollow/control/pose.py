"""The kinematic stage for a 6-joint arm: the path plus a tool orientation (a 6-D task)."""

from __future__ import annotations

import casadi as ca

from ..constants import constant
from ..exceptions import InvalidParameter
from ..interface import Arm, ReferenceExpressions, point_outputs
from ..model.robot import Robot
from ..path.curves import Curve, rotation_matrix
from ..path.timing import TimingLaw
from ..rotation import log3
from .kinematic import (
    ORTHOGONAL,
    KinematicStage,
    margin_message,
    task_reference,
)
from .redundancy import NullSpace, resolve_null_space

ORIENTATION_MODES = ("constant", "path_frame")


class PoseKinematicController(KinematicStage):
    """Eq. (27) extended to the task chi = (s, q2, q3, e_R), e_R = log3(R_d^T R) [rad].

    R is the tool's rotation; the desired one is R_d = R_c (``"constant"``) or R_d = Q(s) R_c
    (``"path_frame"``: the tool axes a fixed rotation R_c of the path frame [T, U1, U2]). With
    the tool's world angular velocity omega = J_w v and the frame's, omega_d = Q w s_dot, where
    w = (k_c, -k_b, k_a) is the axial vector of Omega, the error rate is

        d e_R / dt = Jlog3(R_e) R^T (omega - omega_d),   R_e = R_d^T R,

    so chi_dot = A v with A = [P J_p ; Jlog3(R_e) R^T (J_w - Q w (P J_p)_1)], P the orthogonal
    form of :mod:`pfollow.path.kinematics`. The reference is theta_dot_ref = A^-1 (chi_dot_d -
    Kp e_chi), e_chi = (xi - xi_d, e_R), chi_dot_d = (s_d', 0, 0, 0, 0, 0): the closed loop
    e_chi' = -Kp e_chi holds for position and orientation (on a redundant arm A^-1 is the right
    inverse A^#, plus a motion in A's null space). theta_ddot_ref is its exact derivative
    along the actual motion, by automatic differentiation.

    Args:
        robot: an arm of 6 joints or more (more: redundant, :mod:`pfollow.control.redundancy`).
        curve, timing, offsets: as :class:`KinematicController`.
        Kp: positive definite 6x6 gain (scalar, 6 values or a matrix).
        orientation: ``"constant"`` or ``"path_frame"``.
        rotation: R_c, roll-pitch-yaw [rad] or a 3x3 matrix.
        null_space: a redundant arm's resolution (as :class:`KinematicController`).
    """

    task_dimension = 6
    margin_order = ("path", "jacobian")

    def __init__(
        self,
        robot: Robot,
        curve: Curve,
        timing: TimingLaw,
        Kp=1.0,
        offsets=(0.0, 0.0),
        orientation: str = "path_frame",
        rotation=(0.0, 0.0, 0.0),
        singular_tolerance: float = 1e-6,
        null_space: NullSpace | None = None,
    ):
        if orientation not in ORIENTATION_MODES:
            raise InvalidParameter(
                f"{orientation!r} is not one of {ORIENTATION_MODES}", name="orientation"
            )
        super().__init__(robot, curve, timing, Kp, offsets, singular_tolerance)
        self.null_space = resolve_null_space(
            robot, 6, "a path with a tool orientation", null_space, name="orientation"
        )
        self.orientation = orientation
        self.R_c = rotation_matrix(rotation)

    def singularity_message(self, margin: str, value: float, xi) -> str:
        """What :class:`SingularConfiguration` says when ``margin`` is ``value`` at xi."""
        if margin == "jacobian":
            return f"the 6-D task Jacobian is singular (|det A|/prod|A_i| = {value:.3g})"
        if margin != "path":
            return margin_message(margin, value)
        return f"the tool is at a centre of curvature of the path (h = {value:.3g})"

    def symbolic(self, arm: Arm, t, q, v, s) -> ReferenceExpressions:
        """The 6-D task as CasADi expressions of t, q, v and the foot point s (as
        :meth:`KinematicController.symbolic`). e_R = log3(R_d^T R)
        (:func:`pfollow.rotation.log3`); the task Jacobian A = d chi / dt / v by automatic
        differentiation (the orientation rows are the
        Jacobian in v of d e_R / dt = ``arm.time_derivative(e_R)``, which equals the closed form
        Jlog3(R_e) R^T (omega - omega_d)), and theta_ddot_ref exactly, by automatic
        differentiation along the motion."""
        p, J6, _ = arm.tool_jacobian(q, v)
        R = arm.tool_pose(q)[0]
        J = J6[:3, :]
        coords = self.symbolic_coordinates(p, s)
        pt, h = coords.point, coords.h
        Q = pt.rotation
        A_pos = ORTHOGONAL.matrix(coords) @ J
        R_c = constant(self.R_c, "R_c")
        R_d = R_c if self.orientation == "constant" else Q @ R_c
        e_R = log3(R_d.T @ R)
        s_dot = A_pos[0, :] @ v
        # d e_R / dt is linear in v: its Jacobian in v is the orientation rows of A
        A_ori = ca.jacobian(arm.time_derivative(e_R, t, q, v, s, s_dot), v)
        A = ca.vertcat(A_pos, A_ori)
        sd = self.symbolic_desired_arc_length(t)
        xi = coords.xi
        xi_d = ca.vertcat(sd.s, *self.offsets)
        e = ca.vertcat(xi - xi_d, e_R)
        w = ca.vertcat(sd.s_dot, ca.DM.zeros(5)) - constant(self.Kp, "Kp") @ e
        v_ref, a_ref, margin = task_reference(
            arm, self.robot, self.null_space, A, w, (t, q, v, s, s_dot)
        )
        return ReferenceExpressions(
            **point_outputs(pt),
            theta_dot_ref=v_ref,
            theta_ddot_ref=a_ref,
            xi=xi,
            xi_d=xi_d,
            xi_dot_d=ca.vertcat(sd.s_dot, 0.0, 0.0),
            s_dot=s_dot,
            p=p,
            task_error=e,
            task_jacobian=A,
            orientation_error=e_R,
            margin_jacobian=margin,
            margin_path=h,
        )
