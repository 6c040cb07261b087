"""How large the damping gain may be for the chosen step: the stability bound of the e_dot loop.

Under the dynamic controllers the velocity error obeys, to first order, e_dot' = -M(q)^-1 Kd
e_dot (eqs. 32, 36, 49: the model terms cancel, the damping remains). A fixed step dt keeps
that loop stable only while every eigenvalue dt lambda of M^-1 Kd lies in the integrator's
stability interval: dt lambda < 2 when the torque is held over the step (sampled control,
semi-implicit Euler; RK4 too, since the held torque makes its update the same) and
dt lambda < 2.785 under RK4 with continuous control. Light arms (example-robot-data's
finger_edu: min eig M = 1.1e-4 kg m^2) therefore diverge within milliseconds under a Kd
that suits a heavy one. :func:`damping_bound` estimates the largest dt lambda over sampled
configurations of the true arm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..model.robot import Robot

RK4_REAL_AXIS = 2.785293563405282
"""Where RK4's stability region meets the negative real axis: |R(-x)| = 1."""

MAX_JOINT_SPEED = 1e3
"""A joint speed above which a run is taken to have diverged [rad/s, m/s] (no arm moves near
it: a UR5's joints reach 3.2 rad/s)."""


@dataclass(frozen=True)
class DampingBound:
    """The largest dt lambda(M(q)^-1 Kd) over sampled configurations, against its limit."""

    value: float
    """max over the samples of dt lambda_max(M(q)^-1 Kd) [-]."""
    limit: float
    """2 (held torque) or 2.785 (RK4, continuous control)."""
    dt: float
    """The step [s]."""
    min_inertia: float
    """The smallest eigenvalue of M over the samples [kg m^2 or kg]."""
    samples: int

    @property
    def stable(self) -> bool:
        return self.value < self.limit

    @property
    def margin(self) -> float:
        """By how much Kd may be multiplied (or divided, when < 1) to reach the limit."""
        return self.limit / self.value if self.value > 0 else float("inf")

    def describe(self) -> str:
        """One sentence: the estimate, the limit and what to do."""
        head = (
            f"dt lambda_max(M^-1 Kd) reaches {self.value:.3g} over {self.samples} "
            f"configurations (stable below {self.limit:.3g}; min eig M = {self.min_inertia:.3g})"
        )
        if self.stable:
            return f"{head}: Kd may grow {self.margin:.3g}x before the e_dot loop is unstable"
        return (
            f"{head}: the e_dot loop is unstable at dt = {self.dt:g} s; divide Kd by more than "
            f"{1 / self.margin:.3g} or dt likewise (Kd in proportion to M: docs/config.md)"
        )


def held_torque(integrator: str, control: str) -> bool:
    """Whether the torque is constant over a step, so that the e_dot update is Euler's."""
    return integrator == "euler" or control == "sampled"


def damping_bound(
    robot: Robot,
    Kd: np.ndarray,
    dt: float,
    integrator: str = "euler",
    control: str = "sampled",
    samples: int = 200,
    seed: int = 0,
    extra: tuple[np.ndarray, ...] = (),
) -> DampingBound:
    """Estimate the stability bound of the e_dot loop on ``robot`` (the true arm, whose M the
    damping meets) for damping ``Kd`` (nv x nv) at step ``dt`` [s]: ``samples`` seeded random
    configurations within the joint limits (+-pi where there are none), plus ``extra``."""
    model = robot.model
    rng = np.random.default_rng(seed)
    lower = np.where(np.isfinite(model.lowerPositionLimit), model.lowerPositionLimit, -np.pi)
    upper = np.where(np.isfinite(model.upperPositionLimit), model.upperPositionLimit, np.pi)
    lower, upper = np.maximum(lower, -np.pi), np.minimum(upper, np.pi)
    configurations = [*extra, robot.neutral()]
    for _ in range(samples):
        dq = rng.uniform(0.0, 1.0, model.nv)
        if robot.euclidean:
            configurations.append(lower + dq * (upper - lower))
        else:
            configurations.append(pin.integrate(model, robot.neutral(), np.pi * (2 * dq - 1)))
    M = np.array([robot.mass_matrix(np.asarray(q, dtype=float)) for q in configurations])
    # lambda(M^-1 Kd) as the symmetric L^-1 Kd L^-T (M = L L^T), every configuration at once
    # (numpy's stacked linear algebra; no scipy to import at start-up)
    L_inv = np.linalg.inv(np.linalg.cholesky(M))
    lam = np.linalg.eigvalsh(L_inv @ Kd @ np.swapaxes(L_inv, -1, -2))
    value = dt * float(np.max(lam[:, -1]))
    min_inertia = float(np.min(np.linalg.eigvalsh(M)[:, 0]))
    limit = 2.0 if held_torque(integrator, control) else RK4_REAL_AXIS
    return DampingBound(value, limit, dt, min_inertia, len(configurations))
