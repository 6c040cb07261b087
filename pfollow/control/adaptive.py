"""Adaptive dynamic controller, eqs. (36)-(37)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..constants import constant
from ..exceptions import InvalidParameter
from ..model.parametrization import (
    FrictionParameters,
    Parametrization,
    make_parametrization,
)
from ..schema import DynamicSection, GainValue, register
from .base import DynamicController
from .gains import Gain, gain_matrix
from .guard import AdaptationGuard, GuardConfig


class AdaptiveController(DynamicController):
    """u = M0 theta_ddot_ref + C0 theta_dot_ref + D0 + Y1 a_hat - Kd e_dot (eq. 36),
    d a_hat/dt = -Gamma Y1^T e_dot (eq. 37), Y1 = Y1(q, v, theta_dot_ref, theta_ddot_ref).

    Args:
        parametrization: which parameters are unknown and their regressor.
        Kd: damping gain (default: see :class:`DynamicController`).
        Gamma: adaptation gain, symmetric positive definite k x k (scalar, vector or matrix),
            in the units of the parametrisation's ``a``; required when there are unknown
            parameters: no default suits parameters in kg, kg m and kg m^2 alike.
        initial_estimates: a_hat(0): k values (default zeros), or ``"nominal"`` for the values
            in the controller's model (e.g. the arm without its unknown payload).
        backstepping: see :class:`DynamicController`.
        guard: projection, dead zone and leakage on d a_hat/dt
            (:class:`~pfollow.control.guard.AdaptationGuard`; None: eq. (37) as it is).
    """

    Gamma = Gain()
    """The adaptation gain, k x k, in the units of the parametrisation's ``a`` (read-only)."""

    def __init__(
        self,
        parametrization: Parametrization,
        Kd=None,
        Gamma=None,
        initial_estimates: Sequence[float] | None = None,
        backstepping: bool = False,
        guard: AdaptationGuard | None = None,
    ):
        super().__init__(parametrization.model, Kd, backstepping)
        self.parametrization = parametrization
        k = parametrization.size
        self.estimate_names = parametrization.estimate_names
        if k and Gamma is None:
            raise InvalidParameter(
                f"required for the unknown parameters "
                f"{list(parametrization.estimate_names)} (no default suits parameters in kg, "
                "kg m and kg m^2 alike; choosing it: docs/config.md)",
                name="Gamma",
            )
        self.Gamma = gain_matrix(Gamma, k, "Gamma") if k else np.zeros((0, 0))
        if isinstance(initial_estimates, str):
            if initial_estimates != "nominal":
                raise InvalidParameter(
                    f"{initial_estimates!r} is not 'nominal' or a list of {k} numbers",
                    name="initial_estimates",
                )
            a0 = parametrization.model_values.copy()
        elif initial_estimates is None:
            a0 = np.zeros(k)
        else:
            a0 = np.asarray(initial_estimates, float)
        if a0.shape != (k,) or not np.all(np.isfinite(a0)):
            raise InvalidParameter(
                f"expected {k} finite values for "
                f"{list(self.estimate_names)}, got {initial_estimates!r}",
                name="initial_estimates",
            )
        self._a0 = a0
        if guard is not None and guard.active and not k:
            raise InvalidParameter(
                "the law has no unknown parameters to guard; remove it or name `unknown`",
                name="guard",
            )
        self.guard = guard if guard is not None and guard.active else None
        """The guard on the estimates' rate (None: none)."""
        self.resolved_guard = (  # the guard's box and layers on these estimates
            None
            if self.guard is None
            else self.guard.resolve(
                self.estimate_names, parametrization.model_values, a0, self.Gamma
            )
        )

    def initial_estimates(self) -> np.ndarray:
        return self._a0.copy()

    def symbolic(self, arm, q, v, ref, x) -> tuple:
        """(u, d x/dt): :meth:`DynamicController.symbolic` on the estimates x[:k], the
        law's other terms (:meth:`symbolic_extension`), then the guard on d a_hat/dt."""
        k = self.n_estimates
        a_hat = x[:k]
        u, rate = super().symbolic(arm, q, v, ref, a_hat)
        rate, internal = self.symbolic_extension(arm, q, v, ref, x, u, rate)
        if self.resolved_guard is not None:
            rate = self.resolved_guard.symbolic_rate(rate, a_hat, v - ref.theta_dot_ref)
        return u, ca.vertcat(rate, internal) if self.state_names else rate

    def symbolic_extension(self, arm, q, v, ref, x, u, rate) -> tuple:
        """(d a_hat/dt, d z/dt): a subclass's additions to eq. (37)'s ``rate`` and the rate
        of its internal states z = x[k:] (:attr:`state_names`), at the torque ``u``; here
        ``rate`` unchanged and no internal state."""
        return rate, ca.DM.zeros(0)

    def symbolic_model_torque(self, arm, q, v, ref, a_hat, e_dot):
        """Eq. (36) with Y1 = d tau / d a_hat, and eq. (37) as -Gamma Y1^T e_dot by reverse-
        mode automatic differentiation."""
        tau = self.parametrization.symbolic_torque(
            arm, q, v, ref.theta_dot_ref, ref.theta_ddot_ref, a_hat
        )
        if not self.parametrization.size:
            return tau, ca.DM.zeros(0)
        return tau, -constant(self.Gamma, "Gamma") @ ca.jtimes(tau, a_hat, e_dot, True)


class AdaptiveConfig(DynamicSection):
    """``controller.dynamic.kind: adaptive``: eqs. (36)-(37), unknown parameters estimated
    online."""

    kind: Literal["adaptive"]
    parametrization: Literal["standard", "base", "log_cholesky", "paper_rtr"] = "standard"
    unknown: list[str] = Field(min_length=1)
    scales: list[float] | None = None
    Gamma: GainValue
    initial_estimates: list[float] | Literal["nominal"] | None = None
    friction: list[Literal["viscous", "coulomb"]] = Field(default_factory=list)
    """Joint friction estimated too: per kind one coefficient per joint, after the inertial
    unknowns (:class:`~pfollow.model.parametrization.FrictionParameters`)."""
    friction_smoothing: float = Field(0.0, ge=0)
    """eps [rad/s]: the Coulomb column tanh(v / eps); 0: sign(v)."""
    guard: GuardConfig | None = None
    """Projection, dead zone and leakage (:mod:`pfollow.control.guard`)."""


def adaptive_arguments(c, model) -> dict:
    """The arguments of :class:`AdaptiveController` (and its subclasses) from a section."""
    parametrization = make_parametrization(c.parametrization, model, c.unknown, c.scales)
    friction = getattr(c, "friction", None)  # the adaptive family's sections have it
    if friction:
        parametrization = FrictionParameters(parametrization, friction, c.friction_smoothing)
    return dict(
        parametrization=parametrization,
        Kd=c.Kd,
        Gamma=c.Gamma,
        initial_estimates=c.initial_estimates,
        backstepping=c.backstepping,
        guard=None if getattr(c, "guard", None) is None else c.guard.build(),
    )


register(
    "controller.dynamic",
    AdaptiveConfig,
    lambda c, ctx: AdaptiveController(**adaptive_arguments(c, ctx.model)),
)
