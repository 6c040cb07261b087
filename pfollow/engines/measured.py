"""The arm as Pinocchio measures it: the quantities the stages ask of an arm as CasADi
symbols, filled at every evaluation with Pinocchio's numbers (the ``pinocchio`` engine).

The stages are written once, against the arm of :class:`pfollow.interface.Arm` (its
operations, checked against both arms by tests/test_contracts.py).
:class:`~pfollow.engines.arm.SymbolicArm` answers with expressions of q derived from the model
(the compiled engine). :class:`MeasuredArm` answers with symbols for what Pinocchio computes at
the state (q, v):

- for the kinematic stage, the tool position p, its rotation R (tool to world), the
  LOCAL_WORLD_ALIGNED Jacobian J (6 x nv, (p_dot, omega) = J v) and dJ/dt;
- for the dynamic stage, M(q), C(q, v) (Christoffel), g(q), the energy regressor (kinetic
  plus potential, for a law that predicts the power) and the Slotine-Li regressor
  Y(q, v, v_ref, a_ref) at the kinematic stage's output, as Y_plus - Y_minus: Pinocchio's
  ``computeJointTorqueRegressor`` at (q, (v + v_ref)/2, a_ref) and, without gravity, at
  (q, (v - v_ref)/2, 0) (C is symmetric bilinear: C(x) x - C(y) y = C(x + y)(x - y)).

Derivatives along the motion follow by the chain rule through these symbols with the rates
p_dot = J_p v, R_dot = [J_w v]x R and dJ/dt, which Pinocchio gives too: theta_ddot_ref is the
same exact derivative on both engines, not a difference quotient.
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from ..constants import lifted_value
from ..exceptions import NoSymbolicForm
from ..model.robot import Robot
from ..rotation import skew
from .joints import configuration_rate, joint_slots
from .signals import QUANTITY_SIGNALS, Quantity, signal_shape

KINEMATIC_QUANTITIES = (Quantity.P, Quantity.R, Quantity.J, Quantity.J_DOT)
"""What the kinematic stage may ask of the arm, in this order."""
DYNAMIC_QUANTITIES = (
    Quantity.M,
    Quantity.C,
    Quantity.G,
    Quantity.Y_PLUS,
    Quantity.Y_MINUS,
    Quantity.E,
)
"""What the dynamic stage may ask of the arm, in this order."""


def _constant(x) -> np.ndarray | None:
    """x as numbers if it is a constant (a DM, an array, a constant SX, or a constant lifted
    to an input, :func:`pfollow.constants.lifted_value`), else None."""
    if isinstance(x, ca.SX):
        if x.is_constant():
            return np.asarray(ca.evalf(x), float).ravel()
        value = lifted_value(x)
        return None if value is None else value.ravel()
    return np.asarray(x, float).ravel()


class MeasuredArm:
    """``robot``'s quantities at the state (q, v) as symbols (see the module's text).

    Args:
        robot: the arm Pinocchio evaluates.
        q, v: the state's symbols; the arm answers only at this state (anything else raises
            :class:`~pfollow.exceptions.NoSymbolicForm`).
        v_ref, a_ref: the reference the regressor Y is measured at (the dynamic stage's
            inputs), or None for the kinematic stage.
    """

    def __init__(self, robot: Robot, q, v, v_ref=None, a_ref=None):
        model = robot.model
        self.robot = robot
        self.nq, self.nv = model.nq, model.nv
        self.parameters = np.asarray(robot.standard_parameters, float).copy()
        self.q, self.v, self.v_ref, self.a_ref = q, v, v_ref, a_ref
        nv = self.nv
        sizes = {"nv": nv, "parameters": len(self.parameters)}
        self.shapes: dict[str, tuple[int, ...]] = {
            name: signal_shape(QUANTITY_SIGNALS[name], sizes) for name in Quantity
        }
        """Each quantity's shape, as Pinocchio gives it."""
        self.symbols = {
            name: ca.SX.sym(QUANTITY_SIGNALS[name], *shape) for name, shape in self.shapes.items()
        }
        """Each quantity's symbol (a column for a vector), named by :data:`QUANTITY_SIGNALS`."""
        self.slots = joint_slots(model)

    def _refuse(self, what: str):
        raise NoSymbolicForm(
            f"the pinocchio engine measures {self.robot.name} at the state (q, v) only; "
            f"{what} is not that"
        )

    def _at_state(self, q, v=None) -> None:
        if not ca.is_equal(q, self.q, 1):
            self._refuse("a configuration other than q")
        if v is not None and not ca.is_equal(v, self.v, 1):
            self._refuse("a velocity other than v")

    def _model_parameters(self, pi) -> bool:
        """True if ``pi`` are the measured model's parameters (M, C, g apply)."""
        values = _constant(pi)
        return values is not None and np.array_equal(values, self.parameters)

    # ------------------------------------------------------------- kinematics
    def tool_pose(self, q) -> tuple[ca.SX, ca.SX]:
        """(R, p): the tool frame's rotation (tool to world) and position [m]."""
        self._at_state(q)
        return self.symbols[Quantity.R], self.symbols[Quantity.P]

    def tool_jacobian(self, q, v) -> tuple[ca.SX, ca.SX, ca.SX]:
        """(p, J, dJ/dt v) as :meth:`SymbolicArm.tool_jacobian`."""
        self._at_state(q, v)
        return self.symbols[Quantity.P], self.symbols[Quantity.J], self.symbols[Quantity.J_DOT] @ v

    def configuration_rate(self, q, v) -> ca.SX:
        """dq/dt for joint velocities v (:func:`.joints.configuration_rate`)."""
        return configuration_rate(self.slots, q, v)

    def time_derivative(self, expr, t, q, v, s, s_dot) -> ca.SX:
        """d expr / dt for expr of (t, q, s) and the measured p, R, J, along the motion:
        q_dot from v, the foot point's rate s_dot, p_dot = J_p v, R_dot = [J_w v]x R and
        Pinocchio's dJ/dt."""
        self._at_state(q, v)
        sym = self.symbols
        J = sym[Quantity.J]
        R_dot = skew(J[3:, :] @ v) @ sym[Quantity.R]
        x = ca.vertcat(t, q, s, sym[Quantity.P], ca.vec(sym[Quantity.R]), ca.vec(J))
        dx = ca.vertcat(
            1.0, self.configuration_rate(q, v), s_dot, J[:3, :] @ v, ca.vec(R_dot),
            ca.vec(sym[Quantity.J_DOT]),
        )  # fmt: skip
        return ca.jtimes(expr, x, dx)

    # --------------------------------------------------------------- dynamics
    def mass_matrix(self, q, pi) -> ca.SX:
        """M(q) of the model's parameters."""
        self._at_state(q)
        if not self._model_parameters(pi):
            self._refuse("M for parameters other than the model's")
        return self.symbols[Quantity.M]

    def coriolis_matrix(self, q, v, pi) -> ca.SX:
        """C(q, v) of the model's parameters."""
        self._at_state(q, v)
        if not self._model_parameters(pi):
            self._refuse("C for parameters other than the model's")
        return self.symbols[Quantity.C]

    def rnea(self, q, v, a, pi, gravity: bool = True) -> ca.SX:
        """M a + C(q, v) v [+ g] of the model's parameters, at the state's v or at rest."""
        M = self.mass_matrix(q, pi)
        tau = M @ a
        rest = _constant(v)
        if rest is None or np.any(rest):
            tau = tau + self.coriolis_matrix(q, v, pi) @ v
        return tau + self.symbols[Quantity.G] if gravity else tau

    def slotine_li_torque(self, q, v, v_ref, a_ref, pi) -> ca.SX:
        """M(q) a_ref + C(q, v) v_ref + g(q): from M, C, g for the model's parameters; for
        others (the estimates), Y pi with Pinocchio's regressor at (q, v, v_ref, a_ref),
        which must then be the dynamic stage's reference."""
        self._at_state(q, v)
        if self._model_parameters(pi):
            sym = self.symbols
            return sym[Quantity.M] @ a_ref + sym[Quantity.C] @ v_ref + sym[Quantity.G]
        if self.v_ref is None or not (
            ca.is_equal(v_ref, self.v_ref, 1) and ca.is_equal(a_ref, self.a_ref, 1)
        ):
            self._refuse("a regressor at other than the kinematic stage's reference")
        return (self.symbols[Quantity.Y_PLUS] - self.symbols[Quantity.Y_MINUS]) @ pi

    def energy(self, q, v, pi) -> ca.SX:
        """The kinetic plus potential energy [J] at the state, for any parameters ``pi``:
        Pinocchio's energy regressors (kinetic at (q, v), potential at q) times pi."""
        self._at_state(q, v)
        return ca.dot(self.symbols[Quantity.E], pi)

    def used(self, expressions, names) -> tuple[str, ...]:
        """Which of the quantities ``names`` the ``expressions`` depend on."""
        expr = ca.vertcat(*[ca.vec(ca.SX(e)) for e in expressions])
        return tuple(n for n in names if ca.depends_on(expr, ca.vec(self.symbols[n])))
