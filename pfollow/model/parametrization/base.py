"""The family's abstract base: unknown parameters a and their regressor Y1 (eqs. 3, 36)."""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from functools import cached_property
from typing import TYPE_CHECKING

import casadi as ca
import numpy as np

from ...exceptions import NoSymbolicForm
from ..consistency import Consistency
from ..pseudo_inertia import (
    consistency_margin,
    margin_summary,
)
from ..robot import Robot

if TYPE_CHECKING:  # a type only: the model layer does not import the stages' interface
    from ...interface import Arm


class Parametrization(ABC):
    """The unknown parameters ``a`` of the dynamics and their regressor Y1 (eqs. 3, 36)."""

    def __init__(self, model: Robot, names: Sequence[str]):
        self.model = model
        self.estimate_names = tuple(names)
        """The unknown parameters' names, in the order of a (and of the estimates a_hat)."""

    @property
    def size(self) -> int:
        """Number k of unknown parameters."""
        return len(self.estimate_names)

    @abstractmethod
    def values(self, robot: Robot) -> np.ndarray:
        """The parameters ``a`` of ``robot`` (e.g. the plant's true values)."""

    def true_values(self, plant) -> np.ndarray:
        """The parameters ``a`` of a :class:`~pfollow.model.plant.Plant`: its robot's (and,
        for a parametrisation with friction, its friction's)."""
        return self.values(plant.robot)

    def symbolic_dissipation(self, v, a_hat):
        """The power [W] that the estimated non-conservative forces dissipate at the joint
        velocity v, as a CasADi expression (none: 0; friction: v^T tau_f), for the power
        balance of the composite law."""
        return ca.SX(0.0)

    def symbolic_torque(self, arm: Arm, q, v, v_ref, a_ref, a_hat):
        """tau_known + Y1 a_hat (eq. 36) as a CasADi expression, affine in the symbol a_hat
        (Y1 = d tau / d a_hat follows by automatic differentiation), on the arm ``arm`` of
        :attr:`model` (see :meth:`DynamicController.symbolic_model_torque`)."""
        raise NoSymbolicForm(self)

    def symbolic_parameters(self, a_hat):
        """The model's standard parameters pi (10 per body) with the estimates a_hat in
        place, as a CasADi expression: for a law that needs more of the dynamics than the
        Slotine-Li torque (the composite law's energy). Raises
        :class:`~pfollow.exceptions.NoSymbolicForm` where the estimates are not standard
        parameters (the paper's a4, a5)."""
        raise NoSymbolicForm(
            f"{type(self).__name__}: its estimates are not standard parameters of the model"
        )

    def torque(self, q, v, v_ref, a_ref, a_hat) -> tuple[np.ndarray, np.ndarray]:
        """(tau_known + Y1 a_hat, Y1): :meth:`symbolic_torque` and its Jacobian in a_hat on
        Pinocchio's numbers at (q, v, v_ref, a_ref)."""
        # deferred, start-up: model/ loads no engine (the one import back up, extending.md)
        from ...engines.evaluators import evaluate_measured

        def expressions(arm, qs, vs, vr, ar, a):
            tau = self.symbolic_torque(arm, qs, vs, vr, ar, a)
            return tau, ca.jacobian(tau, a)

        tau, Y1 = evaluate_measured(self.model, expressions, q, v, v_ref, a_ref, a_hat)
        return tau.ravel(), Y1.reshape(self.model.nv, self.size)

    def evaluate(self, q, v, v_ref, a_ref) -> tuple[np.ndarray, np.ndarray]:
        """(tau_known, Y1): M0 a_ref + C0 v_ref + D0 and the regressor of eq. (36)."""
        return self.torque(q, v, v_ref, a_ref, np.zeros(self.size))

    def regressor(self, q, v, v_ref, a_ref) -> np.ndarray:
        """Y1(q, v, v_ref, a_ref), nv x k."""
        return self.evaluate(q, v, v_ref, a_ref)[1]

    def standard_estimate(self, a_hat: np.ndarray) -> np.ndarray | None:
        """The controller's model's standard parameters with the unknown ones replaced by
        what the estimates ``a_hat`` say (:meth:`symbolic_parameters`, evaluated; rows of
        estimates give rows of parameters), or None where the estimates are not standard
        parameters of bodies (the paper's a4, a5; base combinations)."""
        fn = self._parameters_function
        if fn is None:
            return None
        rows = np.atleast_2d(np.asarray(a_hat, float))
        affine = self._affine_parameters
        if affine is not None:  # pi = pi0 + S a_hat: a matrix product (the standard form)
            out = affine[0] + rows @ affine[1].T
        else:
            out = fn.map(len(rows))(rows.T).full().T
        return out[0] if np.ndim(a_hat) == 1 else out

    @cached_property
    def _affine_parameters(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(pi0, S) when the standard parameters are affine in the estimates, pi = pi0 + S a
        (the standard parametrisation), else None (log-Cholesky)."""
        fn = self._parameters_function  # its traced expression, not a second trace
        if fn is None:
            return None
        a = ca.SX.sym("a_hat", self.size)
        pi = fn(a)
        S = ca.jacobian(pi, a)
        if ca.depends_on(S, a):
            return None
        parts = ca.Function("pfollow_affine_parameters", [a], [pi, S])
        pi0, S0 = parts(np.zeros(self.size))
        return np.asarray(pi0.full()).ravel(), np.asarray(S0.full())

    @cached_property
    def _parameters_function(self) -> ca.Function | None:
        a = ca.SX.sym("a_hat", self.size)
        try:
            pi = self.symbolic_parameters(a)
        except NoSymbolicForm:
            return None
        return ca.Function("pfollow_standard_estimate", [a], [pi])

    def estimated_bodies(self, a_hat: np.ndarray) -> dict[str, np.ndarray]:
        """Per body with unknown parameters, its standard parameters (N x 10) at each row of
        ``a_hat`` (N x k); empty when the estimates are not standard parameters of bodies."""
        rows = np.reshape(a_hat, (-1, self.size))
        if not len(rows) or self._parameters_function is None:
            return {}
        names = self.model.parameter_names
        bodies = {nm.split(".")[0] for nm in self.estimate_names}  # friction names: no body
        starts = sorted(names.index(f"{b}.m") for b in bodies if f"{b}.m" in names)
        if not starts:
            return {}
        affine = self._affine_parameters
        if affine is not None:  # the estimated bodies' columns of pi0 + S a_hat alone
            cols = np.concatenate([np.arange(i, i + 10) for i in starts])
            part = affine[0][cols] + rows @ affine[1][cols].T
            return {
                names[i].split(".")[0]: part[:, 10 * n : 10 * n + 10] for n, i in enumerate(starts)
            }
        estimates = np.asarray(self.standard_estimate(rows))  # (not None: a function)
        return {names[i].split(".")[0]: estimates[:, i : i + 10] for i in starts}

    def consistency_margins(self, a_hat: np.ndarray) -> dict[str, np.ndarray]:
        """Per body with unknown parameters, lambda_min of its estimated pseudo-inertia at
        each row of ``a_hat`` (N x k) [kg m^2 for the spatial part; >= 0: physically
        consistent]; empty when the estimates are not standard parameters of bodies."""
        return {
            body: np.atleast_1d(consistency_margin(p))
            for body, p in self.estimated_bodies(a_hat).items()
        }

    def consistency(self, t: np.ndarray, a_hat: np.ndarray) -> dict[str, Consistency]:
        """Per body with unknown parameters, how physically consistent the estimated body
        stayed over the samples (t, a_hat) (N, N x k): a :class:`Consistency` (the first and
        total time its pseudo-inertia was not positive semi-definite, and its lowest
        lambda_min with the time of it; :func:`~pfollow.model.pseudo_inertia.margin_summary`,
        the numbers :meth:`consistency_margins` gives). Empty when the estimates are not
        standard parameters (:meth:`standard_estimate`)."""
        n = len(t)
        bodies = self.estimated_bodies(np.reshape(a_hat, (n, self.size))) if n else {}
        dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if n > 1 else 0.0)) if n else t
        names = self.model.parameter_names
        out = {}
        for body, p in bodies.items():
            i = names.index(f"{body}.m")
            # a margin below -1e-12 of the body's scale: round-off of a consistent body is not
            scale = max(1.0, float(np.abs(self.model.standard_parameters[i : i + 10]).max()))
            summary = margin_summary(p, -1e-12 * scale)
            bad = summary.below
            first = float(t[bad][0]) if bad.any() else float("nan")
            low = summary.lowest_row
            out[body] = Consistency(first, float(dt[bad].sum()), summary.lowest, float(t[low]))
        return out

    @cached_property
    def model_values(self) -> np.ndarray:
        """The parameters ``a`` in the controller's model (they cancel out of the law)."""
        return self.values(self.model)
