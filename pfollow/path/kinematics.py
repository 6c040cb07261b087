"""Kinematics of the tool relative to the path: xi = (s, q2, q3) and xi_dot = P p_dot + R.

With the tool at p = r(s) + q2 U1(s) + q3 U2(s) (orthogonal projection, eq. 12) and
dQ/ds = Q Omega (see :mod:`pfollow.path.curves.base`), differentiating gives

    Q^T p_dot = G xi_dot,   G = [e1 + beta | e2 | e3],   beta = Omega (0, q2, q3)^T,

so with h = 1 + beta_1 (= 1 - c q2 for Serret-Frenet):

    s_dot  = (T, p_dot) / h,
    q2_dot = (U1, p_dot) - beta_2 s_dot     (= (N, p_dot) + tau q3 s_dot),
    q3_dot = (U2, p_dot) - beta_3 s_dot     (= (B, p_dot) - tau q2 s_dot).

This *orthogonal* form, P = G^-1 Q^T and R = 0 for a fixed path, has det P = 1/h: it is
singular only at the centre of curvature (q2 = 1/c). The paper's form (eqs. 19-21) writes the
same relation with r_dot = T s_dot on the right-hand side; its det P = -1/(c q2) (eq. 26) is
undefined on the path itself (q2 = 0), i.e. at the goal of the controller.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from .curves import Curve, PathPoint, project

# The forms below are written once for numbers (numpy arrays, floats) and for CasADi
# expressions alike: these three helpers are the only places that tell the two apart.


def _symbolic(*xs) -> bool:
    return any(isinstance(x, ca.SX | ca.MX) for x in xs)


def column(*parts):
    """A column vector of ``parts``: a CasADi vertcat for expressions, else a numpy array."""
    return ca.vertcat(*parts) if _symbolic(*parts) else np.array(parts, dtype=float)


def rows(*vectors):
    """The matrix with ``vectors`` as rows."""
    if _symbolic(*vectors):
        return ca.vertcat(*[ca.SX(v).T for v in vectors])
    return np.vstack(vectors)


def solve(A, b):
    """A^-1 b."""
    return ca.solve(A, b) if _symbolic(A, b) else np.linalg.solve(A, b)


class PathCoordinates(NamedTuple):
    """Where the tool is relative to the path (numbers, or CasADi expressions)."""

    xi: Any
    """(s, q2, q3): arc length of the foot point [m] and the offsets along U1, U2 [m]."""
    point: PathPoint
    """The path and its frame at s."""
    beta: Any
    """Omega (0, q2, q3): beta = (-c q2, -tau q3, tau q2) for Serret-Frenet [-]."""
    h: Any
    """1 + beta_1, the speed ratio ds/dt per unit tangential tool speed (1 - c q2)."""


def coordinates(point: PathPoint, p) -> PathCoordinates:
    """The path coordinates of the tool position p [m] whose foot point is ``point`` (eqs.
    12-16): rho = Q^T (p - r(s)) = (0, q2, q3), beta = Omega rho, h = 1 + beta_1."""
    rho = point.rotation.T @ (p - point.position)
    q2, q3 = rho[1], rho[2]
    ka, kb, kc = point.curvatures
    beta = column(-ka * q2 - kb * q3, -kc * q3, kc * q2)
    return PathCoordinates(column(point.s, q2, q3), point, beta, 1.0 + beta[0])


def path_coordinates(curve: Curve, p: np.ndarray, s_hint: float) -> PathCoordinates:
    """Project p onto the curve and return its path coordinates (eq. 12), as numbers."""
    p = np.asarray(p, dtype=float)
    return coordinates(curve.frame(project(curve, p, s_hint)), p)


def xi_rate(coords: PathCoordinates, p_dot):
    """xi_dot from the tool velocity p_dot: the orthogonal form's P p_dot."""
    return OrthogonalKinematics().matrix(coords) @ p_dot


class PathKinematics(ABC):
    """A form of xi_dot = P p_dot + R (eq. 22) and its inverse for the kinematic controller,
    on numbers or CasADi expressions."""

    name: str

    @abstractmethod
    def matrix(self, coords: PathCoordinates):
        """P, 3x3, world frame."""

    @abstractmethod
    def drift(self, coords: PathCoordinates, s_dot):
        """R for a foot point moving along the path at s_dot (r_dot = T s_dot)."""

    @abstractmethod
    def tool_velocity(self, coords: PathCoordinates, w):
        """The tool velocity p_dot with xi_dot = w: P^-1 (w - R) in eq. (27)."""

    @abstractmethod
    def singularity_margin(self, coords: PathCoordinates):
        """A scale-free distance from this form's singularity (0 at it)."""


class OrthogonalKinematics(PathKinematics):
    """The non-singular form: P = G^-1 Q^T, R = 0; p_dot = Q G w. Singular only at h = 0."""

    name = "orthogonal"

    def matrix(self, coords: PathCoordinates):
        h, b = coords.h, coords.beta
        G_inv = rows(column(1.0 / h, 0.0, 0.0), column(-b[1] / h, 1.0, 0.0),
                     column(-b[2] / h, 0.0, 1.0))  # fmt: skip
        return G_inv @ coords.point.rotation.T

    def drift(self, coords: PathCoordinates, s_dot):
        return column(0.0, 0.0, 0.0)

    def tool_velocity(self, coords: PathCoordinates, w):
        b = coords.beta
        g = column(coords.h * w[0], b[1] * w[0] + w[1], b[2] * w[0] + w[2])
        return coords.point.rotation @ g

    def singularity_margin(self, coords: PathCoordinates):
        return coords.h


class PaperKinematics(PathKinematics):
    """The paper's form, eqs. (19)-(21), for the Serret-Frenet frame.

    P1 = -T^T / (c q2), P2 = (N - (tau/c)(q3/q2) T)^T, P3 = (B + (tau/c) T)^T,
    R_i = -P_i r_dot with r_dot = T s_dot (so R1 = s_dot/(c q2)). R depends on s_dot itself:
    the kinematic controller (27) evaluates it at the commanded rate s_dot = w_1, the only
    choice for which P p_dot + R = w holds, and with it eq. (27) gives exactly the
    orthogonal form's p_dot. Undefined where c q2 = 0: on the path (the paper's eq. 26).
    """

    name = "paper"

    def matrix(self, coords: PathCoordinates):
        c, _, tau = coords.point.curvatures
        _, q2, q3 = coords.xi[0], coords.xi[1], coords.xi[2]
        Q = coords.point.rotation
        T, N, B = Q[:, 0], Q[:, 1], Q[:, 2]
        return rows(-T / (c * q2), N - (tau / c) * (q3 / q2) * T, B + (tau / c) * T)

    def drift(self, coords: PathCoordinates, s_dot):
        return -self.matrix(coords) @ (coords.point.rotation[:, 0] * s_dot)

    def tool_velocity(self, coords: PathCoordinates, w):
        return solve(self.matrix(coords), w - self.drift(coords, w[0]))

    def singularity_margin(self, coords: PathCoordinates):
        return abs(coords.point.curvatures[0] * coords.xi[1])


KINEMATICS = {k.name: k for k in (OrthogonalKinematics, PaperKinematics)}
"""The available forms by name."""
