"""The time-optimal timing law: the fastest s_d(t) along the joint path within the arm's
limits, by TOPP-RA (Pham and Pham 2018, the ``toppra`` package).

The joint path q(s), with dq/ds and d2q/ds2, comes from the walk of the kinematic stage
(:mod:`.walk`) on a grid of s; toppra sees it as the quintic Hermite interpolant of those
values (exact at the grid points). Its constraints are the joint speeds |q' s_dot| <= v_lim,
the joint accelerations |q' s_ddot + q'' s_dot^2| <= a_lim and the torques of the controller's
model, |rnea(q, q' s_dot, q' s_ddot + q'' s_dot^2)| <= margin tau_lim (Pinocchio's inverse
dynamics), each scaled by its margin. toppra's constant-acceleration parametrisation gives
s_dot at the grid points and a constant s_ddot between them: s_d(t) is then a C1 piecewise
quadratic (:class:`~pfollow.path.timing.tabulated.PiecewiseQuadratic`), which both engines and
the C export evaluate as a degree-2 B-spline.

toppra enforces its constraints at the grid points only; between them the joint path moves on
at a constant path acceleration, and the torque can pass its limit there. The profile is
therefore checked at the control rate along its whole duration, and where a ratio to a
(margin-scaled) limit exceeds 1, every limit is scaled down by that ratio and the profile
solved again (:attr:`TimeOptimalProfile.limit_scale` says how much this costs).
"""

from __future__ import annotations

import hashlib
import math
import time
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Literal

import numpy as np
import pinocchio as pin
from pydantic import Field

from ..cache import cache_dir, keep_in_cache, mark_used
from ..exceptions import InvalidParameter
from ..model.limits import JointLimits, joint_limits
from ..path.curves import project
from ..path.timing import TimingLaw
from ..path.timing.tabulated import PiecewiseQuadratic
from ..schema import Section, register
from .walk import MAX_POINTS, JointPath, JointPathFunctions, resample, walk_path

__all__ = ["TimeOptimal", "TimeOptimalProfile", "limit_ratios", "solve_time_optimal"]

MAX_RESOLVES = 6
"""How many times the limits are scaled down when the control-rate check finds a violation."""
CHECK_TOLERANCE = 1e-6
"""A ratio to a limit up to 1 + this passes the control-rate check."""
MAX_GRID = 20_000
MAX_CHECK_SAMPLES = 20_000
"""The most samples of the control-rate check: every control period dt, or more coarsely
when a profile spans more periods than this (a dt far below what the profile's grid
resolves adds nothing to the check but time and memory)."""
END_TOLERANCE = 1e-9
"""How far [m per m of the path's length, at least 1 m] s0 + distance may pass a finite path's
end and still mean its end: the foot point of q0 is a projection's result, known to
round-off (8.8e-11 m on a 0.6-m line)."""
WALK_STEP = 0.01
"""The largest step [m] of the walk on which the grid's points are then solved."""
MAX_DISTANCE = MAX_POINTS * WALK_STEP
"""The longest distance [m] a time-optimal law walks."""
_MEMORY: dict[str, TimeOptimalProfile] = {}


@dataclass(frozen=True)
class TimeOptimalProfile:
    """A solved time-optimal profile along a joint path."""

    timing: PiecewiseQuadratic
    """s_d(t), starting at t = 0."""
    grid: np.ndarray
    """The grid of s [m] on which toppra solved."""
    limit_scale: float
    """The factor (<= 1) on every limit after the control-rate check (1: none was needed)."""
    worst: dict[str, float]
    """The largest ratio to each margin-scaled limit (``velocity``, ``acceleration``,
    ``torque``) at the control rate, after the scaling."""
    solve_time: float
    """Seconds spent solving (toppra and the checks), 0 when cached."""
    cached: bool = False

    @property
    def traversal_time(self) -> float:
        """The time from the start to the end of the path [s]."""
        return self.timing.duration


def limit_ratios(limits: JointLimits, velocity, torque) -> dict[str, np.ndarray]:
    """max |v| / v_lim and max |u| / tau_lim per joint over samples of joint speeds and torques
    (N x nv each), for the limits that are set (``velocity``, ``torque``)."""
    out = {}
    for key, values, lim in (("velocity", velocity, limits.velocity),
                             ("torque", torque, limits.torque)):  # fmt: skip
        values = np.asarray(values, dtype=float)
        if lim is not None and len(values):
            out[key] = np.max(np.abs(values) / lim, axis=0)
    return out


class _HermitePath:
    """The joint path as toppra's ``AbstractGeometricPath``: the quintic Hermite interpolant
    of q, dq/ds and d2q/ds2 at the walk's points (exact at them, the derivatives too)."""

    def __init__(self, path: JointPath):
        from scipy.interpolate import BPoly  # deferred, start-up: scipy.interpolate

        y = np.stack([path.q, path.dq_ds, path.d2q_ds2], axis=1)
        self._q = BPoly.from_derivatives(path.s, y)
        self._d1 = self._q.derivative()
        self._d2 = self._d1.derivative()
        self._dof = path.q.shape[1]

    def __call__(self, s, order=0):
        return (self._q, self._d1, self._d2)[order](s)

    def eval(self, s):
        return self._q(s)

    def evald(self, s):
        return self._d1(s)

    def evaldd(self, s):
        return self._d2(s)

    @property
    def dof(self) -> int:
        return self._dof

    @property
    def path_interval(self):
        return np.array([self._q.x[0], self._q.x[-1]])

    @property
    def waypoints(self):
        return None


def solve_time_optimal(
    path: JointPath,
    robot,
    limits: JointLimits,
    dt: float,
    start_speed: float = 0.0,
    end_speed: float = 0.0,
    velocity_margin: float = 1.0,
    acceleration_margin: float = 1.0,
    torque_margin: float = 0.8,
) -> TimeOptimalProfile:
    """The time-optimal profile along ``path`` (walked from its first point to its last, on
    the grid of its points) within ``limits`` times their margins, checked at the control
    period ``dt`` [s]. Raises :class:`InvalidParameter` naming ``start_speed`` or
    ``end_speed`` when toppra finds no feasible profile (with the largest it could take)."""
    import toppra  # deferred, start-up: toppra only when used
    import toppra.algorithm  # deferred, start-up: toppra.algorithm only when used
    import toppra.constraint as tc  # deferred, start-up: toppra.constraint only when used

    toppra.setup_logging("CRITICAL")
    t0 = time.perf_counter()
    if path.s[-1] < path.s[0]:
        raise InvalidParameter("the time-optimal law walks the path forwards", name="distance")
    hermite = _HermitePath(path)
    model, data = robot.model, robot.model.createData()

    def inverse_dynamics(q, v, a):
        return pin.rnea(model, data, q, v, a)

    scale = 1.0
    for _ in range(MAX_RESOLVES + 1):
        constraints = []
        if limits.velocity is not None:
            v = scale * velocity_margin * limits.velocity
            constraints.append(tc.JointVelocityConstraint(np.c_[-v, v]))
        if limits.acceleration is not None:
            a = scale * acceleration_margin * limits.acceleration
            constraints.append(
                tc.JointAccelerationConstraint(
                    np.c_[-a, a], discretization_scheme=tc.DiscretizationType.Interpolation
                )
            )
        if limits.torque is not None:
            tau = scale * torque_margin * limits.torque
            constraints.append(
                tc.JointTorqueConstraint(
                    inverse_dynamics,
                    np.c_[-tau, tau],
                    np.zeros(robot.nv),
                    discretization_scheme=tc.DiscretizationType.Interpolation,
                )
            )
        if not constraints:
            raise InvalidParameter(
                "all are 'none'; a time-optimal law needs at least one",
                name=("velocity_limits", "acceleration_limits", "torque_limits"),
            )
        algorithm = toppra.algorithm.TOPPRA(
            constraints, hermite, gridpoints=path.s, parametrizer="ParametrizeConstAccel"
        )
        try:
            _, sd, _, K = algorithm.compute_parameterization(
                start_speed, end_speed, return_data=True
            )
        except ZeroDivisionError as exc:  # toppra's Seidel LP on a degenerate interval
            raise InvalidParameter(
                f"toppra's solver failed on this grid of {len(path.s) - 1} intervals "
                f"({exc}); try another number of intervals",
                name="grid",
            ) from exc
        if sd is None or not np.all(np.isfinite(sd)):
            raise _infeasible(K, start_speed, end_speed)
        timing = _profile(path.s, np.maximum(sd, 0.0))
        worst = _control_rate_check(
            timing,
            hermite,
            robot,
            limits,
            dt,
            (velocity_margin, acceleration_margin, torque_margin),
        )
        largest = max(worst.values(), default=0.0)
        if largest <= 1 + CHECK_TOLERANCE:
            return TimeOptimalProfile(timing, path.s.copy(), scale, worst, time.perf_counter() - t0)
        scale /= largest * (1 + CHECK_TOLERANCE)
    raise InvalidParameter(
        f"the profile still passes a limit between grid points after {MAX_RESOLVES} "
        "rescalings; use a finer grid",
        name="grid",
    )


def _infeasible(K, start_speed: float, end_speed: float) -> InvalidParameter:
    if K is None or not np.all(np.isfinite(K)):
        return InvalidParameter(
            f"no profile along the path can end at {end_speed:g} m/s within the "
            "limits (the path is not controllable; lower end_speed or relax the limits)",
            name="end_speed",
        )
    top = math.sqrt(max(float(K[0, 1]), 0.0))
    return InvalidParameter(
        f"{start_speed:g} m/s is beyond what the limits allow at the start of the "
        f"path (at most {top:.4g} m/s); lower start_speed or relax the limits",
        name="start_speed",
    )


def _profile(s: np.ndarray, sd: np.ndarray) -> PiecewiseQuadratic:
    """Times of the grid points for constant acceleration between them: dt_i = 2 ds_i /
    (sd_i + sd_{i+1})."""
    ds = np.diff(s)
    speed = sd[1:] + sd[:-1]
    if np.any(speed <= 0):
        raise InvalidParameter(
            "the profile stops inside the path (a zero speed at two "
            "neighbouring grid points); the limits leave no motion there",
            name=("start_speed", "end_speed"),
        )
    t = np.r_[0.0, np.cumsum(2 * ds / speed)]
    return PiecewiseQuadratic(t, s, sd)


def _control_rate_check(timing, hermite, robot, limits, dt, margins) -> dict[str, float]:
    """The largest ratio to each margin-scaled limit (not rescaled: the limits the profile
    must keep), sampled every dt along the profile (at most :data:`MAX_CHECK_SAMPLES`)."""
    period = max(dt, timing.duration / MAX_CHECK_SAMPLES)
    times = np.r_[np.arange(0.0, timing.duration, period), timing.duration]
    s, sd, sdd = timing.sample(times)
    s = np.clip(s, timing.s[0], timing.s[-1])
    q, d1, d2 = hermite(s), hermite(s, 1), hermite(s, 2)
    v = d1 * sd[:, None]
    a = d1 * sdd[:, None] + d2 * (sd**2)[:, None]
    worst = {}
    if limits.velocity is not None:
        worst["velocity"] = float(np.max(np.abs(v) / (margins[0] * limits.velocity)))
    if limits.acceleration is not None:
        worst["acceleration"] = float(np.max(np.abs(a) / (margins[1] * limits.acceleration)))
    if limits.torque is not None:
        model, data = robot.model, robot.model.createData()
        tau = np.array(
            [pin.rnea(model, data, qk, vk, ak) for qk, vk, ak in zip(q, v, a, strict=True)]
        )
        worst["torque"] = float(np.max(np.abs(tau) / (margins[2] * limits.torque)))
    return worst


class TimeOptimal(TimingLaw):
    """The fastest s_d(t) from s0 over ``distance`` along the path that the arm can follow
    within its limits (:func:`solve_time_optimal`); s_d holds at s0 + distance afterwards (or
    goes on at ``end_speed``).

    The law depends on the arm and the path it times, so it is solved by :meth:`prepare`
    once the kinematic stage exists (:func:`pfollow.io.experiment.build_experiment` calls it);
    the solution is cached by its inputs, in memory and under ``pfollow``'s cache folder.

    Args:
        distance: arc length to traverse [m] > 0, from s0.
        s0: where to start [m]; None: the foot point of the run's q0.
        velocity_limits, torque_limits: ``"urdf"``, ``"none"`` or one number per joint
            [rad/s, m/s] and [N m, N]. acceleration_limits: ``"none"`` or one per joint.
        velocity_margin, acceleration_margin, torque_margin: fractions in (0, 1] of each limit
            that the profile may use (``torque_margin`` 0.8 keeps 20 % for the feedback and
            for unknown parameters).
        start_speed, end_speed: s_d' at the ends [m/s] >= 0.
        grid: the number of intervals of the grid of s.
    """

    def __init__(
        self,
        distance: float,
        s0: float | None = None,
        velocity_limits="urdf",
        acceleration_limits="none",
        torque_limits="urdf",
        velocity_margin: float = 0.95,
        acceleration_margin: float = 1.0,
        torque_margin: float = 0.8,
        start_speed: float = 0.0,
        end_speed: float = 0.0,
        grid: int = 200,
    ):
        self.distance = _number("distance", distance, positive=True)
        if self.distance > MAX_DISTANCE:
            raise InvalidParameter(
                f"{self.distance:g} m is more than the {MAX_DISTANCE:g} m that a walk "
                f"of {MAX_POINTS} steps of {WALK_STEP} m covers; time a shorter stretch",
                name="distance",
            )
        self.s0 = None if s0 is None else _number("s0", s0)
        for name, value in (
            ("velocity_margin", velocity_margin),
            ("acceleration_margin", acceleration_margin),
            ("torque_margin", torque_margin),
        ):
            if not (math.isfinite(value) and 0 < value <= 1):
                raise InvalidParameter(f"{value!r} must be in (0, 1]", name=name)
        self.margins = (float(velocity_margin), float(acceleration_margin), float(torque_margin))
        self.start_speed = _number("start_speed", start_speed, nonnegative=True)
        self.end_speed = _number("end_speed", end_speed, nonnegative=True)
        if isinstance(grid, bool) or int(grid) != grid or not (2 <= grid <= MAX_GRID):
            raise InvalidParameter(
                f"{grid!r} must be a whole number from 2 to {MAX_GRID}", name="grid"
            )
        self.grid = int(grid)
        self.limit_specs = (velocity_limits, torque_limits, acceleration_limits)
        self.profile: TimeOptimalProfile | None = None
        self.path: JointPath | None = None
        self.limits: JointLimits | None = None

    def prepare(self, stage, q0, s0_hint: float = 0.0, dt: float = 1e-3) -> None:
        """Solve the profile for ``stage`` (its robot is the controller's model) from q0,
        for a control period ``dt`` [s]."""
        if not (isinstance(dt, int | float) and math.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"{dt!r} must be a finite number > 0 [s]", name="dt")
        robot = stage.robot
        velocity, torque, acceleration = self.limit_specs
        self.limits = joint_limits(
            robot, velocity=velocity, torque=torque, acceleration=acceleration
        )
        start = self.s0
        if start is None:
            start = project(stage.curve, robot.tool_position(np.asarray(q0, float)), s0_hint)
        end = start + self.distance
        s_max = stage.curve.s_max
        if math.isfinite(s_max) and end > s_max:
            if end - s_max > END_TOLERANCE * max(1.0, abs(s_max)):
                raise InvalidParameter(
                    f"s0 + distance = {end:.6g} m is past the path's end (s = {s_max:.6g} m) "
                    f"by {_length_in_words(end - s_max)}; at most {s_max - start:.6g} m from "
                    f"s0 = {start:.6g} m",
                    name="distance",
                )
            end = s_max  # the remaining length, given to round-off (the foot point of q0)
        functions = JointPathFunctions(stage)
        step = min(self.distance / self.grid, WALK_STEP)
        walked = walk_path(functions, q0, start, end, step)
        if not walked.complete:
            reach = f"; at most {walked.s[-1] - start:.6g} m from s0" if len(walked) else ""
            raise InvalidParameter(f"{walked.stopped}{reach}", name="distance")
        path = resample(functions, walked, np.linspace(start, end, self.grid + 1))
        key = _key(path, self.limits, dt, self.margins, self.start_speed, self.end_speed)
        profile = _MEMORY.get(key) or _load(key)
        if profile is not None:
            profile = replace(profile, solve_time=0.0, cached=True)
        else:
            profile = solve_time_optimal(
                path, robot, self.limits, dt, self.start_speed, self.end_speed, *self.margins
            )
            _store(key, profile)
        _MEMORY[key] = profile
        self.profile = profile
        self.path = path  # the joint path walked on the profile's grid

    def expression(self, t):
        if self.profile is None:
            raise InvalidParameter(
                "the time-optimal law is solved for an arm and a path first "
                "(TimeOptimal.prepare(stage, q0))",
                name="timing",
            )
        return self.profile.timing.expression(t)

    def __repr__(self) -> str:
        done = "" if self.profile is None else f", {self.profile.traversal_time:.4g} s"
        return f"TimeOptimal(distance={self.distance:g} m{done})"


def _length_in_words(length: float) -> str:
    """A length [m] as a reader says it: in mm below 1 m, in um below 1 mm."""
    if length >= 1.0:
        return f"{length:.4g} m"
    if length >= 1e-3:
        return f"{length * 1e3:.4g} mm"
    return f"{length * 1e6:.4g} um"


def _number(name: str, value, positive=False, nonnegative=False) -> float:
    value = float(value)
    ok = math.isfinite(value) and (not positive or value > 0) and (not nonnegative or value >= 0)
    if not ok:
        what = "> 0" if positive else ">= 0" if nonnegative else "finite"
        raise InvalidParameter(f"{value!r} must be a finite number {what}", name=name)
    return value


def _key(path: JointPath, limits: JointLimits, dt, margins, start_speed, end_speed) -> str:
    h = hashlib.sha256(b"pfollow-time-optimal-1")
    for array in (path.s, path.q, path.dq_ds, path.d2q_ds2):
        h.update(np.ascontiguousarray(array, dtype=float).tobytes())
    for lim in (limits.velocity, limits.acceleration, limits.torque):
        h.update(b"-" if lim is None else np.asarray(lim, float).tobytes())
    h.update(repr((float(dt), margins, start_speed, end_speed)).encode())
    return h.hexdigest()[:32]


def _cache_file(key: str) -> Path:
    return cache_dir() / "time_optimal" / f"{key}.npz"


def _load(key: str) -> TimeOptimalProfile | None:
    try:
        with np.load(_cache_file(key)) as f:
            timing = PiecewiseQuadratic(f["t"], f["s"], f["s_dot"])
            worst = dict(zip(f["worst_names"].tolist(), f["worst"].tolist(), strict=True))
            profile = TimeOptimalProfile(timing, f["grid"], float(f["scale"]), worst, 0.0)
    except (OSError, KeyError, ValueError, InvalidParameter):
        return None
    mark_used(_cache_file(key))
    return profile


def _store(key: str, profile: TimeOptimalProfile) -> None:
    """Save atomically (a temporary file renamed); a cache that cannot be written is skipped."""
    keep_in_cache(
        _cache_file(key),
        lambda f: np.savez(
            f,
            t=profile.timing.t,
            s=profile.timing.s,
            s_dot=profile.timing.s_dot,
            grid=profile.grid,
            scale=profile.limit_scale,
            worst_names=np.array(list(profile.worst)),
            worst=np.array(list(profile.worst.values()), dtype=float),
        ),
    )


JointLimitSpec = Literal["urdf", "none"] | list[float]


class TimeOptimalTiming(Section):
    """``timing.kind: time_optimal``: the fastest s_d(t) within the arm's limits (toppra)."""

    kind: Literal["time_optimal"]
    distance: float = Field(gt=0)
    s0: float | None = None
    velocity_limits: JointLimitSpec = "urdf"
    acceleration_limits: Literal["none"] | list[float] = "none"
    torque_limits: JointLimitSpec = "urdf"
    velocity_margin: float = Field(0.95, gt=0, le=1)
    acceleration_margin: float = Field(1.0, gt=0, le=1)
    torque_margin: float = Field(0.8, gt=0, le=1)
    start_speed: float = Field(0.0, ge=0)
    end_speed: float = Field(0.0, ge=0)
    grid: int = Field(200, ge=2, le=MAX_GRID)


register(
    "timing",
    TimeOptimalTiming,
    lambda c, ctx: TimeOptimal(
        c.distance,
        c.s0,
        c.velocity_limits,
        c.acceleration_limits,
        c.torque_limits,
        c.velocity_margin,
        c.acceleration_margin,
        c.torque_margin,
        c.start_speed,
        c.end_speed,
        c.grid,
    ),
)
