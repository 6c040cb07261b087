"""The kinematic stage of the cascade: the velocity profile theta_dot_ref of eq. (27)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..curves import Curve
from ..exceptions import InvalidParameter, SingularConfiguration
from ..gains import gain_matrix
from ..path_kinematics import KINEMATICS, PathCoordinates, PathKinematics, path_coordinates, skew_apply
from ..robot import Robot
from ..timing import TimingLaw


class KinematicReference(NamedTuple):
    """Output of the kinematic controller at one instant."""

    coordinates: PathCoordinates
    """Path coordinates of the tool (xi, frame at the foot point)."""
    xi_d: np.ndarray
    """(s_d(t), q2d, q3d) [m]."""
    xi_dot: np.ndarray
    """Actual xi_dot = P J v [m/s]."""
    xi_dot_d: np.ndarray
    """d xi_d / dt [m/s]."""
    theta_dot_ref: np.ndarray
    """Reference joint velocities, eq. (27)."""
    theta_ddot_ref: np.ndarray
    """d theta_dot_ref / dt along the actual motion."""
    task_jacobian: np.ndarray
    """P J: xi_dot = P J v, 3 x nv (eq. 25)."""

    @property
    def xi(self) -> np.ndarray:
        return self.coordinates.xi

    @property
    def e_xi(self) -> np.ndarray:
        """xi - xi_d [m]."""
        return self.coordinates.xi - self.xi_d


class KinematicController:
    """theta_dot_ref = J^-1 P^-1 (xi_dot_d - Kp e_xi - R), e_xi = xi - xi_d (eq. 27).

    theta_ddot_ref is its exact time derivative along the actual motion (q, v). With
    p_dot_ref = Q g, g = G w, w = xi_dot_d - Kp e_xi (the orthogonal form):

        p_ddot_ref = Q (s_dot Omega g + g_dot),  J theta_ddot_ref = p_ddot_ref - J_dot theta_dot_ref,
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
        self.robot = robot
        self.curve = curve
        self.timing = timing
        self.Kp = gain_matrix(Kp, 3, "controller.Kp")
        self.offsets = (float(offsets[0]), float(offsets[1]))
        if isinstance(kinematics, str):
            if kinematics not in KINEMATICS:
                raise InvalidParameter(
                    f"controller.kinematics: {kinematics!r} is not one of {sorted(KINEMATICS)}"
                )
            kinematics = KINEMATICS[kinematics]()
        self.kinematics = kinematics
        self.singular_tolerance = float(singular_tolerance)

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """xi_d, xi_dot_d, xi_ddot_d at time t."""
        sd = self.timing(t)
        return (
            np.array([sd.s, self.offsets[0], self.offsets[1]]),
            np.array([sd.s_dot, 0.0, 0.0]),
            np.array([sd.s_ddot, 0.0, 0.0]),
        )

    def reference(self, t: float, q: np.ndarray, v: np.ndarray, s_hint: float) -> KinematicReference:
        """theta_dot_ref and theta_ddot_ref at time t [s] and state (q, v).

        ``s_hint`` warm-starts the projection (the previous foot point). Raises
        :class:`SingularConfiguration` where J or the kinematics form is singular.
        """
        kin = self.robot.tool_kinematics(q, v)
        J = kin.jacobian
        norms = np.sqrt(np.einsum("ij,ij->j", J, J))
        ratio = abs(np.linalg.det(J)) / max(norms.prod(), 1e-300)
        if ratio < self.singular_tolerance:
            raise SingularConfiguration(
                t, f"the arm's position Jacobian J is singular (|det J|/prod|J_i| = {ratio:.3g})"
            )
        coords = path_coordinates(self.curve, kin.position, s_hint)
        margin = self.kinematics.singularity_margin(coords)
        if margin < self.singular_tolerance:
            raise SingularConfiguration(
                t, f"P is singular in the {self.kinematics.name!r} form (margin {margin:.3g}; "
                f"q2 = {coords.xi[1]:.3g} m)"
            )
        Jinv = np.linalg.inv(J)
        Q = coords.point.rotation
        beta, h = coords.beta, coords.h

        xi_d, xi_dot_d, xi_ddot_d = self.desired(t)
        # actual rates (orthogonal identity; valid for either form)
        u = Q.T @ kin.jacobian.dot(v)
        s_dot = u[0] / h
        xi_dot = np.array([s_dot, u[1] - beta[1] * s_dot, u[2] - beta[2] * s_dot])

        w = xi_dot_d - self.Kp.dot(coords.xi - xi_d)
        w_dot = xi_ddot_d - self.Kp.dot(xi_dot - xi_dot_d)
        p_dot_ref = self.kinematics.tool_velocity(coords, w)
        theta_dot_ref = Jinv.dot(p_dot_ref)

        k, dk = coords.point.curvatures, coords.point.curvature_rates
        rho = (0.0, coords.xi[1], coords.xi[2])
        rho_dot = (0.0, xi_dot[1], xi_dot[2])
        beta_dot = s_dot * skew_apply(dk, rho) + skew_apply(k, rho_dot)
        g = np.array([h * w[0], beta[1] * w[0] + w[1], beta[2] * w[0] + w[2]])
        g_dot = np.array(
            [
                w_dot[0] * h + w[0] * beta_dot[0],
                w_dot[0] * beta[1] + w[0] * beta_dot[1] + w_dot[1],
                w_dot[0] * beta[2] + w[0] * beta_dot[2] + w_dot[2],
            ]
        )
        p_ddot_ref = Q.dot(s_dot * skew_apply(k, g) + g_dot)
        theta_ddot_ref = Jinv.dot(p_ddot_ref - kin.jacobian_dot.dot(theta_dot_ref))

        Ginv = np.array([[1.0 / h, 0, 0], [-beta[1] / h, 1, 0], [-beta[2] / h, 0, 1]])
        task_jacobian = Ginv.dot(Q.T.dot(J))
        return KinematicReference(
            coords, xi_d, xi_dot, xi_dot_d, theta_dot_ref, theta_ddot_ref, task_jacobian
        )
