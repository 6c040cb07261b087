"""The dynamic stage of the cascade: torques that realise theta_dot_ref."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple

import casadi as ca
import numpy as np

from .._linalg3 import difference, matvec
from ..exceptions import NoSymbolicForm
from ..gains import Gain, gain_matrix
from ..robot import Robot
from ..state import ArmState
from .kinematic import KinematicReference, ReferenceExpressions


class ControlOutput(NamedTuple):
    """One evaluation of a path-following controller."""

    torque: np.ndarray
    """u, the joint torques/forces [N m, N]."""
    estimate_rate: np.ndarray
    """d a_hat / dt (empty for non-adaptive controllers)."""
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
    Kd = Gain("_Kd_rows")
    """The damping gain, nv x nv [N m s/rad, N s/m] (read-only; assign a new one)."""

    def __init__(self, model: Robot, Kd=None, backstepping: bool = False):
        self.model = model
        if Kd is None:
            Kd = DAMPING_BANDWIDTH * model.mass_matrix(model.neutral())
        self.Kd = gain_matrix(Kd, model.nv, "Kd")
        self.backstepping = bool(backstepping)

    @property
    def n_estimates(self) -> int:
        """Size k of the parameter estimate a_hat."""
        return len(self.estimate_names)

    def initial_estimates(self) -> np.ndarray:
        """a_hat(0)."""
        return np.zeros(0)

    @abstractmethod
    def model_torque(
        self, state: ArmState, ref: KinematicReference, a_hat, e_dot
    ) -> tuple[list[float], list[float]]:
        """(tau_model, d a_hat/dt) before the damping -Kd e_dot, as lists of floats; a_hat
        and e_dot = v - theta_dot_ref are lists of floats too."""

    def symbolic(self, arm, q, v, ref: ReferenceExpressions, a_hat) -> tuple:
        """(u, d a_hat/dt) as CasADi expressions: :meth:`symbolic_model_torque` minus
        Kd e_dot [minus (P J)^T e_xi]. ``arm`` is the SymbolicArm of :attr:`model`."""
        e_dot = v - ref.v_ref
        tau, rate = self.symbolic_model_torque(arm, q, v, ref, a_hat, e_dot)
        u = tau - ca.DM(self.Kd) @ e_dot
        if self.backstepping:
            u = u - ref.task_jacobian.T @ ref.task_error
        return u, rate

    def symbolic_model_torque(self, arm, q, v, ref: ReferenceExpressions, a_hat, e_dot):
        """:meth:`model_torque` as CasADi expressions; laws without one raise
        :class:`NoSymbolicForm` (the compiled engine cannot run them)."""
        raise NoSymbolicForm(self)

    def torque(self, q, v, ref: KinematicReference, a_hat) -> tuple[np.ndarray, np.ndarray]:
        """(u, d a_hat/dt) at state (q, v) with estimate a_hat."""
        state = ArmState(self.model, q, v)
        u, rate = self._torque_list(state, ref, np.asarray(a_hat, dtype=float).tolist())
        return np.array(u), np.array(rate)

    def _torque_list(self, state: ArmState, ref: KinematicReference, a_hat) -> tuple[list, list]:
        """:meth:`torque` at ``state`` (of :attr:`model`) with a_hat and the results as lists
        of floats: the hot loop's form."""
        e_dot = difference(state.v_list, ref.v_ref)
        tau, rate = self.model_torque(state, ref, a_hat, e_dot)
        u = difference(tau, matvec(self._Kd_rows, e_dot))
        if self.backstepping:
            u = difference(u, ref.task_jacobian.T.dot(ref.task_error).tolist())
        return u, rate
