"""Every signal that crosses a function in a step, declared once.

A step of either engine passes values between functions: the loop's state to the
measurement and the stages, Pinocchio's quantities to the stages, the kinematic stage's
outputs (:data:`pfollow.interface.KINEMATIC_OUTPUTS`) to the dynamic stage, the torque to
the plant, the rates to the integrator, all of it to the recorded row. Each such value is a
line of :data:`SIGNALS`: its name, per-instant shape, unit, producer and default. From the
table come the pinocchio engine's buffers (:func:`signal_buffers`), the compiled engine's
state layout (:data:`COMPILED_STATE`) and the recorded rows
(:data:`pfollow.engines.rows.ROW_FIELDS`); engine code names a signal by its member of
:class:`Sig`, never by a string (tests/test_signals.py reads the engines' source for one).

A signal the engines do not name (a new kinematic output, an event) needs no member: it is a
line of its own table, which this one includes.
"""

from __future__ import annotations

from enum import StrEnum
from typing import NamedTuple

import numpy as np

from ..interface import KINEMATIC_OUTPUTS
from .events import JOINT_EVENTS

__all__ = [
    "COMPILED_STATE",
    "QUANTITY_SIGNALS",
    "SIGNALS",
    "Producer",
    "Quantity",
    "Sig",
    "Signal",
    "event_count",
    "event_start",
    "resolve",
    "signal_buffers",
    "signal_shape",
]


class _Name(StrEnum):
    """A name that is its string everywhere, in a message's ``{name!r}`` too."""

    def __repr__(self) -> str:
        return repr(self.value)


class Sig(_Name):
    """The name of each signal engine code names (its value is the name in :data:`SIGNALS`,
    the CasADi functions' argument names and the buffers' keys)."""

    T = "t"
    Q = "q"
    V = "v"
    X = "x"
    S_HINT = "s_hint"
    TIMING_STATE = "timing_state"
    S_DDOT_D = "s_ddot_d"
    TOOL_POSITION = "tool_position"
    TOOL_ROTATION = "tool_rotation"
    TOOL_JACOBIAN = "tool_jacobian"
    TOOL_JACOBIAN_DOT = "tool_jacobian_dot"
    MASS_MATRIX = "mass_matrix"
    CORIOLIS_MATRIX = "coriolis_matrix"
    GRAVITY_TORQUE = "gravity_torque"
    REGRESSOR_PLUS = "regressor_plus"
    REGRESSOR_MINUS = "regressor_minus"
    ENERGY_REGRESSOR = "energy_regressor"
    S = "s"
    S_DOT = "s_dot"
    XI = "xi"
    THETA_DOT_REF = "theta_dot_ref"
    THETA_DDOT_REF = "theta_ddot_ref"
    CONVERGED = "converged"
    KINEMATIC_HEALTHY = "kinematic_healthy"
    THETA_DDOT_REF_SLOPE = "theta_ddot_ref_slope"
    VELOCITY_PLUS = "velocity_plus"
    VELOCITY_MINUS = "velocity_minus"
    U = "u"
    X_RATE = "x_rate"
    COMMAND_FINITE = "command_finite"
    GOVERNOR_U0 = "governor_u0"
    GOVERNOR_SLOPE = "governor_slope"
    APPLIED_TORQUE = "applied_torque"
    ANY_EVENT = "any_event"
    TAU = "tau"
    ACCELERATION = "acceleration"
    Q_NEXT = "q_next"
    V_NEXT = "v_next"
    X_NEXT = "x_next"
    HEALTHY = "healthy"
    A_HAT = "a_hat"
    VALID = "valid"
    STEP = "i"
    LAST_STEP = "n"
    STATUS = "status"
    CONSTANTS = "constants"


class Quantity(_Name):
    """What a stage may ask of its arm at the state (q, v) (:class:`pfollow.interface.Arm`),
    by the name the engines measure and check it under."""

    P = "p"
    R = "R"
    J = "J"
    J_DOT = "J_dot"
    M = "M"
    C = "C"
    G = "g"
    Y_PLUS = "Y_plus"
    Y_MINUS = "Y_minus"
    E = "E"


QUANTITY_SIGNALS: dict[str, Sig] = {
    Quantity.P: Sig.TOOL_POSITION, Quantity.R: Sig.TOOL_ROTATION, Quantity.J: Sig.TOOL_JACOBIAN,
    Quantity.J_DOT: Sig.TOOL_JACOBIAN_DOT, Quantity.M: Sig.MASS_MATRIX,
    Quantity.C: Sig.CORIOLIS_MATRIX, Quantity.G: Sig.GRAVITY_TORQUE,
    Quantity.Y_PLUS: Sig.REGRESSOR_PLUS, Quantity.Y_MINUS: Sig.REGRESSOR_MINUS,
    Quantity.E: Sig.ENERGY_REGRESSOR,
}  # fmt: skip
"""The signal each measured quantity travels as (a function input of the pinocchio engine)."""


class Producer(StrEnum):
    """Which function of a step gives a signal."""

    LOOP = "loop"
    """the loop itself: the state it steps, the time, the foot point's hint"""
    MEASUREMENT = "measurement"
    """Pinocchio at (q, v) (the pinocchio engine; the compiled engine traces them inline)"""
    KINEMATIC = "kinematic"
    DYNAMIC = "dynamic"
    GOVERNOR = "governor"
    """a governed timing law's choice of s_d''"""
    PLANT = "plant"
    """the plant's applied torque and events, a drive's delivered torque"""
    INTEGRATOR = "integrator"
    RECORDING = "recording"
    """the recorded row's own fields"""


class Signal(NamedTuple):
    """One line of :data:`SIGNALS`."""

    name: str
    shape: tuple
    """Per instant: () for a scalar, else sizes; "nq", "nv" for the arm's configuration and
    joints, "k" for the controller's state (the estimates, the law's and a governed timing
    law's states), "estimates", "task" for the task's dimension, "parameters" for the
    dynamic model's standard inertial parameters (10 a body)."""
    unit: str
    producer: Producer
    doc: str
    default: float | None = None
    """The value (each entry) where its producer does not give it, or None: always given."""


_P = Producer


def event_count(flags: str) -> str:
    """The compiled state's entry of the joint event ``flags``'s flagged step counts."""
    return f"{flags}_count"


def event_start(flags: str) -> str:
    """The compiled state's entry of the joint event ``flags``'s first flagged times."""
    return f"{flags}_start"


SIGNALS: tuple[Signal, ...] = (
    Signal(Sig.T, (), "s", _P.LOOP, "time"),
    Signal(Sig.Q, ("nq",), "rad, m", _P.LOOP, "joint positions (as measured, with a drive)"),
    Signal(Sig.V, ("nv",), "rad/s, m/s", _P.LOOP, "joint velocities (as measured, with a drive)"),
    Signal(Sig.X, ("k",), "-", _P.LOOP,
           "the controller's state: the estimates, the law's states, (s_d, s_d') if governed"),
    Signal(Sig.S_HINT, (), "m", _P.LOOP, "where the projection starts: the last foot point"),
    Signal(Sig.TIMING_STATE, (2,), "m, m/s", _P.LOOP, "a governed law's (s_d, s_d') from x"),
    Signal(Sig.TOOL_POSITION, (3,), "m", _P.MEASUREMENT, "p(q), the tool frame's origin"),
    Signal(Sig.TOOL_ROTATION, (3, 3), "-", _P.MEASUREMENT, "R(q), the tool frame's rotation"),
    Signal(Sig.TOOL_JACOBIAN, (6, "nv"), "m, -", _P.MEASUREMENT,
           "J(q), world-aligned (linear rows, then angular)"),
    Signal(Sig.TOOL_JACOBIAN_DOT, (6, "nv"), "m/s, 1/s", _P.MEASUREMENT, "dJ/dt along v"),
    Signal(Sig.MASS_MATRIX, ("nv", "nv"), "kg m^2, kg", _P.MEASUREMENT, "M(q)"),
    Signal(Sig.CORIOLIS_MATRIX, ("nv", "nv"), "kg m^2/s", _P.MEASUREMENT,
           "C(q, v), Mdot - 2C skew"),
    Signal(Sig.GRAVITY_TORQUE, ("nv",), "N m, N", _P.MEASUREMENT, "g(q)"),
    Signal(Sig.REGRESSOR_PLUS, ("nv", "parameters"), "-", _P.MEASUREMENT,
           "Y(q, (v + v_ref)/2, a_ref), with gravity"),
    Signal(Sig.REGRESSOR_MINUS, ("nv", "parameters"), "-", _P.MEASUREMENT,
           "Y(q, (v - v_ref)/2, 0), without gravity: Y_+ - Y_- is the Slotine-Li regressor"),
    Signal(Sig.ENERGY_REGRESSOR, ("parameters",), "-", _P.MEASUREMENT,
           "the total energy's regressor: E = e(q, v) pi"),
    Signal(Sig.S_DDOT_D, (), "m/s^2", _P.GOVERNOR, "a governed law's s_d''", 0.0),
    *(Signal(o.name, o.shape, o.unit, _P.KINEMATIC, o.doc, o.default) for o in KINEMATIC_OUTPUTS),
    Signal(Sig.CONVERGED, (), "-", _P.KINEMATIC, "1 if the traced projection converged"),
    Signal(Sig.KINEMATIC_HEALTHY, (), "-", _P.KINEMATIC,
           "1 if it converged and no margin is below the tolerance"),
    Signal(Sig.THETA_DDOT_REF_SLOPE, ("nv",), "rad/m, 1", _P.KINEMATIC,
           "d theta_ddot_ref / d s_d'' (a governed law)", 0.0),
    Signal(Sig.VELOCITY_PLUS, ("nv",), "rad/s, m/s", _P.KINEMATIC,
           "(v + theta_dot_ref)/2, where the regressor is measured"),
    Signal(Sig.VELOCITY_MINUS, ("nv",), "rad/s, m/s", _P.KINEMATIC, "(v - theta_dot_ref)/2"),
    Signal(Sig.U, ("nv",), "N m, N", _P.DYNAMIC, "the control torque"),
    Signal(Sig.X_RATE, ("k",), "-/s", _P.DYNAMIC, "dx/dt"),
    Signal(Sig.COMMAND_FINITE, (), "-", _P.DYNAMIC, "1 if u and dx/dt are finite"),
    Signal(Sig.GOVERNOR_U0, ("nv",), "N m, N", _P.DYNAMIC, "u at s_d'' = 0 (a governed law)"),
    Signal(Sig.GOVERNOR_SLOPE, ("nv",), "N m s^2/m", _P.DYNAMIC, "du / d s_d''"),
    Signal(Sig.APPLIED_TORQUE, ("nv",), "N m, N", _P.PLANT,
           "on the rigid bodies: limited, minus friction and disturbance"),
    *(Signal(e.flags, ("nv",), "-", _P.PLANT, e.label) for e in JOINT_EVENTS),
    Signal(Sig.ANY_EVENT, (), "-", _P.PLANT, "how many joint events are flagged"),
    Signal(Sig.TAU, ("nv",), "N m, N", _P.PLANT, "what a drive delivers (plant.actuator)"),
    Signal(Sig.ACCELERATION, ("nv",), "rad/s^2, m/s^2", _P.INTEGRATOR, "aba(q, v, applied)"),
    Signal(Sig.Q_NEXT, ("nq",), "rad, m", _P.INTEGRATOR, "q after the step"),
    Signal(Sig.V_NEXT, ("nv",), "rad/s, m/s", _P.INTEGRATOR, "v after the step"),
    Signal(Sig.X_NEXT, ("k",), "-", _P.INTEGRATOR, "x after the step"),
    Signal(Sig.HEALTHY, (), "-", _P.INTEGRATOR, "1 unless the new state diverged"),
    Signal(Sig.A_HAT, ("estimates",), "parameter units", _P.RECORDING, "the estimates: x's first"),
    Signal(Sig.VALID, (), "-", _P.RECORDING, "1 for a sample the run recorded"),
    Signal(Sig.STEP, (), "-", _P.LOOP, "the step index (the compiled state)"),
    Signal(Sig.LAST_STEP, (), "-", _P.LOOP, "the last step's index (the compiled state)"),
    Signal(Sig.STATUS, (), "-", _P.LOOP,
           "the compiled state's health (pfollow.engines.compiled.StepHealth), 0 if healthy"),
    *(signal for e in JOINT_EVENTS for signal in (
        Signal(event_count(e.flags), ("nv",), "-", _P.LOOP,
               f"per joint, the steps {e.label} (the compiled state)"),
        Signal(event_start(e.flags), ("nv",), "s", _P.LOOP,
               f"per joint, when first {e.label}, -1 if never (the compiled state)"),
    )),
)  # fmt: skip
"""Every signal of a step. A function's other arguments are its lifted constants
(:mod:`pfollow.constants`, named ``<function>_constants`` or ``constants``), sized by the
trace."""


BY_NAME: dict[str, Signal] = {s.name: s for s in SIGNALS}

COMPILED_STATE: tuple[str, ...] = (
    Sig.Q, Sig.V, Sig.X, Sig.S_HINT, Sig.STEP, Sig.LAST_STEP, Sig.STATUS,
    *(name for e in JOINT_EVENTS for name in (event_count(e.flags), event_start(e.flags))),
)  # fmt: skip
"""The compiled engine's state vector, in order (each entry's shape is its line of
:data:`SIGNALS`): the signals it carries from one step to the next, then per joint event its
flagged step counts and first flagged times (-1 if never)."""


def resolve(shape: tuple, sizes: dict[str, int]) -> tuple[int, ...]:
    """A per-instant shape (:attr:`Signal.shape`) in numbers, for ``sizes`` ({"nq": ..,
    "nv": .., ...}, its symbols)."""
    return tuple(sizes[d] if isinstance(d, str) else d for d in shape)


def signal_shape(name: str, sizes: dict[str, int]) -> tuple[int, ...]:
    """The shape in numbers of the signal ``name`` for ``sizes`` (:func:`resolve`)."""
    if name not in BY_NAME:
        raise KeyError(f"{name!r} is not a signal of pfollow.engines.signals.SIGNALS")
    return resolve(BY_NAME[name].shape, sizes)


def signal_buffers(sizes: dict[str, int]) -> dict[str, np.ndarray]:
    """A buffer for every signal whose sizes are known in ``sizes``, each filled with its
    default (zeros without one), laid out as CasADi reads it: a matrix (r, c) as an array of
    shape (c, r), whose ``.T`` is the matrix (:class:`~pfollow.engines.rows.BufferedFunction`
    binds the functions' arguments to them by name)."""
    buffers = {}
    for signal in SIGNALS:
        if any(isinstance(d, str) and d not in sizes for d in signal.shape):
            continue
        shape = resolve(signal.shape, sizes)
        buffers[signal.name] = np.full(tuple(reversed(shape)) or (1,), signal.default or 0.0)
    return buffers
