"""The pseudo-inertia of a body: physical consistency and the log-Cholesky parameters.

A body's ten standard parameters p = (m, m c, I) (about its joint frame, Pinocchio's order,
:mod:`pfollow.model.inertia`) are those of some mass distribution exactly when its
pseudo-inertia

    J = [[Sigma, m c], [m c^T, m]],   Sigma = tr(I)/2 1 - I   (the second moment of mass)

is positive semi-definite (Wensing, Kim and Slotine, 2017). The log-Cholesky parameters theta
(Rucker and Wensing, 2022) write J = U U^T with

    U = e^alpha [[e^d1, s12, s13, t1], [0, e^d2, s23, t2], [0, 0, e^d3, t3], [0, 0, 0, 1]],

so every theta in R^10 gives a consistent body (J positive definite), and every body with a
positive definite J has exactly one theta.
"""

from __future__ import annotations

from typing import NamedTuple

import casadi as ca
import numpy as np

from ..exceptions import InvalidParameter

LOG_CHOLESKY_NAMES = ("alpha", "d1", "d2", "d3", "s12", "s23", "s13", "t1", "t2", "t3")
"""The ten log-Cholesky parameters of a body, in order."""


def pseudo_inertia(p) -> np.ndarray:
    """J (4 x 4) of the standard parameters p (10) of one body; for rows p (N x 10), the
    N pseudo-inertias (N x 4 x 4)."""
    p = np.asarray(p, float)
    i = p[..., 4:]
    inertia = np.stack([
        np.stack([i[..., 0], i[..., 1], i[..., 3]], -1),
        np.stack([i[..., 1], i[..., 2], i[..., 4]], -1),
        np.stack([i[..., 3], i[..., 4], i[..., 5]], -1),
    ], -2)  # fmt: skip
    trace = inertia[..., 0, 0] + inertia[..., 1, 1] + inertia[..., 2, 2]
    J = np.zeros((*p.shape[:-1], 4, 4))
    J[..., :3, :3] = 0.5 * trace[..., None, None] * np.eye(3) - inertia
    J[..., :3, 3] = J[..., 3, :3] = p[..., 1:4]
    J[..., 3, 3] = p[..., 0]
    return J


def consistency_margin(p):
    """lambda_min(J) [kg m^2 for the spatial part]: >= 0 for a physically consistent body
    (a number for p of one body, an array for rows p)."""
    margin = np.linalg.eigvalsh(pseudo_inertia(p))[..., 0]
    return float(margin) if margin.ndim == 0 else margin


REFERENCE_STRIDE = 32
"""Every how many rows :func:`margin_summary` computes lambda_min outright."""


class MarginSummary(NamedTuple):
    """What a run's summary says of a body's margins lambda_min(J) over its rows."""

    below: np.ndarray
    """Per row, whether lambda_min < the threshold (booleans)."""
    lowest: float
    """The lowest lambda_min [kg m^2]."""
    lowest_row: int
    """Its row (the first, where several share it)."""


def margin_summary(p: np.ndarray, threshold: float) -> MarginSummary:
    """:func:`consistency_margin` of rows p (N x 10) summarised, the same numbers without
    an eigenvalue problem per row: lambda_min outright every :data:`REFERENCE_STRIDE` rows,
    and for the others Weyl's bound |lambda_min(J) - lambda_min(J_ref)| <= ||J - J_ref||_F
    (J_ref the reference before), computed outright only where the bound cannot tell the
    row's side of ``threshold`` or whether it could be the lowest. Exact: every value it
    reports is one :func:`consistency_margin` computes, and every row it decides by the bound
    is decided rightly (the bound widened by a round-off margin)."""
    J = pseudo_inertia(np.asarray(p, float).reshape(-1, 10))
    n = len(J)
    if n == 0:
        raise ValueError("margin_summary needs at least one row")
    refs = np.arange(0, n, REFERENCE_STRIDE)
    exact = np.full(n, np.nan)
    exact[refs] = np.linalg.eigvalsh(J[refs])[:, 0]
    ref = (np.arange(n) // REFERENCE_STRIDE) * REFERENCE_STRIDE
    flat = J.reshape(n, 16)
    size = np.sqrt(np.einsum("ij,ij->i", flat, flat))
    diff = flat - flat[ref]
    spread = np.sqrt(np.einsum("ij,ij->i", diff, diff))
    spread = spread * (1 + 1e-12) + 1e-13 * (size + size[ref])
    low, high = exact[ref] - spread, exact[ref] + spread

    def fill(rows: np.ndarray) -> None:
        rows = rows[np.isnan(exact[rows])]
        if len(rows):
            exact[rows] = np.linalg.eigvalsh(J[rows])[:, 0]

    fill(np.flatnonzero((low < threshold) & (high >= threshold)))  # either side
    fill(np.flatnonzero(low <= np.nanmin(exact)))  # could be the lowest (ties included)
    known = ~np.isnan(exact)
    below = np.where(known, exact < threshold, high < threshold)
    lowest = float(np.nanmin(exact))
    row = int(np.flatnonzero(known & (exact == lowest))[0])
    return MarginSummary(below, lowest, row)


def standard_from_log_cholesky(theta):
    """The standard parameters (10) of the log-Cholesky parameters ``theta`` (10), as a
    CasADi expression (or numbers, for numbers)."""
    numeric = not isinstance(theta, ca.SX | ca.MX)
    th = ca.DM(np.asarray(theta, float)) if numeric else theta
    alpha, d1, d2, d3, s12, s23, s13, t1, t2, t3 = (th[k] for k in range(10))
    e = ca.exp(alpha)
    U = e * ca.vertcat(
        ca.horzcat(ca.exp(d1), s12, s13, t1),
        ca.horzcat(0, ca.exp(d2), s23, t2),
        ca.horzcat(0, 0, ca.exp(d3), t3),
        ca.horzcat(0, 0, 0, 1),
    )
    J = U @ U.T
    sigma = J[0:3, 0:3]
    inertia = ca.trace(sigma) * ca.DM.eye(3) - sigma
    p = ca.vertcat(
        J[3, 3], J[0, 3], J[1, 3], J[2, 3],
        inertia[0, 0], inertia[0, 1], inertia[1, 1], inertia[0, 2], inertia[1, 2], inertia[2, 2],
    )  # fmt: skip
    return np.asarray(ca.evalf(p), float).ravel() if numeric else p


def log_cholesky_from_standard(p, body: str = "body", name: str | None = None) -> np.ndarray:
    """theta of the standard parameters p; raises :class:`InvalidParameter` about the
    parameter ``name`` (for example the estimated bodies, ``unknown``) that names ``body``
    unless J is positive definite (a massless or degenerate body has no theta)."""
    J = pseudo_inertia(p)
    flip = J[::-1, ::-1]
    try:
        L = np.linalg.cholesky(flip)
    except np.linalg.LinAlgError:
        raise InvalidParameter(
            f"{body}: its pseudo-inertia is not positive definite (eigenvalues "
            f"{np.linalg.eigvalsh(J).round(9).tolist()}: a rod, a plate or a point mass), so it "
            "has no log-Cholesky parameters; estimate it with parametrization: standard",
            name=name,
        ) from None
    U = L[::-1, ::-1]  # upper triangular, U U^T = J
    e = U[3, 3]
    V = U / e
    return np.array([
        np.log(e), np.log(V[0, 0]), np.log(V[1, 1]), np.log(V[2, 2]),
        V[0, 1], V[1, 2], V[0, 2], V[0, 3], V[1, 3], V[2, 3],
    ])  # fmt: skip
