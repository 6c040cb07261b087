"""Robust (sliding-mode) dynamic controller, eq. (49)."""

from __future__ import annotations

from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..constants import constant
from ..exceptions import InvalidParameter
from ..schema import DynamicSection, GainValue, PerJoint, register
from .adaptive import AdaptiveController, adaptive_arguments
from .gains import Gain, nonnegative_vector
from .guard import GuardConfig


class RobustController(AdaptiveController):
    """Eq. (49): the adaptive law (36)-(37) plus the switching term -Ks sign(e_dot).

    With a parametrisation of no unknowns it is the non-adaptive law (32) plus the switching
    term. The paper's condition for V4_dot <= 0 (eq. 55) is Ks >= A + epsilon, with A the
    bound of the structural disturbance (Assumption 1).

    Args:
        Ks: switching gain per joint (scalar or nv values) [N m, N], > 0.
        boundary_layer: phi >= 0 [rad/s, m/s]. 0 (default) gives sign(e_dot) as in the
            paper; phi > 0 replaces it with sat(e_dot / phi), which removes chattering at the
            cost of an ultimate error bound of order phi instead of convergence to zero.
        Other arguments as :class:`AdaptiveController`.
    """

    Ks = Gain()
    """The switching gain per joint [N m, N] (read-only; assign a new one)."""

    def __init__(
        self,
        parametrization,
        Kd=None,
        Ks=1.0,
        boundary_layer: float = 0.0,
        Gamma=None,
        initial_estimates=None,
        backstepping: bool = False,
        guard=None,
    ):
        super().__init__(parametrization, Kd, Gamma, initial_estimates, backstepping, guard)
        nv = parametrization.model.nv
        self.Ks = nonnegative_vector(Ks, nv, "Ks")
        if np.any(self.Ks <= 0.0):
            raise InvalidParameter(f"{Ks!r} must be > 0", name="Ks")
        phi = float(boundary_layer)
        if not (np.isfinite(phi) and phi >= 0.0):
            raise InvalidParameter(f"{boundary_layer!r} must be >= 0", name="boundary_layer")
        self.boundary_layer = phi

    def symbolic_switching(self, e_dot):
        """sign(e_dot), or sat(e_dot / phi) = clip(e_dot / phi, -1, 1) inside the boundary
        layer phi, as a CasADi expression."""
        phi = self.boundary_layer
        if phi == 0.0:
            return ca.sign(e_dot)
        # comparisons, not fmin/fmax, so that NaN stays NaN
        x = e_dot / constant(phi, "boundary_layer")
        return ca.if_else(x > 1.0, 1.0, ca.if_else(x < -1.0, -1.0, x))

    def switching(self, e_dot) -> np.ndarray:
        """:meth:`symbolic_switching` at the numbers e_dot."""
        e = np.asarray(e_dot, dtype=float)
        x = ca.SX.sym("e_dot", len(e))
        f = ca.Function("pfollow_switching", [x], [self.symbolic_switching(x)])
        return np.asarray(f(e), dtype=float).ravel()

    def symbolic_model_torque(self, arm, q, v, ref, a_hat, e_dot):
        """The adaptive law's model torque minus Ks sign(e_dot) (eq. 49)."""
        tau, rate = super().symbolic_model_torque(arm, q, v, ref, a_hat, e_dot)
        return tau - constant(self.Ks, "Ks") * self.symbolic_switching(e_dot), rate


class RobustConfig(DynamicSection):
    """``controller.dynamic.kind: robust``: eq. (49), the switching term Ks sign(e_dot) (or
    sat(e_dot / phi)), with or without unknown parameters."""

    kind: Literal["robust"]
    Ks: PerJoint = 1.0
    boundary_layer: float = Field(0.0, ge=0)
    parametrization: Literal["standard", "base", "log_cholesky", "paper_rtr"] = "standard"
    unknown: list[str] = Field(default_factory=list)
    scales: list[float] | None = None
    Gamma: GainValue | None = None
    initial_estimates: list[float] | Literal["nominal"] | None = None
    guard: GuardConfig | None = None
    """Projection, dead zone and leakage (:mod:`pfollow.control.guard`)."""


register(
    "controller.dynamic",
    RobustConfig,
    lambda c, ctx: RobustController(
        Ks=c.Ks, boundary_layer=c.boundary_layer, **adaptive_arguments(c, ctx.model)
    ),
)
