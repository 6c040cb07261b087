"""The compiled engine: the whole closed loop as one CasADi function, run in chunks.

One *step* evaluates the controller (projection by a fixed number of Newton iterations,
kinematic stage, dynamic stage) and the plant, and advances (q, v, x) by the configured
integrator, exactly as :class:`~pfollow.Simulator` does. A *block* records one sample and
takes ``record_every`` steps; a *chunk* is a fixed number of blocks (``mapaccum``), one call of
the generated code. Between chunks Python updates the progress bar and sees Ctrl-C, so an
interrupted run keeps every sample up to its last chunk.

No exception can rise inside native code, so the state carries its health: every step
computes a status code (:class:`StepHealth`) and the first unhealthy step freezes the state.
The Python side then evaluates that step once more with the Pinocchio engine: if it raises,
that is the run's error, the same the ``pinocchio`` engine raises at the same time; if it does
not (its projection falls back to a sampled search, which native code cannot do), Python
takes the steps up to the next recorded sample and the compiled loop resumes from there.

State layout: q (nq), v (nv), the controller's state x (k: the estimates a_hat, then the law's
internal states), s_hint, step index i, last step index n, status,
then per joint event (:data:`pfollow.engines.events.JOINT_EVENTS`) the per-joint flagged
step counts (nv) and first flagged times (nv, -1 if never).
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import IntFlag
from typing import TYPE_CHECKING, Any, NamedTuple

import casadi as ca
import numpy as np

from ..constants import LiftedConstants, lift_constants
from ..exceptions import (
    EngineError,
    NonFiniteState,
    PfollowError,
    SimulationError,
    as_simulation_error,
)
from ..interface import margins_below
from ..interrupts import interruptible, raise_held
from .arm import CheckedArms
from .cascade import all_finite, controller_function
from .codegen import Build, build, find_compiler, toolchain
from .engine_cache import (
    CachedChunk,
    CachedEngine,
    engine_digest,
    load_engine,
    load_function,
    store_function,
)
from .events import JOINT_EVENTS
from .loop import LoopSettings, count_events, diverged, euler_step, rk4_step, warm_start
from .rows import BufferedFunction, row, row_shapes, split_rows
from .series import RECORDED_OUTPUTS
from .signals import COMPILED_STATE, Sig, event_count, event_start, signal_shape

if TYPE_CHECKING:
    from .pinocchio import PinocchioEngine


class StepHealth(IntFlag):
    """The health of a step of the compiled loop, the state's ``status``: 0 when healthy (not
    the exported controller's sample status, :data:`pfollow.export.STATUS_BITS`, whose bits
    mean other things). Which margin was singular, and why, the Pinocchio engine says when it
    evaluates that step again (:meth:`CompiledEngine._error`)."""

    PROJECTION = 1
    """the projection onto the path did not converge"""
    SINGULAR = 2
    """a singularity margin (any line ``margin_<name>`` of the kinematic outputs) is below the
    tolerance"""
    COMMAND = 8
    """the control torque or the controller state's rate is not finite"""
    STATE = 16
    """the state diverged (NaN or infinite, or a joint speed beyond MAX_JOINT_SPEED)"""


STEP_HEALTH_BITS = {
    StepHealth.PROJECTION: "the projection onto the path did not converge",
    StepHealth.SINGULAR: "a singularity margin is below the tolerance",
    StepHealth.COMMAND: "the control torque or the controller state's rate is not finite",
    StepHealth.STATE: "the state diverged (NaN or infinite, or a joint speed beyond "
    "MAX_JOINT_SPEED)",
}
"""What each :class:`StepHealth` bit says in an error."""


@dataclass
class _Layout:
    nq: int
    nv: int
    k: int

    def slices(self) -> dict[str, slice]:
        """Each entry of the state vector (:data:`~pfollow.engines.signals.COMPILED_STATE`)."""
        sizes = {"nq": self.nq, "nv": self.nv, "k": self.k}
        out, pos = {}, 0
        for name in COMPILED_STATE:
            size = math.prod(signal_shape(name, sizes))
            out[name] = slice(pos, pos + size)
            pos += size
        return out

    @property
    def size(self) -> int:
        return max(sl.stop for sl in self.slices().values())


class EngineRun(NamedTuple):
    """What :meth:`CompiledEngine.run` simulated."""

    samples: dict[str, np.ndarray]
    """The recorded series by name (``ROW_FIELDS`` but ``valid``)."""
    status: str
    """``complete``, ``failed`` or ``interrupted``."""
    error: PfollowError | None
    event_steps: dict[str, np.ndarray]
    """Per joint event and joint, the number of steps it was flagged."""
    event_start: dict[str, np.ndarray]
    """Per joint event and joint, the first time it was flagged [s] (NaN if never)."""
    build: Build
    build_seconds: float
    """Time this call spent building or loading the code [s] (0 when built before)."""
    handovers: int = 0
    """How many times a step the native code refused was handed to the Pinocchio engine
    (whose projection can fall back to a sampled search); each costs up to one recorded
    sample's worth of steps in Python."""


class CompiledEngine:
    """The loop configured by ``settings`` as generated code.

    Args:
        settings: plant, controller, step, integrator, control mode, compiler
            (:class:`~pfollow.engines.loop.LoopSettings`); the stages must have symbolic forms
            (:class:`~pfollow.exceptions.NoSymbolicForm` otherwise).
        pinocchio: gives the :class:`~pfollow.engines.pinocchio.PinocchioEngine` of the same
            settings, which a step the native code refuses is handed to.
        chunk_steps: about how many steps one call computes.

    With a :attr:`~pfollow.engines.loop.LoopSettings.cache_key`, an engine built before for
    the same key comes from the engine cache (:mod:`pfollow.engines.engine_cache`): nothing
    is traced, checked or generated unless a run asks for a chunk shape it has not built.

    Attributes:
        check: the largest relative mismatch with Pinocchio per quantity, over every arm
            (from the cache: as measured when the step was traced).
        constants: the values of the step's ``constants`` input.
        symbolic_time: seconds spent tracing the step and checking the model [s].
    """

    def __init__(
        self,
        settings: LoopSettings,
        pinocchio: Callable[[], PinocchioEngine],
        chunk_steps: int = 20000,
    ):
        self.settings = settings
        self.pinocchio = pinocchio
        self.use_compiler = settings.use_compiler
        self.chunk_steps = int(chunk_steps)
        ctl = settings.controller
        t0 = time.perf_counter()
        self._digest, self._cached = self._cache_entry()
        if self._cached is not None:  # the trace's results, kept by an earlier run
            entry = self._cached
            self.check = dict(entry.check)
            self.layout = _Layout(entry.nq, entry.nv, entry.state_size)
            self.estimates = entry.estimates
            self.constants = np.array(entry.constants, float)
            self._step: tuple[ca.Function, ca.Function] | None = None
        else:
            arm = self._checked_arms()
            self.check = arm.mismatches
            robot = settings.plant.robot
            self.layout = _Layout(robot.nq, robot.nv, ctl.state_size)
            self.estimates = len(ctl.estimate_names)
            self._step = self._step_functions(arm)
        self.row_shapes = row_shapes(self.layout.nq, self.layout.nv, self.estimates)
        """Each recorded field's per-sample shape, in row order."""
        self.row_width = sum(math.prod(shape) for shape in self.row_shapes.values())
        self.symbolic_time = time.perf_counter() - t0 if self.traced else 0.0
        self._blocks: dict[tuple[int, int], Build] = {}

    def _cache_entry(self) -> tuple[str, CachedEngine | None]:
        """The engine cache's name for this engine and its entry, ("", None) without a
        :attr:`~pfollow.engines.loop.LoopSettings.cache_key`."""
        s = self.settings
        if not s.cache_key:
            return "", None
        loop: dict[str, str | int] = {
            "dt": float(s.dt).hex(), "integrator": s.integrator, "control": s.control,
            "chunk_steps": self.chunk_steps,
        }  # fmt: skip
        digest = engine_digest(s.cache_key, loop, toolchain(self.use_compiler))
        return digest, load_engine(digest)

    @property
    def step_function(self) -> ca.Function:
        """(X, constants) -> (next state, recorded sample), traced on first use."""
        return self._traced()[0]

    @property
    def advance_function(self) -> ca.Function:
        """The step without its recorded sample (the steps between samples)."""
        return self._traced()[1]

    @property
    def traced(self) -> bool:
        """Whether this engine traced its step (False: what it ran came from the engine
        cache, :mod:`pfollow.engines.engine_cache`)."""
        return self._step is not None

    def _traced(self) -> tuple[ca.Function, ca.Function]:
        if self._step is None:  # a chunk shape the cached entry has not built
            t0 = time.perf_counter()
            self._step = self._step_functions(self._checked_arms())
            self.symbolic_time += time.perf_counter() - t0
        return self._step

    def _checked_arms(self) -> CheckedArms:
        """The symbolic arms of the controller's and the plant's robots, checked against
        Pinocchio."""
        ctl = self.settings.controller
        return CheckedArms((ctl.kinematic.robot, ctl.dynamic.model, self.settings.plant.robot))

    # ------------------------------------------------------------ symbolic step
    def _step_functions(self, arm: CheckedArms) -> tuple[ca.Function, ca.Function]:
        """The step (X, constants) -> (next state, recorded sample) and the step without its
        sample; the configuration's numbers (gains, limits, inertial parameters:
        :mod:`pfollow.constants`) are the input ``constants``, their values
        :attr:`constants`, so that code built for one set of numbers runs any other."""
        with lift_constants() as lifted:
            X_next, sample, X = self._trace_step(lifted, arm)
        P = lifted.symbols
        constants = np.asarray(lifted.values, float)
        if self._cached is not None and not np.array_equal(constants, self.constants):
            raise EngineError("the engine cache's constants differ from the trace's")
        self.constants = constants
        return (
            ca.Function("pfollow_step", [X, P], [X_next, sample], {"cse": True}),
            ca.Function("pfollow_advance", [X, P], [X_next], {"cse": True}),
        )

    def _trace_step(self, lifted: LiftedConstants, arm: CheckedArms):
        settings = self.settings
        plant = settings.plant
        lay = self.layout
        sl = lay.slices()
        controller = controller_function(settings.controller, arm, lifted)
        controller_constants = lifted.symbols
        plant_arm = arm(plant.robot)
        tol = settings.controller.kinematic.singular_tolerance
        X = ca.SX.sym("X", lay.size)
        q, v, x, s_hint = X[sl[Sig.Q]], X[sl[Sig.V]], X[sl[Sig.X]], X[sl[Sig.S_HINT]]
        i, n, status = X[sl[Sig.STEP]], X[sl[Sig.LAST_STEP]], X[sl[Sig.STATUS]]
        dt = settings.dt
        t = i * dt

        def evaluate(tt, qq, vv, xx, hint):
            args: dict[str, Any] = {Sig.T: tt, Sig.Q: qq, Sig.V: vv, Sig.X: xx, Sig.S_HINT: hint}
            args[Sig.CONSTANTS] = controller_constants
            out = controller.call(args, True, False)
            code = int(StepHealth.PROJECTION) * (1 - out[Sig.CONVERGED])
            code = code + int(StepHealth.SINGULAR) * margins_below(out, tol)
            return out[Sig.S], out, code

        s, out, code = evaluate(t, q, v, x, s_hint)
        u, rate, s_dot = out[Sig.U], out[Sig.X_RATE], out[Sig.S_DOT]
        code = code + int(StepHealth.COMMAND) * (1 - all_finite(ca.vertcat(u, rate)))
        acc = plant.symbolic(plant_arm, t, q, v, u)
        flags = plant.symbolic_event_flags(q, u)

        if settings.integrator == "euler":
            q_new, v_new, x_new = euler_step(dt, q, v, x, acc, rate, plant_arm.integrate)
        else:
            sampled = settings.control == "sampled"
            codes = []

            def slopes(tt, qq, vv, xx):
                uu, rr = u, rate
                if not sampled:
                    _, o, c = evaluate(tt, qq, vv, xx, warm_start(s, s_dot, tt - t))
                    uu, rr = o[Sig.U], o[Sig.X_RATE]
                    codes.append(c)
                return plant.symbolic(plant_arm, tt, qq, vv, uu), rr

            q_new, v_new, x_new = rk4_step(dt, t, q, v, x, acc, rate, slopes, plant_arm.integrate)
            for c in codes:  # a stage the controller refuses is a failed step
                code = ca.if_else(code == 0, c, code)

        active = ca.logic_and(status == 0, i <= n)
        evaluated_ok = ca.logic_and(active, code == 0)
        stepping = ca.logic_and(evaluated_ok, i < n)
        step_bad = diverged(q_new, v_new, x_new)
        advance = ca.logic_and(stepping, step_bad == 0)
        counters = []
        for event in JOINT_EVENTS:
            count, start = X[sl[event_count(event.flags)]], X[sl[event_start(event.flags)]]
            count, first = count_events(count, start, flags[event.flags], t)
            counters += [(event_count(event.flags), count), (event_start(event.flags), first)]
        # the next state: advanced; or, at a failure, frozen with its status; or, after the
        # last evaluation, the same with the step index past the end; or (idle) unchanged
        failed = ca.logic_and(ca.logic_not(advance), ca.logic_and(active, code != 0))
        failed = ca.logic_or(failed, ca.logic_and(stepping, step_bad))
        done = ca.logic_and(evaluated_ok, ca.logic_not(stepping))

        def moved(new, old):  # an entry a step cannot change is kept as it is
            if ca.is_equal(ca.SX(new), old, 3):
                return old
            return ca.if_else(advance, new, old)

        X_next = ca.vertcat(
            moved(q_new, q), moved(v_new, v), moved(x_new, x),
            moved(warm_start(s, s_dot, dt), s_hint),
            i + ca.logic_or(advance, done),
            n,
            ca.if_else(failed, ca.if_else(code != 0, code, int(StepHealth.STATE)), status),
            *[moved(new, X[sl[name]]) for name, new in counters],
        )  # fmt: skip
        parts = {**out, Sig.VALID: evaluated_ok, Sig.T: t, Sig.Q: q, Sig.V: v}
        parts[Sig.A_HAT] = x[: self.estimates]
        for output in RECORDED_OUTPUTS:  # a matrix row by row
            if len(output.shape) == 2:
                parts[output.name] = ca.reshape(out[output.name].T, -1, 1)
        sample = row({**parts, **flags}, lambda xs: ca.vertcat(*xs))
        return X_next, sample, X

    # ------------------------------------------------------------------ running
    def _block_function(self, record_every: int, blocks: int) -> Build:
        """The chunk: ``blocks`` blocks of :func:`samples_per_block` samples, each sample one
        step with its row and ``record_every - 1`` steps without; a block after the end or
        a failure is skipped whole (its rows are zeros: not valid)."""
        key = (record_every, blocks)
        if key not in self._blocks and (found := self._from_cache(key)) is not None:
            self._blocks[key] = found
        if key not in self._blocks:
            X = ca.MX.sym("X", self.layout.size)
            P = ca.MX.sym(Sig.CONSTANTS, len(self.constants))
            X1, row = self.step_function(X, P)
            X1 = _advanced(self.advance_function, record_every - 1)(X1, P)
            sample = ca.Function("pfollow_sample", [X, P], [X1, row])
            group = samples_per_block(record_every)
            if group > 1:  # a sample's steps are idle after the end or a failure
                states, rows = sample.mapaccum("pfollow_samples", group)(X, ca.repmat(P, 1, group))
                sample = ca.Function("pfollow_group", [X, P], [states[:, -1], rows])
            busy = sample
            if self.use_compiler is False or find_compiler() is None:
                # on the virtual machine one flat SX function per block runs about 15 %
                # faster than the fold of calls (generated C is indifferent, and 10x larger)
                busy = busy.expand()
            width = row.shape[0]
            idle = ca.Function("pfollow_idle", [X, P], [X, ca.DM.zeros(width, group)])
            # a real branch in the generated code: blocks after the end or a failure are free
            maybe = ca.Function.if_else("pfollow_maybe", busy, idle)
            sl = self.layout.slices()
            active = ca.logic_and(X[sl[Sig.STATUS]] == 0, X[sl[Sig.STEP]] <= X[sl[Sig.LAST_STEP]])
            block = ca.Function("pfollow_block", [X, P], list(maybe(active, X, P)))
            n_blocks = max(1, blocks // group)
            blocks_out = block.mapaccum("pfollow_blocks", n_blocks)(X, ca.repmat(P, 1, n_blocks))
            chunk = ca.Function("pfollow_chunk", [X, P], list(blocks_out))
            self._blocks[key] = built = build(chunk, self.use_compiler)
            self._keep(key, built)
        return self._blocks[key]

    def _from_cache(self, key: tuple[int, int]) -> Build | None:
        """The chunk of shape ``key`` as an earlier run built it, or None."""
        found = self._cached.chunk(key) if self._cached is not None else None
        if found is None:
            return None
        t0 = time.perf_counter()
        try:
            if found.backend == "c":
                function = ca.external("pfollow_chunk", found.file)
            else:
                function = load_function(found.file)
        except (RuntimeError, OSError):  # a library or file that no longer loads: build anew
            return None
        took = time.perf_counter() - t0
        return Build(function, found.backend, found.compiler, found.flags, took, True, found.file)

    def _keep(self, key: tuple[int, int], built: Build) -> None:
        """Add the chunk just built to this engine's entry in the engine cache."""
        if not self._digest:
            return
        file = built.library
        if built.backend != "c":
            file = store_function(built.function)
        if not file:
            return
        entry = self._cached or CachedEngine(
            self._digest, self.layout.nq, self.layout.nv, self.layout.k, self.estimates,
            [float(c) for c in self.constants], dict(self.check),
        )  # fmt: skip
        self._cached = entry.with_chunk(
            key, CachedChunk(file, built.backend, built.compiler, built.flags)
        )
        self._cached.save()

    def run(
        self,
        q: np.ndarray,
        v: np.ndarray,
        x: np.ndarray,
        s_hint: float,
        n_steps: int,
        record_every: int,
        progress: Callable[[float], None] | None = None,
    ) -> EngineRun:
        """Simulate ``n_steps`` steps from (q, v, x) (x: the controller's state, the estimates
        then the law's internal states), the first foot point near ``s_hint``, recording every
        ``record_every``-th step."""
        lay = self.layout
        sl = lay.slices()
        blocks = max(1, self.chunk_steps // record_every)
        started = time.perf_counter()
        chunk = self._block_function(record_every, blocks)
        build_seconds = time.perf_counter() - started
        X = np.zeros(lay.size)
        X[sl[Sig.Q]], X[sl[Sig.V]], X[sl[Sig.X]] = q, v, x
        X[sl[Sig.S_HINT]], X[sl[Sig.STEP]], X[sl[Sig.LAST_STEP]] = s_hint, 0.0, n_steps
        for event in JOINT_EVENTS:
            X[sl[event_start(event.flags)]] = -1.0
        handovers = 0
        status, error = "complete", None
        fn = chunk.function
        buffers: dict[str, np.ndarray] = {}
        call = BufferedFunction(fn, buffers)
        state_in, states = buffers[fn.name_in(0)], buffers[fn.name_out(0)]
        buffers[fn.name_in(1)][:] = self.constants
        # every recorded row goes straight into one table: the native code writes a chunk's
        # blocks at the cursor, whose valid rows (a prefix: after a failure or the end, the
        # blocks are idle) it then passes; room for one chunk past the last sample
        per_chunk = fn.size_out(1)[1]  # rows: blocks x samples per block
        capacity = n_steps // record_every + 1 + per_chunk
        table = np.zeros((capacity, self.row_width))
        cursor = 0
        raise_held()  # a Ctrl-C while the functions were built ends the run here
        try:
            with interruptible():
                while X[sl[Sig.STATUS]][0] == 0 and X[sl[Sig.STEP]][0] <= n_steps:
                    state_in[:] = X
                    written = table[cursor : cursor + per_chunk]
                    call.bind_output(1, written)
                    call()
                    X = np.atleast_2d(states)[-1].copy()  # mapaccum: every block's state
                    cursor += int(np.count_nonzero(written[:, 0] == 1.0))
                    code = int(X[sl[Sig.STATUS]][0])
                    if code and not code & StepHealth.COMMAND:  # refused, diverged: Pinocchio says
                        X, extra, error = self._handover(X, record_every)
                        handovers += 1
                        if cursor and len(extra):  # the sample both engines recorded, once
                            extra = extra[extra[:, 1] > table[cursor - 1, 1]]
                        table[cursor : cursor + len(extra)] = extra
                        cursor += len(extra)
                    if cursor and progress is not None:
                        progress(float(table[cursor - 1, 1]))
                    if error is not None:
                        break
        except KeyboardInterrupt:
            status = "interrupted"
        code = int(X[sl[Sig.STATUS]][0])
        if error is not None:
            status = "failed"
        elif code:
            status, error = "failed", self._error(X, code)
        samples = split_rows(table[:cursor], self.row_shapes)
        steps, starts = {}, {}
        for event in JOINT_EVENTS:
            steps[event.flags] = X[sl[event_count(event.flags)]].copy()
            start = X[sl[event_start(event.flags)]].copy()
            start[start < 0] = math.nan
            starts[event.flags] = start
        return EngineRun(samples, status, error, steps, starts, chunk, build_seconds, handovers)

    def _handover(self, X: np.ndarray, record_every: int):
        """Steps on the Pinocchio engine from the frozen state X up to the next recorded
        sample: (state to resume from, rows recorded meanwhile, error or None)."""
        sl = self.layout.slices()
        X = X.copy()
        i, n = int(X[sl[Sig.STEP]][0]), int(X[sl[Sig.LAST_STEP]][0])
        counts = {e.flags: X[sl[event_count(e.flags)]].copy() for e in JOINT_EVENTS}
        starts = {e.flags: X[sl[event_start(e.flags)]].copy() for e in JOINT_EVENTS}
        for start in starts.values():
            start[start < 0] = math.nan
        until = (i // record_every + 1) * record_every
        out = self.pinocchio().run(
            X[sl[Sig.Q]], X[sl[Sig.V]], X[sl[Sig.X]], float(X[sl[Sig.S_HINT]][0]), n, record_every,
            first=i, until=until, counters=(counts, starts),
        )  # fmt: skip
        if out.status == "interrupted":
            raise KeyboardInterrupt
        q, v, x, s_hint, i = out.state
        X[sl[Sig.Q]], X[sl[Sig.V]], X[sl[Sig.X]], X[sl[Sig.S_HINT]] = q, v, x, s_hint
        X[sl[Sig.STEP]], X[sl[Sig.STATUS]] = i, 0.0
        for e in JOINT_EVENTS:
            X[sl[event_count(e.flags)]] = out.event_steps[e.flags]
            X[sl[event_start(e.flags)]] = np.nan_to_num(out.event_start[e.flags], nan=-1.0)
        return X, out.rows, out.error

    def _error(self, X: np.ndarray, code: int) -> PfollowError:
        """The typed error of the first unhealthy step: the Pinocchio engine's own, from
        evaluating that step once more in Python."""
        sl = self.layout.slices()
        dt = self.settings.dt
        t = X[sl[Sig.STEP]][0] * dt
        if code == StepHealth.STATE:
            message = STEP_HEALTH_BITS[StepHealth.STATE]
            return NonFiniteState(t + dt, message, self.settings.likely_cause())
        if code == StepHealth.COMMAND:
            return NonFiniteState(t, STEP_HEALTH_BITS[StepHealth.COMMAND])
        q, v, x = X[sl[Sig.Q]].copy(), X[sl[Sig.V]].copy(), X[sl[Sig.X]].copy()
        try:
            self.pinocchio().evaluate(t, q, v, x, float(X[sl[Sig.S_HINT]][0]))
        except PfollowError as exc:
            return as_simulation_error(exc, t)
        reasons = "; ".join(msg for bit, msg in STEP_HEALTH_BITS.items() if code & bit)
        return SimulationError(t, f"{reasons} (compiled engine; the Pinocchio engine disagrees)")


SAMPLE_GROUP_STEPS = 16
"""About how many steps one block of the chunk takes when every step or every few are
recorded: a block's fixed cost in the generated code (the branch that skips blocks after the
end, the state it hands on) is then shared by several samples."""


def samples_per_block(record_every: int) -> int:
    """How many recorded samples one block of the chunk computes (1 from
    :data:`SAMPLE_GROUP_STEPS` steps per sample on)."""
    return max(1, SAMPLE_GROUP_STEPS // max(1, record_every))


FOLD_LENGTH = 1000
"""The longest single fold of steps between two recorded samples: CasADi's fold keeps every
intermediate state, so longer runs of steps are folds of folds (bounded memory)."""


def _advanced(advance: ca.Function, steps: int) -> ca.Function:
    """``advance`` applied ``steps`` times (the identity for 0), as nested folds of at most
    :data:`FOLD_LENGTH` calls each."""
    if steps <= 0:
        X, P = (ca.MX.sym(advance.name_in(k), advance.size_in(k)) for k in range(2))
        return ca.Function("pfollow_identity", [X, P], [X])
    if steps <= FOLD_LENGTH:
        return advance.fold(steps)
    outer, rest = divmod(steps, FOLD_LENGTH)
    inner = advance.fold(FOLD_LENGTH)
    whole = _advanced(inner, outer)
    if rest == 0:
        return whole
    X, P = (ca.MX.sym(advance.name_in(k), advance.size_in(k)) for k in range(2))
    return ca.Function("pfollow_advanced", [X, P], [advance.fold(rest)(whole(X, P), P)])
