"""The identifiable combinations (base parameters) of unknown standard parameters."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from ..robot import Robot
from .standard import StandardParameters


class BaseParametrization(StandardParameters):
    """The identifiable combinations of the unknown standard parameters (their base
    parameters, :mod:`pfollow.model.identifiability`): a = beta = pi_1 + K pi_2 over the
    unknown ones, the others known, and Y1 = the columns of the pivots pi_1. No estimate then
    drifts in a direction that no motion can see: Y1 has full column rank over the state
    space.

    Args:
        model: the controller's model of the arm.
        names: the unknown standard parameters, as for :class:`StandardParameters`.
    """

    def __init__(self, model: Robot, names: Sequence[str] | str):
        from ..identifiability import base_parameters  # deferred, start-up: scipy only when used

        unknown = StandardParameters(model, names).estimate_names
        self.base = base_parameters(model, list(unknown))
        """The base parameters of the unknown ones (the combinations, K)."""
        super().__init__(model, [self.base.names[i] for i in self.base.independent])
        self._pi_known[self.base.columns] = 0.0  # the dependent unknowns are folded into a
        self.estimate_names = self.base.combinations

    def values(self, robot: Robot) -> np.ndarray:
        return self.base.values(robot.standard_parameters)

    def standard_estimate(self, a_hat: np.ndarray) -> None:
        return None  # combinations, not the parameters of bodies
