"""The paper's Lyapunov-like functions, evaluated along a recorded run.

V1 = e_xi^T e_xi / 2 (eq. 30); V2 = V1 + e_dot^T M e_dot / 2 (eq. 34);
V3 = V2 + a_tilde^T Gamma^-1 a_tilde / 2 (eq. 44), e_dot = v - theta_dot_ref,
a_tilde = a_hat - a; and the weighted W = lambda V1 + e_dot^T M e_dot / 2, which decreases
without the backstepping term where lambda < 4 kp kd / ||P J||^2 (docs/theory.md,
correction 4).
"""

from __future__ import annotations

import numpy as np

from ..model.robot import Robot
from .simulator import SimulationResult


def lyapunov_v1(result: SimulationResult) -> np.ndarray:
    """V1 along the run [m^2]."""
    e = result.e_xi
    return 0.5 * np.einsum("ij,ij->i", e, e)


def lyapunov_v2(result: SimulationResult, robot: Robot) -> np.ndarray:
    """V2 along the run, with M of ``robot`` (the true arm)."""
    e_dot = result.e_dot
    kinetic = np.array(
        [ed @ robot.mass_matrix(q) @ ed for q, ed in zip(result.q, e_dot, strict=True)]
    )
    return lyapunov_v1(result) + 0.5 * kinetic


def lyapunov_weighted(result: SimulationResult, robot: Robot, weight: float) -> np.ndarray:
    """W = ``weight`` V1 + e_dot^T M e_dot / 2 along the run, with M of ``robot`` (the true
    arm) [m^2, with M's units for the second term]."""
    return lyapunov_v2(result, robot) + (float(weight) - 1.0) * lyapunov_v1(result)


def lyapunov_v3(result: SimulationResult, robot: Robot, a_true, Gamma) -> np.ndarray:
    """V3 along the run; ``a_true`` are the true unknown parameters, ``Gamma`` eq. (37)'s gain."""
    a_tilde = result.a_hat - np.asarray(a_true, float)
    Ginv = np.linalg.inv(np.atleast_2d(Gamma))
    return lyapunov_v2(result, robot) + 0.5 * np.einsum("ij,jk,ik->i", a_tilde, Ginv, a_tilde)
