"""What stands between the controller and the arm on a real robot: the sensors, a delay and
the actuator (``plant.sensors``, ``plant.delay_samples``, ``plant.actuator``).

Per control period k of length dt (sampled control), :class:`DriveState` does:

1. **measure** the true state (q, v): each joint's position rounded to its encoder's
   quantum (2 pi / counts [rad] for a revolute joint, 1 / counts [m] for a prismatic one:
   ``position_resolution`` counts per turn or per metre), plus Gaussian noise of standard
   deviation ``position_noise``; the velocity either measured (v plus noise of
   ``velocity_noise``) or **differentiated**: (q_m[k] - q_m[k-1]) / dt through a first-order
   low-pass filter of cutoff f_c, y[k] = y[k-1] + alpha (raw - y[k-1]),
   alpha = 1 - exp(-2 pi f_c dt) (the exact discretisation of tau y' = raw - y for a held
   input), plus ``velocity_noise``;
2. **delay** the command: the torque that acts in period k is the one computed from the
   measurement of period k - N (N = ``delay_samples``), zero before the first arrives;
3. **actuate**: a first-order torque response of bandwidth f_b, tau' = a (w - tau),
   a = 2 pi f_b, to the delayed and limited command w held over the period:
   tau(k dt + s) = w + (tau_k - w) exp(-a s). The plant is integrated with the torque held,
   so the torque it is given is the period's mean, w + (tau_k - w)(1 - e)/(a dt) with
   e = exp(-a dt), the exact impulse over the period; then tau_{k+1} = w + (tau_k - w) e.

Noise is drawn from ``numpy.random.default_rng(seed)``, position then velocity, every
period: a run is reproducible from its configuration.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidParameter
from ..validation import nonnegative_vector
from .mujoco_model import mujoco_configuration, pinocchio_configuration
from .robot import Robot

__all__ = ["VELOCITY_SOURCES", "Drive", "DriveState", "Sensors"]

VELOCITY_SOURCES = ("measured", "differentiated")
"""Where the measured velocity comes from."""
MAX_DELAY = 100_000
"""The longest delay [control periods]: the delay line holds that many commands."""


@dataclass(frozen=True)
class Sensors:
    """The encoders and velocity measurement (see the module's text).

    Args:
        position_resolution: encoder counts per turn (revolute) or per metre (prismatic),
            a number or one per joint, > 0; None: exact positions.
        position_noise: standard deviation [rad, m], a number or one per joint, >= 0.
        velocity_noise: standard deviation [rad/s, m/s], >= 0.
        velocity: ``measured`` or ``differentiated``.
        velocity_cutoff: f_c [Hz] of the differentiated velocity's filter, > 0.
        seed: the noise generator's seed.
    """

    position_resolution: float | Sequence[float] | None = None
    position_noise: float | Sequence[float] = 0.0
    velocity_noise: float | Sequence[float] = 0.0
    velocity: str = "measured"
    velocity_cutoff: float = 100.0
    seed: int = 0

    def __post_init__(self) -> None:
        seed = self.seed
        if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or seed < 0:
            raise InvalidParameter(f"{seed!r} must be a whole number >= 0", name="sensors.seed")
        if self.velocity not in VELOCITY_SOURCES:
            raise InvalidParameter(
                f"{self.velocity!r} is not one of {list(VELOCITY_SOURCES)}",
                name="sensors.velocity",
            )
        fc = self.velocity_cutoff
        if not (math.isfinite(fc) and fc > 0):
            raise InvalidParameter(
                f"{fc!r} must be a number > 0 [Hz]", name="sensors.velocity_cutoff"
            )


@dataclass(frozen=True)
class Drive:
    """Sensors, delay and actuator between the controller and the arm.

    Args:
        sensors: the measurement (None: the true state, exactly).
        delay_samples: N >= 0, whole control periods between a measurement and the torque
            computed from it.
        bandwidth: f_b [Hz] of the actuator's first-order torque response (None: the
            torque acts at once).
    """

    sensors: Sensors | None = None
    delay_samples: int = 0
    bandwidth: float | None = None

    def __post_init__(self) -> None:
        n = self.delay_samples
        if isinstance(n, bool) or not isinstance(n, int | np.integer) or not 0 <= n <= MAX_DELAY:
            raise InvalidParameter(
                f"{n!r} must be a whole number of control periods from 0 to {MAX_DELAY}",
                name="delay_samples",
            )
        f = self.bandwidth
        if f is not None and not (math.isfinite(f) and f > 0):
            raise InvalidParameter(f"{f!r} must be a number > 0 [Hz]", name="actuator.bandwidth")

    @property
    def active(self) -> bool:
        """Whether the drive changes anything."""
        return self.sensors is not None or self.delay_samples > 0 or self.bandwidth is not None

    def start(self, robot: Robot, dt: float, q0: np.ndarray, v0: np.ndarray) -> DriveState:
        """The drive's state at the start of a run of ``robot`` with period ``dt`` [s] from
        the true state (q0, v0)."""
        return DriveState(self, robot, dt, q0, v0)


class DriveState:
    """A :class:`Drive` over one run: the noise generator, the last measured position, the
    velocity filter, the delay line and the actuator's torque."""

    def __init__(self, drive: Drive, robot: Robot, dt: float, q0, v0):
        self.drive, self.robot, self.dt = drive, robot, float(dt)
        model = robot.model
        nv = model.nv
        s = drive.sensors
        self._quantum = None
        if s is not None and s.position_resolution is not None:
            counts = nonnegative_vector(s.position_resolution, nv, "sensors.position_resolution")
            if np.any(counts <= 0):
                raise InvalidParameter(
                    f"{s.position_resolution!r} must be > 0 counts per turn (per metre)",
                    name="sensors.position_resolution",
                )
            units = np.array(robot.velocity_units)
            self._quantum = np.where(units == "rad", 2 * np.pi, 1.0) / counts
        self._q_noise = (
            np.zeros(nv)
            if s is None
            else nonnegative_vector(s.position_noise, nv, "sensors.position_noise")
        )
        self._v_noise = (
            np.zeros(nv)
            if s is None
            else nonnegative_vector(s.velocity_noise, nv, "sensors.velocity_noise")
        )
        self._rng = np.random.default_rng(0 if s is None else s.seed)
        self._differentiated = s is not None and s.velocity == "differentiated"
        self._alpha = 0.0 if s is None else 1.0 - math.exp(-2 * math.pi * s.velocity_cutoff * dt)
        self._q_last: np.ndarray | None = None
        self._v_filtered = np.array(v0, float)
        self._line: deque[np.ndarray] = deque(np.zeros(nv) for _ in range(drive.delay_samples))
        self._torque = np.zeros(nv)
        self._decay = (
            0.0 if drive.bandwidth is None else math.exp(-2 * math.pi * drive.bandwidth * dt)
        )

    def measure(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q_m, v_m): what the controller sees of the true state (q, v) this period."""
        if self.drive.sensors is None:
            return q, v
        # one angle per joint, a continuous joint's (cos, sin) included: MuJoCo's convention
        angles = mujoco_configuration(self.robot, q)
        if self._quantum is not None:
            angles = self._quantum * np.round(angles / self._quantum)
        angles = angles + self._q_noise * self._rng.standard_normal(len(angles))
        q_m = pinocchio_configuration(self.robot, angles)
        noise = self._v_noise * self._rng.standard_normal(len(v))
        if self._differentiated:
            if self._q_last is not None:
                raw = pin.difference(self.robot.model, self._q_last, q_m) / self.dt
                self._v_filtered = self._v_filtered + self._alpha * (raw - self._v_filtered)
            self._q_last = q_m
            return q_m, self._v_filtered + noise
        return q_m, v + noise

    def torque(self, command: np.ndarray) -> np.ndarray:
        """The torque held on the arm this period for the (limited) ``command`` computed from
        this period's measurement: the delay line, then the actuator's mean over the period."""
        if self._line:
            self._line.append(np.array(command, float))
            w = self._line.popleft()
        else:
            w = np.array(command, float)
        if self.drive.bandwidth is None:
            return w
        a_dt = 2 * math.pi * self.drive.bandwidth * self.dt
        mean = w + (self._torque - w) * ((1.0 - self._decay) / a_dt)
        self._torque = w + (self._torque - w) * self._decay
        return mean
