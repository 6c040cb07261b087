"""The cascade of Figure 2: kinematic controller (27) feeding a dynamic controller."""

from __future__ import annotations

import numpy as np

from .base import ControlOutput, DynamicController
from .gains import revision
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
        self._evaluator = None

    @property
    def estimate_names(self) -> tuple[str, ...]:
        return self.dynamic.estimate_names

    def initial_estimates(self) -> np.ndarray:
        return self.dynamic.initial_estimates()

    def __call__(
        self, t: float, q: np.ndarray, v: np.ndarray, a_hat: np.ndarray, s_hint: float
    ) -> ControlOutput:
        """The torque and the estimate rate at time t [s], state (q, v) and estimate a_hat,
        evaluated on Pinocchio's numbers."""
        functions = self.evaluator()
        B = functions.buffers
        functions.evaluate(t, np.asarray(q, float), np.asarray(v, float), a_hat, s_hint)
        reference = functions.kinematic.record(t)
        return ControlOutput(B["u"].copy(), B["a_hat_rate"].copy(), reference)

    def evaluator(self):
        """Both stages' :class:`~pfollow.engines.pinocchio.ControllerFunctions`, built on
        first use and again after a gain of either stage changes."""
        from ..engines.pinocchio import ControllerFunctions

        key = (revision(self.kinematic), revision(self.dynamic))
        if self._evaluator is None or self._evaluator[0] != key:
            self._evaluator = (key, ControllerFunctions(self))
        return self._evaluator[1]
