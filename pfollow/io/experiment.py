"""Build an experiment (robot, path, timing, controller, plant, simulator) from a config."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from dataclasses import fields as dataclass_fields
from pathlib import Path

import casadi as ca
import numpy as np

from .. import schema
from ..control import (
    ControlOutput,
    DynamicController,
    KinematicController,
    PathFollowingController,
)
from ..control.kinematic import KinematicStage
from ..control.pose import PoseKinematicController
from ..control.redundancy import (
    Clearance,
    JointLimits,
    Manipulability,
    NullSpace,
    Posture,
    plain_joints,
)
from ..control.trajectory import JointTrajectoryController
from ..exceptions import FrameNotFound, PfollowError
from ..model.collision import CollisionModel, covering_spheres
from ..model.disturbances import (
    CoulombFriction,
    Disturbance,
    DisturbanceSum,
    SinusoidalTorque,
    ViscousFriction,
)
from ..model.drive import Drive, Sensors
from ..model.fourier_trajectory import FourierTrajectory
from ..model.mujoco_plant import MujocoPhysics
from ..model.parametrization import Parametrization
from ..model.plant import Plant
from ..model.robot import Robot
from ..path.curves import (
    Curve,
)
from ..path.timing import TimingLaw
from ..planning.feasibility import SINGULARITY_THRESHOLD, PathPlan, default_limits, plan_path
from ..planning.start import start_on_path
from ..progress import progress_bar
from ..schema import BuildContext
from ..simulation.excitation import excitation_of
from ..simulation.simulator import SimulationResult, Simulator
from .builders import build_curve, build_obstacles, config_keys, load_robot, plant_robot
from .config import ConfigError, ExperimentConfig, MujocoConfig, TrajectoryConfig, load_config
from .keys import PARAMETER_KEYS
from .recorded_files import recorded_config


@dataclass
class Experiment:
    """Everything a configured run needs, built and validated."""

    config: ExperimentConfig
    model: Robot
    """The controller's model of the arm."""
    plant: Plant
    """The true arm (the model plus payload and disturbance)."""
    curve: Curve | None
    """The path (None for a joint ``trajectory``)."""
    timing: TimingLaw
    controller: PathFollowingController
    simulator: Simulator
    parametrization: Parametrization | None
    q0: np.ndarray
    """The initial configuration (size nq)."""
    collisions: CollisionModel | None = None
    """The collision geometry and obstacles of ``scene`` (None without one)."""
    found_q0: bool = False
    """Whether pfollow found q0 (no ``simulation.q0`` given: the inverse kinematics onto the
    path's start, :func:`pfollow.planning.start.start_on_path`); the resolved configuration
    then names it."""

    @property
    def name(self) -> str:
        return self.config.name or "experiment"

    @property
    def estimate_names(self) -> tuple[str, ...]:
        """The unknown parameters' names (empty without adaptation)."""
        return () if self.parametrization is None else self.parametrization.estimate_names

    @property
    def a_true(self) -> np.ndarray:
        """The unknown parameters' true values: those of the plant's robot."""
        if self.parametrization is None:
            return np.zeros(0)
        return self.parametrization.true_values(self.plant)

    def preflight(self) -> ControlOutput:
        """The controller at the initial state (t = 0), as the run's first step evaluates it;
        a failure there (no foot point, singular P J, a non-finite torque) is a
        :class:`ConfigError`: the run would stop at once. ``pfollow check`` calls it."""
        sim = self.config.simulation
        v0 = np.zeros(self.model.nv) if sim.v0 is None else np.asarray(sim.v0, float)
        try:
            x0 = self.controller.initial_state(self.q0, v0, self.controller.initial_estimates())
            out = self.controller(0.0, self.q0, v0, x0, sim.s0)
        except PfollowError as exc:
            why = exc.render(PARAMETER_KEYS)
            raise ConfigError(f"the run would fail at its first step: {why}") from exc
        if not (np.all(np.isfinite(out.torque)) and np.all(np.isfinite(out.state_rate))):
            raise ConfigError("the run would fail at its first step: the torque is not finite")
        return out

    def plan(
        self,
        step: float | None = None,
        singularity_threshold: float = SINGULARITY_THRESHOLD,
        s_range: tuple[float, float] | None = None,
    ) -> PathPlan:
        """What this run asks of the arm (:func:`pfollow.planning.plan_path`): the joint path
        over the arc length s_d covers, from the foot point of q0, against the limits that
        the run uses: the time-optimal law's own, else the plant's torque limits (the URDF's
        effort where the plant has none) and the URDF's speed and position limits; with a
        ``scene``, the distances of its pairs against its ``margin``.

        Args:
            step: the walk's largest step in s [m] (default: 1/200 of the arc length
                covered, within [1e-3, 0.01] m; the walk stops at 10000 points and says so).
            singularity_threshold: the smallest singularity margin accepted silently.
            s_range: the arc length to walk [m] instead of the run's.
        """
        sim = self.config.simulation
        if self.curve is None:
            raise ConfigError("trajectory: a joint trajectory has no path to plan")
        limits = getattr(self.timing, "limits", None)
        if limits is None:
            limits = default_limits(self.model, self.plant.torque_limits)
        if step is None:
            span = abs(self.timing(sim.duration).s - self.timing(0.0).s)
            step = min(max(span / 200, 1e-3), 0.01)
        margin = 0.0 if self.config.scene is None else self.config.scene.margin
        return plan_path(
            self.controller.kinematic, self.q0, sim.duration, sim.dt, limits, sim.s0, step,
            singularity_threshold, s_range, collisions=self.collisions, contact_margin=margin,
        )  # fmt: skip

    def explain_failure(self, t: float) -> str | None:
        """What the plan says of a run that failed at time t [s]: the path leaving the arm's
        reach, or a singularity, that s_d reaches by then (None if the plan explains
        nothing, or cannot be made)."""
        if self.curve is None:
            return None
        try:
            plan = self.plan()
        except PfollowError:
            return None
        return plan.cause_of_failure(t)

    def run(self, progress="auto") -> ExperimentResult:
        """Simulate as configured; failures and Ctrl-C return what was simulated.

        ``progress``: ``"auto"`` (default) a bar of the simulated time where someone sees it
        (:mod:`pfollow.progress`: a widget in Jupyter, text in a terminal); None for none; or
        a callable of the time t [s] of each recorded sample."""
        sim = self.config.simulation
        if progress != "auto":
            return self._run(progress)

        fmt = "{l_bar}{bar}| {n:.1f}/{total:.1f} s [{elapsed}<{remaining}]"
        with progress_bar(sim.duration, self.name, "s", bar_format=fmt) as bar:
            return self._run(None if bar is None else lambda t: bar.update(t - bar.n))

    def _run(self, progress) -> ExperimentResult:
        sim = self.config.simulation
        result = self.simulator.run(
            self.q0,
            sim.duration,
            v0=sim.v0,
            s0=sim.s0,
            record_every=self.config.output.record_every,
            progress=progress,
        )
        return ExperimentResult.of(result, self)


@dataclass
class ExperimentResult(SimulationResult):
    """A :class:`~pfollow.simulation.SimulationResult` that knows the experiment that ran it
    (:meth:`Experiment.run`): its names, units and true values make the summary (``repr``,
    the HTML display in a notebook) and :meth:`recording`."""

    experiment: Experiment | None = field(default=None, repr=False, compare=False)

    @classmethod
    def of(cls, result: SimulationResult, experiment: Experiment) -> ExperimentResult:
        """``result`` with ``experiment`` kept."""
        fields = {f.name: getattr(result, f.name) for f in dataclass_fields(SimulationResult)}
        return cls(**fields, experiment=experiment)

    def recording(self):
        """This result as a :class:`~pfollow.io.recording.Recording` (names, units, the true
        parameters and the configuration from :attr:`experiment`)."""
        from .recording import recording_from_result  # deferred, start-up: h5py only when used

        return recording_from_result(self, self.experiment)

    def __repr__(self) -> str:
        return repr(self.recording()).replace("<Recording>", "<SimulationResult>", 1)

    def _repr_html_(self) -> str:
        return self.recording()._repr_html_()


def build_experiment(config: ExperimentConfig, base_dir: str | Path | None = None) -> Experiment:
    """Build an :class:`Experiment`. Relative file names resolve against ``base_dir``; by
    default the folder of the file the configuration was read from
    (:attr:`ExperimentConfig.folder`), else (a configuration made in Python) the working
    folder. Invalid values raise :class:`ConfigError` naming the key."""
    base_dir = Path(base_dir if base_dir is not None else config.folder or ".")
    model = load_robot(config, base_dir)
    collisions = _collisions(config, model)
    kinematic: KinematicStage
    if config.trajectory is not None:
        curve, kinematic = None, _trajectory_stage(config, model, config.trajectory)
    else:
        curve = build_curve(config, base_dir)
        kinematic = _path_stage(config, model, curve, _timing(config), collisions)
    timing = kinematic.timing
    sim = config.simulation
    found_q0 = sim.q0 is None
    if found_q0:
        with config_keys("simulation"):
            q0 = _start_configuration(kinematic, sim.s0)
        sim.q0 = q0.tolist()  # the resolved config (and so the recording) names the q0 used
    else:
        q0 = initial_configuration(model, sim.q0)
    with config_keys("timing"):
        timing.prepare(kinematic, q0, sim.s0, sim.dt)
    with config_keys("controller.dynamic", names="controller.dynamic.unknown"):
        dynamic, parametrization = _dynamic(config, model)
    plant = build_plant(config, model, base_dir)
    if sim.v0 is not None and len(sim.v0) != model.nv:
        raise ConfigError(f"simulation.v0: expected {model.nv} values, got {len(sim.v0)}")
    if config.controller.dynamic.Kd is None:  # the resolved config names the value used
        config.controller.dynamic.Kd = dynamic.Kd.tolist()
    controller = PathFollowingController(kinematic, dynamic)
    # the pinocchio engine keeps nothing: no key to hash (the config, the URDFs)
    key = "" if sim.engine == "pinocchio" else engine_key(config, base_dir, (model, plant.robot))
    with config_keys("simulation", record_every="output.record_every"):
        use_compiler = {"auto": None, "required": True, "none": False}[sim.compiler]
        simulator = Simulator(
            plant, controller, sim.dt, sim.integrator, sim.control, engine=sim.engine,
            use_compiler=use_compiler, cache_key=key,
        )  # fmt: skip
        simulator.plan(sim.duration, config.output.record_every)
    experiment = Experiment(
        config,
        model,
        plant,
        curve,
        timing,
        controller,
        simulator,
        parametrization,
        q0,
        collisions,
        found_q0,
    )
    simulator.failure_cause = experiment.explain_failure
    return experiment


def engine_key(config: ExperimentConfig, base_dir: str | Path, robots) -> str:
    """Every input of an experiment's trace, for the engine cache
    (:mod:`pfollow.engines.engine_cache`): the resolved configuration but its ``name``,
    ``description``, ``scene`` and ``output`` (which no stage reads; the engine keys each recording
    interval itself), and the contents of every file it names (a string of it that is a
    file, relative to ``base_dir`` or not) and of the ``robots``' URDFs. Empty (nothing
    cached) when a robot has no URDF file."""
    dump = config.model_dump(mode="json", exclude={"name", "description", "output", "scene"})
    h = hashlib.sha256(json.dumps(dump, sort_keys=True).encode())
    files = {r.urdf_path for r in robots}
    if None in files:
        return ""
    stack = [dump]
    while stack:  # every string in the configuration
        item = stack.pop()
        if isinstance(item, dict):
            stack.extend(item.values())
        elif isinstance(item, list):
            stack.extend(item)
        elif isinstance(item, str) and item and "\0" not in item:
            files.add(str(Path(base_dir) / item))
    for name in sorted(files):
        try:
            content = Path(name).read_bytes() if Path(name).is_file() else None
        except OSError:
            content = None
        if content is not None:
            h.update(b"\0" + name.encode() + b"\0" + hashlib.sha256(content).digest())
    return h.hexdigest()


def _collisions(config: ExperimentConfig, model: Robot) -> CollisionModel | None:
    """The collision model of the config's ``scene`` (None without one)."""
    if config.scene is None:
        return None
    obstacles = build_obstacles(config)
    with config_keys("scene"):
        return CollisionModel(model, obstacles, config.scene.self_collision)


def _path_stage(
    config: ExperimentConfig,
    model: Robot,
    curve: Curve,
    timing: TimingLaw,
    collisions: CollisionModel | None,
):
    """The kinematic stage of a path: eq. (27), or the 6-D task with an orientation."""
    kin_cfg = config.controller.kinematic
    with config_keys("controller.kinematic", kinematics="controller.kinematic.form"):
        null_space = _null_space(config, model, collisions)
        if kin_cfg.orientation is None:
            return KinematicController(
                model, curve, timing, Kp=kin_cfg.Kp, offsets=kin_cfg.offsets,
                kinematics=kin_cfg.form, null_space=null_space,
            )  # fmt: skip
        if kin_cfg.form != "orthogonal":
            raise ConfigError(
                "controller.kinematic.form: the 6-D task (with an orientation) "
                "uses the orthogonal form only"
            )
        return PoseKinematicController(
            model, curve, timing, Kp=kin_cfg.Kp, offsets=kin_cfg.offsets,
            orientation=kin_cfg.orientation.mode, rotation=kin_cfg.orientation.rotation,
            null_space=null_space,
        )  # fmt: skip


def _null_space(
    config: ExperimentConfig, model: Robot, collisions: CollisionModel | None
) -> NullSpace | None:
    """The redundancy's resolution the config asks for (None: the stage's default); a
    clearance term keeps away from the obstacles of ``collisions``, the scene's model, its
    covering spheres taken from that model's geometry."""
    kin_cfg = config.controller.kinematic
    damping, margin = kin_cfg.damping, kin_cfg.damping_margin
    if kin_cfg.null_space is None:
        return None if damping == 0 else NullSpace(damping=damping, damping_margin=margin)
    terms: list = []
    for k, term in enumerate(kin_cfg.null_space):
        key = f"controller.kinematic.null_space[{k}]"
        for option, kind in (("q", "posture"), ("distance", "clearance")):
            if getattr(term, option) is not None and term.kind != kind:
                raise ConfigError(f"{key}.{option}: only a {kind} term takes {option}")
        if term.kind == "posture":
            if term.q is None:
                raise ConfigError(f"{key}.q: a posture term needs q, the configuration to "
                                  "move towards (one value per joint)")  # fmt: skip
            joints = plain_joints(model)
            if len(term.q) != len(joints):
                raise ConfigError(
                    f"{key}.q: expected {len(joints)} values (one per joint of {model.name} "
                    f"with one coordinate), got {len(term.q)}"
                )
            terms.append(Posture(term.weight, term.q))
        elif term.kind == "clearance":
            if collisions is None or not collisions.obstacles:
                raise ConfigError(
                    f"{key}: a clearance term keeps away from scene.obstacles, and there are none"
                )
            spheres = covering_spheres(model, collisions.geometry)
            with config_keys(key):
                terms.append(
                    Clearance(term.weight, collisions.obstacles, term.distance or 0.1, spheres)
                )
        elif term.kind == "manipulability":
            terms.append(Manipulability(term.weight))
        else:
            terms.append(JointLimits(term.weight))
    return NullSpace(tuple(terms), damping=damping, damping_margin=margin)


def _trajectory_stage(
    config: ExperimentConfig, model: Robot, tc: TrajectoryConfig
) -> JointTrajectoryController:
    """The joint-trajectory stage of ``tc``, the config's ``trajectory`` (an excitation run)."""
    kin_cfg = config.controller.kinematic
    for key, value, default in (
        ("form", kin_cfg.form, "orthogonal"), ("offsets", kin_cfg.offsets, (0.0, 0.0)),
        ("orientation", kin_cfg.orientation, None), ("null_space", kin_cfg.null_space, None),
        ("damping", kin_cfg.damping, 0.0),
    ):  # fmt: skip
        if value != default:
            raise ConfigError(
                f"controller.kinematic.{key}: a joint trajectory has no path; only "
                "controller.kinematic.Kp applies"
            )
    with config_keys("trajectory"):
        coefficients = (np.asarray(x, dtype=float) for x in (tc.centre, tc.a, tc.b))
        trajectory = FourierTrajectory(tc.period, *coefficients)
    with config_keys("controller.kinematic", trajectory="trajectory.centre"):
        return JointTrajectoryController(model, trajectory, Kp=kin_cfg.Kp)


def _start_configuration(kinematic: KinematicStage, s0: float) -> np.ndarray:
    """q0 where none is given: a joint trajectory's q_d(0); for a path, the inverse kinematics
    onto the point the stage asks at t = 0 (s_d(0); ``s0`` for a timing law fitted to q0's
    foot point, the time-optimal and governed laws), within the joint limits."""
    trajectory = getattr(kinematic, "trajectory", None)
    if trajectory is not None:
        return np.asarray(trajectory.sample(0.0)[0][0], float)
    timing, curve = kinematic.timing, kinematic.curve
    fitted = type(timing).prepare is not TimingLaw.prepare
    s = float(s0)
    if not fitted:  # s_d(0) of a law of time alone
        t = ca.SX.sym("t")
        s = float(ca.Function("pfollow_s_d", [t], [kinematic.symbolic_desired_arc_length(t).s])(0))
    s = min(max(s, curve.s_min), curve.s_max)
    return start_on_path(kinematic, s).q0


def initial_configuration(robot: Robot, values) -> np.ndarray:
    """``simulation.q0`` as a configuration: nq values as they are, or (for arms with continuous
    joints, whose configuration is (cos, sin) per joint) nv joint angles, mapped by
    ``pin.integrate`` from the neutral configuration."""
    values = np.asarray(values, dtype=float)
    names = [robot.model.names[j] for j in range(1, robot.model.njoints)]
    if values.shape == (robot.nq,):
        return values
    if values.shape == (robot.nv,):
        return robot.integrate(robot.neutral(), values)
    expected = f"{robot.nv} joint values" + (
        f" (or the {robot.nq} configuration values)" if robot.nq != robot.nv else ""
    )
    raise ConfigError(f"simulation.q0: expected {expected} for joints {names}, got {len(values)}")


def _timing(config: ExperimentConfig) -> TimingLaw:
    tc = config.timing
    if tc is None:
        raise ConfigError("timing: required key is missing (a path is timed by a timing law)")
    with config_keys("timing"):
        return schema.kinds("timing")[tc.kind].build(tc, BuildContext(Path(".")))


def _dynamic(
    config: ExperimentConfig, model: Robot
) -> tuple[DynamicController, Parametrization | None]:
    """The dynamic law and, for an adaptive one with unknowns, its parametrisation."""
    dc = config.controller.dynamic
    kind = schema.kinds("controller.dynamic")[dc.kind]
    controller = kind.build(dc, BuildContext(Path("."), model))
    parametrization = getattr(controller, "parametrization", None)
    return controller, (parametrization if parametrization and parametrization.size else None)


def build_plant(config: ExperimentConfig, model: Robot, base_dir: str | Path = ".") -> Plant:
    """The plant of ``config``: the model (or ``plant.robot``) with the payload, the
    disturbances and the limits (``plant.*``)."""
    pc = config.plant
    robot = plant_robot(config, model, base_dir)
    if pc.payload is not None:
        p = pc.payload
        try:
            robot = robot.with_payload(
                p.mass, p.com, None if p.inertia is None else np.array(p.inertia), frame=p.frame
            )
        except FrameNotFound as exc:
            raise ConfigError(f"plant.payload.frame: {exc.render(PARAMETER_KEYS)}") from exc
    terms: list[Disturbance] = []
    nv = model.nv
    if pc.friction is not None:
        f = pc.friction
        friction = {"coefficients": "plant.friction.viscous", "levels": "plant.friction.coulomb"}
        with config_keys("plant.friction", **friction):
            if f.viscous is not None:
                terms.append(ViscousFriction(f.viscous, nv))
            if f.coulomb is not None:
                terms.append(CoulombFriction(f.coulomb, nv, smoothing=f.smoothing))
    if pc.external_torque is not None:
        e = pc.external_torque
        with config_keys("plant.external_torque"):
            terms.append(
                SinusoidalTorque(
                    e.amplitude, nv, frequency=e.frequency, phase=e.phase, offset=e.offset
                )
            )
    disturbance = None if not terms else terms[0] if len(terms) == 1 else DisturbanceSum(terms)
    if pc.armature is not None:
        with config_keys("plant"):
            robot = robot.with_armature(pc.armature)
    drive = None
    if pc.sensors is not None or pc.delay_samples or pc.actuator is not None:
        sc = pc.sensors
        sensors = None
        with config_keys("plant"):
            if sc is not None:
                sensors = Sensors(
                    sc.position_resolution, sc.position_noise, sc.velocity_noise,
                    sc.velocity, sc.velocity_cutoff, sc.seed,
                )  # fmt: skip
            bandwidth = None if pc.actuator is None else pc.actuator.bandwidth
            drive = Drive(sensors, pc.delay_samples, bandwidth)
            drive.start(robot, config.simulation.dt, robot.neutral(), np.zeros(robot.nv))  # checks
    physics = None
    if pc.physics == "mujoco":
        m = pc.mujoco or MujocoConfig.model_validate({})
        with config_keys("plant"):
            physics = MujocoPhysics(m.integrator, m.timestep)
            physics.substeps(config.simulation.dt)  # refused here, not when the run starts
    elif pc.mujoco is not None:
        raise ConfigError(
            "plant.mujoco: set for MuJoCo's integrator, but plant.physics is "
            "'pinocchio'; set plant.physics: mujoco or remove plant.mujoco"
        )
    with config_keys("plant"):
        return Plant(
            robot,
            disturbance,
            torque_limits=pc.torque_limits,
            joint_limits=pc.joint_limits,
            physics=physics,
            drive=drive,
        )


def build_configured(config_path: str | Path, overrides: list[str]) -> Experiment:
    """The experiment of the config file ``config_path`` with its ``--set`` overrides;
    errors name the config file (the commands' way to build)."""
    config = load_config(config_path, overrides)
    try:
        return build_experiment(config, Path(config_path).parent)
    except ConfigError as exc:
        raise ConfigError(f"{config_path}: {exc}") from exc


def excitation(recording, window: float | None = None, experiment: Experiment | None = None):
    """The excitation of ``recording``'s unknown parameters
    (:func:`pfollow.simulation.excitation.excitation_of`) over windows of ``window`` seconds;
    ``experiment`` is the run's, rebuilt from the recording's configuration when not given."""
    if experiment is None:
        source = str(recording.path or "recording")
        experiment = build_experiment(
            recorded_config(recording.config, recording.files, source), "/"
        )
    return excitation_of(recording, experiment, window)
