"""The simulated robot: the true dynamics, which may differ from the controller's model."""

from __future__ import annotations

import math
from collections.abc import Sequence

import casadi as ca
import numpy as np
import pinocchio as pin

from ..constants import constant
from ..exceptions import InvalidParameter
from .disturbances import Disturbance
from .drive import Drive
from .limits import per_joint_limits, position_limits
from .mujoco_plant import MujocoPhysics
from .robot import Robot


class Plant:
    """M(q) a + C(q, v) v + D(q) + delta(t, q, v) = sat(u) (eqs. 1 and 4), by ``pin.aba``.

    Args:
        robot: the true arm (e.g. ``model.with_payload(...)``).
        disturbance: the structural disturbance delta, if any.
        torque_limits: None (no saturation), ``"urdf"`` (the URDF's ``effort`` limits) or one
            limit per joint [N m, N]; the applied torque is clip(u, -limit, limit).
        joint_limits: ``"urdf"`` to watch the URDF's finite position limits (reported as
            the ``beyond_limits`` event, not enforced), None or ``"none"`` not to.
        physics: None to integrate the rigid-body dynamics with Pinocchio (``pin.aba``, the
            engine's integrator), or a :class:`~pfollow.model.mujoco_plant.MujocoPhysics` to
            step them with MuJoCo (sampled control only; the applied torque held over each
            control period).
        drive: sensors, delay and actuator between the controller and the arm
            (:class:`~pfollow.model.drive.Drive`; None: the controller sees the true state and
            its torque acts at once).
    """

    def __init__(
        self,
        robot: Robot,
        disturbance: Disturbance | None = None,
        torque_limits: str | Sequence[float] | None = None,
        joint_limits: str | None = None,
        physics: MujocoPhysics | None = None,
        drive: Drive | None = None,
    ):
        self.robot = robot
        self.physics = physics
        """None (Pinocchio) or the :class:`~pfollow.model.mujoco_plant.MujocoPhysics`."""
        self.drive = drive if drive is not None and drive.active else None
        """The :class:`~pfollow.model.drive.Drive`, or None."""
        self.disturbance = disturbance
        self._model = robot.model
        self._data = robot.model.createData()
        self.torque_limits = _limits(robot, torque_limits)
        self.position_limits = _position_limits(robot, joint_limits)
        """(joint's q index, lower, upper) per velocity coordinate with finite limits in the
        URDF, else None; None when not watched."""
        self._function: ca.Function | None = None

    @property
    def events(self) -> tuple[str, ...]:
        """The per-joint events this plant watches
        (:data:`pfollow.engines.events.JOINT_EVENTS`)."""
        watched = []
        if self.torque_limits is not None:
            watched.append("saturated")
        if self.position_limits is not None:
            watched.append("beyond_limits")
        return tuple(watched)

    def symbolic_event_flags(self, q, u) -> dict:
        """:meth:`event_flags` as CasADi expressions (every event; zeros when unwatched)."""
        nv = u.shape[0]
        flags = {"saturated": ca.DM.zeros(nv), "beyond_limits": ca.DM.zeros(nv)}
        if self.torque_limits is not None:
            flags["saturated"] = ca.fabs(u) > constant(self.torque_limits, "torque_limits")
        if self.position_limits is not None:
            flags["beyond_limits"] = ca.vertcat(*[
                0 if lim is None else ca.logic_or(q[lim[0]] < lim[1], q[lim[0]] > lim[2])
                for lim in self.position_limits
            ])  # fmt: skip
        return flags

    def symbolic_applied_torque(self, t, q, v, u) -> ca.SX:
        """clip(u, -limit, limit) - delta(t, q, v) [N m, N] as a CasADi expression: what
        drives the arm's rigid-body dynamics under the command u."""
        tau = self.symbolic_limited_torque(u)
        if self.disturbance is not None:
            tau = tau - self.disturbance.symbolic(t, q, v)
        return tau

    def symbolic_disturbed_torque(self, t, q, v, tau) -> ca.SX:
        """tau - delta(t, q, v) [N m, N]: what drives the rigid-body dynamics when the
        actuator delivers tau (the command already limited, delayed and filtered by the
        drive)."""
        if self.disturbance is None:
            return tau
        return tau - self.disturbance.symbolic(t, q, v)

    def limit(self, u: np.ndarray) -> np.ndarray:
        """clip(u, -limit, limit) [N m, N] on numbers (u itself without limits)."""
        if self.torque_limits is None:
            return np.asarray(u, float)
        return np.clip(u, -self.torque_limits, self.torque_limits)

    def symbolic(self, arm, t, q, v, u) -> ca.SX:
        """The acceleration as a CasADi expression: the forward dynamics of ``arm`` (the
        SymbolicArm of :attr:`robot`) under :meth:`symbolic_applied_torque`."""
        tau = self.symbolic_applied_torque(t, q, v, u)
        return arm.forward_dynamics(q, v, tau, constant(arm.parameters, "parameters"))

    def symbolic_limited_torque(self, u) -> ca.SX:
        """clip(u, -limit, limit) [N m, N] as a CasADi expression (u itself without limits)."""
        if self.torque_limits is None:
            return u
        # comparisons, not fmin/fmax: NaN stays NaN
        lim = constant(self.torque_limits, "torque_limits")
        return ca.if_else(u > lim, lim, ca.if_else(u < -lim, -lim, u))

    # numbers: the expressions above, evaluated
    def _numeric(self) -> ca.Function:
        if self._function is None:
            nv, nq = self.robot.nv, self.robot.nq
            t, q, v, u = ca.SX.sym("t"), ca.SX.sym("q", nq), ca.SX.sym("v", nv), ca.SX.sym("u", nv)
            flags = self.symbolic_event_flags(q, u)
            outs = [self.symbolic_limited_torque(u), self.symbolic_applied_torque(t, q, v, u)]
            self._function = ca.Function("pfollow_plant", [t, q, v, u], [*outs, flags["saturated"]])
        return self._function

    def applied_torque(self, u: np.ndarray) -> np.ndarray:
        """The torque the actuators deliver: u clipped to the limits [N m, N]."""
        u = np.asarray(u, dtype=float)
        zeros_q, zeros_v = np.zeros(self.robot.nq), np.zeros(self.robot.nv)
        return np.asarray(self._numeric()(0.0, zeros_q, zeros_v, u)[0], dtype=float).ravel()

    def saturated(self, u: np.ndarray) -> np.ndarray | None:
        """Which joints' commands exceed their limits (None without limits)."""
        if self.torque_limits is None:
            return None
        u = np.asarray(u, dtype=float)
        zeros_q, zeros_v = np.zeros(self.robot.nq), np.zeros(self.robot.nv)
        return np.asarray(self._numeric()(0.0, zeros_q, zeros_v, u)[2]).ravel() > 0.5

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The joint acceleration [rad/s^2, m/s^2] under the command u: Pinocchio's forward
        dynamics under :meth:`symbolic_applied_torque`."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        tau = np.asarray(self._numeric()(t, q, v, np.asarray(u, float))[1], dtype=float).ravel()
        return pin.aba(self._model, self._data, q, v, tau).copy()


def _position_limits(robot: Robot, spec) -> list | None:
    """(q index, lower, upper) per velocity coordinate with finite URDF limits, else None."""
    if spec is None or spec == "none":
        return None
    if spec != "urdf":
        raise InvalidParameter(f"{spec!r} is not 'urdf' or 'none'", name="joint_limits")
    lower, upper, index = position_limits(robot)
    return [
        (int(k), float(lo), float(hi)) if math.isfinite(lo) else None
        for lo, hi, k in zip(lower, upper, index, strict=True)
    ]


def _limits(robot: Robot, spec) -> np.ndarray | None:
    return per_joint_limits(robot, spec, "torque_limits", "effortLimit")
