"""Physically consistent identification: every body's standard parameters at once, with each
body's pseudo-inertia positive semi-definite (Wensing, Kim and Slotine, 2017), by a conic
solver (``cvxpy`` with ``clarabel``; the ``identify`` extra).

The torques are linear in the standard parameters pi and the friction coefficients f,
u = A(q, v, a) x with x = (pi, f). Least squares on the stacked A reduces to its triangular
factor: with A = Q R, ||A x - u||^2 = ||R x - Q^T u||^2 + const, so the conic problems are
as small as the parameter vector whatever the number of samples. Two problems, in order:

1. **The fit**: minimise ||R x - Q^T u|| subject to J(pi_b - k_b) >= 0 for every body b
   (k_b: the URDF inertia of the body's links that are not identified, see
   :mod:`.urdf_inertials`, so that the identified link itself is physical) and f >= 0 (friction
   dissipates). Its optimum r* is the smallest residual any physical robot has.
2. **The freedom the data leave**: the base parameters fix only combinations of pi; among all
   physical x whose residual is at most r* (1 + ``slack``), the one nearest the URDF's bodies
   in the LogDet divergence of pseudo-inertias, sum_b tr(J0_b^-1 J_b) - log det J_b, J0_b
   the URDF's: the divergence D = tr(J0^-1 J) - log det(J0^-1 J) - 4 less the constant
   log det J0 - 4 (an epsilon-constraint problem; Lee, Wensing and Park, 2020, whose
   divergence this is, regularise the residual with it instead). D is the Bregman divergence
   of -log det, zero at J_b = J0_b, the same for a small link as for a large, infinite at the
   boundary of physical bodies, so that the bodies returned are strictly physical: no rod,
   plate or point mass the data did not ask for).

What the data determine is then the least-squares estimate constrained to physical bodies;
what they do not stays as near the URDF as the data allow.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter, PfollowError
from ..extras import EXTRAS, require_extra
from .identification import MotionSamples, motion_regressor
from .pseudo_inertia import consistency_margin, pseudo_inertia
from .robot import Robot

__all__ = ["IDENTIFY_PACKAGES", "ConsistentIdentification", "identify_consistent"]

IDENTIFY_PACKAGES = EXTRAS["identify"]
"""The modules of the ``identify`` extra (pyproject.toml)."""
SLACK = 1e-6
"""Problem 2's residual may exceed problem 1's optimum by this fraction."""
WIDER_SLACKS = (1e-4, 1e-2)
"""The fractions tried in turn when the solver cannot finish problem 2 within ``SLACK``."""


@dataclass(frozen=True)
class ConsistentIdentification:
    """The physically consistent estimate (:func:`identify_consistent`)."""

    standard: np.ndarray
    """pi: 10 standard parameters per body, in its joint's frame (Pinocchio's order)."""
    friction: np.ndarray
    """The friction coefficients, as :class:`~pfollow.model.identification.Identification`'s."""
    margins: np.ndarray
    """Per body, lambda_min of the identified part's pseudo-inertia (>= 0: physical)."""
    residual_rms: np.ndarray
    """RMS of u - A x per joint on the identification data [N m, N]."""
    fit_ratio: float
    """The residual's norm against the unconstrained least squares' (>= 1)."""
    status: str
    """The conic solver's status of problem 2 (or ``fit only``: problem 1's solution, when
    no strictly physical estimate is within the widest slack)."""
    slack: float
    """The fraction by which the residual was allowed above problem 1's optimum."""


def _pseudo_inertia_expression(p):
    """J(p) (4 x 4) of a cvxpy vector expression p of one body's 10 parameters: J is linear
    in p, the sum of p_k J(e_k)."""
    return sum(p[k] * pseudo_inertia(np.eye(10)[k]) for k in range(10))


def identify_consistent(
    robot: Robot,
    motions: Sequence[MotionSamples],
    stride: int = 5,
    friction: Sequence[str] = (),
    smoothing: float = 0.0,
    known: np.ndarray | None = None,
    slack: float = SLACK,
) -> ConsistentIdentification:
    """Every body's standard parameters of ``robot`` (and the ``friction`` coefficients) from
    ``motions``, each body's identified part physical (the module's two problems). ``known``:
    per body (n_bodies x 10) the parameters of links that are not identified (default none).
    Raises :class:`~pfollow.exceptions.MissingExtra` without the ``identify`` extra,
    :class:`InvalidParameter` for too few samples, :class:`PfollowError` when the solver
    fails."""
    require_extra("consistent identification", "identify", IDENTIFY_PACKAGES)
    import cvxpy as cp  # deferred, the identify extra may be missing; start-up

    friction = tuple(friction)
    nb, nv = robot.model.njoints - 1, robot.nv
    n_std, n_f = 10 * nb, len(friction) * nv
    A = np.vstack([motion_regressor(robot, m, stride, friction, smoothing) for m in motions])
    u = np.concatenate([m.torques(stride).reshape(-1) for m in motions])
    if A.shape[0] < 2 * (n_std + n_f) // 3:
        raise InvalidParameter(
            f"{A.shape[0] // nv} samples are too few for {nb} bodies' parameters; record longer",
            name="samples",
        )
    scale = np.linalg.norm(A, axis=0)
    scale[scale == 0] = 1.0
    Q, R = np.linalg.qr(A / scale, mode="reduced")
    c = Q.T @ u
    norm = max(float(np.linalg.norm(u)), 1e-12)
    # least squares' residual from the same factor: what no x reaches (u off Q's columns)
    # and the small problem's own, instead of a second solve on the whole stack
    plain, *_ = np.linalg.lstsq(R, c, rcond=None)
    plain_residual = math.hypot(
        float(np.linalg.norm(u - Q @ c)), float(np.linalg.norm(R @ plain - c))
    )

    z = cp.Variable(n_std + n_f)  # x = z / scale
    x = cp.multiply(1.0 / scale, z)
    known = np.zeros((nb, 10)) if known is None else np.asarray(known, float).reshape(nb, 10)
    constraints = [
        _pseudo_inertia_expression(x[10 * b : 10 * b + 10] - known[b]) >> 0 for b in range(nb)
    ]
    if n_f:
        constraints.append(x[n_std:] >= 0)
    fit = cp.norm(R @ z - c) / norm

    def solve(problem) -> str | None:
        try:
            problem.solve(solver=cp.CLARABEL)
        except cp.error.SolverError:
            return None
        return problem.status if problem.status in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) else None

    if solve(cp.Problem(cp.Minimize(fit), constraints)) is None:
        raise PfollowError("consistent identification: the conic solver found no fit")
    best, fitted = float(fit.value), np.asarray(x.value, float)
    prior = robot.standard_parameters.reshape(nb, 10) - known
    divergence = 0
    for b in range(nb):
        J0 = pseudo_inertia(prior[b])
        if np.linalg.eigvalsh(J0)[0] <= 0:  # a degenerate URDF body: nudged inside
            J0 = J0 + 1e-9 * max(1.0, float(np.abs(J0).max())) * np.eye(4)
        J = _pseudo_inertia_expression(x[10 * b : 10 * b + 10] - known[b])
        divergence = divergence + cp.trace(np.linalg.inv(J0) @ J) - cp.log_det(J)
    # where the best fit puts a body on the boundary (data that only a degenerate body fits),
    # the strictly physical set within the slack is thin: widened until the solver is sure
    status, used = None, slack
    for used in (slack, *(x for x in WIDER_SLACKS if x > slack)):
        bound = best * (1.0 + used) + 1e-12
        status = solve(cp.Problem(cp.Minimize(divergence), [*constraints, fit <= bound]))
        if status is not None:
            break
    if status is None:  # the best fit itself, on the boundary
        estimate, used, status = fitted, 0.0, "fit only (on the boundary)"
    else:
        estimate = np.asarray(x.value, float)
    parts = estimate[:n_std].reshape(nb, 10) - known
    residual = (u - A @ estimate).reshape(-1, nv)
    return ConsistentIdentification(
        standard=estimate[:n_std],
        friction=estimate[n_std:],
        margins=np.asarray(consistency_margin(parts), float).reshape(nb),
        residual_rms=np.sqrt(np.mean(residual**2, axis=0)),
        fit_ratio=float(np.linalg.norm(residual)) / max(plain_residual, 1e-300),
        status=str(status),
        slack=used,
    )
