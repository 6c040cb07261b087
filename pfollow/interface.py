"""The interface between the stages and the engines, below both :mod:`pfollow.control` and
:mod:`pfollow.engines`: what a stage may ask of the arm it is written on (:class:`Arm`, which
both engines' arms satisfy: :class:`~pfollow.engines.arm.SymbolicArm` for the compiled engine,
:class:`~pfollow.engines.measured.MeasuredArm` for the pinocchio engine; :class:`PlantArm`
adds what the simulated plant needs), and what the kinematic stage gives the dynamic stage and
the engines: its outputs, declared once as a table (:data:`KINEMATIC_OUTPUTS`), as CasADi
expressions (:class:`ReferenceExpressions`) and as numbers at one instant
(:class:`KinematicReference`)."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple, Protocol, runtime_checkable

import casadi as ca
import numpy as np

from .path.curves import PathPoint

__all__ = [
    "KINEMATIC_OUTPUTS",
    "MARGIN_OUTPUTS",
    "Arm",
    "KinematicReference",
    "Output",
    "PlantArm",
    "ReferenceExpressions",
    "StageOutputs",
    "margin_order",
    "margins_below",
    "output_shape",
    "point_outputs",
]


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


class Output(NamedTuple):
    """One output of the kinematic stage (a line of :data:`KINEMATIC_OUTPUTS`)."""

    name: str
    shape: tuple
    """Per instant: () for a scalar, else sizes, "nv" standing for the arm's joints and
    "task" for the task's dimension (3 for a position path, 6 with an orientation)."""
    unit: str
    doc: str
    recorded: bool = False
    """Whether every recording holds it as a series
    (:data:`pfollow.engines.series.RECORDED`)."""
    default: float | None = None
    """The value (each entry) of a stage that does not compute it, or None: every stage must
    give it. A new output with a default is one line here and its expression in the stages
    that compute it; a recording written before it existed reads it as NaN."""


KINEMATIC_OUTPUTS = (
    Output("s", (), "m", "the foot point's arc length"),
    Output("s_dot", (), "m/s", "the foot point's actual rate"),
    Output("xi", (3,), "m", "path coordinates (s, q2, q3)", True),
    Output("xi_d", (3,), "m", "desired path coordinates (s_d, q2d, q3d)", True),
    Output("xi_dot_d", (3,), "m/s", "d xi_d / dt = (s_d', 0, 0)"),
    Output("theta_dot_ref", ("nv",), "rad/s, m/s", "the kinematic stage's output, eq. (27)", True),
    Output("theta_ddot_ref", ("nv",), "rad/s^2, m/s^2",
           "d theta_dot_ref / dt along the actual motion"),
    Output("p", (3,), "m", "tool position", True),
    Output("r", (3,), "m", "foot point r(s) on the path", True),
    Output("rotation", (3, 3), "-", "path frame [T, U1, U2] at the foot point (columns)", True),
    Output("curvatures", (3,), "1/m", "the path frame's curvatures (k_a, k_b, k_c) at s"),
    Output("curvature_rates", (3,), "1/m^2", "their derivatives by s"),
    Output("task_error", ("task",), "m, rad",
           "e_xi, followed by the orientation error for a 6-D task"),
    Output("task_jacobian", ("task", "nv"), "-",
           "d(task)/dt = task_jacobian v (P J = G^-1 Q^T J, eq. 25, for the position task)"),
    Output("orientation_error", (3,), "rad", "log3(R_d^T R) of a 6-D task, zeros otherwise",
           True, 0.0),
    Output("margin_jacobian", (), "-", "scale-free distance from a singular Jacobian (0 at it)"),
    Output("margin_path", (), "-", "scale-free distance from a singular P (0 at it)"),
)  # fmt: skip
"""The kinematic stage's outputs, declared once: the stage's records
(:class:`ReferenceExpressions`, :class:`KinematicReference`), the engines' buffers and
functions and the recorded series are derived from it. A new output is one line here and
its expression in the stages' ``symbolic`` (docs/extending.md). The margins are the lines
named ``margin_<name>``; the controller refuses a state where one is below
``singular_tolerance``."""

MARGIN_PREFIX = "margin_"

MARGIN_OUTPUTS = tuple(o.name for o in KINEMATIC_OUTPUTS if o.name.startswith(MARGIN_PREFIX))
"""The singularity margins' lines of :data:`KINEMATIC_OUTPUTS`, in the table's order: every
engine's health check and the exported controller's status read them from here, so a new
margin is one line (with a default that is healthy, for the stages that do not compute it)."""


def margin_order(preferred: tuple[str, ...]) -> tuple[str, ...]:
    """Every margin's name (without the prefix): a stage's ``preferred`` order first (which
    of two failing margins its error names), then the table's others."""
    names = tuple(n[len(MARGIN_PREFIX) :] for n in MARGIN_OUTPUTS)
    return (*preferred, *(n for n in names if n not in preferred))


def margins_below(outputs: dict, tolerance) -> Any:
    """1 where any margin among ``outputs`` (by name, CasADi expressions) is below
    ``tolerance``, else 0."""
    below: Any = ca.SX(0)
    for name in MARGIN_OUTPUTS:
        below = ca.logic_or(below, outputs[name] < tolerance)
    return below


def output_shape(output: Output, nv: int, task: int) -> tuple[int, ...]:
    """An output's shape in numbers for an arm of ``nv`` joints and a task of ``task``."""
    sizes = {"nv": nv, "task": task}
    return tuple(sizes[d] if isinstance(d, str) else d for d in output.shape)


class StageOutputs:
    """The kinematic stage's outputs by name, one attribute per line of ``table``
    (:data:`KINEMATIC_OUTPUTS`): ``ref.theta_dot_ref``, ``ref.xi``, ... Constructed by
    keyword with every output, but those with a ``default`` (filled in, to their shape: the
    joints from ``theta_dot_ref``, the task from ``task_error``), and no other; read-only."""

    table: tuple[Output, ...] = KINEMATIC_OUTPUTS

    def __init__(self, **values: Any):
        names = [o.name for o in self.table]
        missing = [o.name for o in self.table if o.name not in values and o.default is None]
        extra = sorted(set(values) - set(names))
        if missing or extra:
            raise TypeError(
                f"{type(self).__name__}: missing outputs {missing}, unknown {extra}; the "
                f"outputs are {names} (KINEMATIC_OUTPUTS)"
            )
        defaulted = [o for o in self.table if o.name not in values]
        if defaulted:
            nv, task = (_count(values[n]) for n in ("theta_dot_ref", "task_error"))
            for o in defaulted:
                values[o.name] = self._filled(output_shape(o, nv, task), float(o.default or 0))
        self.__dict__.update({n: values[n] for n in names})

    @staticmethod
    def _filled(shape: tuple[int, ...], value: float) -> Any:
        """An output of ``shape`` whose every entry is ``value`` (a default), as numbers."""
        return value if shape == () else np.full(shape, value)

    if TYPE_CHECKING:

        def __getattr__(self, name: str) -> Any: ...

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"{type(self).__name__} is read-only: build another")

    def as_dict(self) -> dict[str, Any]:
        """The outputs by name, in the table's order."""
        return dict(self.__dict__)

    @property
    def margins(self) -> dict[str, Any]:
        """The singularity margins by name (``margin_<name>`` without the prefix)."""
        n = len(MARGIN_PREFIX)
        return {k[n:]: v for k, v in self.__dict__.items() if k.startswith(MARGIN_PREFIX)}

    @property
    def e_xi(self):
        """xi - xi_d [m]."""
        return self.xi - self.xi_d

    def __repr__(self) -> str:
        return f"{type(self).__name__}({', '.join(self.__dict__)})"


def _count(value: Any) -> int:
    """The number of entries of an output (a CasADi expression or numbers)."""
    return int(value.numel()) if isinstance(value, ca.SX | ca.MX | ca.DM) else int(np.size(value))


def point_outputs(point: PathPoint) -> dict[str, Any]:
    """The outputs of a path point (s, r, rotation, curvatures, curvature_rates), as CasADi
    expressions."""
    return {
        "s": point.s, "r": point.position, "rotation": point.rotation,
        "curvatures": ca.vertcat(*point.curvatures),
        "curvature_rates": ca.vertcat(*point.curvature_rates),
    }  # fmt: skip


class ReferenceExpressions(StageOutputs):
    """The kinematic stage's outputs as CasADi expressions (its ``symbolic``)."""

    @staticmethod
    def _filled(shape: tuple[int, ...], value: float) -> Any:
        return ca.DM(np.full(shape or (1,), value).reshape(shape[0] if shape else 1, -1))

    @property
    def point(self) -> PathPoint:
        """The path and its frame at s."""
        return PathPoint(self.s, self.r, self.rotation, tuple(ca.vertsplit(self.curvatures)),
                         tuple(ca.vertsplit(self.curvature_rates)))  # fmt: skip


class KinematicReference(StageOutputs):
    """The kinematic stage's outputs at one instant, as numbers
    (:meth:`KinematicStage.reference`): scalars as floats, the rest as arrays of the table's
    shapes."""

    @property
    def point(self) -> PathPoint:
        """The path and its frame at the foot point."""
        return PathPoint(self.s, self.r, self.rotation, tuple(self.curvatures.tolist()),
                         tuple(self.curvature_rates.tolist()))  # fmt: skip
