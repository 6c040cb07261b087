"""The kinematic stage of the cascade: the velocity profile theta_dot_ref of eq. (27)."""

from __future__ import annotations

from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from .._linalg3 import inverse_hadamard
from ..curves import Curve, PathPoint, project
from ..exceptions import InvalidParameter, SingularConfiguration
from ..gains import Gain, gain_matrix
from ..path_kinematics import KINEMATICS, OrthogonalKinematics, PathCoordinates, PathKinematics
from ..robot import Robot
from ..state import ArmState
from ..timing import TimingLaw, TimingSample, held_at_ends
from ..timing.base import held_at_ends_symbolic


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


def jacobian_ratio(A) -> Any:
    """|det A| / prod_i |A e_i|: in [0, 1], 1 for orthogonal columns, 0 when singular."""
    norms = 1.0
    for i in range(A.shape[1]):
        norms = norms * ca.norm_2(A[:, i])
    return ca.fabs(ca.det(A)) / norms


def time_derivative(expr, t, q, s, q_dot, s_dot):
    """d expr / dt for expr(t, q, s) along q_dot and the foot point's rate s_dot."""
    return ca.jtimes(expr, ca.vertcat(t, q, s), ca.vertcat(1.0, q_dot, s_dot))


class KinematicReference:
    """Output of the kinematic controller at one instant.

    The controller computes on floats (see :mod:`pfollow._linalg3`); the array attributes are
    built on first access.

    Attributes:
        v_ref: theta_dot_ref of eq. (27) as a list of floats [rad/s, m/s].
        a_ref: theta_ddot_ref, d theta_dot_ref / dt along the actual motion, as a list of
            floats [rad/s^2, m/s^2].
        s, s_dot: the foot point's arc length [m] and its actual rate [m/s].
        orientation_error: log3(R_d^T R) [rad] of a 6-D task, else None.
    """

    __slots__ = (
        "_J",
        "_cache",
        "_frame",
        "_rates",
        "_state",
        "a_ref",
        "orientation_error",
        "s",
        "s_dot",
        "v_ref",
    )

    def __init__(self, state, rates, frame, v_ref, a_ref, jacobian_rows, cache=None):
        # state: (s, q2, q3, s_d, q2d, q3d, s_d_dot, h, beta, p); rates: (s', q2', q3')
        self._state = state
        self._rates = rates
        self._frame = frame  # (r, rows of Q, curvatures, curvature rates)
        self.s = state[0]
        self.s_dot = rates[0]
        self.v_ref = v_ref
        self.a_ref = a_ref
        self._J = jacobian_rows
        self._cache = {} if cache is None else cache
        self.orientation_error = None

    def _get(self, key, build):
        value = self._cache.get(key)
        if value is None:
            value = self._cache[key] = build()
        return value

    @property
    def theta_dot_ref(self) -> np.ndarray:
        """theta_dot_ref, eq. (27) [rad/s, m/s]."""
        return self._get("theta_dot_ref", lambda: np.array(self.v_ref))

    @property
    def theta_ddot_ref(self) -> np.ndarray:
        """d theta_dot_ref / dt along the actual motion [rad/s^2, m/s^2]."""
        return self._get("theta_ddot_ref", lambda: np.array(self.a_ref))

    @property
    def xi(self) -> np.ndarray:
        """(s, q2, q3) [m]."""
        return self._get("xi", lambda: np.array(self._state[0:3]))

    @property
    def xi_d(self) -> np.ndarray:
        """(s_d(t), q2d, q3d) [m]."""
        return self._get("xi_d", lambda: np.array(self._state[3:6]))

    @property
    def xi_dot(self) -> np.ndarray:
        """The actual xi_dot = P J v [m/s]."""
        return self._get("xi_dot", lambda: np.array(self._rates))

    @property
    def xi_dot_d(self) -> np.ndarray:
        """d xi_d / dt [m/s]."""
        return self._get("xi_dot_d", lambda: np.array((self._state[6], 0.0, 0.0)))

    @property
    def e_xi(self) -> np.ndarray:
        """xi - xi_d [m]."""
        return self.xi - self.xi_d

    @property
    def task_error(self) -> np.ndarray:
        """The whole task error: e_xi, followed by the orientation error log3(R_d^T R) [rad]
        for a 6-D task."""
        if self.orientation_error is None:
            return self.e_xi
        return np.concatenate((self.e_xi, self.orientation_error))

    @property
    def position(self) -> np.ndarray:
        """The tool position p [m]."""
        return self._get("position", lambda: np.array(self._state[9]))

    @property
    def coordinates(self) -> PathCoordinates:
        """Path coordinates of the tool: xi and the path frame at the foot point."""

        def build():
            r, rows, k, dk = self._frame
            point = PathPoint(self.s, np.array(r), np.array(rows), k, dk)
            return PathCoordinates(self.xi, point, np.array(self._state[8]), self._state[7])

        return self._get("coordinates", build)

    @property
    def task_jacobian(self) -> np.ndarray:
        """P J = G^-1 Q^T J: xi_dot = P J v, 3 x nv (eq. 25); 6 x nv for a 6-D task."""

        def build():
            h, b = self._state[7], self._state[8]
            Ginv = np.array([[1.0 / h, 0, 0], [-b[1] / h, 1, 0], [-b[2] / h, 0, 1]])
            return Ginv.dot(np.array(self._frame[1]).T.dot(np.array(self._J)))

        return self._get("task_jacobian", build)


class SymbolicCoordinates(NamedTuple):
    """The path coordinates of a tool position p at the foot point s, as CasADi expressions
    (the orthogonal form of :mod:`pfollow.path_kinematics`)."""

    point: PathPoint
    rho: Any
    """Q^T (p - r(s)) = (0, q2, q3) at the foot point [m]."""
    beta: tuple
    """(beta_1, beta_2, beta_3) = Omega rho: p_dot = Q G xi_dot with G = I + beta e1^T."""
    h: Any
    """1 + beta_1: zero at a centre of curvature."""
    G_inv: Any
    """G^-1, so that xi_dot = G^-1 Q^T p_dot."""


class KinematicStage:
    """What the position task (:class:`KinematicController`) and the pose task
    (:class:`~pfollow.controllers.pose.PoseKinematicController`) share: the arm, the path,
    the timing law, the gain, the offsets, s_d(t) held at the path's ends, and the path
    coordinates as expressions.

    Args:
        robot: the controller's model of the arm.
        curve: the path; timing: s_d(t).
        Kp: positive definite gain, ``task_dimension`` square [1/s].
        offsets: (q2d, q3d), the desired offsets in the normal plane [m].
        singular_tolerance: smallest allowed scale-free singularity margin.
    """

    task_dimension = 3
    Kp = Gain("_Kp_rows")
    """The task-error gain [1/s] (read-only; assign a new one)."""

    def __init__(
        self,
        robot: Robot,
        curve: Curve,
        timing: TimingLaw,
        Kp=1.0,
        offsets: tuple[float, float] = (0.0, 0.0),
        singular_tolerance: float = 1e-6,
    ):
        self.robot = robot
        self.curve = curve
        self.timing = timing
        self.Kp = gain_matrix(Kp, self.task_dimension, "Kp")
        self.offsets = (float(offsets[0]), float(offsets[1]))
        self.singular_tolerance = float(singular_tolerance)

    def desired_arc_length(self, t: float) -> TimingSample:
        """s_d(t) and its derivatives, held at an end of a finite path once it is reached."""
        return held_at_ends(self.timing(t), self.curve.s_min, self.curve.s_max)

    def symbolic_desired_arc_length(self, t) -> TimingSample:
        """:meth:`desired_arc_length` as CasADi expressions of the symbol t."""
        return held_at_ends_symbolic(self.timing.symbolic(t), self.curve.s_min, self.curve.s_max)

    def symbolic_coordinates(self, p, s) -> SymbolicCoordinates:
        """The path coordinates of p at the foot point s (eqs. 12-16, orthogonal form)."""
        pt = self.curve.symbolic_frame(s)
        ka, kb, kc = pt.curvatures
        rho = pt.rotation.T @ (p - pt.position)
        q2, q3 = rho[1], rho[2]
        b0, b1, b2 = -ka * q2 - kb * q3, -kc * q3, kc * q2
        h = 1.0 + b0
        G_inv = ca.vertcat(
            ca.horzcat(1.0 / h, 0, 0), ca.horzcat(-b1 / h, 1, 0), ca.horzcat(-b2 / h, 0, 1)
        )
        return SymbolicCoordinates(pt, rho, (b0, b1, b2), h, G_inv)


class KinematicController(KinematicStage):
    """theta_dot_ref = J^-1 P^-1 (xi_dot_d - Kp e_xi - R), e_xi = xi - xi_d (eq. 27).

    theta_ddot_ref is its exact time derivative along the actual motion (q, v). With
    p_dot_ref = Q g, g = G w, w = xi_dot_d - Kp e_xi (the orthogonal form):

        p_ddot_ref = Q (s_dot Omega g + g_dot),
        J theta_ddot_ref = p_ddot_ref - J_dot theta_dot_ref,
        g_dot = w_dot_1 (e1 + beta) + w_1 beta_dot + (0, w_dot_2, w_dot_3),
        beta_dot = Omega' s_dot rho + Omega rho_dot,  w_dot = xi_ddot_d - Kp (xi_dot - xi_dot_d),

    with xi_dot the actual rate. Both forms of :mod:`pfollow.path_kinematics` give the same
    theta_dot_ref, so the same theta_ddot_ref.

    Args:
        robot: the controller's model of the arm (kinematics only).
        curve: the path.
        timing: s_d(t).
        Kp: positive definite 3x3 gain (scalar, 3-vector or matrix) [1/s].
        offsets: (q2d, q3d), the desired offsets in the normal plane [m] (usually 0).
        kinematics: ``"orthogonal"`` (default, non-singular on the path) or ``"paper"``
            (eqs. 19-21, singular on the path).
        singular_tolerance: smallest allowed |det J| / prod |J_i| and singularity margin of
            the kinematics form; below it :class:`SingularConfiguration` is raised.
    """

    def __init__(
        self,
        robot: Robot,
        curve: Curve,
        timing: TimingLaw,
        Kp=1.0,
        offsets: tuple[float, float] = (0.0, 0.0),
        kinematics: str | PathKinematics = "orthogonal",
        singular_tolerance: float = 1e-6,
    ):
        if robot.nv != 3:
            raise InvalidParameter(
                f"{robot.name} has {robot.nv} joints but a position path is a 3-D task: add a "
                "tool orientation (controller.kinematic.orientation) for a 6-D task, or lock "
                f"{robot.nv - 3} joints (robot.locked_joints)"
            )
        super().__init__(robot, curve, timing, Kp, offsets, singular_tolerance)
        if isinstance(kinematics, str):
            if kinematics not in KINEMATICS:
                raise InvalidParameter(
                    f"kinematics: {kinematics!r} is not one of {sorted(KINEMATICS)}"
                )
            kinematics = KINEMATICS[kinematics]()
        self.kinematics = kinematics
        self._orthogonal = isinstance(kinematics, OrthogonalKinematics)

    def symbolic(self, arm, t, q, v, s) -> ReferenceExpressions:
        """Eq. (27) as CasADi expressions of the symbols t, q, v and the foot point s.

        theta_dot_ref = J^-1 Q G w (the orthogonal form, w = xi_dot_d - Kp e_xi) depends on
        (t, q, s) only; theta_ddot_ref is its derivative along the motion (q_dot, and the
        foot point's rate s_dot = (T, J v) / h that the projection implies), by automatic
        differentiation. ``arm`` is the :class:`~pfollow.engines.arm.SymbolicArm` of
        :attr:`robot`.
        """
        p, J6, _ = arm.tool_jacobian(q, v)
        J = J6[:3, :]
        pt, rho, (_, b1, b2), h, G_inv = self.symbolic_coordinates(p, s)
        Q = pt.rotation
        q2, q3 = rho[1], rho[2]
        sd = self.symbolic_desired_arc_length(t)
        xi = ca.vertcat(s, q2, q3)
        xi_d = ca.vertcat(sd.s, *self.offsets)
        e = xi - xi_d
        w = ca.vertcat(sd.s_dot, 0.0, 0.0) - ca.DM(self.Kp) @ e
        g = ca.vertcat(h * w[0], b1 * w[0] + w[1], b2 * w[0] + w[2])
        margin = h
        if self._orthogonal:
            p_dot_ref = Q @ g
        else:  # the paper's eqs. (19)-(21): P p_dot + R = w, R = -P T s_dot at s_dot = w_1
            c, tau = pt.curvatures[0], pt.curvatures[2]
            T, N, B = Q[:, 0], Q[:, 1], Q[:, 2]
            P = ca.horzcat(-T / (c * q2), N - (tau / c) * (q3 / q2) * T, B + (tau / c) * T).T
            p_dot_ref = ca.solve(P, w + P @ (T * w[0]))
            margin = ca.fabs(c * q2)  # eq. (26): det P = -1/(c q2)
        v_ref = ca.solve(J, p_dot_ref)
        u = Q.T @ (J @ v)  # Q^T p_dot = G xi_dot
        s_dot = u[0] / h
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
            task_jacobian=G_inv @ Q.T @ J,
            orientation_error=ca.DM.zeros(3),
            margins={"jacobian": jacobian_ratio(J), "path": margin},
        )

    def reference(
        self, t: float, q: np.ndarray, v: np.ndarray, s_hint: float
    ) -> KinematicReference:
        """theta_dot_ref and theta_ddot_ref at time t [s] and state (q, v).

        ``s_hint`` warm-starts the projection (the previous foot point). Raises
        :class:`SingularConfiguration` where J or the kinematics form is singular.
        """
        return self._reference(t, ArmState(self.robot, q, v), s_hint)

    def _reference(self, t: float, state: ArmState, s_hint: float) -> KinematicReference:
        """:meth:`reference` at ``state``, whose Pinocchio pass the dynamic stage shares.

        The 3-vector algebra is done on Python floats (see :mod:`pfollow._linalg3`); the
        numpy forms in :mod:`pfollow.path_kinematics` are the reference it is tested against.
        """
        p, J, Jdot = state.tool_kinematics_rows()
        Jinv, ratio = inverse_hadamard(J)
        if ratio < self.singular_tolerance:
            raise SingularConfiguration(
                t, f"the arm's position Jacobian J is singular (|det J|/prod|J_i| = {ratio:.3g})"
            )
        s = project(self.curve, p, s_hint)
        frame = self.curve.frame_rows(s)
        (rx, ry, rz), rows, (ka, kb, kc), (dka, dkb, dkc) = frame
        (T0, U0, V0), (T1, U1, V1), (T2, U2, V2) = rows  # Q = [T U1 U2]
        px, py, pz = p
        dx, dy, dz = px - rx, py - ry, pz - rz
        q2 = U0 * dx + U1 * dy + U2 * dz
        q3 = V0 * dx + V1 * dy + V2 * dz
        # beta = Omega (0, q2, q3), h = 1 + beta_0
        b0, b1, b2 = -ka * q2 - kb * q3, -kc * q3, kc * q2
        h = 1.0 + b0
        coords = None
        if self._orthogonal:
            margin = h
        else:
            r_, rows_ = np.array(frame[0]), np.array(rows)
            point = PathPoint(s, r_, rows_, (ka, kb, kc), (dka, dkb, dkc))
            coords = PathCoordinates(np.array((s, q2, q3)), point, np.array((b0, b1, b2)), h)
            margin = self.kinematics.singularity_margin(coords)
        if margin < self.singular_tolerance:
            raise SingularConfiguration(
                t,
                f"P is singular in the {self.kinematics.name!r} form (margin {margin:.3g}; "
                f"q2 = {q2:.3g} m)",
            )

        # actual rates from Q^T p_dot = G xi_dot (the orthogonal identity, valid for either form)
        v0, v1, v2 = state.v_list
        (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = J
        pd0 = j00 * v0 + j01 * v1 + j02 * v2
        pd1 = j10 * v0 + j11 * v1 + j12 * v2
        pd2 = j20 * v0 + j21 * v1 + j22 * v2
        s_dot = (T0 * pd0 + T1 * pd1 + T2 * pd2) / h
        q2_dot = U0 * pd0 + U1 * pd1 + U2 * pd2 - b1 * s_dot
        q3_dot = V0 * pd0 + V1 * pd1 + V2 * pd2 - b2 * s_dot

        # w = xi_dot_d - Kp e_xi and its time derivative
        sd, sd_dot, sd_ddot = self.desired_arc_length(t)
        q2d, q3d = self.offsets
        e0, e1, e2 = s - sd, q2 - q2d, q3 - q3d
        f0, f1, f2 = s_dot - sd_dot, q2_dot, q3_dot
        (k00, k01, k02), (k10, k11, k12), (k20, k21, k22) = self._Kp_rows
        w0 = sd_dot - (k00 * e0 + k01 * e1 + k02 * e2)
        w1 = -(k10 * e0 + k11 * e1 + k12 * e2)
        w2 = -(k20 * e0 + k21 * e1 + k22 * e2)
        wd0 = sd_ddot - (k00 * f0 + k01 * f1 + k02 * f2)
        wd1 = -(k10 * f0 + k11 * f1 + k12 * f2)
        wd2 = -(k20 * f0 + k21 * f1 + k22 * f2)

        # p_dot_ref = Q g, g = G w; theta_dot_ref = J^-1 p_dot_ref (eq. 27)
        g0, g1, g2 = h * w0, b1 * w0 + w1, b2 * w0 + w2
        if self._orthogonal:
            pr0 = T0 * g0 + U0 * g1 + V0 * g2
            pr1 = T1 * g0 + U1 * g1 + V1 * g2
            pr2 = T2 * g0 + U2 * g1 + V2 * g2
        else:
            pr0, pr1, pr2 = self.kinematics.tool_velocity(coords, np.array((w0, w1, w2))).tolist()
        i00, i01, i02, i10, i11, i12, i20, i21, i22 = Jinv
        tr0 = i00 * pr0 + i01 * pr1 + i02 * pr2
        tr1 = i10 * pr0 + i11 * pr1 + i12 * pr2
        tr2 = i20 * pr0 + i21 * pr1 + i22 * pr2

        # p_ddot_ref = Q (s_dot Omega g + g_dot), beta_dot = s_dot Omega' rho + Omega rho_dot
        bd0 = s_dot * (-dka * q2 - dkb * q3) - ka * q2_dot - kb * q3_dot
        bd1 = s_dot * (-dkc * q3) - kc * q3_dot
        bd2 = s_dot * (dkc * q2) + kc * q2_dot
        a0 = s_dot * (-ka * g1 - kb * g2) + wd0 * h + w0 * bd0
        a1 = s_dot * (ka * g0 - kc * g2) + wd0 * b1 + w0 * bd1 + wd1
        a2 = s_dot * (kb * g0 + kc * g1) + wd0 * b2 + w0 * bd2 + wd2
        (d00, d01, d02), (d10, d11, d12), (d20, d21, d22) = Jdot
        c0 = T0 * a0 + U0 * a1 + V0 * a2 - (d00 * tr0 + d01 * tr1 + d02 * tr2)
        c1 = T1 * a0 + U1 * a1 + V1 * a2 - (d10 * tr0 + d11 * tr1 + d12 * tr2)
        c2 = T2 * a0 + U2 * a1 + V2 * a2 - (d20 * tr0 + d21 * tr1 + d22 * tr2)
        return KinematicReference(
            (s, q2, q3, sd, q2d, q3d, sd_dot, h, (b0, b1, b2), p),
            (s_dot, q2_dot, q3_dot),
            frame,
            [tr0, tr1, tr2],
            [
                i00 * c0 + i01 * c1 + i02 * c2,
                i10 * c0 + i11 * c1 + i12 * c2,
                i20 * c0 + i21 * c1 + i22 * c2,
            ],
            J,
        )
