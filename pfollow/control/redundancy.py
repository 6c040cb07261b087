"""A redundant arm: more joints than its task has dimensions (issue 33).

Eq. (27) asks for theta_dot_ref with A theta_dot_ref = w, A the task Jacobian (P J for the
position task, the 6-D task's A for a pose), w = chi_dot_d - Kp e_chi. With n > m joints for
an m-D task, the solutions are

    theta_dot_ref = A^# w + (I - A^# A) z,     A^# = A^T (A A^T + lambda^2 I)^-1,

the right inverse A^# (the minimum-norm one, lambda = 0; damped, lambda > 0, where the task
Jacobian nears a singularity) plus any motion z projected into the null space of A, so that
A theta_dot_ref = w exactly where the damping is off: the task error obeys the paper's
e_chi' = -Kp e_chi whatever z is. z is the descent of a secondary objective chosen per run
(:class:`NullSpace`): :class:`JointLimits` (every joint towards the middle of its range),
:class:`Posture` (towards a given configuration), :class:`Manipulability` (away from the tool
position's singularities) and :class:`Clearance` (away from obstacles). theta_ddot_ref is the
derivative of the whole expression along the motion, by automatic differentiation
(``arm.time_derivative``), so it carries the null-space term's rate.

The damping: lambda^2 = lambda_max^2 (1 - mu / mu_0)^2 while the scale-free margin
mu = sqrt(det(A A^T)) / prod_i |A_i| (rows A_i; 1 for orthogonal rows, 0 at a singularity) is
below mu_0, else 0. While it is on, A theta_dot_ref = A A^T (A A^T + lambda^2 I)^-1 w: the task
error's rate is no longer -Kp e_chi exactly, the price of a bounded joint speed near the
singularity (docs/redundancy.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..constants import constant
from ..engines.arm import SymbolicArm
from ..engines.joints import joint_slots
from ..exceptions import InvalidParameter, literal
from ..model.collision import CoveringSphere, Obstacle, covering_spheres
from ..model.robot import Robot

__all__ = [
    "Clearance", "JointLimits", "Manipulability", "NullSpace", "NullSpaceTerm", "Posture",
    "plain_joints", "resolve_null_space", "row_margin",
]  # fmt: skip


def plain_joints(robot: Robot) -> list[tuple[int, int, float, float]]:
    """(q index, v index, lower, upper) of every joint with one coordinate (revolute,
    prismatic); continuous joints, with a (cos, sin) pair and no limits, are left out."""
    lower, upper = robot.model.lowerPositionLimit, robot.model.upperPositionLimit
    return [
        (iq, iv, float(lower[iq]), float(upper[iq]))
        for iq, iv, continuous in joint_slots(robot.model)
        if not continuous
    ]


class NullSpaceTerm:
    """One term of the secondary objective: its descent direction z(q) [rad/s, m/s]."""

    kind = ""

    def __init__(self, weight: float = 1.0):
        if not (np.isfinite(weight) and weight >= 0):
            raise InvalidParameter(f"expected a number >= 0, got {weight!r}", name="weight")
        self.weight = float(weight)

    def descent(self, robot: Robot, q) -> Any:
        """z(q), as a CasADi column of the arm's nv joints."""
        raise NotImplementedError

    def rate(self, robot: Robot) -> float:
        """How fast the flow dq/dt = z(q) pulls a joint back [1/s]: the largest eigenvalue
        of -dz/dq where it is known (the joint-limit and posture terms), else the weight;
        what a step of that flow must stay under to be stable (:func:`NullSpace.rate`)."""
        return self.weight


class JointLimits(NullSpaceTerm):
    """Every joint with finite limits towards the middle of its range:
    z_i = -weight (q_i - m_i) / h_i, m_i the middle and h_i the half range of joint i (the
    descent of phi = 1/2 sum ((q_i - m_i) / h_i)^2 in the metric diag(h_i^2)); ``weight``
    [rad/s, m/s] is the speed at which a joint at a limit is pulled back. The default
    objective of a redundant arm."""

    kind = "joint_limits"

    def rate(self, robot: Robot) -> float:
        halves = [0.5 * (hi - lo) for _, _, lo, hi in plain_joints(robot)
                  if np.isfinite(lo) and np.isfinite(hi) and hi > lo]  # fmt: skip
        return self.weight / min(halves) if halves else 0.0

    def descent(self, robot: Robot, q) -> Any:
        z = ca.SX.zeros(robot.nv)
        w = constant(self.weight, "null_space.weight")
        for iq, iv, lo, hi in plain_joints(robot):
            if np.isfinite(lo) and np.isfinite(hi) and hi > lo:
                middle, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
                z[iv] = -w * (q[iq] - middle) / half
        return z


class Posture(NullSpaceTerm):
    """Towards the configuration ``q`` [rad, m]: z_i = -weight (q_i - q_ref_i) [weight: 1/s]
    for every joint with one coordinate (a continuous joint is left free)."""

    kind = "posture"

    def __init__(self, weight: float = 1.0, q: Sequence[float] = ()):
        super().__init__(weight)
        self.q = np.asarray(q, float)

    def descent(self, robot: Robot, q) -> Any:
        joints = plain_joints(robot)
        if len(self.q) != len(joints):
            raise InvalidParameter(
                f"expected {len(joints)} values (one per joint with one coordinate of "
                f"{robot.name}), got {len(self.q)}",
                name="q",
            )
        z = ca.SX.zeros(robot.nv)
        w = constant(self.weight, "null_space.weight")
        target = constant(self.q, "null_space.q")
        for k, (iq, iv, _, _) in enumerate(joints):
            z[iv] = -w * (q[iq] - target[k])
        return z


def _tangent_gradient(robot: Robot, q, potential) -> Any:
    """The gradient of ``potential`` (a CasADi function of the kinematics and q) in the
    joints' tangent space (nv values: a continuous joint's angle, not its (cos, sin)), at q,
    by automatic differentiation. The gradient needs the kinematics as expressions of q, so
    the potential is written on a :class:`~pfollow.engines.arm.SymbolicArm` of its own in both
    engines (the pinocchio engine's arm gives Pinocchio's numbers, which have no gradient)."""
    kinematics = SymbolicArm(robot)
    q_sym, dq = ca.SX.sym("q", robot.nq), ca.SX.sym("dq", robot.nv)
    moved = ca.substitute(potential(kinematics, q_sym), q_sym, kinematics.integrate(q_sym, dq))
    gradient = ca.substitute(ca.gradient(moved, dq), dq, ca.DM.zeros(robot.nv))
    return ca.substitute(gradient, q_sym, q)


class Manipulability(NullSpaceTerm):
    """Away from singularities of the tool's position: z = weight grad m(q), the ascent of
    Yoshikawa's measure m = sqrt(det(J J^T)) of the tool's 3 x n position Jacobian [m^3]
    (``weight`` [rad^2/(m^3 s)]: a joint speed per unit of m's gradient)."""

    kind = "manipulability"

    def descent(self, robot: Robot, q) -> Any:
        def measure(kinematics, x):
            _, J, _ = kinematics.tool_jacobian(x, ca.SX.sym("v", robot.nv))
            Jp = J[:3, :]
            return ca.sqrt(ca.fmax(ca.det(Jp @ Jp.T), 0.0) + 1e-30)

        w = constant(self.weight, "null_space.weight")
        return w * _tangent_gradient(robot, q, measure)


class Clearance(NullSpaceTerm):
    """Away from obstacles: the arm as spheres covering its bodies
    (:func:`~pfollow.model.collision.covering_spheres`), d_k the signed distance of sphere k
    to its nearest obstacle's surface, and z = weight sum_k (1 - d_k / d0)_+^2 grad d_k: the
    descent of phi = weight d0 / 3 sum_k (1 - d_k / d0)_+^3, zero beyond ``distance`` d0 [m]
    and continuous with its gradient there. At contact (d_k = 0) a joint moves at ``weight``
    times d_k's gradient [m/rad]: ``weight`` [rad^2/(m s)], about the joint speed [rad/s] per
    metre of lever arm.

    Args:
        weight: the gain.
        obstacles: the scene's obstacles.
        distance: d0, the distance within which an obstacle pushes [m].
        spheres: the arm's covering spheres (default: from its URDF's collision geometry,
            read at the first descent and kept).
    """

    kind = "clearance"

    def __init__(
        self,
        weight: float = 1.0,
        obstacles: Sequence[Obstacle] = (),
        distance: float = 0.1,
        spheres: Sequence[CoveringSphere] | None = None,
    ):
        super().__init__(weight)
        if not (np.isfinite(distance) and distance > 0):
            raise InvalidParameter(f"expected a number > 0 [m], got {distance!r}", name="distance")
        if not obstacles:
            raise InvalidParameter(
                "a clearance term needs obstacles to keep away from (none given)",
                name="obstacles",
            )
        self.obstacles = tuple(obstacles)
        self.distance = float(distance)
        self.spheres = None if spheres is None else tuple(spheres)

    def descent(self, robot: Robot, q) -> Any:
        if self.spheres is None:  # read once: every trace of the stage asks again
            self.spheres = covering_spheres(robot)
        spheres = self.spheres
        d0 = constant(self.distance, "null_space.distance")

        def potential(kinematics, x):
            world = kinematics.placements(x)
            phi = 0.0
            for sphere in spheres:
                R, p = world[sphere.joint - 1]
                centre = R @ ca.DM(sphere.centre) + p
                for obstacle in self.obstacles:
                    d = obstacle.signed_distance(centre) - sphere.radius
                    phi = phi + d0 / 3 * ca.fmax(1.0 - d / d0, 0.0) ** 3
            return phi

        w = constant(self.weight, "null_space.weight")
        return -w * _tangent_gradient(robot, q, potential)


NULL_SPACE_TERMS = {cls.kind: cls for cls in (JointLimits, Posture, Manipulability, Clearance)}
"""The terms a config may name (``controller.kinematic.null_space``)."""


def row_margin(A) -> Any:
    """sqrt(det(A A^T)) / prod_i |A_i| over the rows A_i: in [0, 1] (Hadamard), 1 for
    orthogonal rows, 0 where A loses rank: the scale-free margin of a wide task Jacobian."""
    norms = 1.0
    for i in range(A.shape[0]):
        norms = norms * ca.norm_2(A[i, :].T)
    return ca.sqrt(ca.fmax(ca.det(A @ A.T), 0.0)) / norms


@dataclass(frozen=True)
class NullSpace:
    """The redundancy's resolution: the terms of z and the damping of the right inverse.

    Args:
        terms: the secondary objective (their descents add up); empty: z = 0, the minimum-norm
            solution.
        damping: lambda_max [m/s or rad/s per unit of w]: 0 (default) for the exact right
            inverse.
        damping_margin: mu_0, the row margin below which the damping is on.
    """

    terms: tuple[NullSpaceTerm, ...] = (JointLimits(),)
    damping: float = 0.0
    damping_margin: float = 0.05

    def __post_init__(self):
        for name in ("damping", "damping_margin"):
            value = getattr(self, name)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidParameter(f"expected a number >= 0, got {value!r}", name=name)

    def rate(self, robot: Robot) -> float:
        """The sum of the terms' rates [1/s]: a bound on how fast the null-space flow
        moves, which the walk's and the start's steps keep under."""
        return sum(term.rate(robot) for term in self.terms)

    def descent(self, robot: Robot, q) -> Any:
        """z(q): the sum of the terms' descents."""
        z = ca.SX.zeros(robot.nv)
        for term in self.terms:
            z = z + term.descent(robot, q)
        return z

    def right_inverse(self, A, w, z) -> tuple[Any, Any]:
        """(theta_dot_ref, mu): A^# w + (I - A^# A) z and the row margin of A."""
        m = A.shape[0]
        mu = row_margin(A)
        AAt = A @ A.T
        if self.damping > 0:
            mu0 = constant(self.damping_margin, "null_space.damping_margin")
            lam = constant(self.damping, "null_space.damping")
            gap = ca.fmax(1.0 - mu / mu0, 0.0)
            AAt = AAt + (lam * gap) ** 2 * ca.SX.eye(m)
        y = ca.solve(AAt, w - A @ z)  # A^# (w - A z) + z = A^# w + (I - A^# A) z
        return A.T @ y + z, mu

    def reference(self, arm, robot: Robot, A, w, motion: tuple) -> tuple[Any, Any, Any]:
        """(theta_dot_ref, theta_ddot_ref, mu) for the task Jacobian A and w at the motion
        (t, q, v, s, s_dot); theta_ddot_ref by automatic differentiation along it."""
        q = motion[1]
        v_ref, mu = self.right_inverse(A, w, self.descent(robot, q))
        return v_ref, arm.time_derivative(v_ref, *motion), mu


def resolve_null_space(
    robot: Robot, task: int, what: str, null_space: NullSpace | None, name: str | None = None
) -> NullSpace | None:
    """The null-space resolution a stage of a ``task``-D task (``what``) uses on ``robot``:
    None for an arm with as many joints as the task (eq. (27) as written), ``null_space`` or
    the default (joint limits) for a redundant one. Fewer joints than the task (an error
    about ``name``), or a null space asked of an arm without one, are refused."""
    if robot.nv < task:
        raise InvalidParameter(
            f"{robot.name} has {robot.nv} joints but {what} is a {task}-D task: it needs at "
            f"least {task}",
            name=name,
        )
    if robot.nv > task:
        return NullSpace() if null_space is None else null_space
    if null_space is not None and null_space.terms:
        raise InvalidParameter(
            f"{literal(robot.name)} has {robot.nv} joints for {what}, a {task}-D task: "
            "it has no null space to move in",
            name="null_space",
        )
    return None
