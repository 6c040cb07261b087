"""The interface between the stages and the engines, below both :mod:`pfollow.control` and
:mod:`pfollow.engines`: what a stage may ask of the arm it is written on (:class:`Arm`, which
both engines' arms satisfy: :class:`~pfollow.engines.arm.SymbolicArm` for the compiled engine,
:class:`~pfollow.engines.measured.MeasuredArm` for the pinocchio engine; :class:`PlantArm`
adds what the simulated plant needs), and what the kinematic stage gives the dynamic stage and
the engines: its output as CasADi expressions (:class:`ReferenceExpressions`) and as numbers at
one instant (:class:`KinematicReference`)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np

from .path.curves import PathPoint

__all__ = ["Arm", "KinematicReference", "PlantArm", "ReferenceExpressions"]


@runtime_checkable
class Arm(Protocol):
    """Every operation a stage (a kinematic stage, a dynamic law, a parametrisation) may ask
    of the arm it is written on; each returns CasADi expressions. ``pi`` are standard inertial
    parameters, 10 per body (Pinocchio's order), ``parameters`` the model's own. Checked
    against both engines' arms by ``tests/test_contracts.py``."""

    robot: Any
    """The :class:`~pfollow.model.Robot` the arm is of."""
    nq: int
    nv: int
    parameters: np.ndarray
    """The model's standard parameters (10 per body)."""

    def tool_pose(self, q) -> tuple:
        """(R, p): the tool frame's rotation (tool to world) and position [m]."""
        ...

    def tool_jacobian(self, q, v) -> tuple:
        """(p, J, dJ/dt v), J the 6 x nv LOCAL_WORLD_ALIGNED Jacobian, (p_dot, omega) = J v."""
        ...

    def configuration_rate(self, q, v) -> Any:
        """dq/dt (v, but for continuous joints' (cos, sin) pairs)."""
        ...

    def time_derivative(self, expr, t, q, v, s, s_dot) -> Any:
        """d expr / dt along the motion, for expr of t, q, the foot point s and the arm's
        quantities."""
        ...

    def rnea(self, q, v, a, pi, gravity: bool = True) -> Any:
        """M(q) a + C(q, v) v (+ g(q)) [N m, N]."""
        ...

    def slotine_li_torque(self, q, v, v_ref, a_ref, pi) -> Any:
        """M(q) a_ref + C(q, v) v_ref + g(q) [N m, N] (eq. 36's model torque)."""
        ...

    def mass_matrix(self, q, pi) -> Any:
        """M(q) [kg m^2, kg]."""
        ...

    def coriolis_matrix(self, q, v, pi) -> Any:
        """C(q, v), the Christoffel form (M_dot - 2 C skew)."""
        ...

    def energy(self, q, v, pi) -> Any:
        """Kinetic plus potential energy [J] (the composite law's power balance)."""
        ...


@runtime_checkable
class PlantArm(Arm, Protocol):
    """What the simulated plant asks beyond a stage's :class:`Arm` (the compiled engine's
    symbolic arm only: the pinocchio engine steps the plant with Pinocchio itself)."""

    def integrate(self, q, dq) -> Any:
        """q (+) dq on the configuration space."""
        ...

    def forward_dynamics(self, q, v, tau, pi) -> Any:
        """The acceleration with M a + C v + g = tau [rad/s^2, m/s^2]."""
        ...


class ReferenceExpressions(NamedTuple):
    """The kinematic stage's output as CasADi expressions (see ``symbolic``)."""

    v_ref: Any
    """theta_dot_ref (nv) [rad/s, m/s]."""
    a_ref: Any
    """theta_ddot_ref (nv), d theta_dot_ref / dt along the actual motion."""
    xi: Any
    """(s, q2, q3) [m]."""
    xi_d: Any
    """(s_d, q2d, q3d) [m]."""
    s_dot: Any
    """The foot point's actual rate [m/s]."""
    position: Any
    """The tool position p [m]."""
    point: PathPoint
    """The path and its frame at s."""
    task_error: Any
    """e_xi, followed by the orientation error for a 6-D task."""
    task_jacobian: Any
    """d(task)/dt = task_jacobian v (P J for the position task)."""
    orientation_error: Any
    """log3(R_d^T R) [rad] of a 6-D task, zeros for a position task."""
    margins: dict
    """Scale-free distances from each singularity, by name (0 at it); the controller
    refuses a state where one is below ``singular_tolerance``."""


@dataclass(frozen=True)
class KinematicReference:
    """The kinematic stage's output at one instant (:meth:`KinematicStage.reference`)."""

    s: float
    """The foot point's arc length [m]."""
    s_dot: float
    """Its actual rate [m/s]."""
    xi: np.ndarray
    """(s, q2, q3) [m]."""
    xi_d: np.ndarray
    """(s_d(t), q2d, q3d) [m]."""
    xi_dot_d: np.ndarray
    """d xi_d / dt = (s_d', 0, 0) [m/s]."""
    theta_dot_ref: np.ndarray
    """theta_dot_ref, eq. (27) [rad/s, m/s]."""
    theta_ddot_ref: np.ndarray
    """d theta_dot_ref / dt along the actual motion [rad/s^2, m/s^2]."""
    position: np.ndarray
    """The tool position p [m]."""
    point: PathPoint
    """The path and its frame at the foot point."""
    task_error: np.ndarray
    """e_xi, followed by the orientation error log3(R_d^T R) [rad] for a 6-D task."""
    task_jacobian: np.ndarray
    """d(task)/dt = task_jacobian v: P J = G^-1 Q^T J (eq. 25), 6 x nv for a 6-D task."""
    orientation_error: np.ndarray | None
    """log3(R_d^T R) [rad] of a 6-D task, None for a position task."""
    margins: dict[str, float]
    """The scale-free singularity margins, by name (0 at a singularity)."""

    @property
    def e_xi(self) -> np.ndarray:
        """xi - xi_d [m]."""
        return self.xi - self.xi_d
