"""Composite adaptation (Slotine and Li, 1989): eq. (37) plus a prediction error.

The plain law (37) corrects the estimates only through the tracking error e_dot. The
composite law adds the error of a torque model's prediction, here in the power form that
needs no acceleration: the arm's energy E = T + U obeys dE/dt = q_dot^T tau. Filtered by
lambda / (s + lambda), both sides are known without differentiating:

    y = lambda/(s+lambda)[q_dot^T u]          (measured: the filtered power)
    y_hat = lambda (E(q, q_dot; a_hat) - E_f)  (predicted: E minus its filtered value)

E is affine in the estimates, E = E0 + E1^T a, so with the filter states F' = lambda (E1 - F),
F0' = lambda (E0 - F0) (started at E1, E0 of the initial state), y_hat = lambda (E0 - F0) +
phi^T a_hat with phi = lambda (E1 - F) (the prediction's regressor; not the excitation's
information matrix W of :mod:`pfollow.simulation.excitation`), and the prediction error is
eps = y_hat - y = phi^T a_tilde. The law

    d a_hat / dt = -Gamma (Y1^T e_dot + kappa phi eps)

adds -kappa a_tilde^T phi phi^T a_tilde <= 0 to the derivative of eq. (44)'s V3, so V3 still does
not increase (with backstepping, exactly), and the estimates converge along every direction
the power excites, not only through e_dot. The filter states are the law's internal states
(:attr:`DynamicController.state_names`), integrated with the estimates by both engines.

The power balance assumes that u is the whole torque on the rigid bodies. Joint friction does
work: q_dot^T u = dE/dt + q_dot^T tau_f. With friction estimated
(:class:`~pfollow.model.parametrization.FrictionParameters`), q_dot^T tau_f = D(q_dot)^T f is
linear in the coefficients and filtered alike, G' = lambda (D - G), G(0) = 0, so the
prediction gains G^T f_hat and phi gains G in the friction entries: eps = phi^T a_tilde again,
with the friction included. Without it, friction (like saturation or an external torque)
biases the power, and the prediction term drives the inertial estimates to absorb it.
"""

from __future__ import annotations

from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..constants import constant
from ..engines.arm import CheckedArms
from ..exceptions import InvalidParameter, NoSymbolicForm
from ..schema import register
from .adaptive import AdaptiveConfig, AdaptiveController, adaptive_arguments


class CompositeAdaptiveController(AdaptiveController):
    """The adaptive law (36)-(37) with the prediction error of the filtered power.

    Args:
        parametrization: an affine parametrisation by standard parameters (``standard`` or
            ``base``: its estimates must enter the energy linearly).
        filter_bandwidth: lambda, the power filter's bandwidth [1/s], > 0.
        prediction_gain: kappa >= 0, the weight of the prediction error [1/W]; 0 gives the
            plain law.
        Kd, Gamma, initial_estimates, backstepping, guard: as :class:`AdaptiveController`.
    """

    def __init__(
        self, parametrization, Kd=None, Gamma=None, initial_estimates=None,
        backstepping: bool = False, filter_bandwidth: float = 5.0, prediction_gain: float = 1.0,
        guard=None,
    ):  # fmt: skip
        super().__init__(parametrization, Kd, Gamma, initial_estimates, backstepping, guard)
        for name, value, low in (("filter_bandwidth", filter_bandwidth, 0.0),
                                 ("prediction_gain", prediction_gain, None)):  # fmt: skip
            value = float(value)
            if not np.isfinite(value) or value < 0 or (low is not None and value <= low):
                bound = "> 0" if low is not None else ">= 0"
                raise InvalidParameter(f"{value!r} must be a finite number {bound}", name=name)
        self.filter_bandwidth = float(filter_bandwidth)
        self.prediction_gain = float(prediction_gain)
        if not self.n_estimates:
            raise InvalidParameter("the composite law needs unknown parameters", name="unknown")
        self._dissipative = self._dissipative_estimates()
        self.state_names = (
            *(f"filter.E1[{n}]" for n in self.estimate_names), "filter.E0", "filter.power",
            *(f"filter.dissipation[{self.estimate_names[i]}]" for i in self._dissipative),
        )  # fmt: skip
        self._energy_function: ca.Function | None = None
        self.initial_internal_state(self.model.neutral(), np.zeros(self.model.nv))  # checks

    def _energy_terms(self, arm, q, v) -> tuple:
        """(E0, E1): the energy at (q, v) is E0 + E1^T a_hat [J]."""
        k = self.n_estimates
        a = ca.SX.sym("a", k)
        refusal = InvalidParameter(
            "the composite law needs estimates that are standard parameters, "
            f"entering the energy linearly (standard or base), not "
            f"{type(self.parametrization).__name__}",
            name="parametrization",
        )
        try:
            pi = self.parametrization.symbolic_parameters(a)
        except NoSymbolicForm:
            raise refusal from None
        energy = arm.energy(q, v, pi)
        E1 = ca.jacobian(energy, a).T
        if ca.depends_on(E1, a):
            raise refusal
        return ca.substitute(energy, a, ca.DM.zeros(k)), E1

    def _dissipative_estimates(self) -> tuple[int, ...]:
        """The estimates that the dissipated power depends on (the friction coefficients)."""
        v, a = ca.SX.sym("v", self.model.nv), ca.SX.sym("a", self.n_estimates)
        power = ca.SX(self.parametrization.symbolic_dissipation(v, a))
        gradient = ca.jacobian(power, a)
        return tuple(i for i in range(self.n_estimates) if not gradient[0, i].is_zero())

    def _dissipation_terms(self, v) -> ca.SX:
        """D with v^T tau_f = D^T a_hat [W] for the dissipative estimates (linear in them)."""
        a = ca.SX.sym("a", self.n_estimates)
        power = ca.SX(self.parametrization.symbolic_dissipation(v, a))
        D = ca.jacobian(power, a).T
        if ca.depends_on(D, a):
            raise InvalidParameter(
                "the composite law needs a dissipated power linear in the estimates",
                name="friction",
            )
        return D[list(self._dissipative)] if self._dissipative else ca.SX.zeros(0)

    def symbolic_extension(self, arm, q, v, ref, x, u, rate) -> tuple:
        """(d a_hat/dt, d z/dt) for the state x = (a_hat, F, F0, P, G): the module's law,
        with G the filtered dissipation regressor of the friction estimates (empty without
        them)."""
        k, d = self.n_estimates, len(self._dissipative)
        a_hat, F, F0, P = x[:k], x[k : 2 * k], x[2 * k], x[2 * k + 1]
        G = x[2 * k + 2 : 2 * k + 2 + d]
        E0, E1 = self._energy_terms(arm, q, v)
        lam = constant(self.filter_bandwidth, "filter_bandwidth")
        kappa = constant(self.prediction_gain, "prediction_gain")
        phi = lam * (E1 - F)
        if d:  # the friction's share of the filtered power: G^T f
            phi = ca.SX(phi)
            for n, i in enumerate(self._dissipative):
                phi[i] = phi[i] + G[n]
        eps = lam * (E0 - F0) + ca.dot(phi, a_hat) - P
        rate = rate - kappa * (constant(self.Gamma, "Gamma") @ phi) * eps
        filters = [lam * (E1 - F), lam * (E0 - F0), lam * (ca.dot(v, u) - P)]
        if d:
            filters.append(lam * (self._dissipation_terms(v) - G))
        return rate, ca.vertcat(*filters)

    def initial_internal_state(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """F(0) = E1, F0(0) = E0 at the initial state (so that y_hat(0) = y(0) = 0 for the
        true parameters), P(0) = 0, G(0) = 0 (the filtered power and dissipation start
        together)."""
        if self._energy_function is None:
            arm = CheckedArms((self.model,))(self.model)
            qs, vs = ca.SX.sym("q", self.model.nq), ca.SX.sym("v", self.model.nv)
            E0, E1 = self._energy_terms(arm, qs, vs)
            self._energy_function = ca.Function("pfollow_energy", [qs, vs], [E0, E1])
        E0, E1 = (np.asarray(x, float).ravel() for x in self._energy_function(q, v))
        return np.concatenate([E1, E0, [0.0], np.zeros(len(self._dissipative))])


class CompositeConfig(AdaptiveConfig):
    """``controller.dynamic.kind: composite``: the adaptive law plus the prediction error of
    the filtered power (Slotine and Li's composite adaptation)."""

    kind: Literal["composite"]  # type: ignore[assignment]
    parametrization: Literal["standard", "base"] = "standard"  # type: ignore[assignment]
    filter_bandwidth: float = Field(5.0, gt=0)
    prediction_gain: float = Field(1.0, ge=0)


def _build(c, ctx) -> CompositeAdaptiveController:
    return CompositeAdaptiveController(
        filter_bandwidth=c.filter_bandwidth,
        prediction_gain=c.prediction_gain,
        **adaptive_arguments(c, ctx.model),
    )


register("controller.dynamic", CompositeConfig, _build)
