"""What an engine asks of what it runs: typed protocols for the timing law, the kinematic
stage, the dynamic law, the controller that chains them and the plant.

Both engines receive these through :class:`~pfollow.engines.loop.LoopSettings` and ask for
nothing else (mypy checks the engines against them; ``tests/test_protocols.py`` checks every
registered stage, law, timing law and the plant against them). A new kind of any of them is
written against its protocol, not against the engines' code. What a stage asks of its *arm*
is the other direction, :class:`pfollow.interface.Arm`.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np

from ..interface import Arm, PlantArm, ReferenceExpressions
from ..model.robot import Robot

__all__ = [
    "ControllerProtocol",
    "DriveProtocol",
    "DynamicLawProtocol",
    "GovernedTimingProtocol",
    "KinematicStageProtocol",
    "PhysicsProtocol",
    "PlantProtocol",
    "TimingLawProtocol",
]


@runtime_checkable
class TimingLawProtocol(Protocol):
    """s_d(t) as the engines see it (:class:`~pfollow.path.timing.TimingLaw`)."""

    state_names: tuple[str, ...]
    """A governed law's states (s_d, s_d') in the controller's state, () for a law of time."""

    def at_time(self, expressions: list, t: Any) -> list:
        """``expressions`` with a law's own clock (if any) set to the run's time t [s]."""
        ...


@runtime_checkable
class GovernedTimingProtocol(TimingLawProtocol, Protocol):
    """A timing law whose s_d'' is chosen online from the torque (a governor,
    :class:`~pfollow.planning.Governed`): the controller's state carries (s_d, s_d')."""

    state_symbols: Any
    """The SX symbol of (s_d [m], s_d' [m/s]) the stages' expressions use."""
    acceleration_symbol: Any
    """The SX symbol of s_d'' [m/s^2] in theta_ddot_ref."""

    def symbolic_acceleration(self, u0: Any, b: Any, s_d: Any, s_d_dot: Any) -> Any:
        """s_d'' [m/s^2] for the torque u = u0 + b s_d'' [N m, N], as an expression."""
        ...


@runtime_checkable
class KinematicStageProtocol(Protocol):
    """The kinematic stage (eq. 27, a pose task, a joint trajectory:
    :class:`~pfollow.control.kinematic.KinematicStage`)."""

    @property
    def robot(self) -> Robot: ...

    @property
    def timing(self) -> TimingLawProtocol:
        """s_d(t) (a :class:`GovernedTimingProtocol` if governed)."""
        ...

    @property
    def singular_tolerance(self) -> float:
        """The smallest healthy singularity margin (``margin_<name>`` outputs) [-]."""
        ...

    @property
    def task_dimension(self) -> int:
        """3 for a position path, 6 with the tool's orientation."""
        ...

    @property
    def margin_order(self) -> tuple[str, ...]:
        """Which margins its errors name first."""
        ...

    def symbolic(self, arm: Arm, t: Any, q: Any, v: Any, s: Any) -> ReferenceExpressions:
        """Every kinematic output at (t, q, v) and the foot point s, as expressions."""
        ...

    def symbolic_foot_point(self, p: Any, s_hint: Any) -> tuple:
        """(s, converged) of the tool position p near ``s_hint``, as expressions."""
        ...

    def search_foot_point(self, p: np.ndarray, s_hint: float) -> float:
        """The foot point [m] searched for where the traced Newton steps did not converge."""
        ...

    def singularity_message(self, margin: str, value: float, xi: np.ndarray) -> str:
        """What a :class:`~pfollow.exceptions.SingularConfiguration` says of ``margin``."""
        ...


@runtime_checkable
class DynamicLawProtocol(Protocol):
    """The dynamic stage (eqs. 32, 36-37, 49: :class:`~pfollow.DynamicController`)."""

    @property
    def model(self) -> Robot:
        """The controller's model of the arm, which the law's Pinocchio quantities are of."""
        ...

    @property
    def estimate_names(self) -> tuple[str, ...]: ...

    @property
    def n_states(self) -> int:
        """The law's state size: the estimates, then its internal states."""
        ...

    def symbolic(self, arm: Arm, q: Any, v: Any, ref: ReferenceExpressions, x: Any) -> tuple:
        """(u [N m, N], dx/dt) as expressions of the law's state x."""
        ...


@runtime_checkable
class ControllerProtocol(Protocol):
    """The cascade (:class:`~pfollow.control.PathFollowingController`)."""

    @property
    def kinematic(self) -> KinematicStageProtocol: ...

    @property
    def dynamic(self) -> DynamicLawProtocol: ...

    @property
    def estimate_names(self) -> tuple[str, ...]: ...

    @property
    def state_size(self) -> int:
        """x = (a_hat, the law's states, a governed timing law's (s_d, s_d'))."""
        ...


@runtime_checkable
class PhysicsProtocol(Protocol):
    """An integrator of the plant's own (``plant.physics``: MuJoCo)."""

    def stepper(self, robot: Robot, dt: float) -> Any:
        """What steps ``robot`` over one control period dt [s]: ``step(q, v, tau)`` ->
        (q, v) with the torque held."""
        ...


@runtime_checkable
class DriveProtocol(Protocol):
    """A real drive between the controller and the arm (``plant.sensors``, ``delay``,
    ``actuator``: :class:`~pfollow.model.drive.Drive`)."""

    def start(self, robot: Robot, dt: float, q: np.ndarray, v: np.ndarray) -> Any:
        """Its state at the run's start: ``measure(q, v)`` -> what the controller sees,
        ``torque(u)`` -> what the arm receives this period."""
        ...


@runtime_checkable
class PlantProtocol(Protocol):
    """The simulated arm (:class:`~pfollow.Plant`)."""

    @property
    def robot(self) -> Robot:
        """The true arm."""
        ...

    @property
    def physics(self) -> PhysicsProtocol | None:
        """MuJoCo's integrator, or None: Pinocchio's forward dynamics."""
        ...

    @property
    def drive(self) -> DriveProtocol | None:
        """A real drive, or None: the command applied as computed, the state measured exactly."""
        ...

    @property
    def disturbance(self) -> Any:
        """Friction and disturbances on the joints, or None."""
        ...

    @property
    def events(self) -> tuple[str, ...]:
        """The joint events it flags (:data:`~pfollow.engines.events.JOINT_EVENTS`)."""
        ...

    def symbolic(self, arm: PlantArm, t: Any, q: Any, v: Any, u: Any) -> Any:
        """The acceleration under the command u, as an expression."""
        ...

    def symbolic_applied_torque(self, t: Any, q: Any, v: Any, u: Any) -> Any:
        """The torque on the rigid bodies under the command u (limited, disturbed)."""
        ...

    def symbolic_disturbed_torque(self, t: Any, q: Any, v: Any, tau: Any) -> Any:
        """The torque on the rigid bodies when the drive delivers tau."""
        ...

    def symbolic_event_flags(self, q: Any, u: Any) -> dict:
        """Each joint event's flags (1 per flagged joint), as expressions."""
        ...

    def limit(self, u: np.ndarray) -> np.ndarray:
        """The command within the torque limits [N m, N]."""
        ...
