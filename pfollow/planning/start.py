"""Where a run starts when its configuration gives no ``simulation.q0`` (issue 33, item 5):
the inverse kinematics onto the path's start, within the joint limits.

The target is what the kinematic stage asks at t = 0: the tool at p_d = r(s) + q2d U1 + q3d U2
(the desired offsets in the normal plane), with s = s_d(0), the path frame's orientation for a
6-D task too (the stage's own ``orientation_error``, log3(R_d^T R)). A timing law fitted to the
start (time-optimal, governed: they start at q0's foot point) starts at ``simulation.s0``. The
residual is written from the stage's outputs (:data:`pfollow.interface.KINEMATIC_OUTPUTS`), so
every stage that gives them is served alike, and solved by bounded least squares
(``scipy.optimize.least_squares``, its Jacobian by automatic differentiation) from the
robot's reference configuration: the SRDF's named posture where one is shipped beside the
URDF, else the middle of its joint limits (the neutral value for a joint without).
"""

from __future__ import annotations

import copy
from typing import NamedTuple
from xml.etree import ElementTree

import casadi as ca
import numpy as np

from ..engines.arm import SymbolicArm
from ..exceptions import InvalidParameter
from ..model.robot import Robot
from ..model.urdf_files import srdf_path
from ..path.timing import Polynomial

__all__ = [
    "START_TOLERANCE", "StartConfiguration", "reference_configuration", "srdf_posture",
    "start_on_path",
]  # fmt: skip

START_TOLERANCE = 1e-9
"""The largest residual [m, rad] of a start configuration that counts as on the path."""


class StartConfiguration(NamedTuple):
    """The start found."""

    q0: np.ndarray
    """The configuration [rad, m] (nq values)."""
    s: float
    """The arc length [m] of the path point it reaches."""
    residual: float
    """|p - p_d| and |log3(R_d^T R)| at q0, the larger [m, rad]."""


def reference_configuration(robot: Robot) -> np.ndarray:
    """Where the search for a start begins: the SRDF's named posture where the robot ships
    one (:func:`srdf_posture`), for the joints it names; elsewhere the middle of each joint's
    position limits, and a joint without finite limits at its neutral value."""
    model = robot.model
    lower, upper = np.asarray(model.lowerPositionLimit), np.asarray(model.upperPositionLimit)
    q = np.asarray(robot.neutral(), float).copy()
    bounded = np.isfinite(lower) & np.isfinite(upper) & (upper - lower < 1e10)
    q[bounded] = 0.5 * (lower[bounded] + upper[bounded])
    for name, value in srdf_posture(robot).items():
        if model.existJointName(name):
            joint = model.joints[model.getJointId(name)]
            if joint.nq == 1:
                q[joint.idx_q] = value
    return q


def srdf_posture(robot: Robot) -> dict[str, float]:
    """The joint values of the SRDF's named posture (its ``group_state`` "default", else its
    first) where the robot's URDF has an SRDF beside it (:func:`srdf_path`); empty where
    there is none."""
    srdf = srdf_path(robot)
    if srdf is None:
        return {}
    try:
        root = ElementTree.parse(srdf).getroot()
    except ElementTree.ParseError:
        return {}
    states = root.findall("group_state")
    chosen = next((g for g in states if g.get("name") == "default"), states[0] if states else None)
    if chosen is None:
        return {}
    out = {}
    for joint in chosen.findall("joint"):
        try:
            out[str(joint.get("name"))] = float(str(joint.get("value")).split()[0])
        except ValueError:
            continue
    return out


def start_on_path(stage, s: float, reference: np.ndarray | None = None) -> StartConfiguration:
    """The configuration within the joint limits nearest ``reference`` (by default
    :func:`reference_configuration`) that puts the tool where ``stage`` asks at the path's
    arc length ``s`` [m]. Raises :class:`InvalidParameter` about ``q0`` when none is within
    :data:`START_TOLERANCE`."""
    robot: Robot = stage.robot
    if robot.nq != robot.nv:
        raise InvalidParameter(
            "finding a start needs an arm without continuous joints; give it", name="q0"
        )
    reference = reference_configuration(robot) if reference is None else reference
    at_s = copy.copy(stage)  # the same stage, s_d held at s (a law fitted to q0 needs q0)
    at_s.timing = Polynomial([float(s)])
    arm = SymbolicArm(robot)
    t, sym_s = ca.SX.sym("t"), ca.SX.sym("s")
    q, v = ca.SX.sym("q", robot.nq), ca.SX.sym("v", robot.nv)
    ref = at_s.symbolic(arm, t, q, v, sym_s)
    offsets = ca.vertcat(0.0, *getattr(stage, "offsets", (0.0, 0.0)))
    error = ref.p - ref.r - ref.rotation @ offsets
    if stage.task_dimension == 6:
        error = ca.vertcat(error, ref.orientation_error)
    outputs = [error, ca.jacobian(error, q), ref.theta_dot_ref]
    parts = ca.Function("pfollow_start_parts", [t, q, v, sym_s], outputs)
    rest = np.zeros(robot.nv)

    def function(x):  # at t = 0, at rest, at the path point s
        return parts(0.0, x, rest, float(s))

    model = robot.model
    lower = np.maximum(np.asarray(model.lowerPositionLimit, float), -1e10)
    upper = np.minimum(np.asarray(model.upperPositionLimit, float), 1e10)
    x0 = np.clip(reference, lower, upper)
    from scipy.optimize import least_squares  # deferred, start-up: scipy.optimize (0.5 s)

    fit = least_squares(
        lambda x: np.asarray(function(x)[0]).ravel(),
        x0,
        jac=lambda x: np.asarray(function(x)[1]),
        bounds=(lower, upper),
        xtol=1e-15, ftol=1e-15, gtol=1e-15,
    )  # fmt: skip
    x = fit.x
    if getattr(stage, "null_space", None) is not None and stage.null_space.terms:
        x = _at_rest(function, robot, x, stage.null_space.rate(robot))
    e = np.asarray(function(x)[0]).ravel()
    residual = max(float(np.linalg.norm(e[:3])), float(np.linalg.norm(e[3:])) if e.size > 3 else 0)
    if not residual <= START_TOLERANCE:
        raise InvalidParameter(
            f"none given, and no configuration within the joint limits puts the tool at the "
            f"path's start (s = {s:.4g} m; the closest is {residual * 1e3:.3g} mm off); give "
            "one",
            name="q0",
        )
    return StartConfiguration(x, float(s), residual)


REST_STEP = 1e-10
"""The null-space flow's step [rad] below which a redundant arm's start is at rest (its speed
below 2e-10 rad/s per unit of the flow's rate)."""
REST_ITERATIONS = 100
"""The most Gauss-Newton steps that :func:`_at_rest` takes."""


def _at_rest(function, robot: Robot, x0: np.ndarray, rate: float) -> np.ndarray:
    """A redundant arm's start moved, the tool held at the path's start, to where its
    null-space flow stops: the configuration the controller would settle at if s_d stood
    still there. There theta_dot_ref (at zero error, s_d held) = (I - A^# A) z = 0, so that a
    run from rest starts without a step in its reference speed. Found by Gauss-Newton steps
    (their Jacobian by forward differences in the joints' tangent space, halved until the
    residual falls) on the task error and h theta_dot_ref together, h = 0.5 / ``rate`` [s]
    (:meth:`~pfollow.control.redundancy.NullSpace.rate`): h theta_dot_ref is the step the
    flow would take, below :data:`REST_STEP` at rest. The flow itself is stiff (a joint of a
    small range is pulled back fast, the others slowly): explicit steps of it took thousands.
    Gauss-Newton finds any point where the flow stops; one that the flow leaves (an unstable
    equilibrium: the linearised flow on the null space of the task Jacobian has an eigenvalue
    > 0) is refused, and the flow is then followed by explicit steps from ``x0``
    (:func:`_flow`). Where neither stays within the limits on the path, ``x0`` is kept."""
    if rate <= 0:
        return x0
    h = 0.5 / rate
    lower = np.asarray(robot.model.lowerPositionLimit, float)
    upper = np.asarray(robot.model.upperPositionLimit, float)
    nv = robot.nv

    def residual(y):
        e, _, v = (np.asarray(z).ravel() for z in function(y))
        return np.concatenate([e, h * v])

    x, F = x0, residual(x0)
    for _ in range(REST_ITERATIONS):
        if not np.all(np.isfinite(F)) or np.max(np.abs(F[-nv:])) < REST_STEP:
            break
        try:
            dx = -np.linalg.lstsq(_jacobian(residual, robot, x, F), F, rcond=None)[0]
        except np.linalg.LinAlgError:
            break
        step, accepted = 1.0, False
        for _ in range(20):
            y = np.asarray(robot.integrate(x, step * dx), float)
            if np.all((y >= lower) & (y <= upper)):
                Fy = residual(y)
                if np.all(np.isfinite(Fy)) and np.linalg.norm(Fy) < np.linalg.norm(F):
                    accepted = True
                    break
            step /= 2
        if not accepted:
            break
        x, F = y, Fy
    end = _onto_path(function, robot, x, 5)
    if end is not None and _on_path(function, end, lower, upper):
        F = residual(end)
        at_rest = np.max(np.abs(F[-nv:])) < 1e3 * REST_STEP
        M = _jacobian(residual, robot, end, F)[-nv:] / h  # d theta_dot_ref / dq, where it stops
        if at_rest and _stable(M, np.asarray(function(end)[1])):
            return end
    return _flow(function, robot, x0, h, lower, upper)


def _jacobian(residual, robot: Robot, x: np.ndarray, F: np.ndarray) -> np.ndarray:
    """d residual / dq at x (where it is F), by forward differences of 1e-7 in the joints'
    tangent space."""
    eps = 1e-7
    steps = np.eye(robot.nv)
    return np.column_stack([(residual(robot.integrate(x, eps * d)) - F) / eps for d in steps])


def _onto_path(function, robot: Robot, y: np.ndarray, steps: int) -> np.ndarray | None:
    """y put back onto the path by up to ``steps`` minimum-norm Newton steps on the task
    error (None where a step cannot be solved)."""
    for _ in range(steps):
        e, A, _ = (np.asarray(z) for z in function(y))
        if not np.all(np.isfinite(e)) or np.linalg.norm(e) <= 1e-13:
            break
        try:
            step = np.linalg.lstsq(A, e.ravel(), rcond=None)[0]
        except np.linalg.LinAlgError:
            return None
        y = np.asarray(robot.integrate(y, -step), float)
    return y


def _on_path(function, x: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> bool:
    """Whether x puts the tool on the path (to :data:`START_TOLERANCE`) within the limits."""
    e = np.asarray(function(x)[0]).ravel()
    inside = np.all((x >= lower) & (x <= upper))
    return bool(np.all(np.isfinite(e)) and np.linalg.norm(e) <= START_TOLERANCE and inside)


def _stable(M: np.ndarray, A: np.ndarray) -> bool:
    """Whether the flow dq/dt = v(q), linearised (dv/dq = ``M``), is stable on the null space
    of the task Jacobian ``A``: no eigenvalue of its restriction there above 1e-9."""
    _, sv, vt = np.linalg.svd(A)
    basis = vt[int(np.sum(sv > 1e-12 * max(sv.max(), 1.0))) :].T
    if not basis.size:
        return True
    restricted = basis.T @ M @ basis
    return bool(
        np.all(np.isfinite(restricted)) and np.linalg.eigvals(restricted).real.max() <= 1e-9
    )


FLOW_ITERATIONS = 5000
"""The most explicit steps that :func:`_flow` takes."""


def _flow(function, robot: Robot, x: np.ndarray, h: float, lower, upper) -> np.ndarray:
    """The null-space flow from x by explicit steps of h [s], each put back on the path by
    Newton's method, to where its step falls below :data:`REST_STEP` (or the last
    configuration on the path within the limits)."""
    for _ in range(FLOW_ITERATIONS):
        v_ref = np.asarray(function(x)[2]).ravel()
        if not np.all(np.isfinite(v_ref)) or h * np.max(np.abs(v_ref)) < REST_STEP:
            break
        y = np.clip(np.asarray(robot.integrate(x, h * v_ref), float), lower, upper)
        y = _onto_path(function, robot, y, 3)  # the flow leaves the path to second order
        if y is None or not _on_path(function, y, lower, upper):
            return x
        x = y
    return x
