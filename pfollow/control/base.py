"""The dynamic stage of the cascade: torques that realise theta_dot_ref."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import numpy as np

from ..constants import constant
from ..engines.evaluators import DynamicFunction
from ..interface import Arm, KinematicReference, ReferenceExpressions
from ..model.robot import Robot
from .gains import Gain, gain_matrix, revision


class ControlOutput(NamedTuple):
    """One evaluation of a path-following controller."""

    torque: np.ndarray
    """u, the joint torques/forces [N m, N]."""
    state_rate: np.ndarray
    """d x / dt, the rate of the controller's state x: the estimates a_hat, then the law's
    internal states (a filter's), then a governed timing law's (s_d, s_d') (empty for a
    non-adaptive law on a law of time alone)."""
    reference: KinematicReference
    """The kinematic stage's output."""


DAMPING_BANDWIDTH = 10.0
"""The default Kd is this [1/s] times M at the neutral configuration."""


class DynamicController(ABC):
    """u = tau_model(q, v, theta_dot_ref, theta_ddot_ref, a_hat) - Kd e_dot [- (P J)^T e_xi].

    e_dot = v - theta_dot_ref. The optional backstepping term -(P J)^T e_xi (off by default, as
    in the paper) cancels the cross term e_xi^T P J e_dot that the paper's derivations of
    V2_dot and V3_dot drop: with it, V2_dot = -e_xi^T Kp e_xi - e_dot^T Kd e_dot holds exactly.

    Args:
        model: the controller's model of the arm.
        Kd: positive definite damping gain (scalar, vector or matrix) [N m s/rad, N s/m].
            Default (None): :data:`DAMPING_BANDWIDTH` times the model's M at its neutral
            configuration, so that e_dot decays at about 10 /s on any arm, light or heavy
            (a fixed number suits one arm's inertia only: docs/config.md).
        backstepping: add -(P J)^T e_xi.
    """

    estimate_names: tuple[str, ...] = ()
    state_names: tuple[str, ...] = ()
    """The law's internal states beyond the estimates (a filter's), integrated with them:
    the law's state is x = (a_hat, z), its ``symbolic`` rate d x / dt."""
    Kd = Gain()
    """The damping gain, nv x nv [N m s/rad, N s/m] (read-only; assign a new one)."""

    def __init__(self, model: Robot, Kd=None, backstepping: bool = False):
        self.model = model
        if Kd is None:
            Kd = DAMPING_BANDWIDTH * model.mass_matrix(model.neutral())
        self.Kd = gain_matrix(Kd, model.nv, "Kd")
        self.backstepping = bool(backstepping)
        self._evaluators: dict = {}

    @property
    def n_estimates(self) -> int:
        """Size k of the parameter estimate a_hat."""
        return len(self.estimate_names)

    @property
    def n_states(self) -> int:
        """Size of the law's state x = (a_hat, z): the estimates, then :attr:`state_names`."""
        return self.n_estimates + len(self.state_names)

    def initial_estimates(self) -> np.ndarray:
        """a_hat(0)."""
        return np.zeros(0)

    def initial_internal_state(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """z(0) at the initial state (q, v) (empty without :attr:`state_names`)."""
        return np.zeros(len(self.state_names))

    def symbolic(self, arm: Arm, q, v, ref: ReferenceExpressions, x) -> tuple:
        """(u, d x/dt) as CasADi expressions for the law's state x (:attr:`n_states`):
        :meth:`symbolic_model_torque` minus Kd e_dot [minus (P J)^T e_xi]. Here x is the
        estimates a_hat alone; a law with internal states (:attr:`state_names`) overrides
        this, splits x = (a_hat, z) and returns the rate of both. ``arm`` is the arm of
        :attr:`model` (:class:`~pfollow.interface.Arm`)."""
        e_dot = v - ref.theta_dot_ref
        tau, rate = self.symbolic_model_torque(arm, q, v, ref, x, e_dot)
        u = tau - constant(self.Kd, "Kd") @ e_dot
        if self.backstepping:
            u = u - ref.task_jacobian.T @ ref.task_error
        return u, rate

    @abstractmethod
    def symbolic_model_torque(self, arm: Arm, q, v, ref: ReferenceExpressions, a_hat, e_dot):
        """(tau_model, d a_hat/dt) before the damping -Kd e_dot, as CasADi expressions:
        the law itself, on the arm ``arm`` (:class:`~pfollow.engines.arm.SymbolicArm` on
        the compiled engine, :class:`~pfollow.engines.measured.MeasuredArm` on the pinocchio
        engine) at the reference ``ref``; e_dot = v - theta_dot_ref."""

    def torque(self, q, v, ref: KinematicReference, x) -> tuple[np.ndarray, np.ndarray]:
        """(u, d x/dt) at the arm's state (q, v) with the law's state x (the estimates a_hat,
        then :attr:`state_names`), evaluated on Pinocchio's numbers
        (:class:`~pfollow.engines.evaluators.DynamicFunction`)."""
        return self.evaluator(len(ref.task_error)).torque(q, v, ref, x)

    def evaluator(self, task_dimension: int):
        """This law's :class:`~pfollow.engines.evaluators.DynamicFunction` for a task of
        ``task_dimension``, built on first use and again after a gain changes."""
        key = (task_dimension, revision(self))
        if key not in self._evaluators:
            self._evaluators[key] = DynamicFunction(self, task_dimension, {})
        return self._evaluators[key]
