"""The simulated robot: the true dynamics, which may differ from the controller's model."""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from .disturbances import Disturbance
from .robot import Robot


class Plant:
    """M(q) a + C(q, v) v + D(q) + delta(t, q, v) = u (eqs. 1 and 4), solved by ``pin.aba``.

    Args:
        robot: the true arm (e.g. ``model.with_payload(...)``).
        disturbance: the structural disturbance delta, if any.
    """

    def __init__(self, robot: Robot, disturbance: Disturbance | None = None):
        self.robot = robot
        self.disturbance = disturbance
        self._model = robot.model
        self._data = robot.model.createData()

    def acceleration(self, t: float, q: np.ndarray, v: np.ndarray, u: np.ndarray) -> np.ndarray:
        """The joint acceleration [rad/s^2, m/s^2] under the command u."""
        tau = u if self.disturbance is None else u - self.disturbance(t, q, v)
        return pin.aba(self._model, self._data, q, v, tau).copy()
