"""The cascade of Figure 2: kinematic controller (27) feeding a dynamic controller."""

from __future__ import annotations

import numpy as np

from ..state import ArmState
from .base import ControlOutput, DynamicController
from .kinematic import KinematicController


class PathFollowingController:
    """Kinematic stage plus dynamic stage.

    Args:
        kinematic: produces theta_dot_ref, theta_ddot_ref (eq. 27).
        dynamic: realises them with torques (eqs. 32, 36-37 or 49).
    """

    def __init__(self, kinematic: KinematicController, dynamic: DynamicController):
        self.kinematic = kinematic
        self.dynamic = dynamic

    @property
    def estimate_names(self) -> tuple[str, ...]:
        return self.dynamic.estimate_names

    def initial_estimates(self) -> np.ndarray:
        return self.dynamic.initial_estimates()

    def __call__(
        self, t: float, q: np.ndarray, v: np.ndarray, a_hat: np.ndarray, s_hint: float
    ) -> ControlOutput:
        """The torque and the estimate rate at time t [s], state (q, v) and estimate a_hat."""
        u, rate, ref = self._evaluate(t, q, v, np.asarray(a_hat, dtype=float).tolist(), s_hint)
        return ControlOutput(np.array(u), np.array(rate), ref)

    def _evaluate(self, t: float, q: np.ndarray, v: np.ndarray, a_hat: list[float], s_hint):
        """(u, d a_hat/dt, reference) with a_hat, u and the rate as lists of floats: the
        simulator's hot loop."""
        state = ArmState(self.kinematic.robot, q, v)
        ref = self.kinematic._reference(t, state, s_hint)
        if self.dynamic.model is not state.robot:  # stages on different models share nothing
            state = ArmState(self.dynamic.model, q, v)
        u, rate = self.dynamic._torque_list(state, ref, a_hat)
        return u, rate, ref
