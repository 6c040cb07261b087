"""Which combinations of a robot's standard parameters any motion can identify.

The dynamics are linear in the standard parameters, tau = Y(q, v, a) pi, but Y's columns are
linearly dependent: some parameters never act (a massless link's), others only in fixed
combinations (a body's mass and the next one's, through a prismatic joint). Stacking Y over
random states and factoring it by QR with column pivoting, Y P = Q [R1 R2], gives the rank r
and the base parameters beta = pi_1 + K pi_2 (K = R1^-1 R2, pi_1 the r pivot columns, pi_2
the rest) with Y pi = Y_1 beta for every state (Gautier and Khalil's numerical method).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg

from ..exceptions import InvalidParameter
from .robot import Robot

RANK_TOLERANCE = 1e-9
"""A pivot |R_kk| below this times |R_00| ends the rank."""
COEFFICIENT_TOLERANCE = 1e-10
"""Entries of K below this are round-off, and dropped."""


@dataclass(frozen=True)
class BaseParameters:
    """The identifiable combinations of (some of) a robot's standard parameters."""

    names: tuple[str, ...]
    """The standard parameters considered, in the order of ``columns``."""
    columns: np.ndarray
    """Their indices in the robot's parameter vector."""
    independent: np.ndarray
    """Positions (in ``names``) of the r pivot parameters, one per base parameter."""
    dependent: np.ndarray
    """Positions of the others."""
    K: np.ndarray
    """r x (n - r): beta = pi[independent] + K pi[dependent]."""

    @property
    def rank(self) -> int:
        return len(self.independent)

    def values(self, pi: np.ndarray) -> np.ndarray:
        """beta for the parameters ``pi`` of the ``names`` (or of the whole robot)."""
        pi = np.asarray(pi, float)
        if len(pi) != len(self.names):
            pi = pi[self.columns]
        return pi[self.independent] + self.K @ pi[self.dependent]

    def regressor(self, Y: np.ndarray) -> np.ndarray:
        """The base regressor Y_1 from a regressor of the ``names`` (or of the robot)."""
        if Y.shape[1] != len(self.names):
            Y = Y[:, self.columns]
        return Y[:, self.independent]

    @property
    def combinations(self) -> tuple[str, ...]:
        """Each base parameter as a sum of standard ones, in their names."""
        out = []
        for i, pivot in enumerate(self.independent):
            terms = [self.names[pivot]]
            for j, dep in enumerate(self.dependent):
                k = self.K[i, j]
                if abs(k) > COEFFICIENT_TOLERANCE:
                    sign = "-" if k < 0 else "+"
                    coef = "" if abs(abs(k) - 1.0) < 1e-12 else f"{abs(k):.6g} "
                    terms.append(f"{sign} {coef}{self.names[dep]}")
            out.append(" ".join(terms))
        return tuple(out)

    @property
    def unidentifiable(self) -> tuple[str, ...]:
        """The parameters that act in no combination at all (a zero column of Y)."""
        acting = np.abs(self.K).max(axis=0, initial=0.0) > COEFFICIENT_TOLERANCE
        return tuple(self.names[d] for d, a in zip(self.dependent, acting, strict=True) if not a)


def base_parameters(
    robot: Robot, names: list[str] | None = None, samples: int | None = None, seed: int = 0
) -> BaseParameters:
    """The base parameters of ``names`` (default every standard parameter of ``robot``),
    the others taken as known, from regressors stacked over ``samples`` random states (q in
    the joint limits or [-pi, pi], v and a uniform in [-2, 2]; default: enough rows for five
    times the columns)."""
    all_names = robot.parameter_names
    names = list(all_names) if names is None else list(names)
    unknown = [n for n in names if n not in all_names]
    if unknown:
        raise InvalidParameter(f"{unknown} are not parameters of {robot.name}", name="names")
    columns = np.array([all_names.index(n) for n in names], dtype=int)
    Y = stacked_regressor(robot, samples or max(10, -(-5 * len(names) // robot.nv)), seed)
    Y = Y[:, columns]
    _, R, perm = scipy.linalg.qr(Y, mode="economic", pivoting=True)
    diag = np.abs(np.diag(R))
    rank = int(np.sum(diag > RANK_TOLERANCE * diag[0])) if diag.size and diag[0] > 0 else 0
    K = scipy.linalg.solve_triangular(R[:rank, :rank], R[:rank, rank:])
    K[np.abs(K) < COEFFICIENT_TOLERANCE] = 0.0
    return BaseParameters(tuple(names), columns, perm[:rank], perm[rank:], K)


def stacked_regressor(robot: Robot, samples: int, seed: int = 0) -> np.ndarray:
    """Y(q_i, v_i, a_i) of ``samples`` random states, stacked (samples nv x n_parameters)."""
    rng = np.random.default_rng(seed)
    pin.seed(seed)  # randomConfiguration's own generator
    model = robot.model
    lower = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    lower, upper = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    rows = []
    for _ in range(samples):
        q = pin.randomConfiguration(model, lower, upper)
        v, a = rng.uniform(-2, 2, robot.nv), rng.uniform(-2, 2, robot.nv)
        rows.append(robot.inverse_dynamics_regressor(q, v, a))
    return np.vstack(rows)
