"""The stages' functions on Pinocchio's numbers: each controller evaluation measures the
controller's model with Pinocchio (p, R, J, dJ/dt; then M, C, g or the Slotine-Li regressor at
the reference) and evaluates the stages' expressions on those numbers, through shared numpy
buffers (:class:`~pfollow.engines.rows.BufferedFunction`), so no value is converted between
the stages. The kinematic stage (:class:`KinematicFunction`, with a fixed-count Newton
projection and :func:`pfollow.path.curves.project` when it has not converged), the dynamic
stage (:class:`DynamicFunction`), both (:class:`ControllerFunctions`), and any expression of
an arm (:func:`evaluate_measured`). The pinocchio engine's loop (:mod:`.pinocchio`) and the
stages' own numeric methods use them.
"""

from __future__ import annotations

from collections.abc import Callable

import casadi as ca
import numpy as np
import pinocchio as pin

from ..constants import LiftedConstants, lift_constants
from ..exceptions import (
    NonFiniteState,
    SingularConfiguration,
)
from ..interface import KINEMATIC_OUTPUTS as OUTPUTS
from ..interface import KinematicReference, Output, margin_order, margins_below
from ..model.robot import polarised
from .cascade import all_finite, kinematic_outputs, reference_symbols
from .codegen import build
from .measured import DYNAMIC_QUANTITIES, KINEMATIC_QUANTITIES, MeasuredArm
from .rows import BufferedFunction
from .signals import QUANTITY_SIGNALS, Quantity, Sig, signal_buffers

LOCAL_WORLD_ALIGNED = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def named_function(
    name: str, inputs: dict, outputs: dict, lifted: LiftedConstants | None = None
) -> ca.Function:
    """The function ``name`` of ``inputs`` and ``outputs`` by name; with ``lifted`` (the
    configuration's numbers traced as symbols, :mod:`pfollow.constants`), one more input
    ``<name>_constants``."""
    if lifted is not None:
        inputs = {**inputs, f"{name}_constants": lifted.symbols}
    return ca.Function(
        name,
        list(inputs.values()),
        [ca.densify(ca.SX(x)) for x in outputs.values()],
        list(inputs),
        list(outputs),
        {"cse": True},
    )


def buffered(
    function: ca.Function,
    buffers: dict,
    use_compiler: bool | None,
    lifted: LiftedConstants | None = None,
) -> BufferedFunction:
    """``function`` on ``buffers``, generated as C and compiled where ``use_compiler``
    allows (:func:`pfollow.engines.codegen.build`), else on CasADi's virtual machine; the
    values of ``lifted`` written into its constants input."""
    built = build(function, use_compiler)
    call = BufferedFunction(built.function, buffers, built)
    if lifted is not None:
        buffers[f"{function.name()}_constants"][:] = lifted.values
    return call


def _put(buffers: dict, name: str, value) -> None:
    """Write ``value`` into the buffer ``name`` in place (a bound buffer must stay the same
    array), creating it if no function has."""
    if name in buffers:
        buffers[name][:] = value
    else:
        buffers[name] = np.array(value, dtype=float)


def _put_polarised(buffers: dict, v, v_ref) -> None:
    """(v +- v_ref)/2 (:func:`pfollow.model.robot.polarised`) into the buffers that Pinocchio's
    regressor reads."""
    plus, minus = polarised(np.asarray(v, float), np.asarray(v_ref, float))
    _put(buffers, Sig.VELOCITY_PLUS, plus)
    _put(buffers, Sig.VELOCITY_MINUS, minus)


class _Measurement:
    """Pinocchio's numbers for the quantities a :class:`MeasuredArm` was asked for, written
    into the shared buffers."""

    def __init__(self, arm: MeasuredArm, used: tuple[str, ...], buffers: dict):
        robot = arm.robot
        self.model, self.data, self.frame = robot.model, robot.model.createData(), robot.frame_id
        self.views = {}
        for name in used:
            arr = buffers.setdefault(
                QUANTITY_SIGNALS[name], np.zeros(tuple(reversed(arm.shapes[name])))
            )
            self.views[name] = arr.T if arr.ndim == 2 else arr  # the quantity itself
        if Quantity.Y_MINUS in used:
            self.model_no_gravity = robot.model_no_gravity
            self.data_no_gravity = robot.model_no_gravity.createData()
            self.zero = np.zeros(robot.nv)
        self.buffers = buffers
        self.coriolis = None

    def take_coriolis(self, other: _Measurement) -> None:
        """Compute C(q, v) for ``other`` (the dynamic stage, on the same model) in this
        kinematic pass: ``computeCoriolisMatrix`` leaves the joint placements, Jacobians and
        their time variation in the data as ``computeJointJacobiansTimeVariation`` does, so
        one pass serves both stages (the engine-agreement tests would see a difference)."""
        if Quantity.C in other.views and self.views:
            self.coriolis = other.views.pop(Quantity.C)

    def kinematics(self, q: np.ndarray, v: np.ndarray) -> None:
        """p, R, J, dJ/dt at (q, v), those asked for (and C, see :meth:`take_coriolis`)."""
        views = self.views
        if not views:
            return
        model, data, fid = self.model, self.data, self.frame
        if self.coriolis is not None:
            self.coriolis[:] = pin.computeCoriolisMatrix(model, data, q, v)
        else:
            pin.computeJointJacobiansTimeVariation(model, data, q, v)
        if Quantity.P in views or Quantity.R in views:
            placement = pin.updateFramePlacement(model, data, fid)
            if Quantity.P in views:
                views[Quantity.P][:] = placement.translation
            if Quantity.R in views:
                views[Quantity.R][:] = placement.rotation
        if Quantity.J in views:
            views[Quantity.J][:] = pin.getFrameJacobian(model, data, fid, LOCAL_WORLD_ALIGNED)
        if Quantity.J_DOT in views:
            views[Quantity.J_DOT][:] = pin.getFrameJacobianTimeVariation(
                model, data, fid, LOCAL_WORLD_ALIGNED
            )

    def dynamics(self, q: np.ndarray, v: np.ndarray) -> None:
        """M, C, g at (q, v) and the regressor's two parts at the reference, those asked
        for (the kinematic function leaves (v +- v_ref)/2 and a_ref in the buffers)."""
        model, data, views, B = self.model, self.data, self.views, self.buffers
        if Quantity.M in views:
            views[Quantity.M][:] = pin.crba(model, data, q)
        if Quantity.C in views:
            views[Quantity.C][:] = pin.computeCoriolisMatrix(model, data, q, v)
        if Quantity.G in views:
            views[Quantity.G][:] = pin.computeGeneralizedGravity(model, data, q)
        if Quantity.Y_PLUS in views:
            views[Quantity.Y_PLUS][:] = pin.computeJointTorqueRegressor(
                model, data, q, B[Sig.VELOCITY_PLUS], B[Sig.THETA_DDOT_REF]
            )
        if Quantity.Y_MINUS in views:
            views[Quantity.Y_MINUS][:] = pin.computeJointTorqueRegressor(
                self.model_no_gravity, self.data_no_gravity, q, B[Sig.VELOCITY_MINUS], self.zero
            )
        if Quantity.E in views:
            views[Quantity.E][:] = pin.computeKineticEnergyRegressor(
                model, data, q, v
            ) + pin.computePotentialEnergyRegressor(model, data, q)


class KinematicFunction:
    """The kinematic stage ``stage`` on Pinocchio's numbers: :meth:`evaluate` leaves
    its outputs (:data:`pfollow.engines.cascade.OUTPUT_NAMES`) in ``buffers``
    (``regressor_velocities``: also (v +- v_ref)/2, for a dynamic stage that asks for the
    regressor)."""

    def __init__(
        self,
        stage,
        buffers: dict,
        regressor_velocities: bool = False,
        use_compiler: bool | None = False,
    ):
        self.stage = stage
        robot = stage.robot
        t, s_hint = ca.SX.sym(Sig.T), ca.SX.sym(Sig.S_HINT)
        q, v = ca.SX.sym(Sig.Q, robot.nq), ca.SX.sym(Sig.V, robot.nv)
        arm = MeasuredArm(robot, q, v)
        timing = stage.timing
        with lift_constants() as lifted:
            outs, _ = kinematic_outputs(stage, arm, t, q, v, s_hint)
        governed = {}
        if timing.state_names:  # (s_d, s_d') and s_d'' as inputs; d theta_ddot_ref / d s_d''
            sdd = timing.acceleration_symbol
            governed = {Sig.TIMING_STATE: timing.state_symbols, Sig.S_DDOT_D: sdd}
            outs[Sig.THETA_DDOT_REF_SLOPE] = ca.jacobian(outs[Sig.THETA_DDOT_REF], sdd)
        if regressor_velocities:
            outs[Sig.VELOCITY_PLUS], outs[Sig.VELOCITY_MINUS] = polarised(
                v, outs[Sig.THETA_DOT_REF]
            )
        tol = stage.singular_tolerance
        outs[Sig.KINEMATIC_HEALTHY] = ca.logic_and(
            outs[Sig.CONVERGED], ca.logic_not(margins_below(outs, tol))
        )
        used = arm.used(outs.values(), KINEMATIC_QUANTITIES)
        inputs = {Sig.T: t, Sig.Q: q, Sig.V: v, Sig.S_HINT: s_hint, **governed}
        inputs.update({QUANTITY_SIGNALS[n]: arm.symbols[n] for n in used})
        self.buffers = buffers
        fn = named_function("pfollow_kinematic", inputs, outs, lifted)
        self._function = buffered(fn, buffers, use_compiler, lifted)
        self._measure = _Measurement(arm, used, buffers)

    @property
    def build(self):
        """How the stage's function came to run (:class:`pfollow.engines.codegen.Build`)."""
        return self._function.build

    def share_pass(self, dynamic: DynamicFunction) -> None:
        """Let this stage's Pinocchio pass compute the dynamic stage's C(q, v) too (the two
        stages on one model)."""
        self._measure.take_coriolis(dynamic.measurement)

    def evaluate(self, t: float, q: np.ndarray, v: np.ndarray, s_hint: float) -> None:
        """The stage at time t [s] and state (q, v), the foot point found from ``s_hint``.
        Raises :class:`ProjectionError` or :class:`SingularConfiguration`."""
        B, stage = self.buffers, self.stage
        B[Sig.T][0] = t
        B[Sig.Q][:] = q
        B[Sig.V][:] = v
        B[Sig.S_HINT][0] = s_hint
        self._measure.kinematics(q, v)
        self._function()
        if B[Sig.KINEMATIC_HEALTHY][0]:
            return
        if not B[Sig.CONVERGED][0]:  # Newton from the hint failed: search, then once more
            B[Sig.S_HINT][0] = stage.search_foot_point(B[Quantity.P], s_hint)
            self._function()
        for margin in margin_order(stage.margin_order):
            value = float(B[f"margin_{margin}"][0])
            if not value >= stage.singular_tolerance:
                raise SingularConfiguration(t, stage.singularity_message(margin, value, B[Sig.XI]))

    def reference(self, t: float, q, v, s_hint: float) -> KinematicReference:
        """:meth:`evaluate`, as a record."""
        self.evaluate(t, np.asarray(q, float), np.asarray(v, float), float(s_hint))
        return self.record(t)

    def record(self, t: float) -> KinematicReference:
        """The last evaluation (at time t [s]) as a record of copies."""
        return KinematicReference(**{o.name: _read(self.buffers[o.name], o) for o in OUTPUTS})


def _read(buffer: np.ndarray, output: Output):
    """An output's value from its buffer: a float for a scalar, a copy of the array for a
    vector, the matrix itself (the buffer holds its transpose: CasADi is column-major)."""
    if output.shape == ():
        return float(buffer[0])
    return (buffer.T if len(output.shape) == 2 else buffer).copy()


def _write(buffers: dict, output: Output, value) -> None:
    """An output's value into its buffer (:func:`_read`'s inverse)."""
    buffer = buffers[output.name]
    if len(output.shape) == 2:
        buffer.T[:] = value
    else:
        buffer[:] = value


class DynamicFunction:
    """The dynamic stage ``dynamic`` on Pinocchio's numbers, reading the kinematic stage's
    output from ``buffers``: :meth:`evaluate` leaves ``u``, ``x_rate`` (the rate of the
    controller's state x: the estimates a_hat, the law's internal states, a governed timing
    law's) and, with a
    ``plant``, its ``applied_torque`` and event flags there."""

    def __init__(
        self,
        dynamic,
        task_dimension: int,
        buffers: dict,
        plant=None,
        use_compiler: bool | None = False,
        timing_states: int = 0,
    ):
        robot = dynamic.model
        nv, n_law = robot.nv, dynamic.n_states
        k = n_law + timing_states
        t = ca.SX.sym(Sig.T)
        q, v, x = ca.SX.sym(Sig.Q, robot.nq), ca.SX.sym(Sig.V, nv), ca.SX.sym(Sig.X, k)
        ref, ref_symbols = reference_symbols(nv, task_dimension)
        if timing_states:  # a governed law's (s_d, s_d') follow the law's states
            ref_symbols[Sig.S_DDOT_D] = ca.SX.sym(Sig.S_DDOT_D)
        arm = MeasuredArm(robot, q, v, ref.theta_dot_ref, ref.theta_ddot_ref)
        with lift_constants() as lifted:
            u, rate = dynamic.symbolic(arm, q, v, ref, x[:n_law])
            if timing_states:
                rate = ca.vertcat(rate, x[n_law + 1], ref_symbols[Sig.S_DDOT_D])
            outputs = {
                Sig.U: u,
                Sig.X_RATE: ca.reshape(rate, k, 1),
                Sig.COMMAND_FINITE: all_finite(ca.vertcat(u, rate)),
            }
            if plant is not None:
                outputs[Sig.APPLIED_TORQUE] = plant.symbolic_applied_torque(t, q, v, u)
                flags = plant.symbolic_event_flags(q, u)
                outputs.update(flags)
                outputs[Sig.ANY_EVENT] = ca.sum1(ca.vertcat(*flags.values()))
        used = arm.used([u, rate], DYNAMIC_QUANTITIES)
        inputs = {Sig.T: t, Sig.Q: q, Sig.V: v, Sig.X: x, **ref_symbols}
        inputs.update({QUANTITY_SIGNALS[n]: arm.symbols[n] for n in used})
        self.uses_regressor = Quantity.Y_PLUS in used or Quantity.Y_MINUS in used
        """Whether the kinematic function must leave (v +- v_ref)/2 for the regressor."""
        self.buffers = buffers
        fn = named_function("pfollow_dynamic", inputs, outputs, lifted)
        self._function = buffered(fn, buffers, use_compiler, lifted)
        self._measure = _Measurement(arm, used, buffers)

    @property
    def build(self):
        """How the stage's function came to run (:class:`pfollow.engines.codegen.Build`)."""
        return self._function.build

    @property
    def measurement(self) -> _Measurement:
        """The Pinocchio quantities this stage reads."""
        return self._measure

    def torque(self, q, v, ref: KinematicReference, x) -> tuple[np.ndarray, np.ndarray]:
        """(u, d x/dt) at (q, v), the law's state x (the estimates a_hat, then its internal
        states) and the kinematic stage's output ``ref``."""
        B = self.buffers
        q, v = np.asarray(q, float), np.asarray(v, float)
        B[Sig.Q][:], B[Sig.V][:] = q, v
        for output in OUTPUTS:
            _write(B, output, getattr(ref, output.name))
        if self.uses_regressor:
            _put_polarised(B, v, ref.theta_dot_ref)
        self.evaluate(0.0, q, v, x)
        return B[Sig.U].copy(), B[Sig.X_RATE].copy()

    def evaluate(self, t: float, q: np.ndarray, v: np.ndarray, x) -> None:
        """The stage at (t, q, v, x) after the kinematic stage's evaluation at (t, q, v).
        Raises :class:`NonFiniteState` if the torque or the state's rate is not finite."""
        B = self.buffers
        B[Sig.X][:] = x
        self._measure.dynamics(q, v)
        self._function()
        if not B[Sig.COMMAND_FINITE][0]:
            raise NonFiniteState(
                t, "the control torque or the controller state's rate is not finite"
            )


def step_sizes(controller) -> dict[str, int]:
    """The sizes of ``controller``'s signals (the symbols of
    :attr:`~pfollow.engines.signals.Signal.shape`)."""
    robot = controller.kinematic.robot
    return {
        "nq": robot.nq, "nv": robot.nv, "k": controller.state_size,
        "task": controller.kinematic.task_dimension,
        "estimates": len(controller.estimate_names),
        "parameters": len(controller.dynamic.model.standard_parameters),
    }  # fmt: skip


class ControllerFunctions:
    """Both stages of ``controller`` on Pinocchio's numbers, sharing their buffers."""

    def __init__(self, controller, plant=None, use_compiler: bool | None = False):
        task = controller.kinematic.task_dimension
        self.buffers: dict[str, np.ndarray] = signal_buffers(step_sizes(controller))
        """Every signal of the step (:data:`~pfollow.engines.signals.SIGNALS`), by name."""
        timing = controller.kinematic.timing
        self.dynamic = DynamicFunction(
            controller.dynamic, task, self.buffers, plant, use_compiler, len(timing.state_names)
        )
        self.kinematic = KinematicFunction(
            controller.kinematic, self.buffers, self.dynamic.uses_regressor, use_compiler
        )
        if controller.kinematic.robot is controller.dynamic.model:
            self.kinematic.share_pass(self.dynamic)
        self._law_states = controller.dynamic.n_states
        self.governor: BufferedFunction | None = None
        """A governed timing law's s_d'' as a function of the torque's two parts
        (:meth:`evaluate`), None for a law of time alone."""
        if timing.state_names:
            nv = controller.dynamic.model.nv
            u0, b = ca.SX.sym(Sig.GOVERNOR_U0, nv), ca.SX.sym(Sig.GOVERNOR_SLOPE, nv)
            z = timing.state_symbols
            with lift_constants() as lifted:
                sdd = timing.symbolic_acceleration(u0, b, z[0], z[1])
            inputs = {Sig.GOVERNOR_U0: u0, Sig.GOVERNOR_SLOPE: b, Sig.TIMING_STATE: z}
            fn = named_function("pfollow_governor", inputs, {Sig.S_DDOT_D: sdd}, lifted)
            self.governor = buffered(fn, self.buffers, use_compiler, lifted)

    @property
    def builds(self) -> list:
        """How each function came to run (:class:`pfollow.engines.codegen.Build`)."""
        governor = [] if self.governor is None else [self.governor.build]
        return [self.kinematic.build, self.dynamic.build, *governor]

    def evaluate(self, t: float, q: np.ndarray, v: np.ndarray, x, s_hint: float) -> None:
        """Both stages at (t, q, v) and the controller's state x, the foot point found from
        ``s_hint``."""
        if self.governor is None:
            self.kinematic.evaluate(t, q, v, s_hint)
            self.dynamic.evaluate(t, q, v, x)
            return
        self._evaluate_governed(self.governor, t, q, v, x, s_hint)

    def _evaluate_governed(self, governor: BufferedFunction, t, q, v, x, s_hint) -> None:
        """The stages with a governed timing law (:mod:`pfollow.planning.governor`): the
        kinematic stage at s_d'' = 0 and its slope d theta_ddot_ref / d s_d''; the dynamic
        stage at s_d'' = 0 and 1, whose torques give u = u0 + b s_d'' (exact: the law is
        affine in theta_ddot_ref); the governor's s_d''; the dynamic stage once more there,
        which leaves u, the state's rate and the plant's torque as for any law."""
        B = self.buffers
        B[Sig.TIMING_STATE][:] = x[self._law_states :]
        B[Sig.S_DDOT_D][0] = 0.0
        self.kinematic.evaluate(t, q, v, s_hint)
        a_ref, slope = B[Sig.THETA_DDOT_REF].copy(), B[Sig.THETA_DDOT_REF_SLOPE]
        self.dynamic.evaluate(t, q, v, x)
        B[Sig.GOVERNOR_U0][:] = B[Sig.U]
        B[Sig.THETA_DDOT_REF][:] = a_ref + slope
        self.dynamic.evaluate(t, q, v, x)
        B[Sig.GOVERNOR_SLOPE][:] = B[Sig.U] - B[Sig.GOVERNOR_U0]
        governor()  # writes s_d'' into the buffer the stages read
        B[Sig.THETA_DDOT_REF][:] = a_ref + slope * B[Sig.S_DDOT_D][0]
        self.dynamic.evaluate(t, q, v, x)


def evaluate_measured(robot, expressions: Callable, q, v, v_ref, a_ref, a_hat) -> list:
    """``expressions(arm, q, v, v_ref, a_ref, a_hat)`` (CasADi expressions on the
    :class:`MeasuredArm` of ``robot``) at these numbers, as arrays."""
    nq, nv, k = robot.nq, robot.nv, len(a_hat)
    shapes = {Sig.Q: nq, Sig.V: nv, Sig.THETA_DOT_REF: nv, Sig.THETA_DDOT_REF: nv, Sig.A_HAT: k}
    sym = {name: ca.SX.sym(name, n) for name, n in shapes.items()}  # in the argument order
    arm = MeasuredArm(
        robot, sym[Sig.Q], sym[Sig.V], sym[Sig.THETA_DOT_REF], sym[Sig.THETA_DDOT_REF]
    )
    outs = expressions(arm, *sym.values())
    used = arm.used(outs, DYNAMIC_QUANTITIES)
    inputs = {**sym, **{QUANTITY_SIGNALS[n]: arm.symbols[n] for n in used}}
    fn = named_function("pfollow_measured", inputs, {f"out{i}": x for i, x in enumerate(outs)})
    B: dict[str, np.ndarray] = {}
    call = BufferedFunction(fn, B)
    q, v = np.asarray(q, float), np.asarray(v, float)
    B[Sig.Q][:], B[Sig.V][:], B[Sig.A_HAT][:] = q, v, a_hat
    B[Sig.THETA_DOT_REF][:], B[Sig.THETA_DDOT_REF][:] = v_ref, a_ref
    _put_polarised(B, v, v_ref)
    _Measurement(arm, used, B).dynamics(q, v)
    call()
    return [B[f"out{i}"].T.copy() for i in range(len(outs))]
