"""Partial parametrisations of the dynamics: tau = tau_known + Y1 a (paper eq. 3).

A parametrisation splits the controller's model of
``M(q) a_ref + C(q, v) v_ref + D(q)`` into a known part ``M0 a_ref + C0 v_ref + D0`` and
``Y1(q, v, v_ref, a_ref) a`` with ``a`` the unknown parameters. The known part is always
``model.reference_torque - Y1 a_model`` where ``a_model`` are the parameter values in the
controller's model, so the split is exact by construction and ``a_model`` never enters the
control law.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from functools import cached_property

import casadi as ca
import numpy as np

from ..constants import constant
from ..exceptions import InvalidParameter, NoSymbolicForm, ParameterNotFound
from .inertia import PARAMETER_SUFFIXES
from .pseudo_inertia import (
    LOG_CHOLESKY_NAMES,
    consistency_margin,
    log_cholesky_from_standard,
    standard_from_log_cholesky,
)
from .robot import Robot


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

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """tau_known + Y1 a_hat (eq. 36) as a CasADi expression, affine in the symbol a_hat
        (Y1 = d tau / d a_hat follows by automatic differentiation), on the arm ``arm`` of
        :attr:`model` (see :meth:`DynamicController.symbolic_model_torque`)."""
        raise NoSymbolicForm(self)

    def torque(self, q, v, v_ref, a_ref, a_hat) -> tuple[np.ndarray, np.ndarray]:
        """(tau_known + Y1 a_hat, Y1): :meth:`symbolic_torque` and its Jacobian in a_hat on
        Pinocchio's numbers at (q, v, v_ref, a_ref)."""
        from ..engines.pinocchio import evaluate_measured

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
        what the estimates ``a_hat`` say, or None where the estimates are not standard
        parameters of bodies (the paper's a4, a5; base combinations)."""
        return None

    def consistency(self, t: np.ndarray, a_hat: np.ndarray) -> dict[str, tuple[float, float]]:
        """Per body with unknown parameters, (first time [s], total time [s]) that the
        estimated body was not physically consistent (its pseudo-inertia not positive
        semi-definite) over the samples (t, a_hat) (N, N x k); (NaN, 0) if never. Empty when
        the estimates are not standard parameters (:meth:`standard_estimate`)."""
        n = len(t)
        if not n or self.standard_estimate(np.asarray(a_hat[0], float)) is None:
            return {}
        names = self.model.parameter_names
        starts = sorted({names.index(f"{nm.split('.')[0]}.m") for nm in self._bodies()})
        dt = np.diff(t, append=t[-1] + (t[-1] - t[-2] if n > 1 else 0.0))
        out = {}
        margins = np.array([
            [consistency_margin(pi[i : i + 10]) for i in starts]
            for pi in (self.standard_estimate(np.asarray(a, float)) for a in a_hat)
        ])  # fmt: skip
        for col, i in enumerate(starts):
            body = names[i].split(".")[0]
            # a margin below -1e-12 of the body's scale: round-off of a consistent body is not
            scale = max(1.0, float(np.abs(self.model.standard_parameters[i : i + 10]).max()))
            bad = margins[:, col] < -1e-12 * scale
            first = float(t[bad][0]) if bad.any() else float("nan")
            out[body] = (first, float(dt[bad].sum()))
        return out

    def _bodies(self) -> tuple[str, ...]:
        return self.estimate_names

    @cached_property
    def model_values(self) -> np.ndarray:
        """The parameters ``a`` in the controller's model (they cancel out of the law)."""
        return self.values(self.model)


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

    def standard_estimate(self, a_hat: np.ndarray) -> np.ndarray:
        pi = self.model.standard_parameters.copy()
        pi[self.index] = np.asarray(a_hat, float) / self.scales
        return pi

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """Y(q, v, v_ref, a_ref) pi with the unknowns of pi set to a_hat / scales."""
        pi = ca.SX(constant(self._pi_known, "known_parameters"))
        for j, (i, scale) in enumerate(zip(self.index, self.scales, strict=True)):
            pi[int(i)] = a_hat[j] / scale
        return arm.slotine_li_torque(q, v, v_ref, a_ref, pi)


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
        from .identifiability import base_parameters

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
            raise InvalidParameter(f"unknown: bodies listed twice in {bodies}")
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
            log_cholesky_from_standard(pi[i : i + 10], f"{robot.name}: body {b!r}")
            for b, i in zip(self.bodies, self.slots, strict=True)
        ])  # fmt: skip

    def standard_estimate(self, a_hat: np.ndarray) -> np.ndarray:
        pi = self.model.standard_parameters.copy()
        for j, i in enumerate(self.slots):
            pi[i : i + 10] = standard_from_log_cholesky(a_hat[10 * j : 10 * j + 10])
        return pi

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """Y(q, v, v_ref, a_ref) pi, each unknown body's ten parameters from its theta."""
        pi = ca.SX(constant(self._pi_known, "known_parameters"))
        for j, i in enumerate(self.slots):
            pi[i : i + 10] = standard_from_log_cholesky(a_hat[10 * j : 10 * j + 10])
        return arm.slotine_li_torque(q, v, v_ref, a_ref, pi)


PARAMETRIZATIONS = {
    "standard": StandardParameters,
    "base": BaseParametrization,
    "log_cholesky": LogCholeskyParameters,
    "paper_rtr": PaperRTRParameters,
}
"""``controller.dynamic.parametrization``: the class of each choice."""


def make_parametrization(
    kind: str, model: Robot, unknown: Sequence[str], scales: Sequence[float] | None = None
) -> Parametrization:
    """The parametrisation ``kind`` (:data:`PARAMETRIZATIONS`) of ``unknown`` on ``model``."""
    if kind not in PARAMETRIZATIONS:
        raise InvalidParameter(f"parametrization: {kind!r} is not one of {list(PARAMETRIZATIONS)}")
    if kind != "standard" and scales is not None:
        raise InvalidParameter("scales: only for the standard parametrization")
    if kind == "paper_rtr":
        return PaperRTRParameters(model, unknown)
    if kind == "base":
        return BaseParametrization(model, unknown)
    if kind == "log_cholesky":
        return LogCholeskyParameters(model, unknown)
    return StandardParameters(model, unknown, scales=scales)
