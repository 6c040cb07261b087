"""The paper's own parametrisation of the RTR, a4 and a5 (section 9)."""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...constants import constant
from ...exceptions import InvalidParameter, ParameterNotFound
from ..robot import Robot
from .base import Parametrization


class PaperRTRParameters(Parametrization):
    """The paper's own parametrisation of the RTR (section 9), in the paper's units.

    ``a4 = m2 + m3`` [kg] with Y1 column (0, a_ref_2 + g, 0) (eqs. 67-70) and
    ``a5 = g m3 l3 / 2`` [N m] with column (0, 0, cos q3) (eqs. 62-66). Only those entries of
    M and D are treated as unknown; every other appearance of m3 (in M11, M23, M33, C) stays in
    the known part M0, C0, D0, exactly as in the paper. Tied to ``urdf/rtr.urdf``: link 2 on
    joint 2 (prismatic along z), link 3 on joint 3 with its rod along the local x axis.
    """

    CHOICES = ("a4", "a5")

    def __init__(self, model: Robot, names: Sequence[str] = ("a5",)):
        names = [names] if isinstance(names, str) else list(names)
        for n in names:
            if n not in self.CHOICES:
                raise ParameterNotFound(n, self.CHOICES)
        if len(set(names)) != len(names):
            raise InvalidParameter(f"parameters listed twice in {names}", name="names")
        for link in ("link2", "link3"):
            if f"{link}.m" not in model.parameter_names:
                links = sorted({n.split(".")[0] for n in model.parameter_names})
                raise InvalidParameter(
                    "the paper's RTR parametrisation needs links 'link2' and 'link3' (the RTR "
                    f"of urdf/rtr.urdf); model {model.name!r} has {links}"
                )
        super().__init__(model, names)
        self.g = float(np.linalg.norm(model.gravity))

    def values(self, robot: Robot) -> np.ndarray:
        names = robot.parameter_names
        pi = robot.standard_parameters
        g = float(np.linalg.norm(robot.gravity))
        table = {
            "a4": pi[names.index("link2.m")] + pi[names.index("link3.m")],
            "a5": g * pi[names.index("link3.mc_x")],
        }
        return np.array([table[n] for n in self.estimate_names])

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """The model's M a_ref + C v_ref + D plus Y1 (a_hat - a_model), Y1 of eqs. 64, 70."""
        tau = arm.slotine_li_torque(q, v, v_ref, a_ref, constant(arm.parameters, "parameters"))
        cols = self._columns(ca.cos(q[2]), a_ref[1])
        for col, a, a0 in zip(cols, ca.vertsplit(a_hat), self.model_values, strict=True):
            tau = tau + ca.vertcat(*col) * (a - a0)
        return tau

    def _columns(self, cos_q3, a_ref_2) -> list[tuple]:
        """The columns of Y1 for :attr:`names`, from cos(q3) and the second joint's
        reference acceleration (floats, or CasADi expressions)."""
        table = {
            "a5": (0.0, 0.0, cos_q3),  # eq. (64)
            "a4": (0.0, a_ref_2 + self.g, 0.0),  # eq. (70)
        }
        return [table[name] for name in self.estimate_names]
