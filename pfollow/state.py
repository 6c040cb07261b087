"""The arm's state (q, v) with the Pinocchio quantities both controller stages need.

Pinocchio's ``computeCoriolisMatrix(q, v)`` pass leaves in its data the joint placements, the
joint Jacobians and their time variation, exactly as ``computeJointJacobiansTimeVariation``
does (checked in tests/test_state.py). So one call gives the Coriolis matrix C(q, v) of the
dynamic stage and the tool's position p, Jacobian J and dJ/dt of the kinematic stage: the
controller's model is evaluated once per control step, not once per stage.
"""

from __future__ import annotations

from operator import add

import numpy as np
import pinocchio as pin

from ._linalg3 import matvec

LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class ArmState:
    """Joint positions q and velocities v of a :class:`~pfollow.Robot`, with p, J, dJ/dt of
    its tool and C(q, v) computed together on first use, as lists of floats.

    Args:
        robot: the model the quantities are computed on (the controller's model).
        q: joint positions, (nq,) array. v: joint velocities [rad/s, m/s], (nv,) array.
    """

    __slots__ = ("_C", "_J", "_Jdot", "_p", "q", "robot", "v", "v_list")

    def __init__(self, robot, q: np.ndarray, v: np.ndarray):
        self.robot = robot
        self.q = q
        self.v = v
        self.v_list: list[float] = v.tolist()
        self._C = None

    def _evaluate(self) -> None:
        robot = self.robot
        model, data, fid = robot.model, robot.data, robot.frame_id
        self._C = pin.computeCoriolisMatrix(model, data, self.q, self.v).tolist()
        self._p = pin.updateFramePlacement(model, data, fid).translation.tolist()
        self._J = pin.getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED)[:3].tolist()
        Jdot = pin.getFrameJacobianTimeVariation(model, data, fid, LOCAL_WORLD_ALIGNED)
        self._Jdot = Jdot[:3].tolist()

    def tool_kinematics_rows(self) -> tuple[list[float], list[list[float]], list[list[float]]]:
        """(p [m], J, dJ/dt): the tool position and its LOCAL_WORLD_ALIGNED position Jacobian
        and time derivative, as rows (p_dot = J v)."""
        if self._C is None:
            self._evaluate()
        return self._p, self._J, self._Jdot

    def coriolis_rows(self) -> list[list[float]]:
        """C(q, v), the Christoffel Coriolis matrix, as rows."""
        if self._C is None:
            self._evaluate()
        return self._C

    def reference_torque_list(self, v_ref, a_ref) -> list[float]:
        """M(q) a_ref + C(q, v) v_ref + D(q) [N m, N] (eq. 32): ``rnea(q, 0, a_ref)`` gives
        M a_ref + D, the shared pass gives C."""
        robot = self.robot
        C = self.coriolis_rows()
        tau = pin.rnea(robot.model, robot.data, self.q, robot._zero_v, np.array(a_ref, float))
        return list(map(add, tau.tolist(), matvec(C, v_ref)))
