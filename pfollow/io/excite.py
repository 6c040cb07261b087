"""``pfollow excite``: a periodic joint trajectory designed to excite an arm's base parameters
(:func:`pfollow.model.excitation_design.design_excitation`), written as a configuration that
``pfollow run`` executes (a joint ``trajectory`` in place of the path and timing law; the
dynamic law tracks it, :class:`~pfollow.control.trajectory.JointTrajectoryController`) and
whose recording ``pfollow identify`` reads."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..exceptions import InvalidParameter, PfollowError

if TYPE_CHECKING:  # the command line's start-up imports this module: nothing heavy at the top
    from ..model.excitation_design import ExcitationDesign
    from ..model.robot import Robot

__all__ = [
    "CONFIG_SUFFIXES",
    "ExcitationConfig",
    "ExciteError",
    "excitation_config",
    "excitation_text",
]

CONFIG_SUFFIXES = (".yaml", ".yml")


class ExciteError(PfollowError, ValueError):
    """A bad argument of ``pfollow excite`` (its message names the option)."""


@dataclass(frozen=True)
class ExcitationConfig:
    """What :func:`excitation_config` made: the configuration and the design behind it."""

    config: dict[str, Any]
    """The experiment configuration (as YAML would hold it)."""
    design: ExcitationDesign
    helix_condition_number: float | None = None
    """The same measure on the source configuration's path-following run of the same
    duration (a source config with a path only), for comparison."""


def _source(source: str, frame: str | None, locked: dict[str, float], package_dirs: list[str]):
    """(robot section, plant section, controller section or None, the model, the source
    experiment's config or None) of ``source``: an experiment configuration, a URDF file or an
    example-robot-data name."""
    from ..model.robot import Robot  # deferred, start-up: numpy, pinocchio only when used

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .config import load_config

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .experiment import load_robot

    if Path(source).suffix in CONFIG_SUFFIXES:
        if frame is not None or locked or package_dirs:
            raise ExciteError(
                f"{source}: --frame, --lock and --package-dir are for a robot; a "
                "configuration names its own"
            )
        config = load_config(source)
        model = load_robot(config, Path(source).parent)
        data = config.model_dump(mode="json")  # (what dump_config writes)
        robot: dict[str, Any] = {k: v for k, v in data["robot"].items() if v not in (None, [], {})}
        return robot, data.get("plant"), data["controller"], model, config
    if frame is None:
        raise ExciteError(
            f"--frame: give the tool frame of {source!r} (pfollow inspect lists them)"
        )
    robot = {"frame": frame}
    if Path(source).suffix == ".urdf" or Path(source).exists():
        path = Path(source).resolve()
        robot["urdf"] = str(path)
        robot["package_dirs"] = [str(Path(d).resolve()) for d in package_dirs]
        model = Robot.from_urdf(path, frame, package_dirs=robot["package_dirs"],
                                locked_joints=locked)  # fmt: skip
    else:
        robot["example"] = source
        model = Robot.from_example(source, frame, locked_joints=locked)
    if locked:
        robot["locked_joints"] = dict(locked)
    return robot, None, None, model, None


def excitation_config(
    source: str,
    name: str = "excitation",
    frame: str | None = None,
    locked: dict[str, float] | None = None,
    package_dirs: list[str] | None = None,
    period: float = 10.0,
    harmonics: int = 5,
    periods: int = 3,
    margin: float = 0.9,
    starts: int = 3,
    seed: int = 0,
    dt: float = 1e-3,
    Kp: float = 10.0,
    Kd: float | None = None,
    compare: bool = False,
) -> ExcitationConfig:
    """The excitation run of ``source`` (an experiment configuration, whose robot and plant
    it keeps, a URDF file or an example-robot-data name with its tool ``frame`` and
    ``locked`` joints): the trajectory of :func:`~pfollow.model.excitation_design.
    design_excitation` (``period`` [s], ``harmonics``, ``margin``, ``starts``, ``seed``),
    repeated ``periods`` times, tracked by the non-adaptive law (eq. 32 on the model) with
    the joint-space gain ``Kp`` [1/s] and damping ``Kd`` (default: the source's, else the
    law's own default, proportional to the arm's mass matrix, docs/config.md),
    integrated by RK4 at ``dt`` [s] under continuous control, every sample recorded.
    ``compare``: also the same measure on the source configuration's own path-following run
    of the same duration."""
    import numpy as np  # deferred, start-up: numpy only when used

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..model.excitation_design import design_excitation

    # deferred, start-up: numpy only when used
    from ..model.fourier_trajectory import FourierTrajectory

    if not (isinstance(periods, int) and periods >= 1):
        raise InvalidParameter(f"{periods!r} must be a whole number >= 1", name="periods")
    robot, plant, controller, model, source_config = _source(
        source, frame, dict(locked or {}), list(package_dirs or [])
    )
    if Kd is None:  # the source's; else none given: the law's default, Kd in proportion to M
        Kd = None if controller is None else controller.get("dynamic", {}).get("Kd")
    # the run's own settings (dt, Kp, Kd, the duration) checked before the design's seconds,
    # on a trajectory at rest at the neutral configuration
    at_rest = FourierTrajectory(
        period, model.neutral(), np.zeros((model.nv, harmonics)), np.zeros((model.nv, harmonics))
    )
    _check_runs(_run_config(name, "", robot, plant, at_rest, Kp, Kd, periods, dt))
    design = design_excitation(model, period, harmonics, margin=margin, starts=starts,
                               seed=seed)  # fmt: skip
    description = (
        f"excitation by design (Swevers et al. 1997): {harmonics} harmonics of "
        f"{period:g} s, cond {design.condition_number:.4g} (unit-norm columns)"
    )
    config = _run_config(name, description, robot, plant, design.trajectory, Kp, Kd, periods, dt)
    _check_runs(config)
    helix = None
    if compare and source_config is not None and source_config.path is not None:
        helix = _path_condition_number(source, model, periods * period)
    return ExcitationConfig(config, design, helix)


def _run_config(
    name: str,
    description: str,
    robot: dict,
    plant: dict | None,
    trajectory,
    Kp: float,
    Kd: float | None,
    periods: int,
    dt: float,
) -> dict[str, Any]:
    """The configuration of the run that tracks ``trajectory`` (a FourierTrajectory) from its
    start, ``periods`` times, by the non-adaptive law (as YAML would hold it)."""
    q0 = trajectory.sample(0.0)[0][0]
    dynamic: dict[str, Any] = {"kind": "non_adaptive"}
    if Kd is not None:
        dynamic["Kd"] = Kd
    config: dict[str, Any] = {
        "name": name,
        "description": description,
        "robot": robot,
        "trajectory": {"kind": "fourier", **trajectory.to_dict()},
        "controller": {
            "kinematic": {"Kp": Kp},
            "dynamic": dynamic,
        },
        "simulation": {
            "duration": periods * trajectory.period,
            "dt": dt,
            "integrator": "rk4",  # (with a held command, see docs/identification.md)
            "control": "continuous",
            "q0": q0.tolist(),
        },
        "output": {"record_every": 1},
    }
    if plant is not None:
        config["plant"] = plant
    return config


def _check_runs(config: dict[str, Any]) -> None:
    """Refuse a configuration that ``pfollow run`` would refuse (a step, a gain or a length
    out of range), by building its experiment as a run does: one line naming the key."""
    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .config import ConfigError, parse_config

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .experiment import build_experiment

    try:
        build_experiment(parse_config(config, "the configuration to write"), ".")
    except ConfigError as exc:
        raise ExciteError(f"{exc} (nothing was written)") from None


def _path_condition_number(source: str, model: Robot, duration: float) -> float | None:
    """The design's measure (cond of the base regressor, unit-norm columns) on the source
    configuration's own run over ``duration`` [s], from its recorded motion (None if the run
    fails)."""
    import numpy as np  # deferred, start-up: numpy only when used

    # deferred, start-up: numpy, pinocchio, scipy only when used
    from ..model.identifiability import base_parameters

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..model.identification import MotionSamples, condition_number, motion_regressor

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from .experiment import build_configured

    experiment = build_configured(source, [f"simulation.duration={duration!r}"])
    result = experiment.run(progress=None)
    if len(result.t) < 10:
        return None
    acc = np.gradient(result.v, result.t, axis=0)
    motion = MotionSamples(result.t, result.q, result.v, acc, np.zeros_like(result.v))
    return condition_number(base_parameters(model).regressor(motion_regressor(model, motion)))


def excitation_text(made: ExcitationConfig, source: str) -> str:
    """The configuration ``made`` as the YAML text ``pfollow excite`` writes: a header of
    comments (what it is, its condition number, the limits it uses) over the configuration."""
    import yaml  # deferred, start-up: yaml only when used

    d = made.design
    lines = [
        f"# Written by 'pfollow excite {source}':",
        "# a periodic joint trajectory (finite Fourier series, Swevers et al. 1997) that",
        "# minimises the condition number of the base regressor within the URDF's position,",
        "# velocity and effort limits. Run it with 'pfollow run', then identify with",
        "# 'pfollow identify' on its recording.",
        f"# condition number (unit-norm columns): {d.condition_number:.4g} "
        f"(best random start {d.start_condition_number:.4g})",
        f"# peak use of the limits: position {d.peaks['position']:.0%}, velocity "
        f"{d.peaks['velocity']:.0%}, torque {d.peaks['torque']:.0%} (of the model)",
    ]
    if made.helix_condition_number is not None:
        lines.append(
            f"# the source's path-following run of the same duration: "
            f"{made.helix_condition_number:.4g}"
        )
    return "\n".join(lines) + "\n" + yaml.safe_dump(made.config, sort_keys=False)
