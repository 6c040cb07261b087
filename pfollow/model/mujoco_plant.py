"""The plant's rigid-body dynamics stepped by MuJoCo (``plant.physics: mujoco``).

:class:`MujocoPhysics` is what a :class:`~pfollow.model.plant.Plant` is given in place of
Pinocchio's forward dynamics: MuJoCo's integrator (``RK4``, ``implicitfast`` or ``Euler``)
and its timestep, a divisor of the control period. :meth:`MujocoPhysics.stepper` makes the
:class:`MujocoStepper` that an engine calls once per control period: it writes the state
(q, v) into MuJoCo's ``qpos``, ``qvel``, the plant's applied torque (the command after the
torque limits and the disturbance, evaluated at the period's start) into ``qfrc_applied``,
held over the period as a zero-order hold, and calls ``mj_step`` as many times as the
timestep divides the period.

MuJoCo's ``RK4`` with the timestep equal to the control period is the classical Runge-Kutta
that the pinocchio engine applies to its own plant under sampled control, and ``Euler`` the
same semi-implicit Euler (v first, then q with the new v), so the two plants give the same
run to round-off (tests/test_mujoco_plant.py): the check that both physics agree.
``implicitfast`` treats the joint damping implicitly, as MuJoCo recommends for stiff drives.

Needs the ``mujoco`` extra (``pip install "pfollow[mujoco]"``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ..exceptions import InvalidParameter
from .mujoco_model import (
    load_mujoco,
    mujoco_configuration,
    mujoco_model,
    pinocchio_configuration,
)
from .robot import Robot

__all__ = ["MUJOCO_INTEGRATORS", "MujocoPhysics", "MujocoStepper"]

MUJOCO_INTEGRATORS = ("RK4", "implicitfast", "Euler")
"""MuJoCo's integrators a plant may choose (``mjtIntegrator``: ``mjINT_RK4``, ...)."""


@dataclass(frozen=True)
class MujocoPhysics:
    """MuJoCo as the plant's physics.

    Args:
        integrator: one of :data:`MUJOCO_INTEGRATORS`.
        timestep: MuJoCo's step [s], a divisor of the control period; None: the period.
    """

    integrator: str = "RK4"
    timestep: float | None = None

    def __post_init__(self) -> None:
        if self.integrator not in MUJOCO_INTEGRATORS:
            raise InvalidParameter(
                f"{self.integrator!r} is not one of {list(MUJOCO_INTEGRATORS)}",
                name="mujoco.integrator",
            )
        h = self.timestep
        if h is not None and not (np.isfinite(h) and h > 0):
            raise InvalidParameter(f"{h!r} must be a number > 0 [s]", name="mujoco.timestep")

    def substeps(self, dt: float) -> int:
        """How many MuJoCo steps make the control period ``dt`` [s]; refuses a timestep that
        does not divide it (to 1e-9 relative)."""
        h = dt if self.timestep is None else self.timestep
        n = round(dt / h)
        if n < 1 or abs(n * h - dt) > 1e-9 * dt:
            raise InvalidParameter(
                f"{h!r} does not divide the control period simulation.dt = {dt!r} s; "
                f"use dt / n, e.g. {dt / max(1, round(dt / h)):.6g}",
                name="mujoco.timestep",
            )
        return n

    def stepper(self, robot: Robot, dt: float) -> MujocoStepper:
        """The :class:`MujocoStepper` of the true arm ``robot`` for the control period ``dt``."""
        return MujocoStepper(robot, dt, self)


class MujocoStepper:
    """One control period of the plant on MuJoCo (see the module's text).

    Args:
        robot: the true arm (its Pinocchio model, payload and locked joints included).
        dt: the control period [s].
        physics: the integrator and timestep.
    """

    def __init__(self, robot: Robot, dt: float, physics: MujocoPhysics):
        mujoco = load_mujoco()
        self.robot = robot
        self.substeps = physics.substeps(dt)
        self.model: Any = mujoco_model(robot, dt / self.substeps)
        """The ``mujoco.MjModel``."""
        integrator = f"mjINT_{physics.integrator.upper()}"
        self.model.opt.integrator = getattr(mujoco.mjtIntegrator, integrator)
        # a diverging state stays NaN (the engine reports it), not silently reset to qpos0
        self.model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
        self.data: Any = mujoco.MjData(self.model)
        self._mujoco = mujoco
        self.warnings: list[str] = []
        """MuJoCo's warnings during the steps (its own handler would print them and append
        them to MUJOCO_LOG.TXT in the working folder)."""

    def step(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q, v) one control period after (q, v) under the joint torque ``tau`` [N m, N]
        held over it."""
        d = self.data
        d.qpos[:] = mujoco_configuration(self.robot, q)
        d.qvel[:] = v
        d.qfrc_applied[:] = tau
        mujoco = self._mujoco
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(self.warnings.append)
        try:
            for _ in range(self.substeps):
                mujoco.mj_step(self.model, d)
        finally:
            mujoco.set_mju_user_warning(previous)
        return pinocchio_configuration(self.robot, d.qpos), np.array(d.qvel, float)
