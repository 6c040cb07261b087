"""Closed-loop simulation of a plant under a path-following controller."""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, NamedTuple

import numpy as np

from ..control import PathFollowingController
from ..engines.compiled import CompiledEngine
from ..engines.events import JOINT_EVENTS
from ..engines.loop import LoopSettings
from ..engines.pinocchio import PinocchioEngine
from ..engines.rows import split_rows
from ..engines.series import RECORDED, width, with_recorded_series
from ..engines.stability import DampingBound, damping_bound
from ..exceptions import (
    InvalidParameter,
    ModelError,
    NoSymbolicForm,
    PfollowError,
    ProjectionError,
    SimulationError,
)
from ..model.plant import Plant
from .engine_report import EngineReport

INTEGRATORS = ("rk4", "euler")
"""``rk4``: classical fixed-step Runge-Kutta; ``euler``: semi-implicit (symplectic) Euler."""
ENGINES = ("pinocchio", "compiled", "auto")
"""``pinocchio``: step by step in Python on Pinocchio (the reference); ``compiled``: the whole
loop as one CasADi function, generated as C where a compiler is found
(:mod:`pfollow.engines.compiled`); ``auto``: compiled if every stage has a symbolic form,
else pinocchio."""
MAX_STEPS = 10**10
"""The most steps one run may take (about three hours at 1 us a step)."""
CONTROL_MODES = ("continuous", "sampled")
"""``continuous``: the controller is evaluated at every integrator stage (the paper's Simulink
runs); ``sampled``: once per step, its torque and estimate rate held over the step."""


class RunPlan(NamedTuple):
    """The size of a run, known before it starts."""

    n_steps: int
    samples: int
    """Recorded samples (every ``record_every``-th step, the first included)."""
    bytes: int
    """Memory the recorded samples take [bytes]."""


def memory_budget() -> int:
    """The most memory a run's recording may take [bytes]: a quarter of this machine's."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES") // 4
    except (ValueError, OSError, AttributeError):
        return 4 * 2**30


@dataclass
@with_recorded_series
class SimulationResult:
    """What a simulation produced, one row per recorded sample (also on failure): one array
    per recorded series (:data:`pfollow.engines.series.RECORDED`: ``t`` [s] (N,), ``q``
    (N, nq), ``v``, ``u`` [N m, N], ``theta_dot_ref`` (N, nv), ``xi``, ``xi_d`` [m], ``p``,
    ``r`` [m], ``orientation_error`` [rad] (N, 3), ``rotation`` (N, 3, 3), ``a_hat`` (N, k);
    docs/recording.md), then what the run says of itself."""

    if TYPE_CHECKING:  # the series' fields, added from the table

        def __getattr__(self, name: str) -> np.ndarray: ...

    estimate_names: tuple[str, ...] = ()
    status: str = "complete"
    """``complete``, ``failed`` or ``interrupted``."""
    error: PfollowError | None = None
    """The typed error that stopped a failed run."""
    wall_time: float = 0.0
    """Wall-clock duration of the run [s]."""
    saturated: np.ndarray | None = None
    """Per sample and joint, whether the command exceeded the torque limit (N, nv), or None."""
    saturation_time: np.ndarray | None = None
    """Per joint, how long the command was saturated [s], counted at every step."""
    saturation_start: np.ndarray | None = None
    """Per joint, when it first saturated [s] (NaN if never)."""
    beyond_limits: np.ndarray | None = None
    """Per sample and joint, whether q was outside the URDF's position limits (N, nv), or
    None when not watched (``plant.joint_limits: none``); the limits are not enforced."""
    limit_time: np.ndarray | None = None
    """Per joint, how long q was outside its limits [s], counted at every step."""
    limit_start: np.ndarray | None = None
    """Per joint, when it first left its limits [s] (NaN if never)."""
    engine: EngineReport = field(default_factory=EngineReport)
    """How the run was computed (:class:`~pfollow.simulation.engine_report.EngineReport`)."""
    q_measured: np.ndarray | None = None
    """(N, nq) the positions the controller measured (``plant.sensors``: quantised, noisy);
    None without sensors, where they are ``q``."""
    v_measured: np.ndarray | None = None
    """(N, nv) the velocities the controller measured; None without sensors."""

    @property
    def ok(self) -> bool:
        return self.status == "complete"

    def __repr__(self) -> str:
        e = self.e_xi[-1] if len(self.t) else np.full(3, np.nan)
        return (
            f"<SimulationResult {self.message}; {len(self.t)} samples, final e_xi "
            f"({e[0]:+.3e}, {e[1]:+.3e}, {e[2]:+.3e}) m>"
        )

    @property
    def message(self) -> str:
        if self.status == "complete":
            return "complete"
        if self.error is not None:
            return f"{self.status}: {self.error}"
        return f"{self.status} at t = {self.t[-1] if len(self.t) else 0.0:.6g} s"

    @property
    def s(self) -> np.ndarray:
        return self.xi[:, 0]

    @property
    def s_d(self) -> np.ndarray:
        return self.xi_d[:, 0]

    @property
    def e_xi(self) -> np.ndarray:
        """xi - xi_d [m]: (e_s, e2, e3)."""
        return self.xi - self.xi_d

    @property
    def e_dot(self) -> np.ndarray:
        """v - theta_dot_ref."""
        return self.v - self.theta_dot_ref

    def __len__(self) -> int:
        return len(self.t)


class Simulator:
    """Fixed-step simulation of ``plant`` under ``controller``.

    The state is (q, v, x), x the controller's (the estimates a_hat, then the law's internal
    states); the foot point s is recomputed by projection at every
    controller evaluation, warm-started at the previous one, so the condition
    (T, p - r(s)) = 0 never drifts. Every step checks that the state and the torque are
    finite; the controller checks that P J is invertible. Between the stages values travel
    in numpy buffers (docs/performance.md).

    Args:
        plant: the true robot.
        controller: the cascade.
        dt: time step [s].
        integrator: one of :data:`INTEGRATORS`.
        control: one of :data:`CONTROL_MODES`.
        engine: one of :data:`ENGINES`.
        use_compiler: for the compiled engine: True requires a C compiler, False runs
            CasADi's virtual machine, None uses a compiler where found.
        cache_key: for the compiled engine: a description of every input of ``plant`` and
            ``controller`` (the configuration and the contents of the files it names), under
            which what the engine traces and builds is kept between processes
            (:mod:`pfollow.engines.engine_cache`); empty (the default) keeps nothing. A key
            that misses an input would hand a changed arm the code of the old one, so only
            a caller that built both from the description should give one
            (:func:`pfollow.io.experiment.build_experiment` does).
    """

    def __init__(
        self,
        plant: Plant,
        controller: PathFollowingController,
        dt: float,
        integrator: str = "rk4",
        control: str = "continuous",
        engine: str = "pinocchio",
        use_compiler: bool | None = None,
        cache_key: str = "",
    ):
        if not (np.isfinite(dt) and dt > 0):
            raise InvalidParameter(f"{dt!r} must be a number > 0 [s]", name="dt")
        if integrator not in INTEGRATORS:
            raise InvalidParameter(f"{integrator!r} is not one of {INTEGRATORS}", name="integrator")
        if control not in CONTROL_MODES:
            raise InvalidParameter(f"{control!r} is not one of {CONTROL_MODES}", name="control")
        if engine not in ENGINES:
            raise InvalidParameter(f"{engine!r} is not one of {ENGINES}", name="engine")
        what = _stepped_in_python(plant)
        if what and control != "sampled":
            raise InvalidParameter(
                f"{control!r}: with {what} the torque is held over each control period, so the "
                "control must be 'sampled'",
                name="control",
            )
        if what and engine == "compiled":
            raise InvalidParameter(
                f"'compiled' does not step {what} yet (its C loop would call it); 'pinocchio' "
                "or 'auto' steps it, the controller from its expressions",
                name="engine",
            )
        self.plant = plant
        self.controller = controller
        self.engine = engine
        self.use_compiler = use_compiler
        self.cache_key = cache_key
        self._compiled: CompiledEngine | None = None
        self._pinocchio: PinocchioEngine | None = None
        self._fallback = ""
        self._damping_bound: DampingBound | None = None
        self.failure_cause: Callable[[float], str | None] | None = None
        """What explains a run that failed at time t [s], when something does (the path
        leaving the arm's reach there: set by :func:`pfollow.io.experiment.build_experiment`
        from the run's plan); it replaces the likely cause of the error."""
        self.dt = float(dt)
        self.integrator = integrator
        self.control = control

    def plan(self, duration: float, record_every: int = 1) -> RunPlan:
        """The number of steps and recorded samples of a run of ``duration`` [s], and their
        memory; refuses (:class:`InvalidParameter`) a run beyond :data:`MAX_STEPS` or whose
        recording would not fit in :func:`memory_budget`."""
        if not (isinstance(duration, int | float) and math.isfinite(duration) and duration >= 0):
            raise InvalidParameter(
                f"{duration!r} must be a finite number >= 0 [s]", name="duration"
            )
        if isinstance(record_every, bool) or not isinstance(record_every, int) or record_every < 1:
            raise InvalidParameter(f"{record_every!r} must be an integer >= 1", name="record_every")
        steps = duration / self.dt
        if steps > MAX_STEPS:
            raise InvalidParameter(
                f"{duration:g} s / {self.dt:g} s is "
                f"{steps:.3g} steps, more than one run takes ({MAX_STEPS:.0e}); shorten the "
                "run or raise dt",
                name=("duration", "dt"),
            )
        n_steps = round(steps)
        samples = n_steps // record_every + 1
        robot = self.plant.robot
        sizes = {"nq": robot.nq, "nv": robot.nv, "k": len(self.controller.estimate_names)}
        flags = len(self.plant.events) * robot.nv  # one byte each
        row = 8 * sum(width(sr.shape, sizes) for sr in RECORDED) + flags
        size = samples * row
        budget = memory_budget()
        if size > budget:
            raise InvalidParameter(
                f"recording {samples:.3g} samples of {row} bytes needs "
                f"{size / 2**30:.3g} GiB, more than {budget / 2**30:.3g} GiB (a quarter of this "
                "machine's memory); raise record_every, shorten duration or "
                "raise dt",
                name="record_every",
            )
        return RunPlan(n_steps, samples, size)

    def run(
        self,
        q0: Sequence[float] | np.ndarray,
        duration: float,
        v0: Sequence[float] | None = None,
        a_hat0: Sequence[float] | None = None,
        s0: float = 0.0,
        record_every: int = 1,
        progress: Callable[[float], None] | None = None,
    ) -> SimulationResult:
        """Simulate from (q0, v0) for ``duration`` [s] and return what was simulated.

        A failure (divergence, singular P J, lost projection) or Ctrl-C ends the run early:
        the result then holds every sample recorded until then, ``status`` says why and
        ``error`` is the typed exception with the time it happened. ``s0`` is the hint for
        the first projection. ``progress(t)`` is called at every recorded sample.
        """
        robot = self.plant.robot
        nq, nv = robot.nq, robot.nv
        q = _vector(q0, nq, "q0")
        v = np.zeros(nv) if v0 is None else _vector(v0, nv, "v0")
        a_hat = self.controller.initial_estimates() if a_hat0 is None else np.asarray(a_hat0, float)
        k = len(self.controller.estimate_names)
        if a_hat.shape != (k,):
            raise InvalidParameter(f"expected {k} values, got {a_hat.shape}", name="a_hat0")
        x = self.controller.initial_state(q, v, a_hat)  # the law's internal states after a_hat
        record_every = max(1, int(record_every))
        n_steps, _, _ = self.plan(duration, record_every)
        record_every = min(record_every, n_steps + 1)  # past the run's end: only t = 0
        compiled = self.compiled_engine()
        if compiled is not None:
            return self._run_compiled(compiled, q, v, x, s0, n_steps, record_every, progress)
        engine = self.pinocchio_engine()
        wall0 = time.perf_counter()
        run = engine.run(q, v, x, float(s0), n_steps, record_every, progress)
        wall = time.perf_counter() - wall0
        samples = split_rows(run.rows, engine.shapes)
        builds = engine.builds
        info = EngineReport(
            name="pinocchio",
            backend=builds[0].backend,
            compiler=builds[0].compiler,
            flags=builds[0].flags,
            build_time=sum(b.build_time for b in builds),
            cached=all(b.cached for b in builds),
            fallback=self._fallback or "",
        )
        result = self._result(samples, run, wall, info, run.event_steps, run.event_start)
        drive = self.plant.drive
        if run.measured is not None and drive is not None and drive.sensors is not None:
            result.q_measured, result.v_measured = run.measured
        return result

    def pinocchio_engine(self):
        """The :class:`~pfollow.engines.pinocchio.PinocchioEngine` of this simulator, built
        on first use (the compiled engine hands over to it where native code cannot say
        why a step failed)."""
        if self._pinocchio is None:
            self._pinocchio = PinocchioEngine(self.loop_settings())
        return self._pinocchio

    def _result(self, samples, run, wall_time, engine, steps, starts) -> SimulationResult:
        flags = {event.flags: samples.pop(event.flags) for event in JOINT_EVENTS}
        error = run.error
        if isinstance(error, SimulationError) and self.failure_cause is not None:
            reason = self.failure_cause(error.time)
            if reason:
                error = error.explained(f"cause: {reason} (pfollow plan shows the joint path)")
        result = SimulationResult(
            **samples,
            estimate_names=tuple(self.controller.estimate_names),
            status=run.status,
            error=error,
            wall_time=wall_time,
            engine=engine,
        )
        self._attach_events(result, flags, steps, starts)
        return result

    def compiled_engine(self):
        """The :class:`~pfollow.engines.compiled.CompiledEngine` of this simulator (built on
        first use), or None for the pinocchio engine. Under ``auto`` a stage without a
        symbolic form, or an arm the symbolic model does not match, selects pinocchio and
        the reason is kept in the result's ``engine.fallback``."""
        if self.engine == "pinocchio" or self._fallback:
            return None
        what = _stepped_in_python(self.plant)
        if what:
            self._fallback = f"the pinocchio engine steps {what}"
            return None
        if self._compiled is None:
            try:
                self._compiled = CompiledEngine(self.loop_settings(), self.pinocchio_engine)
            except (NoSymbolicForm, ModelError) as exc:
                if self.engine == "compiled":
                    raise
                self._fallback = str(exc)
                return None
        return self._compiled

    def _run_compiled(self, engine, q, v, x, s0, n_steps, record_every, progress):
        wall0 = time.perf_counter()
        kinematic = self.controller.kinematic  # the first foot point as the pinocchio engine
        try:  # finds it, with its sampled fallback, on the controller's model
            s_hint = kinematic.search_foot_point(kinematic.robot.tool_position(q), s0)
        except ProjectionError:
            s_hint = s0
        run = engine.run(q, v, np.asarray(x, float), s_hint, n_steps, record_every, progress)
        build = run.build
        info = EngineReport(
            name="compiled",
            backend=build.backend,
            compiler=build.compiler,
            flags=build.flags,
            build_time=build.build_time,
            symbolic_time=engine.symbolic_time,
            model_mismatch=max(engine.check.values()),
            cached=build.cached,
            traced=engine.traced,
            handovers=run.handovers,
        )
        wall = time.perf_counter() - wall0 - run.build_seconds
        return self._result(dict(run.samples), run, wall, info, run.event_steps, run.event_start)

    def _attach_events(self, result, flags: dict, steps: dict, starts: dict) -> None:
        """Set the result's per-joint events that the plant watches: per-sample flags, time
        flagged [s] from the step counts, first time [s]
        (:data:`pfollow.engines.events.JOINT_EVENTS`)."""
        for event in JOINT_EVENTS:
            if event.flags in self.plant.events:
                setattr(result, event.flags, flags[event.flags])
                setattr(result, event.time, steps[event.flags] * self.dt)
                setattr(result, event.start, starts[event.flags])

    def loop_settings(self) -> LoopSettings:
        """What the engines' loops are configured with
        (:class:`~pfollow.engines.loop.LoopSettings`)."""
        return LoopSettings(
            plant=self.plant, controller=self.controller, dt=self.dt,
            integrator=self.integrator, control=self.control, use_compiler=self.use_compiler,
            likely_cause=self.likely_cause, cache_key=self.cache_key,
        )  # fmt: skip

    def damping_bound(self) -> DampingBound:
        """The stability bound of the e_dot loop for this plant, Kd, dt and integrator
        (:func:`pfollow.engines.stability.damping_bound`), computed once."""
        if self._damping_bound is None:
            self._damping_bound = damping_bound(
                self.plant.robot, self.controller.dynamic.Kd, self.dt, self.integrator,
                self.control,
            )  # fmt: skip
        return self._damping_bound

    def likely_cause(self) -> str:
        """Why a run of this simulator would diverge: the damping beyond its bound, else the
        other gains or the step."""
        bound = self.damping_bound()
        if not bound.stable:
            return f"likely cause: the damping gain Kd: {bound.describe()}"
        return (
            f"the damping is within its stability bound (dt lambda_max(M^-1 Kd) = "
            f"{bound.value:.3g} < {bound.limit:.3g}); likely cause: Gamma (adaptation) or Kp "
            "too large for this arm, or dt too long (docs/config.md, choosing gains)"
        )


def _vector(value, n: int, name: str) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n,):
        raise InvalidParameter(f"expected {n} values, got {np.shape(value)}", name=name)
    if not np.all(np.isfinite(arr)):
        raise InvalidParameter(f"{arr.tolist()} has non-finite values", name=name)
    return arr.copy()


def _stepped_in_python(plant: Plant) -> str:
    """What of ``plant`` only the pinocchio engine steps (a MuJoCo plant, a drive), in words;
    "" for none."""
    parts = []
    if plant.physics is not None:
        parts.append("a MuJoCo plant")
    if plant.drive is not None:
        parts.append("a drive (plant.sensors, plant.delay_samples, plant.actuator)")
    return " and ".join(parts)
