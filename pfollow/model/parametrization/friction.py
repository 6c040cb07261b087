"""Joint friction as unknown parameters beside a parametrisation's inertial ones.

The plant's friction (:class:`~pfollow.model.disturbances.ViscousFriction`,
:class:`~pfollow.model.disturbances.CoulombFriction`) opposes the motion, so the torque a law
must give gains tau_f = f_v v + f_c sign(v) per joint (tanh(v / eps) with a smoothing eps > 0):
linear in the coefficients, with the regressor columns diag(v) and diag(sign v) of the
*measured* velocity (friction acts on the motion, not on the reference). The coefficients are
estimated with the inertial unknowns by the same law: their Slotine-Li term is
e_dot^T diag(v) f_tilde, which eq. (37)'s rate cancels in eq. (44)'s V3 as it does the
inertial terms. Friction does work: the power balance of the composite law becomes
q_dot^T u = dE/dt + q_dot^T tau_f (:meth:`FrictionParameters.symbolic_dissipation`).
"""

from __future__ import annotations

from collections.abc import Sequence

import casadi as ca
import numpy as np

from ...constants import constant
from ...exceptions import InvalidParameter
from ..disturbances import CoulombFriction, ViscousFriction
from ..robot import Robot
from .base import Parametrization

__all__ = ["FRICTION_KINDS", "FrictionParameters"]

FRICTION_KINDS = ("viscous", "coulomb")
"""The friction terms per joint: viscous f_v v [N m s/rad], Coulomb f_c sign(v) [N m]."""


class FrictionParameters(Parametrization):
    """``inner``'s unknowns, then per kind in ``kinds`` one friction coefficient per joint
    (named ``<joint>.viscous`` [N m s/rad, N s/m], ``<joint>.coulomb`` [N m, N]).

    Args:
        inner: the inertial parametrisation.
        kinds: a subset of :data:`FRICTION_KINDS`, in that order or any.
        smoothing: eps [rad/s, m/s] >= 0: the Coulomb column is tanh(v / eps), or sign(v)
            for 0 (match the plant's friction where it is known).
    """

    def __init__(self, inner: Parametrization, kinds: Sequence[str], smoothing: float = 0.0):
        kinds = tuple(kinds)
        for kind in kinds:
            if kind not in FRICTION_KINDS:
                raise InvalidParameter(f"{kind!r} is not one of {list(FRICTION_KINDS)}", "friction")
        if not kinds or len(set(kinds)) != len(kinds):
            raise InvalidParameter(
                f"{list(kinds)}: give each of {list(FRICTION_KINDS)} at most once, at least one",
                name="friction",
            )
        smoothing = float(smoothing)
        if not (np.isfinite(smoothing) and smoothing >= 0):
            raise InvalidParameter(f"{smoothing!r} must be a finite number >= 0", "smoothing")
        joints = inner.model.velocity_names
        friction = (f"{j}.{kind}" for kind in kinds for j in joints)
        super().__init__(inner.model, (*inner.estimate_names, *friction))
        self.inner = inner
        self.kinds = kinds
        self.smoothing = smoothing

    @property
    def n_inertial(self) -> int:
        """The number of the inner parametrisation's (inertial) unknowns, first in a."""
        return self.inner.size

    def values(self, robot: Robot) -> np.ndarray:
        """The inner values, and no friction (a robot model has none)."""
        return np.r_[self.inner.values(robot), np.zeros(self.size - self.n_inertial)]

    def true_values(self, plant) -> np.ndarray:
        """The plant's: its robot's inertial values and its friction coefficients."""
        found = {"viscous": np.zeros(plant.robot.nv), "coulomb": np.zeros(plant.robot.nv)}
        for term in _terms(plant.disturbance):
            if isinstance(term, ViscousFriction):
                found["viscous"] = found["viscous"] + term.coefficients
            elif isinstance(term, CoulombFriction):
                found["coulomb"] = found["coulomb"] + term.levels
        return np.concatenate([self.inner.values(plant.robot), *(found[k] for k in self.kinds)])

    def symbolic_friction_torque(self, v, a_hat):
        """tau_f = f_v v + f_c sign(v) (or tanh(v / eps)) [N m, N] with the estimated
        coefficients, as a CasADi expression."""
        nv, k = self.model.nv, self.n_inertial
        tau = ca.SX.zeros(nv)
        for n, kind in enumerate(self.kinds):
            f = a_hat[k + n * nv : k + (n + 1) * nv]
            if kind == "viscous":
                column = v
            elif self.smoothing > 0:
                column = ca.tanh(v / constant(self.smoothing, "friction_smoothing"))
            else:
                column = ca.sign(v)
            tau = tau + f * column
        return tau

    def symbolic_torque(self, arm, q, v, v_ref, a_ref, a_hat):
        """The inner torque (on the inertial estimates) plus :meth:`symbolic_friction_torque`."""
        inner = self.inner.symbolic_torque(arm, q, v, v_ref, a_ref, a_hat[: self.n_inertial])
        return inner + self.symbolic_friction_torque(v, a_hat)

    def symbolic_parameters(self, a_hat):
        """The inner parametrisation's standard parameters (friction is none of them)."""
        return self.inner.symbolic_parameters(a_hat[: self.n_inertial])

    def symbolic_dissipation(self, v, a_hat):
        """The power the estimated friction dissipates, v^T tau_f [W]."""
        return ca.dot(v, self.symbolic_friction_torque(v, a_hat))

    def __repr__(self) -> str:
        return f"FrictionParameters({self.inner!r}, {list(self.kinds)})"


def _terms(disturbance) -> list:
    if disturbance is None:
        return []
    return list(getattr(disturbance, "terms", [disturbance]))
