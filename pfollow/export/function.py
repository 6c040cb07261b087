"""The configured controller as one CasADi function for export: one control sample.

The function is the cascade the compiled engine runs (:func:`~pfollow.engines.cascade.
controller_function`) with what a control loop needs around it: the estimates integrated
over the control period, the next foot-point guess, and a status word. Its inputs are
(t, q, v, x, s_hint, constants, period); the configuration's numbers (gains, limits, the
model's inertial parameters) are the input ``constants`` (:mod:`pfollow.constants`), so a
user can change them at run time without regenerating the code.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..constants import constant, lift_constants
from ..engines.arm import CheckedArms
from ..engines.cascade import all_finite, controller_function
from ..exceptions import InvalidParameter, ProjectionError
from ..interface import margins_below

STATUS_BITS = {
    1: ("PROJECTION_NOT_CONVERGED", "the projection onto the path did not converge"),
    2: ("ILL_CONDITIONED", "P J is ill-conditioned (J singular, or a centre of curvature)"),
    4: ("NONFINITE_INPUT", "an input (t, q, v, the state, constants, period) is not finite"),
    8: ("TORQUE_LIMIT", "a torque is beyond the configured limit (|u_j| > limit_j)"),
    16: ("NONFINITE_OUTPUT", "the torque or the state's rate is not finite"),
}
"""The status word of one sample: bit -> (the C name's suffix, its meaning). A sample with
bit 1, 2, 4 or 16 set leaves the state as it was. The next foot-point guess is
s + s_dot period after a healthy sample; the last Newton iterate s after one whose projection
did not converge, whose P J is ill-conditioned, or whose predicted move s_dot period is
longer than the path's projection window (an absurd joint speed); the old guess after a
non-finite input, foot point or output (so one absurd sample cannot throw the guess away)."""

HOLDING = 1 | 2 | 4 | 16
"""The bits that keep the controller's state (the estimates, the internal states) unchanged."""

INPUTS = ("t", "q", "v", "x", "s_hint", "constants", "period")
OUTPUTS = (
    "u", "x_next", "x_rate", "s_hint_next", "s", "s_dot", "xi", "xi_d",
    "task_error", "status",
)  # fmt: skip


@dataclass(frozen=True)
class ControllerExport:
    """The exported controller: its function and the configuration's defaults."""

    function: ca.Function
    """(:data:`INPUTS`) -> (:data:`OUTPUTS`), one control sample."""
    constant_names: tuple[str, ...]
    """The name of each entry of the ``constants`` input (``Kd[1,1]``, ``parameters[23]``)."""
    constants: np.ndarray
    """Their values in the configuration."""
    initial_state: np.ndarray
    """The controller's initial state x: the estimates, then its internal states (a law's
    filters, a governed timing law's s_d and s_d')."""
    state_names: tuple[str, ...]
    """Their names (the estimates', then the controller's ``state_names``)."""
    s_hint: float
    """The first foot-point guess [m]: the projection of the configuration's initial tool
    position."""
    period: float
    """The control period [s]: the configuration's ``simulation.dt``."""
    q0: np.ndarray
    """The configuration's initial joint positions (for the benchmark and the docs)."""
    nq: int
    nv: int
    task_dimension: int
    torque_limits: np.ndarray | None
    description: str
    internal_states: int = 0
    """How many of the state's entries (after the estimates) are the controller's internal
    states (a law's filters, a governed timing law's s_d and s_d')."""


UNHEALTHY_TORQUES = ("auto", "clip", "zero", "raw")
"""What the export outputs as u under bits 1 and 2 (no trustworthy reference): ``clip``, the
law's torque clipped to ``plant.torque_limits``; ``zero``; ``raw``, the law's torque as it is;
``auto``: ``clip`` where limits are configured, else ``zero``."""


def controller_export(
    experiment, name: str = "pfollow_eval", unhealthy_torque: str = "auto"
) -> ControllerExport:
    """The controller of ``experiment`` (a :class:`~pfollow.io.experiment.Experiment`) as
    one function ``name``; ``unhealthy_torque`` (:data:`UNHEALTHY_TORQUES`) is its u under
    bits 1 and 2. Raises :class:`~pfollow.exceptions.NoSymbolicForm` for a stage without a
    symbolic form and :class:`~pfollow.exceptions.ModelError` when the symbolic model of an
    arm disagrees with Pinocchio."""
    if unhealthy_torque not in UNHEALTHY_TORQUES:
        raise InvalidParameter(
            f"--unhealthy-torque: {unhealthy_torque!r} is not one of {list(UNHEALTHY_TORQUES)}"
        )

    sim = experiment.simulator
    ctl, plant = sim.controller, sim.plant
    arm_of = CheckedArms((ctl.kinematic.robot, ctl.dynamic.model))
    robot = ctl.kinematic.robot
    nq, nv, k = robot.nq, robot.nv, ctl.state_size
    task = ctl.kinematic.task_dimension
    t, hint, period = ca.SX.sym("t"), ca.SX.sym("s_hint"), ca.SX.sym("period")
    q, v, x = ca.SX.sym("q", nq), ca.SX.sym("v", nv), ca.SX.sym("x", k)
    with lift_constants() as lifted:
        cascade = controller_function(ctl, arm_of, lifted)
        args = {"t": t, "q": q, "v": v, "x": x, "s_hint": hint, "constants": lifted.symbols}
        out = cascade.call(args, True, False)
        limited: Any = ca.DM(0)  # (SX once limits apply)
        u_unhealthy: Any = ca.DM.zeros(nv)
        if plant.torque_limits is not None:
            limit = constant(plant.torque_limits, "torque_limits")
            limited = ca.mmax(ca.fabs(out["u"]) > limit)
            if unhealthy_torque in ("auto", "clip"):
                u_unhealthy = ca.fmin(ca.fmax(out["u"], -limit), limit)
        elif unhealthy_torque == "clip":
            raise InvalidParameter(
                "--unhealthy-torque: 'clip' needs plant.torque_limits; give them, or use 'zero'"
            )
        if unhealthy_torque == "raw":
            u_unhealthy = out["u"]
    P = lifted.symbols
    u, rate, s, s_dot = out["u"], out["x_rate"], out["s"], out["s_dot"]
    tol = ctl.kinematic.singular_tolerance
    input_ok = all_finite(ca.vertcat(t, q, v, x, hint, P, period))
    output_ok = all_finite(ca.vertcat(u, rate))
    ill = margins_below(out, tol)
    step = s_dot * period  # the foot point's predicted move, trusted within the window
    window = ctl.kinematic.projection_window
    status = (1 - out["converged"]) + 2 * ill + 4 * (1 - input_ok) + 8 * limited
    status = status + 16 * (1 - output_ok)
    hold = (1 - out["converged"]) + ill + (1 - input_ok) + (1 - output_ok) > 0
    outputs = {
        "u": ca.if_else(
            output_ok,
            ca.if_else(ca.logic_or(1 - out["converged"], ill), u_unhealthy, u),
            ca.DM.zeros(nv),
        ),
        "x_next": ca.if_else(hold, x, x + period * rate),
        "x_rate": ca.if_else(output_ok, rate, ca.DM.zeros(k)),
        "s_hint_next": ca.if_else(
            ca.logic_and(ca.logic_and(input_ok, output_ok), all_finite(ca.vertcat(s, s_dot))),
            ca.if_else(
                ca.logic_or(ca.logic_or(1 - out["converged"], ill), ca.fabs(step) > window),
                s,
                s + step,
            ),
            hint,
        ),
        "s": s,
        "s_dot": s_dot,
        "xi": out["xi"],
        "xi_d": out["xi_d"],
        "task_error": out["task_error"],
        "status": status,
    }
    inputs = {"t": t, "q": q, "v": v, "x": x, "s_hint": hint, "constants": P}
    inputs["period"] = period
    function = ca.Function(
        name, list(inputs.values()), [ca.densify(ca.SX(x)) for x in outputs.values()],
        list(inputs), list(outputs), {"cse": True},
    )  # fmt: skip
    q0 = np.asarray(experiment.config.simulation.q0, float)
    try:
        s0 = ctl.kinematic.search_foot_point(robot.tool_position(q0), 0.0)
    except ProjectionError:  # a start far off the path: the caller sets the guess
        s0 = 0.0
    return ControllerExport(
        function=function,
        constant_names=tuple(lifted.entry_names),
        constants=lifted.values,
        initial_state=ctl.initial_state(q0, np.zeros(nv), ctl.initial_estimates()),
        state_names=(*ctl.estimate_names, *ctl.state_names),
        s_hint=float(s0),
        period=float(sim.dt),
        q0=q0,
        nq=nq,
        nv=nv,
        task_dimension=task,
        torque_limits=None if plant.torque_limits is None else np.asarray(plant.torque_limits),
        description=experiment.config.description or "",
        internal_states=len(ctl.state_names),
    )
