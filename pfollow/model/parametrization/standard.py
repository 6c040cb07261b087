"""Unknown standard inertial parameters (Pinocchio's ten per body), optionally scaled."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...constants import constant
from ...exceptions import InvalidParameter, ParameterNotFound
from ..inertia import PARAMETER_SUFFIXES
from ..robot import Robot
from .base import Parametrization


class StandardParameters(Parametrization):
    """Unknown standard inertial parameters (Pinocchio's 10 per body), optionally scaled.

    Args:
        model: the controller's model of the arm.
        names: parameter names as in ``model.parameter_names`` (``"link3.mc_x"``), a link
            name for all ten of that body (``"link3"``), or ``"all"`` for the full
            parametrisation (M0 = C0 = D0 = 0).
        scales: optional factor per unknown: ``a_i = scale_i * pi_i`` (e.g. g for the
            paper's a5 = g m3 l3/2 = g mc_x); the adaptation gain acts on ``a``.
    """

    def __init__(
        self, model: Robot, names: Sequence[str] | str, scales: Sequence[float] | None = None
    ):
        all_names = model.parameter_names
        if isinstance(names, str):
            names = [names]
        links = {n.split(".")[0] for n in all_names}
        expanded: list[str] = []
        for name in names:
            if name == "all":
                expanded.extend(all_names)
            elif name in links:
                expanded.extend(f"{name}.{p}" for p in PARAMETER_SUFFIXES)
            elif name in all_names:
                expanded.append(name)
            else:
                raise ParameterNotFound(name, ["all", *sorted(links), *all_names])
        if len(set(expanded)) != len(expanded):
            raise InvalidParameter(f"parameters listed twice in {list(names)}", name="names")
        super().__init__(model, expanded)
        self.index = np.array([all_names.index(n) for n in expanded], dtype=int)
        factors = np.ones(len(expanded)) if scales is None else np.asarray(scales, dtype=float)
        if (
            factors.shape != (len(expanded),)
            or np.any(factors == 0)
            or not np.all(np.isfinite(factors))
        ):
            raise InvalidParameter(
                f"{scales!r} must be {len(expanded)} non-zero numbers", name="scales"
            )
        self.scales = factors
        pi = model.standard_parameters.copy()
        pi[self.index] = 0.0
        self._pi_known = pi

    def values(self, robot: Robot) -> np.ndarray:
        return robot.standard_parameters[self.index] * self.scales

    def symbolic_parameters(self, a_hat):
        """pi with the unknowns set to a_hat / scales."""
        pi = ca.SX(constant(self._pi_known, "known_parameters"))
        for j, (i, scale) in enumerate(zip(self.index, self.scales, strict=True)):
            pi[int(i)] = a_hat[j] / scale
        return pi

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """Y(q, v, v_ref, a_ref) pi with the unknowns of pi set to a_hat / scales."""
        return arm.slotine_li_torque(q, v, v_ref, a_ref, self.symbolic_parameters(a_hat))
