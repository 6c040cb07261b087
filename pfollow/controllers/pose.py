"""The kinematic stage for a 6-joint arm: the path plus a tool orientation (a 6-D task)."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pinocchio as pin

from ..curves import Curve, PathPoint, project, rotation_matrix
from ..exceptions import InvalidParameter, SingularConfiguration
from ..path_kinematics import PathCoordinates
from ..robot import Robot
from ..state import ArmState
from ..timing import TimingLaw
from .kinematic import (
    KinematicReference,
    KinematicStage,
    ReferenceExpressions,
    jacobian_ratio,
    time_derivative,
)

ORIENTATION_MODES = ("constant", "path_frame")


class PoseKinematicController(KinematicStage):
    """Eq. (27) extended to the task chi = (s, q2, q3, e_R), e_R = log3(R_d^T R) [rad].

    R is the tool's rotation; the desired one is R_d = R_c (``"constant"``) or R_d = Q(s) R_c
    (``"path_frame"``: the tool axes a fixed rotation R_c of the path frame [T, U1, U2]). With
    the tool's world angular velocity omega = J_w v and the frame's, omega_d = Q w s_dot, where
    w = (k_c, -k_b, k_a) is the axial vector of Omega, the error rate is

        d e_R / dt = Jlog3(R_e) R^T (omega - omega_d),   R_e = R_d^T R,

    so chi_dot = A v with A = [P J_p ; Jlog3(R_e) R^T (J_w - Q w (P J_p)_1)], P the orthogonal
    form of :mod:`pfollow.path_kinematics`. The reference is theta_dot_ref = A^-1 (chi_dot_d -
    Kp e_chi), e_chi = (xi - xi_d, e_R), chi_dot_d = (s_d', 0, 0, 0, 0, 0): the closed loop
    e_chi' = -Kp e_chi holds for position and orientation. theta_ddot_ref is its derivative along
    the actual motion, by a central difference along the flow (q (+) h v, t + h), error O(h^2).

    Args:
        robot: a 6-joint arm.
        curve, timing, offsets: as :class:`KinematicController`.
        Kp: positive definite 6x6 gain (scalar, 6 values or a matrix).
        orientation: ``"constant"`` or ``"path_frame"``.
        rotation: R_c, roll-pitch-yaw [rad] or a 3x3 matrix.
        fd_step: h [s] of the derivative along the flow.
    """

    task_dimension = 6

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
        fd_step: float = 1e-6,
    ):
        if robot.nv != 6:
            raise InvalidParameter(
                f"orientation: a path with a tool orientation is a 6-D task "
                f"and needs 6 joints; {robot.name} has {robot.nv}"
            )
        if orientation not in ORIENTATION_MODES:
            raise InvalidParameter(
                f"orientation: {orientation!r} is not one of {ORIENTATION_MODES}"
            )
        super().__init__(robot, curve, timing, Kp, offsets, singular_tolerance)
        self.orientation = orientation
        self.R_c = rotation_matrix(rotation)
        self.fd_step = float(fd_step)

    def symbolic(self, arm, t, q, v, s) -> ReferenceExpressions:
        """The 6-D task as CasADi expressions of t, q, v and the foot point s (as
        :meth:`KinematicController.symbolic`). e_R = log3(R_d^T R) (:func:`log3`); the task
        Jacobian A = d chi / dt / v by automatic differentiation (the orientation rows are
        d e_R/dq q_dot + d e_R/ds s_dot, the closed form Jlog3(R_e) R^T (omega - omega_d) of
        the numeric form), and theta_ddot_ref exactly, by automatic differentiation along the
        motion (the numeric form's central difference is O(h^2))."""
        p, J6, _ = arm.tool_jacobian(q, v)
        R = arm.tool_pose(q)[0]
        J = J6[:3, :]
        pt, rho, _, h, G_inv = self.symbolic_coordinates(p, s)
        Q = pt.rotation
        q2, q3 = rho[1], rho[2]
        A_pos = G_inv @ Q.T @ J
        R_c = ca.DM(self.R_c)
        R_d = R_c if self.orientation == "constant" else Q @ R_c
        e_R = log3(R_d.T @ R)
        q_dot_of_v = ca.jacobian(arm.configuration_rate(q, v), v)  # dq/dt = this v
        A_ori = ca.jacobian(e_R, q) @ q_dot_of_v + ca.jacobian(e_R, s) @ A_pos[0, :]
        A = ca.vertcat(A_pos, A_ori)
        sd = self.symbolic_desired_arc_length(t)
        xi = ca.vertcat(s, q2, q3)
        xi_d = ca.vertcat(sd.s, *self.offsets)
        e = ca.vertcat(xi - xi_d, e_R)
        w = ca.vertcat(sd.s_dot, ca.DM.zeros(5)) - ca.DM(self.Kp) @ e
        v_ref = ca.solve(A, w)
        s_dot = A_pos[0, :] @ v
        q_dot = arm.configuration_rate(q, v)
        return ReferenceExpressions(
            v_ref=v_ref,
            a_ref=time_derivative(v_ref, t, q, s, q_dot, s_dot),
            xi=xi,
            xi_d=xi_d,
            s_dot=s_dot,
            position=p,
            point=pt,
            task_error=e,
            task_jacobian=A,
            orientation_error=e_R,
            margins={"jacobian": jacobian_ratio(A), "path": h},
        )

    def _task(self, t: float, q: np.ndarray, s_hint: float):
        """(theta_dot_ref, A, e_chi, coordinates, frame, p, s_d sample)."""
        p, R, J = self.robot.tool_pose(q)
        s = project(self.curve, p, s_hint)
        point = self.curve.frame(s)
        Q = point.rotation
        rho = Q.T @ (p - point.position)
        ka, kb, kc = point.curvatures
        beta = np.array([-ka * rho[1] - kb * rho[2], -kc * rho[2], kc * rho[1]])
        h = 1.0 + beta[0]
        if h < self.singular_tolerance:
            raise SingularConfiguration(
                t, f"the tool is at a centre of curvature of the path (h = {h:.3g})"
            )
        Ginv = np.array([[1.0 / h, 0, 0], [-beta[1] / h, 1, 0], [-beta[2] / h, 0, 1]])
        A_pos = Ginv @ Q.T @ J[:3]
        R_d = self.R_c if self.orientation == "constant" else Q @ self.R_c
        R_e = R_d.T @ R
        e_R = pin.log3(R_e)
        omega_frame = (
            Q @ np.array([kc, -kb, ka]) if self.orientation == "path_frame" else np.zeros(3)
        )
        A_ori = pin.Jlog3(R_e) @ R.T @ (J[3:] - np.outer(omega_frame, A_pos[0]))
        A = np.vstack((A_pos, A_ori))
        norms = np.linalg.norm(A, axis=0)
        ratio = abs(np.linalg.det(A)) / max(norms.prod(), 1e-300)
        if ratio < self.singular_tolerance:
            raise SingularConfiguration(
                t, f"the 6-D task Jacobian is singular (|det A|/prod|A_i| = {ratio:.3g})"
            )
        sd = self.desired_arc_length(t)
        e = np.array([s - sd.s, rho[1] - self.offsets[0], rho[2] - self.offsets[1], *e_R])
        w = -self.Kp @ e
        w[0] += sd.s_dot
        coords = PathCoordinates(np.array([s, rho[1], rho[2]]), point, beta, h)
        return np.linalg.solve(A, w), A, e, coords, p, sd

    def _reference(self, t: float, state: ArmState, s_hint: float) -> KinematicReference:
        return self.reference(t, state.q, state.v, s_hint)

    def reference(
        self, t: float, q: np.ndarray, v: np.ndarray, s_hint: float
    ) -> KinematicReference:
        """theta_dot_ref and theta_ddot_ref at time t [s] and state (q, v)."""
        tdr, A, e, coords, p, sd = self._task(t, q, s_hint)
        hh = self.fd_step
        s0 = coords.xi[0]
        plus = self._task(t + hh, self.robot.integrate(q, hh * v), s0)[0]
        minus = self._task(t - hh, self.robot.integrate(q, -hh * v), s0)[0]
        tddr = (plus - minus) / (2 * hh)
        chi_dot = A @ v
        point: PathPoint = coords.point
        frame = (
            tuple(point.position),
            tuple(map(tuple, point.rotation)),
            point.curvatures,
            point.curvature_rates,
        )
        state = (
            *coords.xi,
            sd.s,
            self.offsets[0],
            self.offsets[1],
            sd.s_dot,
            coords.h,
            tuple(coords.beta),
            tuple(p),
        )
        cache = {
            "theta_dot_ref": tdr,
            "theta_ddot_ref": tddr,
            "task_jacobian": A,
            "coordinates": coords,
        }
        ref = KinematicReference(
            state, tuple(chi_dot[:3]), frame, tdr.tolist(), tddr.tolist(), None, cache
        )
        ref.orientation_error = e[3:].copy()
        return ref


def log3(R) -> ca.SX:
    """log3 of a rotation matrix as a CasADi expression: theta n, the rotation vector [rad].

    theta / sin(theta) times the axial vector of (R - R^T) / 2; near the identity, where
    theta / sin(theta) is 0 / 0, its series 1 + x/3 + 2 x^2/15 in x = 1 - cos(theta) (error
    O(x^3), below 1e-13 for x < 1e-4), so that the value and its derivatives are exact there
    too. (At theta = pi the axis is undefined, as for any log3; the task does not go there.)
    """
    c = ca.fmin(ca.fmax(0.5 * (R[0, 0] + R[1, 1] + R[2, 2] - 1.0), -1.0), 1.0)
    x = 1.0 - c
    theta = ca.acos(c)
    small = x < 1e-4
    safe = ca.if_else(small, 1.0, theta / ca.sin(ca.if_else(small, 1.0, theta)))
    factor = ca.if_else(small, 1.0 + x / 3.0 + 2.0 * x**2 / 15.0, safe)
    axial = 0.5 * ca.vertcat(R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1])
    return factor * axial
