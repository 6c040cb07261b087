"""The pinocchio engine: the simulation loop stepped in Python, the arm's quantities from
Pinocchio, the stages' algebra from their expressions (:mod:`.evaluators`): per step the
controller, then the plant's applied torque (limits, disturbance); ``pin.aba`` gives the
acceleration, or MuJoCo steps the plant over the period
(:class:`~pfollow.model.mujoco_plant.MujocoStepper`, ``plant.physics: mujoco``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import NamedTuple

import casadi as ca
import numpy as np
import pinocchio as pin

from ..constants import lift_constants
from ..exceptions import (
    NonFiniteState,
    PfollowError,
    as_simulation_error,
)
from ..interrupts import interruptible, raise_held
from .evaluators import ControllerFunctions, buffered, named_function, step_sizes
from .events import JOINT_EVENTS
from .joints import integrate, joint_slots
from .loop import (
    NUMERIC,
    LoopSettings,
    check_state,
    count_events,
    diverged,
    euler_step,
    rk4_step,
    warm_start,
)
from .rows import BufferedFunction, row_shapes
from .series import RECORDED_OUTPUTS
from .signals import Sig, signal_buffers


class StepOutcome(NamedTuple):
    """What :meth:`PinocchioEngine.run` simulated."""

    rows: np.ndarray
    """The recorded samples, one row each (:data:`pfollow.engines.rows.ROW_FIELDS`)."""
    status: str
    error: PfollowError | None
    event_steps: dict[str, np.ndarray]
    event_start: dict[str, np.ndarray]
    state: tuple
    """(q, v, x, s_hint, next step index) where the run stopped (x: the controller's state)."""
    measured: tuple[np.ndarray, np.ndarray] | None = None
    """(q, v) as the controller measured them at each recorded sample, with a drive's sensors
    (``plant.sensors``); None without."""


class PinocchioEngine:
    """The loop configured by ``settings``, stepped in Python on Pinocchio.

    Args:
        settings: plant, controller, step, integrator, control mode
            (:class:`~pfollow.engines.loop.LoopSettings`).
    """

    def __init__(self, settings: LoopSettings):
        self.settings = settings
        ctl, plant = settings.controller, settings.plant
        robot = plant.robot
        self.controller = ControllerFunctions(ctl, plant, settings.use_compiler)
        self.buffers = self.controller.buffers
        t, u = ca.SX.sym(Sig.T), ca.SX.sym(Sig.U, robot.nv)
        q, v = ca.SX.sym(Sig.Q, robot.nq), ca.SX.sym(Sig.V, robot.nv)
        inputs = {Sig.T: t, Sig.Q: q, Sig.V: v, Sig.U: u}
        with lift_constants() as lifted:
            outputs = {Sig.APPLIED_TORQUE: plant.symbolic_applied_torque(t, q, v, u)}
        fn = named_function("pfollow_plant", inputs, outputs, lifted)
        self._plant = buffered(fn, self.buffers, settings.use_compiler, lifted)
        self.builds = [*self.controller.builds, self._plant.build]
        """How each function came to run."""
        if settings.integrator == "euler":
            self._euler = self._euler_function(robot, ctl.state_size)
            self.builds.append(self._euler.build)
        """How each function came to run."""
        self._plant_model, self._plant_data = robot.model, robot.model.createData()
        physics = plant.physics
        self._mujoco = None if physics is None else physics.stepper(robot, settings.dt)
        """MuJoCo's step of the plant (``plant.physics: mujoco``), else None: Pinocchio's."""
        self._disturbed: BufferedFunction | None = None
        self._drive_buffers: dict[str, np.ndarray] = {}
        """The buffers of :attr:`_disturbed` (its own: t, q, v are the true state's)."""
        if plant.drive is not None and plant.disturbance is not None:
            self._drive_buffers = signal_buffers(step_sizes(ctl))
            tau = ca.SX.sym(Sig.TAU, robot.nv)
            with lift_constants() as lifted:
                out = {Sig.APPLIED_TORQUE: plant.symbolic_disturbed_torque(t, q, v, tau)}
            inputs = {Sig.T: t, Sig.Q: q, Sig.V: v, Sig.TAU: tau}
            fn = named_function("pfollow_disturbed", inputs, out, lifted)
            self._disturbed = buffered(fn, self._drive_buffers, settings.use_compiler, lifted)
            self.builds.append(self._disturbed.build)
        self.estimates = len(ctl.estimate_names)
        """How many of the state's entries are the estimates (recorded)."""
        self.shapes = row_shapes(robot.nq, robot.nv, self.estimates)
        self.row_width = sum(math.prod(s) for s in self.shapes.values())

    def _euler_function(self, robot, k: int) -> BufferedFunction:
        """Semi-implicit Euler from the acceleration and the estimate rate
        (:func:`~pfollow.engines.loop.euler_step`), with the new state's health
        (:func:`~pfollow.engines.loop.diverged`), as one function."""
        q, v = ca.SX.sym(Sig.Q, robot.nq), ca.SX.sym(Sig.V, robot.nv)
        acc, rate = ca.SX.sym(Sig.ACCELERATION, robot.nv), ca.SX.sym(Sig.X_RATE, k)
        x = ca.SX.sym(Sig.X, k)
        slots = joint_slots(robot.model)
        q_next, v_next, x_next = euler_step(
            self.settings.dt, q, v, x, acc, rate, lambda y, dy: integrate(slots, y, dy)
        )
        healthy = 1 - diverged(q_next, v_next, x_next)
        inputs = {Sig.Q: q, Sig.V: v, Sig.X: x, Sig.ACCELERATION: acc, Sig.X_RATE: rate}
        outputs = {Sig.Q_NEXT: q_next, Sig.V_NEXT: v_next, Sig.X_NEXT: x_next, Sig.HEALTHY: healthy}
        fn = named_function("pfollow_euler", inputs, outputs)
        return buffered(fn, self.buffers, self.settings.use_compiler)

    def _check(self, t: float, q, v, x) -> None:
        """Raise the typed error of a diverged state (:func:`~pfollow.engines.loop.check_state`)."""
        check_state(self.settings.plant.robot, t, q, v, x, self.settings.likely_cause)

    # ------------------------------------------------------------- evaluation
    def evaluate(self, t: float, q: np.ndarray, v: np.ndarray, x, s_hint: float) -> None:
        """The controller and the plant's applied torque at (t, q, v, x) (x: the controller's
        state, the estimates then the law's internal states), the foot point found from
        ``s_hint``; the results are in :attr:`buffers` (``u``, ``x_rate``,
        ``applied_torque``, the event flags and :data:`KINEMATIC_OUTPUTS`). Raises the typed
        error of a lost projection, a singular configuration or a non-finite command."""
        self.controller.evaluate(t, q, v, x, s_hint)

    def _acceleration(self, t, q, v) -> np.ndarray:
        """The plant's acceleration under the command in the ``u`` buffer."""
        B = self.buffers
        B[Sig.T][0] = t
        B[Sig.Q][:] = q
        B[Sig.V][:] = v
        self._plant()
        return pin.aba(self._plant_model, self._plant_data, q, v, B[Sig.APPLIED_TORQUE]).copy()

    def step(self, t: float, q, v, x) -> tuple:
        """One step from the evaluated state (t, q, v, x): (q, v, x) after it."""
        settings, B = self.settings, self.buffers
        dt = settings.dt
        if self._mujoco is not None:
            return self._step_mujoco(self._mujoco, t, q, v, x, B[Sig.APPLIED_TORQUE], B[Sig.X_RATE])
        if settings.integrator == "euler":  # q, v, x and the rate are in the buffers
            B[Sig.ACCELERATION][:] = pin.aba(
                self._plant_model, self._plant_data, q, v, B[Sig.APPLIED_TORQUE]
            )
            self._euler()
            q_new, v_new, x_new = B[Sig.Q_NEXT].copy(), B[Sig.V_NEXT].copy(), B[Sig.X_NEXT].copy()
            if not B[Sig.HEALTHY][0]:
                self._check(t + dt, q_new, v_new, x_new)
            return q_new, v_new, x_new
        return self._step_rk4(t, q, v, x)

    def _step_mujoco(self, stepper, t: float, q, v, x, applied, rate) -> tuple:
        """One period on MuJoCo's integrator (``stepper``) with the torque ``applied`` held,
        the controller's state advanced by its held ``rate``."""
        q_new, v_new = stepper.step(q, v, applied)
        x_new = x + self.settings.dt * rate
        self._check(t + self.settings.dt, q_new, v_new, x_new)
        return q_new, v_new, x_new

    def _applied(self, t: float, q, v, tau: np.ndarray) -> np.ndarray:
        """The torque on the rigid bodies when the drive delivers ``tau``: tau - delta."""
        if self._disturbed is None:
            return tau
        D = self._drive_buffers
        D[Sig.T][0] = t
        D[Sig.Q][:] = q
        D[Sig.V][:] = v
        D[Sig.TAU][:] = tau
        self._disturbed()
        return D[Sig.APPLIED_TORQUE].copy()

    def _step_driven(self, t: float, q, v, x, drive) -> tuple:
        """One period behind a drive (:class:`~pfollow.model.drive.DriveState`): the limited
        command through the delay line and the actuator, held over the period, on MuJoCo or
        by the configured integrator (the controller's rate held: sampled control)."""
        settings, B = self.settings, self.buffers
        dt, plant = settings.dt, settings.plant
        rate = B[Sig.X_RATE].copy()
        tau = drive.torque(plant.limit(B[Sig.U]))
        if self._mujoco is not None:
            applied = self._applied(t, q, v, tau)
            return self._step_mujoco(self._mujoco, t, q, v, x, applied, rate)
        model, data = self._plant_model, self._plant_data

        def acceleration(tt, qq, vv):
            return pin.aba(model, data, qq, vv, self._applied(tt, qq, vv, tau)).copy()

        integrate_ = plant.robot.integrate
        if settings.integrator == "euler":
            q_new, v_new, x_new = euler_step(dt, q, v, x, acceleration(t, q, v), rate, integrate_)
        else:
            q_new, v_new, x_new = rk4_step(
                dt, t, q, v, x, acceleration(t, q, v), rate,
                lambda tt, qq, vv, xx: (acceleration(tt, qq, vv), rate), integrate_,
            )  # fmt: skip
        self._check(t + dt, q_new, v_new, x_new)
        return q_new, v_new, x_new

    def _step_rk4(self, t: float, q, v, x) -> tuple:
        """Classical Runge-Kutta (:func:`~pfollow.engines.loop.rk4_step`); under sampled
        control u and the estimate rate are held over the step, under continuous control the
        controller is evaluated at every stage (its foot point warm-started along the
        predicted s, :func:`~pfollow.engines.loop.warm_start`)."""
        settings, B = self.settings, self.buffers
        u, rate = B[Sig.U].copy(), B[Sig.X_RATE].copy()
        acc = pin.aba(self._plant_model, self._plant_data, q, v, B[Sig.APPLIED_TORQUE]).copy()
        sampled = settings.control == "sampled"
        s, s_dot = float(B[Sig.S][0]), float(B[Sig.S_DOT][0])

        def slopes(tt, qq, vv, xx):
            if sampled:
                B[Sig.U][:] = u
                return self._acceleration(tt, qq, vv), rate
            self.evaluate(tt, qq, vv, xx, warm_start(s, s_dot, tt - t))
            acc_ = pin.aba(self._plant_model, self._plant_data, qq, vv, B[Sig.APPLIED_TORQUE])
            return acc_.copy(), B[Sig.X_RATE].copy()

        integrate_ = settings.plant.robot.integrate
        q_new, v_new, x_new = rk4_step(settings.dt, t, q, v, x, acc, rate, slopes, integrate_)
        self._check(t + settings.dt, q_new, v_new, x_new)
        return q_new, v_new, x_new

    # ------------------------------------------------------------------ running
    def run(
        self,
        q: np.ndarray,
        v: np.ndarray,
        x: np.ndarray,
        s_hint: float,
        n_steps: int,
        record_every: int,
        progress: Callable[[float], None] | None = None,
        first: int = 0,
        until: int | None = None,
        counters: tuple[dict, dict] | None = None,
    ) -> StepOutcome:
        """Steps ``first`` ... ``n_steps`` (the last evaluated, not advanced) from (q, v,
        x), the first foot point near ``s_hint``, recording every ``record_every``-th
        step; stop before step ``until`` if given. ``counters``: the event step counts and
        first times so far (per event, per joint), continued."""
        B = self.buffers
        dt = self.settings.dt
        plant_events = self.settings.plant.events
        nv = len(v)
        if counters is None:
            counters = ({e.flags: np.zeros(nv) for e in JOINT_EVENTS}, {})
        counts = {e.flags: np.array(counters[0][e.flags], float) for e in JOINT_EVENTS}
        starts = {  # -1 while never flagged (count_events), NaN in what it returns
            e.flags: np.nan_to_num(counters[1].get(e.flags, np.full(nv, -1.0)), nan=-1.0)
            for e in JOINT_EVENTS
        }
        last = n_steps if until is None else min(n_steps, until - 1)
        capacity = max(0, last // record_every - (first - 1) // record_every) + 1
        table = np.zeros((capacity, self.row_width))
        cols, pos = {}, 0
        for name, shape in self.shapes.items():
            cols[name] = slice(pos, pos + math.prod(shape))
            pos += math.prod(shape)
        n_rec = 0
        status, error = "complete", None
        q, v, x = np.array(q, float), np.array(v, float), np.array(x, float)
        drive_model = self.settings.plant.drive
        drive = (
            None if drive_model is None else drive_model.start(self.settings.plant.robot, dt, q, v)
        )
        measured: tuple[list, list] = ([], [])
        q_seen, v_seen = q, v
        i = first
        t = i * dt
        raise_held()  # a Ctrl-C while the functions were built ends the run here
        try:
            with interruptible():
                while i <= last:
                    t = i * dt
                    if drive is not None:
                        q_seen, v_seen = drive.measure(q, v)
                    self.evaluate(t, q_seen, v_seen, x, s_hint)
                    if i % record_every == 0:
                        out = table[n_rec]
                        out[0] = 1.0
                        out[cols[Sig.T]] = t
                        out[cols[Sig.Q]] = q
                        out[cols[Sig.V]] = v
                        out[cols[Sig.A_HAT]] = x[: self.estimates]
                        out[cols[Sig.U]] = B[Sig.U]
                        for output in RECORDED_OUTPUTS:  # a matrix row by row
                            value = B[output.name]
                            out[cols[output.name]] = value.T.ravel() if value.ndim == 2 else value
                        for event in JOINT_EVENTS:
                            out[cols[event.flags]] = B[event.flags]
                        n_rec += 1
                        if drive is not None:
                            measured[0].append(q_seen)
                            measured[1].append(v_seen)
                        if progress is not None:
                            progress(t)
                    if i == n_steps:
                        i += 1
                        break
                    if B[Sig.ANY_EVENT][0]:
                        for name in plant_events:
                            counts[name], starts[name] = count_events(
                                counts[name], starts[name], B[name], t, NUMERIC
                            )
                    s_now, s_dot = float(B[Sig.S][0]), float(B[Sig.S_DOT][0])
                    if drive is None:
                        q, v, x = self.step(t, q, v, x)
                        q_seen, v_seen = q, v
                    else:
                        q, v, x = self._step_driven(t, q, v, x, drive)
                    s_hint = warm_start(s_now, s_dot, dt)
                    i += 1
        except PfollowError as exc:
            status, error = "failed", as_simulation_error(exc, t)
        except (FloatingPointError, np.linalg.LinAlgError) as exc:
            status, error = "failed", NonFiniteState(t, f"numerical failure ({exc})")
        except KeyboardInterrupt:
            status = "interrupted"
        first_times = {name: np.where(start < 0, math.nan, start) for name, start in starts.items()}
        seen = None
        if drive is not None:
            nq = len(q)
            seen = (np.reshape(measured[0], (-1, nq)), np.reshape(measured[1], (-1, nv)))
        state = (q, v, x, s_hint, i)
        return StepOutcome(table[:n_rec], status, error, counts, first_times, state, seen)
