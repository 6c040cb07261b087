"""Non-adaptive dynamic controller, eq. (32)."""

from __future__ import annotations

from typing import Literal

import casadi as ca

from ..constants import constant
from ..model.robot import Robot
from ..schema import DynamicSection, register
from .base import DynamicController


class ComputedTorque(DynamicController):
    """u = M theta_ddot_ref + C(q, v) theta_dot_ref + D - Kd e_dot (eq. 32).

    Args:
        model: the controller's (fully known) model of the arm.
        Kd: damping gain. backstepping: see :class:`DynamicController`.
    """

    def __init__(self, model: Robot, Kd=None, backstepping: bool = False):
        super().__init__(model, Kd, backstepping)

    def symbolic_model_torque(self, arm, q, v, ref, a_hat, e_dot):
        tau = arm.slotine_li_torque(
            q, v, ref.theta_dot_ref, ref.theta_ddot_ref, constant(arm.parameters, "parameters")
        )
        return tau, ca.DM.zeros(0)


class NonAdaptiveConfig(DynamicSection):
    """``controller.dynamic.kind: non_adaptive``: eq. (32), the model fully known."""

    kind: Literal["non_adaptive"]


register(
    "controller.dynamic",
    NonAdaptiveConfig,
    lambda c, ctx: ComputedTorque(ctx.model, Kd=c.Kd, backstepping=c.backstepping),
)
