"""The joint path q(s) of a kinematic stage: inverse kinematics along the path by continuation.

The walk solves the stage's task at zero error, chi(q, s) = chi_d(s), for q at each arc length
s of a grid, starting from a configuration near the first point (the run's q0) and predicting
each next solution from the last one's dq/ds and d2q/ds2 (so it stays on q0's branch). The
residual, dq/ds and d2q/ds2 all come from the stage's own expressions
(:meth:`~pfollow.control.kinematic.KinematicStage.symbolic`, the same ones both engines run)
with the timing law replaced by s_d(t) = t:

- the residual is (Q^T (p - r(s)) - (0, q2d, q3d), e_R): the foot-point condition (T, p - r) = 0
  (eq. 12), the offsets in the normal plane and, for a 6-D task, the orientation error;
- eq. (27) with xi_dot_d = (1, 0, 0) and Kp = 0 gives theta_dot_ref = dq/ds, and
  theta_ddot_ref along v = dq/ds (so s_dot = 1, s_ddot = 0) gives d2q/ds2.

A redundant arm's joint path depends on the timing law, not only on the path: its null-space
motion z is per second, not per metre, and goes on where s_d stands still. :func:`walk_in_time`
follows it as the run does at zero error: dq/dt = theta_dot_ref(t, q) with the run's own s_d(t)
and Kp = 0, integrated by the classical Runge-Kutta method, each step put back on the path at
s_d(t) by Newton's method (issue 33, item 2).
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from ..control.kinematic import KinematicStage
from ..engines.arm import SymbolicArm
from ..engines.rows import BufferedFunction
from ..exceptions import InvalidParameter
from ..path.timing.profiles import ConstantSpeed
from ..progress import progress_bar

__all__ = ["JointPath", "JointPathFunctions", "resample", "walk_in_time", "walk_path"]

RESIDUAL_TOLERANCE = 1e-9
"""Largest task residual [m, rad] at which a point of the joint path is solved."""
NEWTON_ITERATIONS = 12
"""Newton steps at one point before its step is halved."""
FIRST_ITERATIONS = 200
"""Newton steps for the first point, from a configuration that may be far off the path."""
MAX_POINTS = 200_000
"""The most points one walk may take (a bound on its time and memory)."""
MIN_STEP_FRACTION = 1.0 / 4096
"""The smallest step of the walk, as a fraction of the grid's step, before it stops."""
MAX_JOINT_STEP = 0.25
"""Largest change of a joint [rad, m] between two solved points: a larger one is a jump to
another branch (or the edge of the reach), and the step is halved."""


def _min_norm(A: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The least-norm x of A x = b for a wide A of full rank (a redundant arm's Newton step)."""
    return A.T @ np.linalg.solve(A @ A.T, b)


@dataclass(frozen=True)
class JointPath:
    """The joint path along an interval of arc length, as far as the walk got.

    ``s`` is increasing or decreasing with the direction of the walk; every array has one row
    per point of ``s``.
    """

    s: np.ndarray
    """Arc length of each point [m]."""
    q: np.ndarray
    """Configurations (N x nq)."""
    dq_ds: np.ndarray
    """dq/ds (N x nv) [rad/m, m/m]."""
    d2q_ds2: np.ndarray
    """d2q/ds2 (N x nv) [rad/m^2, m/m^2]."""
    margins: dict[str, np.ndarray]
    """The stage's scale-free singularity margins at each point, by name (0 at one)."""
    residual: np.ndarray
    """The task residual's norm at each point [m, rad]."""
    target: float
    """Where the walk was asked to go [m]."""
    stopped: str | None
    """Why the walk ended before ``target`` (None if it got there)."""
    truncated: bool = False
    """Whether it ended at its bound on points, not at the end of the reach."""
    t: np.ndarray | None = None
    """For a walk in time (:func:`walk_in_time`): the time of each point [s]; None for a walk
    along s."""
    velocity: np.ndarray | None = None
    """For a walk in time: theta_dot_ref at each point (N x nv) [rad/s, m/s]."""
    acceleration: np.ndarray | None = None
    """For a walk in time: theta_ddot_ref at each point (N x nv) [rad/s^2, m/s^2]."""

    @property
    def complete(self) -> bool:
        """Whether the walk reached its target."""
        return self.stopped is None

    def __len__(self) -> int:
        return len(self.s)


class JointPathFunctions:
    """The stage's expressions for the walk, as CasADi functions built once per stage.

    Args:
        stage: a kinematic stage (position or pose task).
        arm: its symbolic arm (built from ``stage.robot`` when not given).
    """

    def __init__(self, stage: KinematicStage, arm: SymbolicArm | None = None):
        arm = SymbolicArm(stage.robot) if arm is None else arm
        unit = copy.copy(stage)  # the same stage, timed by s_d(t) = t, without feedback:
        unit.timing = ConstantSpeed(1.0)  # v_ref is dq/ds whatever the residual left (and Kp)
        unit.Kp = np.zeros_like(stage.Kp)
        nq, nv = arm.nq, arm.nv
        q, v, s = ca.SX.sym("q", nq), ca.SX.sym("v", nv), ca.SX.sym("s")
        t, dq = ca.SX.sym("t"), ca.SX.sym("dq", nv)
        ref = unit.symbolic(arm, t, q, v, s)  # then t = s: s_d = s, the foot point's s

        def at_s(x):
            return ca.substitute(x, t, s)

        rho = at_s(ref.rotation.T @ (ref.p - ref.r))
        residual = ca.vertcat(rho[0], rho[1] - stage.offsets[0], rho[2] - stage.offsets[1])
        if stage.task_dimension == 6:
            residual = ca.vertcat(residual, at_s(ref.orientation_error))
        moved = ca.substitute(residual, q, arm.integrate(q, dq))
        tangent = ca.substitute(ca.jacobian(moved, dq), dq, ca.DM.zeros(nv))
        # evaluated in place on numpy buffers (rows.BufferedFunction): a DM call and its
        # conversions cost 60-100 us, most of a walk's time
        self._buffers: dict[str, np.ndarray] = {}
        self.newton = ca.Function(
            "pfollow_walk_newton", [q, s], [ca.densify(residual), ca.densify(tangent)],
            ["q", "s"], ["residual", "tangent"],
        )  # fmt: skip
        """(q, s) -> (residual, its Jacobian in the joints' tangent space)."""
        self._newton = BufferedFunction(self.newton, self._buffers)
        names = tuple(stage.margin_order)
        self.margin_names = names
        v_ref = at_s(ref.theta_dot_ref)
        a_ref = ca.substitute(at_s(ref.theta_ddot_ref), v, v_ref)
        margins = at_s(ca.vertcat(*[ref.margins[n] for n in names]))
        self.derivatives = ca.Function(
            "pfollow_walk_rates", [q, s], [ca.densify(x) for x in (v_ref, a_ref, margins)],
            ["q", "s"], ["dq_ds", "d2q_ds2", "margins"],
        )  # fmt: skip
        """(q, s) -> (dq/ds, d2q/ds2, the singularity margins)."""
        self._derivatives = BufferedFunction(self.derivatives, self._buffers)
        self.arm = arm
        self.nq, self.nv = nq, nv
        self.stage = stage
        self._timed: tuple[BufferedFunction, BufferedFunction] | None = None

    def timed_rates(self, q: np.ndarray, t: float) -> tuple[np.ndarray, ...]:
        """(s_d, s_d', s_d'', theta_dot_ref, theta_ddot_ref, margins) at time t [s] and q on
        the path at s_d(t), with the stage's own timing law and Kp = 0 (built on first use)."""
        full = self._timed_functions()[1]
        buffers = self._buffers
        buffers["q"][:], buffers["t"][:] = q, t
        full()
        names = ("s_d", "s_d_dot", "s_d_ddot", "v_ref", "a_ref", "timed_margins")
        return tuple(np.atleast_1d(buffers[n]).copy() for n in names)

    def timed_velocity(self, q: np.ndarray, t: float) -> tuple[float, np.ndarray]:
        """(s_d, theta_dot_ref) of :meth:`timed_rates` alone (the Runge-Kutta stages')."""
        light = self._timed_functions()[0]
        buffers = self._buffers
        buffers["q"][:], buffers["t"][:] = q, t
        light()
        return float(np.atleast_1d(buffers["s_d_only"])[0]), buffers["v_ref_only"].copy()

    def _timed_functions(self) -> tuple[BufferedFunction, BufferedFunction]:
        if self._timed is None:
            light, full = self._timed_function()
            self._timed = (
                BufferedFunction(light, self._buffers),
                BufferedFunction(full, self._buffers),
            )
        return self._timed

    def _timed_function(self) -> tuple[ca.Function, ca.Function]:
        stage, arm = self.stage, self.arm
        timed = copy.copy(stage)
        timed.Kp = np.zeros_like(stage.Kp)
        q, v = ca.SX.sym("q", self.nq), ca.SX.sym("v", self.nv)
        s, t = ca.SX.sym("s"), ca.SX.sym("t")
        ref = timed.symbolic(arm, t, q, v, s)
        sample = stage.symbolic_desired_arc_length(t)

        def on_path(x):  # at zero error: the foot point is s_d(t)
            return ca.substitute(x, s, sample.s)

        v_ref = on_path(ref.theta_dot_ref)
        a_ref = ca.substitute(on_path(ref.theta_ddot_ref), v, v_ref)
        margins = on_path(ca.vertcat(*[ref.margins[n] for n in self.margin_names]))
        outputs = [sample.s, sample.s_dot, sample.s_ddot, v_ref, a_ref, margins]
        names = ["s_d", "s_d_dot", "s_d_ddot", "v_ref", "a_ref", "timed_margins"]
        light = ca.Function(
            "pfollow_walk_timed_velocity", [q, t], [ca.densify(sample.s), ca.densify(v_ref)],
            ["q", "t"], ["s_d_only", "v_ref_only"],
        )  # fmt: skip
        full = ca.Function(
            "pfollow_walk_timed", [q, t], [ca.densify(x) for x in outputs], ["q", "t"], names
        )
        return light, full

    def solve(
        self, q: np.ndarray, s: float, iterations: int = NEWTON_ITERATIONS
    ) -> tuple[np.ndarray, float]:
        """Newton's method on the residual at s from q, each step cut to at most
        :data:`MAX_JOINT_STEP` per joint: (q, residual norm), the norm above
        :data:`RESIDUAL_TOLERANCE` where it did not converge in ``iterations``."""
        norm = math.inf
        buffers = self._buffers
        for _ in range(iterations):
            buffers["q"][:], buffers["s"][:] = q, s
            self._newton()
            r, A = buffers["residual"].copy(), buffers["tangent"].T.copy()
            with np.errstate(over="ignore", invalid="ignore"):
                norm = float(np.linalg.norm(r))
            if not math.isfinite(norm):
                return q, math.inf
            if norm <= RESIDUAL_TOLERANCE:
                return q, norm
            try:  # a redundant arm: the minimum-norm step
                step = np.linalg.solve(A, -r) if A.shape[0] == A.shape[1] else _min_norm(A, -r)
            except np.linalg.LinAlgError:
                return q, math.inf
            largest = float(np.max(np.abs(step))) if step.size else 0.0
            if not math.isfinite(largest):
                return q, math.inf
            if largest > MAX_JOINT_STEP:
                step = step * (MAX_JOINT_STEP / largest)
            q = np.asarray(self.arm.robot.integrate(q, step), dtype=float)
        return q, norm

    def rates(self, q: np.ndarray, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(dq/ds, d2q/ds2, margins) at a solved point."""
        buffers = self._buffers
        buffers["q"][:], buffers["s"][:] = q, s
        self._derivatives()
        return (
            buffers["dq_ds"].copy(),
            buffers["d2q_ds2"].copy(),
            np.atleast_1d(buffers["margins"]).copy(),
        )


def walk_path(
    functions: JointPathFunctions,
    q_start,
    s_start: float,
    s_end: float,
    step: float = 0.01,
    stop_margin: float = 0.0,
    max_points: int = MAX_POINTS,
) -> JointPath:
    """Walk the joint path from ``s_start`` to ``s_end`` [m] in steps of at most ``step``
    [m], starting from the configuration ``q_start`` (solved onto the path at s_start first:
    it may be off the path, as a run's q0 is).

    The walk stops early, saying why in :attr:`JointPath.stopped`, where no solution is found
    near the predicted one even with steps :data:`MIN_STEP_FRACTION` of ``step`` (the path
    leaves the arm's reach, or the branch ends at a singularity), or where a singularity
    margin falls to ``stop_margin`` or below; and, with :attr:`JointPath.truncated` set,
    after ``max_points`` points or four times as many attempts (a bound on its time).
    """
    if not (math.isfinite(step) and step > 0):
        raise InvalidParameter(f"{step!r} must be a finite number > 0", name="step")
    if not (math.isfinite(s_start) and math.isfinite(s_end)):
        raise InvalidParameter(f"{s_start!r}, {s_end!r} must be finite", name=("s_start", "s_end"))
    rows: list[tuple] = []
    q, norm = functions.solve(np.asarray(q_start, dtype=float), s_start, FIRST_ITERATIONS)
    if norm > RESIDUAL_TOLERANCE:
        return _joint_path(
            functions,
            rows,
            s_end,
            f"no configuration of the arm puts the tool on the path at s = {s_start:.6g} m",
        )
    s = s_start
    d1, d2, m = functions.rates(q, s)
    rows.append((s, q, d1, d2, m, norm))
    fmt = "{l_bar}{bar}| {n:.3g}/{total:.3g} m [{elapsed}]"  # shown after 1 s, if ever
    with progress_bar(abs(s_end - s_start), "walking", "m", delay=1.0, bar_format=fmt) as bar:
        return _walk(functions, rows, q, s, s_start, s_end, step, stop_margin, max_points, bar)


def _walk(functions, rows, q, s, s_start, s_end, step, stop_margin, max_points, bar) -> JointPath:
    """The loop of :func:`walk_path` from its first point (``rows``), a bar updated by the
    arc length walked (or None)."""
    nv = functions.nv
    direction = 1.0 if s_end >= s_start else -1.0
    d1, d2, m = rows[-1][2], rows[-1][3], rows[-1][4]
    h = step
    stopped = None
    attempts = 0
    shown = 0.0
    while direction * (s_end - s) > 1e-12:
        if bar is not None and abs(s - s_start) - shown > 1e-3 * bar.total:
            bar.update(abs(s - s_start) - shown)
            shown = abs(s - s_start)
        attempts += 1
        if len(rows) >= max_points or attempts > 4 * max_points:
            stopped = f"the walk stopped after {len(rows)} points at s = {s:.6g} m (its bound)"
            return _joint_path(functions, rows, s_end, stopped, truncated=True)
        if m.size and m.min() <= stop_margin:
            worst = functions.margin_names[int(np.argmin(m))]
            stopped = f"the {worst} margin falls to {m.min():.3g} at s = {s:.6g} m"
            break
        h_try = min(h, abs(s_end - s))
        ds = direction * h_try
        with np.errstate(over="ignore", invalid="ignore"):
            move = d1 * ds + 0.5 * d2 * ds * ds
        if np.all(np.isfinite(move)):
            guess = np.asarray(functions.arm.robot.integrate(q, move), float)
            q_new, norm = functions.solve(guess, s + ds)
        else:
            q_new, norm = q, math.inf
        jump = np.max(np.abs(_difference(functions, q, q_new))) if nv else 0.0
        if norm > RESIDUAL_TOLERANCE or jump > MAX_JOINT_STEP:
            if h_try <= step * MIN_STEP_FRACTION:
                stopped = f"no solution near the joint path beyond s = {s:.6g} m"
                break
            h = h_try / 2
            continue
        s, q = s + ds, q_new
        d1, d2, m = functions.rates(q, s)
        rows.append((s, q, d1, d2, m, norm))
        h = min(step, 2 * h)
    return _joint_path(functions, rows, s_end, stopped)


TIME_STEP_WEIGHT = 0.1
"""The time walk's largest step is this over the null-space flow's rate [s] (RK4 is stable
below 2.8 / rate)."""


def walk_in_time(
    functions: JointPathFunctions,
    q_start,
    t_end: float,
    step: float = 0.01,
    max_step: float = 0.02,
    max_points: int = MAX_POINTS,
) -> JointPath:
    """Follow the run's kinematic loop at zero error from t = 0 to ``t_end`` [s]: dq/dt =
    theta_dot_ref(t, q) (eq. 27 with the null-space motion, the stage's own s_d(t), Kp = 0)
    by the classical Runge-Kutta method from ``q_start`` (solved onto the path at s_d(0)
    first), each step's end put back on the path at s_d(t) by Newton's method. Steps of at
    most ``max_step`` [s], ``step`` [m] of s and :data:`MAX_JOINT_STEP` per joint; halved where
    the solve fails, and the walk stops (saying why) below :data:`MIN_STEP_FRACTION` of
    ``max_step`` or after ``max_points`` points."""
    for name, value in (("t_end", t_end), ("step", step), ("max_step", max_step)):
        if not (math.isfinite(value) and value > 0):
            raise InvalidParameter(f"{value!r} must be a finite number > 0", name=name)
    rows: list[tuple] = []
    stopped: str | None = None
    s0 = functions.timed_velocity(np.asarray(q_start, float), 0.0)[0]
    q, norm = functions.solve(np.asarray(q_start, dtype=float), s0, FIRST_ITERATIONS)
    if norm > RESIDUAL_TOLERANCE:
        stopped = f"no configuration of the arm puts the tool on the path at s = {s0:.6g} m"
        return _timed_path(functions, rows, s0, stopped)
    t, h = 0.0, max_step
    rows.append((t, q, *functions.timed_rates(q, t), norm))
    robot = functions.arm.robot
    while t_end - t > 1e-12:
        if len(rows) >= max_points:
            stopped = f"the walk stopped after {len(rows)} points at t = {t:.6g} s (its bound)"
            return _timed_path(functions, rows, float(rows[-1][2][0]), stopped, truncated=True)
        h_try = min(h, t_end - t)
        q_new, s_new, norm = _runge_kutta(functions, robot, q, t, h_try)
        jump = np.max(np.abs(_difference(functions, q, q_new))) if functions.nv else 0.0
        ds = abs(s_new - float(rows[-1][2][0]))
        if norm > RESIDUAL_TOLERANCE or jump > MAX_JOINT_STEP or ds > step * (1 + 1e-9):
            if h_try <= max_step * MIN_STEP_FRACTION:
                stopped = f"no solution near the joint path beyond t = {t:.6g} s"
                break
            h = h_try / 2
            continue
        t, q = t + h_try, q_new
        rows.append((t, q, *functions.timed_rates(q, t), norm))  # the rates of a kept point
        h = min(max_step, 2 * h)
    return _timed_path(functions, rows, float(rows[-1][2][0]), stopped)


def _runge_kutta(functions, robot, q, t, h) -> tuple[np.ndarray, float, float]:
    """One classical Runge-Kutta step of dq/dt = theta_dot_ref(t, q), put back on the path
    at s_d(t + h): (q, s_d(t + h), the residual's norm)."""

    def rate(x, at):
        return functions.timed_velocity(np.asarray(x, float), at)[1]

    with np.errstate(over="ignore", invalid="ignore"):
        k1 = rate(q, t)
        k2 = rate(robot.integrate(q, 0.5 * h * k1), t + h / 2)
        k3 = rate(robot.integrate(q, 0.5 * h * k2), t + h / 2)
        k4 = rate(robot.integrate(q, h * k3), t + h)
        move = h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    s_next = functions.timed_velocity(q, t + h)[0]  # s_d depends on t alone
    if not np.all(np.isfinite(move)):
        return q, s_next, math.inf
    q_next, norm = functions.solve(np.asarray(robot.integrate(q, move), float), s_next)
    return q_next, s_next, norm


def _timed_path(functions, rows, target: float, stopped, truncated: bool = False) -> JointPath:
    """A :class:`JointPath` of the rows (t, q, s_d, s_d', s_d'', v, a, margins, norm) of a
    walk in time; dq/ds and d2q/ds2 where s_d' > 0 (NaN where s_d stands still)."""
    if not rows:
        empty = _joint_path(functions, [], target, stopped)
        nv = functions.nv
        return replace(empty, t=np.zeros(0), velocity=np.zeros((0, nv)),
                       acceleration=np.zeros((0, nv)))  # fmt: skip
    t, q, s, s_dot, s_ddot, v, a, m, norm = (np.array(x) for x in zip(*rows, strict=True))
    s, s_dot, s_ddot = s[:, 0], s_dot[:, 0], s_ddot[:, 0]
    moving = s_dot > 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        rate = np.where(moving, s_dot, np.nan)[:, None]
        dq_ds = v / rate
        d2q_ds2 = (a - dq_ds * s_ddot[:, None]) / rate**2
    margins = {n: m[:, i].copy() for i, n in enumerate(functions.margin_names)}
    return JointPath(s, q, dq_ds, d2q_ds2, margins, norm, target, stopped, truncated,
                     t=t, velocity=v, acceleration=a)  # fmt: skip


def resample(functions: JointPathFunctions, path: JointPath, s: np.ndarray) -> JointPath:
    """The joint path at the arc lengths ``s`` [m] (within ``path``'s, in its direction):
    each solved by Newton's method from the walk's nearest point, predicted to s by its dq/ds
    and d2q/ds2, so that q, dq/ds and d2q/ds2 are exact there, not interpolated."""
    s = np.asarray(s, dtype=float)
    order = np.argsort(path.s)
    rows = []
    for x in s:
        k = int(order[np.clip(np.searchsorted(path.s[order], x) - 1, 0, len(path) - 1)])
        ds = x - path.s[k]
        move = path.dq_ds[k] * ds + 0.5 * path.d2q_ds2[k] * ds * ds
        q, norm = functions.solve(np.asarray(functions.arm.robot.integrate(path.q[k], move)), x)
        if norm > RESIDUAL_TOLERANCE:
            raise InvalidParameter(f"no solution at s = {x:.6g} m near the walked path", name="s")
        d1, d2, m = functions.rates(q, x)
        rows.append((x, q, d1, d2, m, norm))
    return _joint_path(functions, rows, float(s[-1]), None)


def _difference(functions: JointPathFunctions, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
    return np.asarray(functions.arm.robot.difference(q0, q1), dtype=float)


def _joint_path(
    functions, rows, target: float, stopped: str | None, truncated: bool = False
) -> JointPath:
    nq, nv, names = functions.nq, functions.nv, functions.margin_names
    if not rows:
        empty = np.zeros((0, nv))
        return JointPath(
            np.zeros(0),
            np.zeros((0, nq)),
            empty,
            empty.copy(),
            {n: np.zeros(0) for n in names},
            np.zeros(0),
            target,
            stopped,
        )
    s, q, d1, d2, m, norm = (np.array(x) for x in zip(*rows, strict=True))
    margins = {n: m[:, i].copy() for i, n in enumerate(names)}
    return JointPath(s, q, d1, d2, margins, norm, target, stopped, truncated)
