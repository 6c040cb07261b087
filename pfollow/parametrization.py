"""Partial parametrisations of the dynamics: tau = tau_known + Y1 a (paper eq. 3).

A parametrisation splits the controller's model of
``M(q) a_ref + C(q, v) v_ref + D(q)`` into a known part ``M0 a_ref + C0 v_ref + D0`` and
``Y1(q, v, v_ref, a_ref) a`` with ``a`` the unknown parameters. The known part is always
``model.reference_torque - Y1 a_model`` where ``a_model`` are the parameter values in the
controller's model, so the split is exact by construction and ``a_model`` never enters the
control law.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence
from functools import cached_property

import casadi as ca
import numpy as np

from ._linalg3 import axpy
from .exceptions import InvalidParameter, NoSymbolicForm, ParameterNotFound
from .inertia import PARAMETER_SUFFIXES
from .robot import Robot
from .state import ArmState


class Parametrization(ABC):
    """The unknown parameters ``a`` of the dynamics and their regressor Y1 (eqs. 3, 36)."""

    def __init__(self, model: Robot, names: Sequence[str]):
        self.model = model
        self.names = tuple(names)

    @property
    def size(self) -> int:
        """Number k of unknown parameters."""
        return len(self.names)

    @abstractmethod
    def values(self, robot: Robot) -> np.ndarray:
        """The parameters ``a`` of ``robot`` (e.g. the plant's true values)."""

    def regressor(self, q, v, v_ref, a_ref) -> np.ndarray:
        """Y1(q, v, v_ref, a_ref), nv x k."""
        cols = self._regressor_columns(q, v, v_ref, a_ref)
        return np.array(cols).T if cols else np.zeros((self.model.nv, 0))

    @abstractmethod
    def _regressor_columns(self, q, v, v_ref, a_ref) -> list[list[float]]:
        """The k columns of Y1 as lists of floats, one per unknown (the hot loop's form)."""

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """tau_known + Y1 a_hat (eq. 36) as a CasADi expression, affine in the symbol a_hat
        (Y1 = d tau / d a_hat follows by automatic differentiation). ``arm`` is the
        SymbolicArm of :attr:`model`."""
        raise NoSymbolicForm(self)

    def evaluate(self, q, v, v_ref, a_ref) -> tuple[np.ndarray, np.ndarray]:
        """(tau_known, Y1): M0 a_ref + C0 v_ref + D0 and the regressor of eq. (36)."""
        return self.torque(q, v, v_ref, a_ref, np.zeros(self.size))

    def torque(self, q, v, v_ref, a_ref, a_hat) -> tuple[np.ndarray, np.ndarray]:
        """(tau_known + Y1 a_hat, Y1): the model part of eq. (36) with estimates a_hat.

        Computed as model.reference_torque + Y1 (a_hat - a_model).
        """
        state = ArmState(self.model, q, v)
        tau, cols = self._torque_columns(state, v_ref, a_ref, np.asarray(a_hat, float).tolist())
        Y1 = np.array(cols).T if cols else np.zeros((self.model.nv, 0))
        return np.array(tau), Y1

    def _torque_columns(
        self, state: ArmState, v_ref, a_ref, a_hat
    ) -> tuple[list[float], list[list[float]]]:
        """:meth:`torque` at ``state`` on lists of floats: (tau, columns of Y1)."""
        tau = state.reference_torque_list(v_ref, a_ref)
        if not self.size:
            return tau, []
        cols = self._regressor_columns(state.q, state.v, v_ref, a_ref)
        for col, a, a0 in zip(cols, a_hat, self._model_list, strict=True):
            tau = axpy(a - a0, col, tau)
        return tau, cols

    @cached_property
    def model_values(self) -> np.ndarray:
        """The parameters ``a`` in the controller's model (they cancel out of the law)."""
        return self.values(self.model)

    @cached_property
    def _model_list(self) -> list[float]:
        return self.model_values.tolist()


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
            raise InvalidParameter(f"names: parameters listed twice in {list(names)}")
        super().__init__(model, expanded)
        self.index = np.array([all_names.index(n) for n in expanded], dtype=int)
        scales = np.ones(len(expanded)) if scales is None else np.asarray(scales, dtype=float)
        if (
            scales.shape != (len(expanded),)
            or np.any(scales == 0)
            or not np.all(np.isfinite(scales))
        ):
            raise InvalidParameter(f"scales: {scales!r} must be {len(expanded)} non-zero numbers")
        self.scales = scales
        pi = model.standard_parameters.copy()
        pi[self.index] = 0.0
        self._pi_known = pi

    def values(self, robot: Robot) -> np.ndarray:
        return robot.standard_parameters[self.index] * self.scales

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """Y(q, v, v_ref, a_ref) pi with the unknowns of pi set to a_hat / scales."""
        pi = ca.SX(ca.DM(self._pi_known))
        for j, (i, scale) in enumerate(zip(self.index, self.scales, strict=True)):
            pi[int(i)] = a_hat[j] / scale
        return arm.slotine_li_torque(q, v, v_ref, a_ref, pi)

    def _full_regressor(self, q, v, v_ref, a_ref) -> np.ndarray:
        """The model's Slotine-Li regressor on all its standard parameters."""
        return self.model.regressor(q, v, np.asarray(v_ref, float), np.asarray(a_ref, float))

    def _columns(self, Y: np.ndarray) -> list[list[float]]:
        """The unknowns' columns of the full regressor, scaled to the units of ``a``."""
        return (Y[:, self.index] / self.scales).T.tolist()

    def _regressor_columns(self, q, v, v_ref, a_ref) -> list[list[float]]:
        return self._columns(self._full_regressor(q, v, v_ref, a_ref))

    def _torque_columns(self, state: ArmState, v_ref, a_ref, a_hat):
        # the full regressor gives the known part too: Y pi with the unknowns set to a_hat
        Y = self._full_regressor(state.q, state.v, v_ref, a_ref)
        pi = self._pi_known.copy()
        pi[self.index] = np.asarray(a_hat, float) / self.scales
        return Y.dot(pi).tolist(), self._columns(Y)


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
            raise InvalidParameter(f"names: parameters listed twice in {names}")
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
        return np.array([table[n] for n in self.names])

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """The model's M a_ref + C v_ref + D plus Y1 (a_hat - a_model), Y1 of eqs. 64, 70."""
        tau = arm.slotine_li_torque(q, v, v_ref, a_ref, ca.DM(arm.parameters))
        cols = self._columns(ca.cos(q[2]), a_ref[1])
        for col, a, a0 in zip(cols, ca.vertsplit(a_hat), self._model_list, strict=True):
            tau = tau + ca.vertcat(*col) * (a - a0)
        return tau

    def _regressor_columns(self, q, v, v_ref, a_ref) -> list[list[float]]:
        return [list(col) for col in self._columns(math.cos(q[2]), float(a_ref[1]))]

    def _columns(self, cos_q3, a_ref_2) -> list[tuple]:
        """The columns of Y1 for :attr:`names`, from cos(q3) and the second joint's
        reference acceleration (floats, or CasADi expressions)."""
        table = {
            "a5": (0.0, 0.0, cos_q3),  # eq. (64)
            "a4": (0.0, a_ref_2 + self.g, 0.0),  # eq. (70)
        }
        return [table[name] for name in self.names]


PARAMETRIZATIONS = {"standard": StandardParameters, "paper_rtr": PaperRTRParameters}
"""``controller.dynamic.parametrization``: the class of each choice."""


def make_parametrization(
    kind: str, model: Robot, unknown: Sequence[str], scales: Sequence[float] | None = None
) -> Parametrization:
    """The parametrisation ``kind`` (:data:`PARAMETRIZATIONS`) of ``unknown`` on ``model``."""
    if kind not in PARAMETRIZATIONS:
        raise InvalidParameter(f"parametrization: {kind!r} is not one of {list(PARAMETRIZATIONS)}")
    if kind == "paper_rtr":
        if scales is not None:
            raise InvalidParameter("scales: only for the standard parametrization")
        return PaperRTRParameters(model, unknown)
    return StandardParameters(model, unknown, scales=scales)
