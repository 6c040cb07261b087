"""Unknown bodies by their log-Cholesky parameters: every estimate physically consistent."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...constants import constant
from ...exceptions import InvalidParameter, ParameterNotFound
from ..pseudo_inertia import (
    LOG_CHOLESKY_NAMES,
    log_cholesky_from_standard,
    standard_from_log_cholesky,
)
from ..robot import Robot
from .base import Parametrization


class LogCholeskyParameters(Parametrization):
    """Whole unknown bodies by their log-Cholesky parameters (:mod:`pfollow.model.pseudo_inertia`):
    every estimate is a physically consistent body, whatever the adaptation does. The torque
    is not affine in these estimates, so eq. (37)'s rate -Gamma Y1^T e_dot uses the local
    regressor Y1 = d tau / d theta at the current estimate (a gradient law in theta; the
    Lyapunov argument of eq. 44, which needs a torque linear in the estimates, does not
    carry over).

    Args:
        model: the controller's model of the arm.
        bodies: the unknown links (all ten parameters of each); each must have a positive
            definite pseudo-inertia in ``model``, the initial estimate.
    """

    def __init__(self, model: Robot, bodies: Sequence[str] | str):
        bodies = [bodies] if isinstance(bodies, str) else list(bodies)
        links = sorted({n.split(".")[0] for n in model.parameter_names})
        for body in bodies:
            if body not in links:
                raise ParameterNotFound(body, links)
        if len(set(bodies)) != len(bodies):
            raise InvalidParameter(f"bodies listed twice in {bodies}", name="unknown")
        names = [f"{b}.{n}" for b in bodies for n in LOG_CHOLESKY_NAMES]
        super().__init__(model, names)
        self.bodies = tuple(bodies)
        self.slots = [model.parameter_names.index(f"{b}.m") for b in bodies]
        """The index of each body's first standard parameter."""
        pi = model.standard_parameters.copy()
        for i in self.slots:
            pi[i : i + 10] = 0.0
        self._pi_known = pi

    def values(self, robot: Robot) -> np.ndarray:
        pi = robot.standard_parameters
        return np.concatenate([
            log_cholesky_from_standard(pi[i : i + 10], f"body {b!r} of {robot.name}", "unknown")
            for b, i in zip(self.bodies, self.slots, strict=True)
        ])  # fmt: skip

    def symbolic_parameters(self, a_hat):
        """pi with each unknown body's ten parameters from its theta (not affine in it)."""
        pi = ca.SX(constant(self._pi_known, "known_parameters"))
        for j, i in enumerate(self.slots):
            pi[i : i + 10] = standard_from_log_cholesky(a_hat[10 * j : 10 * j + 10])
        return pi

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """Y(q, v, v_ref, a_ref) pi, each unknown body's ten parameters from its theta."""
        return arm.slotine_li_torque(q, v, v_ref, a_ref, self.symbolic_parameters(a_hat))
