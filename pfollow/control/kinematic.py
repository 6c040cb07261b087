"""The kinematic stage of the cascade: the velocity profile theta_dot_ref of eq. (27)."""

from __future__ import annotations

from typing import Any

import casadi as ca

from ..constants import constant
from ..engines.evaluators import KinematicFunction
from ..exceptions import InvalidParameter
from ..interface import Arm, KinematicReference, ReferenceExpressions, point_outputs
from ..model.robot import Robot
from ..path.curves import Curve, foot_point, project
from ..path.kinematics import (
    KINEMATICS,
    OrthogonalKinematics,
    PathCoordinates,
    PathKinematics,
    coordinates,
)
from ..path.timing import TimingLaw, TimingSample, held_at_ends
from .gains import Gain, gain_matrix, revision
from .redundancy import NullSpace, resolve_null_space


def solve_rate(arm, A, x, b, motion: tuple) -> Any:
    """d x / dt for x = A^-1 b along the motion (t, q, v, s, s_dot):
    A^-1 (b_dot - A_dot x), the derivative of A x taken at fixed x, so that one solve with
    the same A serves (no derivative through its factorisation)."""
    fixed = ca.SX.sym("fixed", x.shape[0])
    A_dot_x = ca.substitute(arm.time_derivative(A @ fixed, *motion), fixed, x)
    return ca.solve(A, arm.time_derivative(b, *motion) - A_dot_x)


def jacobian_ratio(A) -> Any:
    """|det A| / prod_i |A e_i|: in [0, 1], 1 for orthogonal columns, 0 when singular."""
    norms = 1.0
    for i in range(A.shape[1]):
        norms = norms * ca.norm_2(A[:, i])
    return ca.fabs(ca.det(A)) / norms


def task_reference(arm, robot: Robot, null_space: NullSpace | None, A, b, motion: tuple):
    """(theta_dot_ref, theta_ddot_ref, the Jacobian margin) with A theta_dot_ref = b: A^-1 b,
    its rate by :func:`solve_rate` and :func:`jacobian_ratio` for a square A; on a redundant
    arm, ``null_space``'s right inverse plus its null-space motion
    (:meth:`~pfollow.control.redundancy.NullSpace.reference`) and the row margin."""
    if null_space is not None:
        return null_space.reference(arm, robot, A, b, motion)
    v_ref = ca.solve(A, b)
    return v_ref, solve_rate(arm, A, v_ref, b, motion), jacobian_ratio(A)


ORTHOGONAL = OrthogonalKinematics()
"""The orthogonal form: P of the actual xi_dot = P p_dot, whichever form the reference uses."""


class KinematicStage:
    """What the position task (:class:`KinematicController`) and the pose task
    (:class:`~pfollow.control.pose.PoseKinematicController`) share: the arm, the path,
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
    margin_order: tuple[str, ...] = ("jacobian", "path")
    """The singularity margins this stage names first, in the order they are checked (the
    outputs ``margin_<name>``; the table's others after them,
    :func:`pfollow.interface.margin_order`)."""
    Kp = Gain()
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
        self._evaluator: tuple[int, KinematicFunction] | None = None

    def singularity_message(self, margin: str, value: float, xi) -> str:
        """What :class:`SingularConfiguration` says when ``margin`` is ``value`` at xi; a
        stage with words of its own for its margins says them instead."""
        return margin_message(margin, value)

    def symbolic(self, arm: Arm, t, q, v, s) -> ReferenceExpressions:
        """Every output of :data:`~pfollow.interface.KINEMATIC_OUTPUTS` at time t, state
        (q, v) and foot point s, as CasADi expressions on ``arm``: each task gives its own."""
        raise NotImplementedError(f"{type(self).__name__} gives no symbolic outputs")

    def symbolic_desired_arc_length(self, t) -> TimingSample:
        """s_d(t) and its derivatives as CasADi expressions of the symbol t, held at an end
        of a finite path once it has passed it (:meth:`~pfollow.path.timing.TimingLaw.held`)."""
        return self.timing.held(self.timing.symbolic(t), self.curve.s_min, self.curve.s_max)

    def symbolic_planned_arc_length(self, t) -> TimingSample:
        """As :meth:`symbolic_desired_arc_length`, for s_d(t) as planned before the run
        (:meth:`~pfollow.path.timing.TimingLaw.planned`: a governed law's offline profile)."""
        return held_at_ends(self.timing.planned(t), self.curve.s_min, self.curve.s_max)

    def reference(self, t: float, q, v, s_hint: float) -> KinematicReference:
        """theta_dot_ref and theta_ddot_ref at time t [s] and state (q, v), evaluated on
        Pinocchio's numbers (:class:`~pfollow.engines.evaluators.KinematicFunction`).

        ``s_hint`` warm-starts the projection (the previous foot point). Raises
        :class:`SingularConfiguration` where a singularity margin is below
        ``singular_tolerance``, :class:`ProjectionError` without a foot point.
        """
        return self.evaluator().reference(t, q, v, s_hint)

    def evaluator(self):
        """This stage's :class:`~pfollow.engines.evaluators.KinematicFunction`, built on
        first use and again after a gain changes."""
        if self._evaluator is None or self._evaluator[0] != revision(self):
            self._evaluator = (revision(self), KinematicFunction(self, {}))
        return self._evaluator[1]

    @property
    def projection_window(self) -> float:
        """How far [m] the foot point may move from its hint in one evaluation."""
        return self.curve.projection_window

    def symbolic_foot_point(self, p, s_hint) -> tuple:
        """(s, converged): the foot point of the tool position p on the path, by a fixed
        number of Newton steps from ``s_hint``, as CasADi expressions
        (:func:`pfollow.path.curves.foot_point`)."""
        return foot_point(self.curve, p, s_hint)

    def search_foot_point(self, p, s_hint: float) -> float:
        """The foot point [m] of p searched for near ``s_hint``, where the traced Newton steps
        have not converged (:func:`pfollow.path.curves.project`; raises
        :class:`ProjectionError` if there is none)."""
        return project(self.curve, p, s_hint)

    def symbolic_coordinates(self, p, s) -> PathCoordinates:
        """The path coordinates of p at the foot point s as CasADi expressions (eqs. 12-16,
        :func:`pfollow.path.kinematics.coordinates` on the path's frame at s)."""
        return coordinates(self.curve.symbolic_frame(s), p)


def margin_message(margin: str, value: float) -> str:
    """What :class:`~pfollow.exceptions.SingularConfiguration` says of a margin a stage has
    no words of its own for (a line ``margin_<name>`` added to the kinematic outputs)."""
    return f"the singularity margin {margin!r} is {value:.3g}, below the singular tolerance"


class KinematicController(KinematicStage):
    """theta_dot_ref = J^-1 P^-1 (xi_dot_d - Kp e_xi - R), e_xi = xi - xi_d (eq. 27); on an
    arm with more than 3 joints, J^-1 is the right inverse J^# and the motion (I - J^# J) z in
    its null space is added (:mod:`pfollow.control.redundancy`).

    theta_ddot_ref is its exact time derivative along the actual motion (q, v), which
    :meth:`symbolic` takes by automatic differentiation of the expression of theta_dot_ref
    (``solve_rate``: the arm's ``time_derivative``, CasADi's ``jtimes``), with the foot
    point's rate s_dot that the projection implies; no hand derivation is coded
    (tests/test_kinematic.py checks it against finite differences along the motion). Both
    forms of :mod:`pfollow.path.kinematics` give the same theta_dot_ref, so the same
    theta_ddot_ref.

    Args:
        robot: the controller's model of the arm (kinematics only).
        curve: the path.
        timing: s_d(t).
        Kp: positive definite 3x3 gain (scalar, 3-vector or matrix) [1/s].
        offsets: (q2d, q3d), the desired offsets in the normal plane [m] (usually 0).
        kinematics: ``"orthogonal"`` (default, non-singular on the path) or ``"paper"``
            (eqs. 19-21, singular on the path).
        singular_tolerance: smallest allowed |det J| / prod |J_i| (the row margin on a
            redundant arm) and singularity margin of the kinematics form; below it
            :class:`SingularConfiguration` is raised.
        null_space: a redundant arm's resolution (default: towards the middle of the joint
            ranges); refused on an arm of 3 joints.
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
        null_space: NullSpace | None = None,
    ):
        super().__init__(robot, curve, timing, Kp, offsets, singular_tolerance)
        self.null_space = resolve_null_space(robot, 3, "a position path", null_space)
        if isinstance(kinematics, str):
            if kinematics not in KINEMATICS:
                raise InvalidParameter(
                    f"{kinematics!r} is not one of {sorted(KINEMATICS)}", name="kinematics"
                )
            kinematics = KINEMATICS[kinematics]()
        self.kinematics = kinematics

    def singularity_message(self, margin: str, value: float, xi) -> str:
        """What :class:`SingularConfiguration` says when ``margin`` is ``value`` at xi."""
        if margin == "jacobian":
            return f"the arm's position Jacobian J is singular (|det J|/prod|J_i| = {value:.3g})"
        if margin != "path":
            return margin_message(margin, value)
        return (
            f"P is singular in the {self.kinematics.name!r} form (margin {value:.3g}; "
            f"q2 = {xi[1]:.3g} m)"
        )

    def symbolic(self, arm: Arm, t, q, v, s) -> ReferenceExpressions:
        """Eq. (27) as CasADi expressions of the symbols t, q, v and the foot point s.

        theta_dot_ref = J^-1 Q G w (the orthogonal form, w = xi_dot_d - Kp e_xi) depends on
        (t, q, s) only; theta_ddot_ref is its derivative along the motion (q_dot, and the
        foot point's rate s_dot = (T, J v) / h that the projection implies), by automatic
        differentiation. ``arm`` is the :class:`~pfollow.engines.arm.SymbolicArm` of
        :attr:`robot`.
        """
        p, J6, _ = arm.tool_jacobian(q, v)
        J = J6[:3, :]
        coords = self.symbolic_coordinates(p, s)
        sd = self.symbolic_desired_arc_length(t)
        xi = coords.xi
        xi_d = ca.vertcat(sd.s, *self.offsets)
        e = xi - xi_d
        w = ca.vertcat(sd.s_dot, 0.0, 0.0) - constant(self.Kp, "Kp") @ e
        p_dot_ref = self.kinematics.tool_velocity(coords, w)
        P_J = ORTHOGONAL.matrix(coords) @ J  # the actual xi_dot = P J v, either form
        s_dot = P_J[0, :] @ v
        v_ref, a_ref, margin = task_reference(  # eq. (27)
            arm, self.robot, self.null_space, J, p_dot_ref, (t, q, v, s, s_dot)
        )
        return ReferenceExpressions(
            **point_outputs(coords.point),
            theta_dot_ref=v_ref,
            theta_ddot_ref=a_ref,
            xi=xi,
            xi_d=xi_d,
            xi_dot_d=ca.vertcat(sd.s_dot, 0.0, 0.0),
            s_dot=s_dot,
            p=p,
            task_error=e,
            task_jacobian=P_J,
            margin_jacobian=margin,
            margin_path=self.kinematics.singularity_margin(coords),
        )
