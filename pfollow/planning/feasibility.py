"""What a path and its timing law ask of the arm, found without simulating the dynamics.

:func:`plan_path` walks the joint path (:mod:`.walk`) over the arc length that a run covers,
from the foot point of q0 to where s_d(t) goes, and sets against the arm's limits what
following it at the timing law's speed takes: the joint positions, the joint speeds
q' s_d', and the torque of the controller's model, tau = rnea(q, q' s_d', q' s_d'' + q'' s_d'^2)
(Pinocchio's inverse dynamics). It reports the first place (s, and the time t at which s_d
reaches it) where the path leaves the reach, a singularity margin falls below its threshold,
or a limit is crossed, and the smallest margins along the way (:class:`PathPlan`). Given a
:class:`~pfollow.model.collision.CollisionModel`, it also sets the distance of every pair of
bodies (and of the arm to each obstacle) at each point of the walk against a contact margin,
and reports the first contact of each pair.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from ..control.kinematic import KinematicStage
from ..engines.rows import evaluate_samples
from ..exceptions import InvalidParameter, ProjectionError
from ..model.collision import CollisionModel, CollisionPair
from ..model.limits import JointLimits, joint_limits, per_joint_limits
from ..path.curves import project
from .walk import TIME_STEP_WEIGHT, JointPath, JointPathFunctions, walk_in_time, walk_path

__all__ = ["PathPlan", "PlanEvent", "default_limits", "plan_path"]

SINGULARITY_THRESHOLD = 0.05
"""The default smallest scale-free singularity margin (|det J| / prod |J_i|, the path form's
margin) that a plan accepts without a warning."""
MAX_WALK_POINTS = 10_000
"""The most points a plan walks on each side of s_start (about 2 s at worst)."""
MAX_TIME_SAMPLES = 200_001
"""The most samples of s_d(t) that a plan takes to find when s_d reaches each point."""
FAILURE_SLACK = 1.0
"""A run that fails up to this long [s] before s_d reaches a place where the path leaves the
reach or passes a singularity is taken to fail there (the tool may lead s_d)."""
EVENT_KINDS = (
    "reach", "singularity", "joint_limit", "velocity_limit", "torque_limit", "collision",
)  # fmt: skip


@dataclass(frozen=True)
class PlanEvent:
    """The first place along the path where one thing goes wrong."""

    kind: str
    """One of :data:`EVENT_KINDS`."""
    s: float
    """Arc length [m] (for ``reach``: the last point solved)."""
    t: float | None
    """When s_d reaches s [s], None if it never does within the run."""
    value: float
    """The quantity there (margin, position, speed or torque, in the joint's units; the
    distance [m] for ``collision``)."""
    limit: float
    """The threshold or limit it crosses (the contact margin [m] for ``collision``)."""
    joint: str | None = None
    """The joint, for limits; the margin's name for ``singularity``."""
    at_start: bool = False
    """For ``reach``: no configuration puts the tool on the path where the run starts."""
    pair: CollisionPair | None = None
    """For ``collision``: the two bodies (or a body and an obstacle)."""

    @property
    def when(self) -> str:
        """``s = 12.72 m (t = 254.4 s)``: where, and when s_d reaches it."""
        at = f"s = {self.s:.6g} m"
        return at + (f" (s_d reaches it at t = {self.t:.6g} s)" if self.t is not None else "")

    def describe(self) -> str:
        """One sentence saying what happens where."""
        if self.kind == "reach" and self.at_start:
            return (
                f"the path is out of the arm's reach from the start: no configuration puts the "
                f"tool on it at s = {self.s:.6g} m, the foot point of q0"
            )
        if self.kind == "reach":
            return f"the path leaves the arm's reach after {self.when}"
        if self.kind == "singularity":
            return (
                f"the {self.joint} singularity margin falls to {self.value:.3g} (below "
                f"{self.limit:.3g}) at {self.when}"
            )
        if self.kind == "collision" and self.pair is not None:
            what = "touch" if self.limit == 0 else f"come within {self.limit * 1e3:.3g} mm"
            return (
                f"{self.pair.first} and {self.pair.second} {what} (distance "
                f"{self.value * 1e3:.3g} mm) at {self.when}"
            )
        if self.kind == "joint_limit":
            return (
                f"joint {self.joint!r} reaches {self.value:.4g}, beyond its position limit "
                f"{self.limit:.4g}, at {self.when}"
            )
        what = "speed" if self.kind == "velocity_limit" else "torque"
        return (
            f"joint {self.joint!r} needs a {what} of {self.value:.4g}, beyond its limit "
            f"{self.limit:.4g}, at {self.when}"
        )


@dataclass(frozen=True)
class PathPlan:
    """The joint path of a run and what following it at the timing law's speed takes."""

    path: JointPath
    """q(s), dq/ds, d2q/ds2 and the margins, by increasing s."""
    t: np.ndarray
    """When s_d first reaches each point [s] (NaN where it never does within the run)."""
    s_dot: np.ndarray
    """s_d' there [m/s] (0 where NaN t)."""
    s_ddot: np.ndarray
    """s_d'' there [m/s^2] (0 where NaN t)."""
    velocity: np.ndarray
    """Joint speeds q' s_d' (N x nv) [rad/s, m/s]."""
    torque: np.ndarray
    """The controller's model's torque (N x nv) [N m, N]."""
    limits: JointLimits
    singularity_threshold: float
    s_start: float
    """The foot point of q0 [m]: where the run starts."""
    s_range: tuple[float, float]
    """The arc length the run's s_d covers [m]."""
    events: tuple[PlanEvent, ...] = field(default=())
    """The first event of each kind (per joint for limits, per pair for collisions), in order
    of s from s_start."""
    pairs: tuple[CollisionPair, ...] = ()
    """The pairs whose distances are checked (none without a collision model)."""
    distances: np.ndarray | None = None
    """The distance of each pair at each point (N x pairs) [m]; None without a collision
    model."""
    contact_margin: float = 0.0
    """The distance [m] at or below which a pair counts as in contact."""

    @property
    def feasible(self) -> bool:
        """No event along the walk: within reach, away from singularities, within limits (over
        the part walked, when :attr:`JointPath.truncated`)."""
        return not self.events

    @property
    def out_of_reach_at_start(self) -> bool:
        """No configuration puts the tool on the path where the run starts."""
        return len(self.path) == 0

    def first(self, *kinds: str) -> PlanEvent | None:
        """The earliest event of these kinds (by time, then by distance from s_start)."""
        found = [e for e in self.events if e.kind in kinds]
        if not found:
            return None
        return min(found, key=lambda e: (math.inf if e.t is None else e.t, abs(e.s - self.s_start)))

    def smallest_margins(self) -> dict[str, tuple[float, float]]:
        """(the smallest value, the s where it is) of each singularity margin."""
        out = {}
        for name, m in self.path.margins.items():
            if len(m):
                k = int(np.argmin(m))
                out[name] = (float(m[k]), float(self.path.s[k]))
        return out

    def smallest_distances(self) -> dict[CollisionPair, tuple[float, float]]:
        """(the smallest distance [m], the s where it is [m]) of each pair."""
        if self.distances is None or not len(self.path):
            return {}
        k = np.argmin(self.distances, axis=0)
        return {
            pair: (float(self.distances[k[j], j]), float(self.path.s[k[j]]))
            for j, pair in enumerate(self.pairs)
        }

    def worst_ratios(self) -> dict[str, np.ndarray]:
        """max |speed| / limit and max |torque| / limit per joint, over the points that s_d
        reaches (``velocity``, ``torque``; a key only where the limit is checked)."""
        out = {}
        reached = np.isfinite(self.t)
        for key, values, lim in (
            ("velocity", self.velocity, self.limits.velocity),
            ("torque", self.torque, self.limits.torque),
        ):
            if lim is not None and reached.any():
                out[key] = np.max(np.abs(values[reached]) / lim, axis=0)
        return out

    def cause_of_failure(self, t: float) -> str | None:
        """Why a run that failed at time t [s] failed, if the plan explains it: the path
        leaving the reach and the singularity on the way there, where s_d gets by then (at
        most :data:`FAILURE_SLACK` after t); None otherwise."""
        found = [
            e for e in (self.first("reach"), self.first("singularity"))
            if e is not None and (e.at_start or (e.t is not None and e.t <= t + FAILURE_SLACK))
        ]  # fmt: skip
        return "; ".join(e.describe() for e in found) or None

    def summary(self) -> str:
        """The plan in a few lines."""
        lo, hi = self.s_range
        lines = [
            f"joint path: {len(self.path)} points over s = {self.path.s[0]:.6g} .. "
            f"{self.path.s[-1]:.6g} m (the run starts at s = {self.s_start:.6g} m; s_d covers "
            f"{lo:.6g} .. {hi:.6g} m)"
            if len(self.path)
            else f"joint path: none (the run starts at s = {self.s_start:.6g} m)"
        ]
        if self.path.truncated:
            lines.append(f"not walked further: {self.path.stopped}; give a --step or --range")
        for name, (value, s) in self.smallest_margins().items():
            lines.append(f"smallest {name} margin: {value:.3g} at s = {s:.6g} m")
        smallest = self.smallest_distances()
        for obstacle in (False, True):
            among = [(d, s, p) for p, (d, s) in smallest.items() if p.obstacle == obstacle]
            if among:
                d, s, p = min(among, key=lambda x: x[0])
                lines.append(
                    f"smallest distance {'to an obstacle' if obstacle else 'between bodies'}:"
                    f" {d * 1e3:.3g} mm ({p.label}) at s = {s:.6g} m ({len(among)} pairs)"
                )
        for key, ratio in self.worst_ratios().items():
            j = int(np.argmax(ratio))
            lines.append(
                f"largest {key} / limit: {ratio[j]:.3g} ({self.limits.names[j]}); per joint "
                + ", ".join(f"{r:.3g}" for r in ratio)
            )
        if self.feasible:
            lines.append(
                "feasible: within reach, margins and limits along the whole run"
                + (", without contact" if self.distances is not None else "")
            )
        for event in self.events:
            lines.append(f"{event.kind}: {event.describe()}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        """The plan as plain data (numbers, lists; None for NaN) for ``--json``."""
        p = self.path
        lim = self.limits
        data = {
            "feasible": self.feasible,
            "s_start": self.s_start,
            "s_range": list(self.s_range),
            "singularity_threshold": self.singularity_threshold,
            "stopped": p.stopped,
            "joints": list(lim.names),
            "events": [
                {
                    "kind": e.kind,
                    "s": e.s,
                    "t": e.t,
                    "joint": e.joint,
                    "value": e.value,
                    "limit": e.limit,
                    "at_start": e.at_start,
                    "pair": None if e.pair is None else [e.pair.first, e.pair.second],
                    "message": e.describe(),
                }
                for e in self.events
            ],
            "smallest_margins": {
                k: {"value": v, "s": s} for k, (v, s) in self.smallest_margins().items()
            },
            "worst_ratios": self.worst_ratios(),
            "collisions": None
            if self.distances is None
            else {
                "margin": self.contact_margin,
                "pairs": [
                    {
                        "first": p.first,
                        "second": p.second,
                        "obstacle": p.obstacle,
                        "smallest": d,
                        "s": s,
                    }
                    for p, (d, s) in self.smallest_distances().items()
                ],
            },
            "limits": {
                "lower": lim.lower,
                "upper": lim.upper,
                "velocity": lim.velocity,
                "torque": lim.torque,
            },
            "samples": {
                "s": p.s,
                "t": self.t,
                "q": p.q,
                "dq_ds": p.dq_ds,
                "d2q_ds2": p.d2q_ds2,
                "velocity": self.velocity,
                "torque": self.torque,
                "margins": p.margins,
                "distances": self.distances,
            },
        }
        return _plain(data)


def _plain(x):
    """``x`` with arrays as lists and every non-finite number as None (strict JSON)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, list | tuple):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return _plain(x.tolist())
    if isinstance(x, float | np.floating):
        return float(x) if math.isfinite(x) else None
    return x


def plan_path(
    stage: KinematicStage,
    q0,
    duration: float,
    dt: float,
    limits: JointLimits | None = None,
    s0_hint: float = 0.0,
    step: float = 0.01,
    singularity_threshold: float = SINGULARITY_THRESHOLD,
    s_range: tuple[float, float] | None = None,
    functions: JointPathFunctions | None = None,
    max_points: int = MAX_WALK_POINTS,
    collisions: CollisionModel | None = None,
    contact_margin: float = 0.0,
) -> PathPlan:
    """Walk the joint path of ``stage`` over a run of ``duration`` [s] from q0, and set what
    it asks against ``limits`` (the URDF's position limits, and the URDF's speed and torque
    limits where it has them, when not given).

    Args:
        stage: the kinematic stage (its robot is the controller's model; its timing law s_d).
        q0: the run's initial configuration; the walk starts from its foot point.
        duration, dt: the run's length and control period [s] (s_d is sampled at dt, at most
            :data:`MAX_TIME_SAMPLES` times).
        s0_hint: where the projection of q0 starts looking (``simulation.s0``) [m].
        step: the walk's largest step in s [m].
        singularity_threshold: the smallest singularity margin accepted without an event.
        s_range: the arc length to walk [m] instead of the run's (from the foot point of q0).
        functions: the stage's walk functions, if already built.
        max_points: the most points of each walk (ahead of s_start, and behind it): a bound
            on the plan's time; a walk cut there says so (:attr:`PathPlan.summary`).
        collisions: the arm's collision geometry and obstacles: every pair's distance at
            every point of the walk (between points, a contact may pass unseen: the walk's
            step bounds each joint's move to 0.25 rad and s's to ``step``).
        contact_margin: the distance [m] at or below which a pair is in contact.
    """
    for name, value in (("duration", duration), ("dt", dt), ("step", step)):
        if not (math.isfinite(value) and value > 0):
            raise InvalidParameter(f"{value!r} must be a finite number > 0", name=name)
    if not (math.isfinite(contact_margin) and contact_margin >= 0):
        raise InvalidParameter(f"{contact_margin!r} must be a number >= 0 [m]", name="margin")
    if not (math.isfinite(singularity_threshold) and 0 <= singularity_threshold < 1):
        raise InvalidParameter(
            f"{singularity_threshold!r} must be in [0, 1)", name="singularity_threshold"
        )
    robot = stage.robot
    limits = default_limits(robot) if limits is None else limits
    functions = JointPathFunctions(stage) if functions is None else functions
    q0 = np.asarray(q0, dtype=float)
    try:
        s_start = project(stage.curve, robot.tool_position(q0), s0_hint)
    except ProjectionError:
        s_start = s0_hint
    times, s_d = _timing_samples(stage, duration, dt)
    lo, hi = (float(s_d.min()), float(s_d.max())) if s_range is None else map(float, s_range)
    rate = time_walk_rate(stage)
    if s_range is None and rate is not None:  # a redundant arm: the run's own flow
        max_step = min(0.05, TIME_STEP_WEIGHT / rate) if rate > 0 else 0.05
        path = walk_in_time(functions, q0, duration, step, max_step, max_points=max_points)
        pieces = [path]
        t, velocity, accel = (np.asarray(x) for x in (path.t, path.velocity, path.acceleration))
        s_dot, s_ddot = _timing_rates(stage, t)
    else:
        if s_range is not None:
            s_start = min(max(s_start, lo), hi)
        ahead = walk_path(functions, q0, s_start, max(hi, s_start), step, max_points=max_points)
        pieces = [ahead]
        if lo < s_start and len(ahead):
            behind = walk_path(functions, ahead.q[0], s_start, lo, step, max_points=max_points)
            pieces.insert(0, behind)
        path = _joined(pieces)
        t = _first_times(path.s, times, s_d)
        reached = np.isfinite(t)
        rates = _timing_rates(stage, np.where(reached, t, 0.0))
        s_dot = np.where(reached, rates[0], 0.0)
        s_ddot = np.where(reached, rates[1], 0.0)
        velocity = path.dq_ds * s_dot[:, None]
        accel = path.dq_ds * s_ddot[:, None] + path.d2q_ds2 * (s_dot**2)[:, None]
    torque = np.array(
        [robot.inverse_dynamics(q, v, a) for q, v, a in zip(path.q, velocity, accel, strict=True)]
    )
    torque = torque.reshape(len(path), robot.nv)
    plan = PathPlan(path, t, s_dot, s_ddot, velocity, torque, limits, singularity_threshold,
                    float(s_start), (lo, hi))  # fmt: skip
    if collisions is not None:
        plan = replace(
            plan,
            pairs=collisions.pairs,
            distances=collisions.distances_along(path.q).reshape(len(path), len(collisions.pairs)),
            contact_margin=float(contact_margin),
        )
    return replace(plan, events=_events(plan, pieces, times, s_d))


def time_walk_rate(stage: KinematicStage) -> float | None:
    """The null-space flow's rate [1/s] (:meth:`~pfollow.control.redundancy.NullSpace.rate`)
    where the plan of ``stage`` walks in time (:func:`~.walk.walk_in_time`): a redundant arm
    with an objective, whose joint path depends on the timing law, on a law planned before the
    run (a governed law's s_d depends on the run: walked along s); None where it walks
    along s."""
    null_space = getattr(stage, "null_space", None)
    if null_space is None or not null_space.terms or hasattr(stage.timing, "state_symbols"):
        return None
    return null_space.rate(stage.robot)


def default_limits(robot, torque: np.ndarray | None = None) -> JointLimits:
    """The URDF's position limits, its speed limits where it has them for every joint, and
    ``torque`` [N m, N] (when None, the URDF's effort limits where it has them all)."""

    def usable(attribute: str) -> str | None:
        try:
            per_joint_limits(robot, "urdf", attribute, attribute)
        except InvalidParameter:
            return None
        return "urdf"

    spec = usable("effortLimit") if torque is None else list(torque)
    return joint_limits(robot, velocity=usable("velocityLimit"), torque=spec)


def _timing_samples(stage: KinematicStage, duration: float, dt: float):
    n = int(min(math.floor(duration / dt) + 1, MAX_TIME_SAMPLES))
    times = np.linspace(0.0, duration, max(n, 2))
    t = ca.SX.sym("t")
    f = ca.Function("pfollow_plan_timing", [t], [stage.symbolic_planned_arc_length(t).s])
    (s_d,) = evaluate_samples(f, times)
    return times, s_d


def _timing_rates(stage: KinematicStage, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t = ca.SX.sym("t")
    sample = stage.symbolic_planned_arc_length(t)
    f = ca.Function("pfollow_plan_rates", [t], [sample.s_dot, sample.s_ddot])
    s_dot, s_ddot = evaluate_samples(f, times)
    return s_dot, s_ddot


def _first_times(s: np.ndarray, times: np.ndarray, s_d: np.ndarray) -> np.ndarray:
    """The first time at which s_d reaches each s (linear between samples), NaN if never."""
    out = np.full(len(s), np.nan)
    for sign in (1.0, -1.0):  # ahead of s_d(0) along its running maximum, behind: its minimum
        run = np.maximum.accumulate(sign * s_d)
        side = sign * (s - s_d[0]) >= 0
        target = sign * s[side]
        k = np.searchsorted(run, target, side="left")
        found = k < len(run)
        k = np.clip(k, 1, len(run) - 1)
        x0, x1 = run[k - 1], run[k]
        w = np.where(x1 > x0, (target - x0) / np.where(x1 > x0, x1 - x0, 1.0), 1.0)
        t = times[k - 1] + np.clip(w, 0.0, 1.0) * (times[k] - times[k - 1])
        t = np.where(target <= run[0], times[0], t)
        idx = np.flatnonzero(side)
        out[idx] = np.where(found, t, np.nan)
    return out


def _joined(pieces: list[JointPath]) -> JointPath:
    """One joint path by increasing s from a walk behind s_start (reversed) and one ahead."""
    if len(pieces) == 1:
        return pieces[0]
    behind, ahead = pieces
    order = slice(None, 0, -1)  # reversed, without the shared first point

    def cat(a, b):
        return np.concatenate([a[order], b])

    return JointPath(
        cat(behind.s, ahead.s),
        cat(behind.q, ahead.q),
        cat(behind.dq_ds, ahead.dq_ds),
        cat(behind.d2q_ds2, ahead.d2q_ds2),
        {k: cat(behind.margins[k], ahead.margins[k]) for k in ahead.margins},
        cat(behind.residual, ahead.residual),
        ahead.target,
        ahead.stopped or behind.stopped,
    )


def _events(plan: PathPlan, pieces, times, s_d) -> tuple[PlanEvent, ...]:
    path, events = plan.path, []
    order = np.argsort(np.abs(path.s - plan.s_start), kind="stable")  # outward from s_start

    def at(k: int) -> tuple[float, float | None]:
        tk = plan.t[k]
        return float(path.s[k]), (None if not math.isfinite(tk) else float(tk))

    for piece in pieces:
        if piece.stopped is not None and not piece.truncated:
            if len(piece):
                s_last = float(piece.s[-1])
                tl = _first_times(np.array([s_last]), times, s_d)[0]
                t_last = None if not math.isfinite(tl) else float(tl)
                events.append(PlanEvent("reach", s_last, t_last, math.nan, math.nan))
            else:
                events.append(
                    PlanEvent("reach", plan.s_start, 0.0, math.nan, math.nan, at_start=True)
                )
    for name, margin in path.margins.items():
        below = np.flatnonzero(margin[order] < plan.singularity_threshold)
        if below.size:
            k = int(order[below[0]])
            s, t = at(k)
            events.append(
                PlanEvent("singularity", s, t, float(margin[k]), plan.singularity_threshold, name)
            )
    lim = plan.limits
    reached = np.isfinite(plan.t)
    for j, joint in enumerate(lim.names):
        checks = []  # (kind, the values along the path, where they pass the bound, bound)
        if math.isfinite(lim.lower[j]):
            qj = path.q[:, lim.q_index[j]]
            checks.append(("joint_limit", qj, qj < lim.lower[j], lim.lower[j]))
            checks.append(("joint_limit", qj, qj > lim.upper[j], lim.upper[j]))
        for kind, values, bound in (
            ("velocity_limit", plan.velocity[:, j], lim.velocity),
            ("torque_limit", plan.torque[:, j], lim.torque),
        ):
            if bound is not None:
                checks.append((kind, values, reached & (np.abs(values) > bound[j]), bound[j]))
        first: dict[str, tuple[int, float, float]] = {}
        for kind, values, bad, bound in checks:
            hits = np.flatnonzero(bad[order])
            if hits.size and (kind not in first or hits[0] < first[kind][0]):
                k = int(order[hits[0]])
                first[kind] = (int(hits[0]), float(values[k]), float(bound))
        for kind, (pos, value, crossed) in first.items():
            s, t = at(int(order[pos]))
            events.append(PlanEvent(kind, s, t, value, crossed, joint))
    if plan.distances is not None:
        for j, pair in enumerate(plan.pairs):
            hits = np.flatnonzero(plan.distances[order, j] <= plan.contact_margin)
            if hits.size:
                k = int(order[hits[0]])
                s, t = at(k)
                d = float(plan.distances[k, j])
                events.append(PlanEvent("collision", s, t, d, plan.contact_margin, pair=pair))
    return tuple(
        sorted(events, key=lambda e: (math.inf if e.t is None else e.t, abs(e.s - plan.s_start)))
    )
