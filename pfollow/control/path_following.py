"""The cascade of Figure 2: kinematic controller (27) feeding a dynamic controller."""

from __future__ import annotations

import numpy as np

from ..engines.evaluators import ControllerFunctions
from .base import ControlOutput, DynamicController
from .gains import revision
from .kinematic import KinematicStage


class PathFollowingController:
    """Kinematic stage plus dynamic stage.

    Args:
        kinematic: produces theta_dot_ref, theta_ddot_ref (eq. 27; any
            :class:`~pfollow.control.kinematic.KinematicStage`: a path task, a pose task or a
            joint trajectory).
        dynamic: realises them with torques (eqs. 32, 36-37 or 49).
    """

    def __init__(self, kinematic: KinematicStage, dynamic: DynamicController):
        self.kinematic = kinematic
        self.dynamic = dynamic
        self._evaluator: tuple[tuple[int, int], ControllerFunctions] | None = None

    @property
    def estimate_names(self) -> tuple[str, ...]:
        return self.dynamic.estimate_names

    def initial_estimates(self) -> np.ndarray:
        return self.dynamic.initial_estimates()

    @property
    def state_names(self) -> tuple[str, ...]:
        """The names of the controller's states after the estimates: the dynamic law's
        (:attr:`DynamicController.state_names`), then a governed timing law's (s_d, s_d')."""
        return (*self.dynamic.state_names, *self.kinematic.timing.state_names)

    @property
    def state_size(self) -> int:
        """Size of the controller's state x = (a_hat, z, z_timing): the dynamic law's
        (:attr:`DynamicController.n_states`), then a governed timing law's."""
        return self.dynamic.n_states + len(self.kinematic.timing.state_names)

    def initial_state(self, q: np.ndarray, v: np.ndarray, a_hat: np.ndarray) -> np.ndarray:
        """x(0) = (a_hat(0), z(0), z_timing(0)) at the initial state (q, v)."""
        z = self.dynamic.initial_internal_state(np.asarray(q, float), np.asarray(v, float))
        z_timing = self.kinematic.timing.initial_state()
        return np.concatenate([np.asarray(a_hat, float), z, z_timing])

    def __call__(
        self, t: float, q: np.ndarray, v: np.ndarray, x: np.ndarray, s_hint: float
    ) -> ControlOutput:
        """The torque and the rate of the controller's state at time t [s], the arm's state
        (q, v) and the controller's state x (:meth:`initial_state`: the estimates a_hat,
        the law's internal states, a governed timing law's), evaluated on Pinocchio's
        numbers."""
        functions = self.evaluator()
        B = functions.buffers
        functions.evaluate(t, np.asarray(q, float), np.asarray(v, float), x, s_hint)
        reference = functions.kinematic.record(t)
        return ControlOutput(B["u"].copy(), B["x_rate"].copy(), reference)

    def evaluator(self):
        """Both stages' :class:`~pfollow.engines.evaluators.ControllerFunctions`, built on
        first use and again after a gain of either stage changes."""
        key = (revision(self.kinematic), revision(self.dynamic))
        if self._evaluator is None or self._evaluator[0] != key:
            self._evaluator = (key, ControllerFunctions(self))
        return self._evaluator[1]
