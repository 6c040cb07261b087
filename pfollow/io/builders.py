"""The parts of an experiment that a config names and that more than the experiment needs:
the robot (:func:`load_robot`), the path (:func:`build_curve`) and the obstacles
(:func:`build_obstacles`); the viewer rebuilds a recording's scene from them,
:mod:`pfollow.io.experiment` builds the whole run."""

from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import numpy as np

from .. import schema
from ..exceptions import FrameNotFound, InvalidParameter, PfollowError, RobotNotFound
from ..model.collision import Obstacle
from ..model.robot import Robot
from ..path.curves import Curve, ParallelTransport, Placed, rotation_matrix
from ..schema import BuildContext
from .config import ConfigError, ExperimentConfig, RobotConfig
from .keys import PARAMETER_KEYS

__all__ = ["build_curve", "build_obstacles", "config_keys", "load_robot", "plant_robot"]


@contextmanager
def config_keys(section: str, **renames: str):
    """Inside, an error of the library, which names its own parameters (``Helix(radius=-1)``
    says ``radius: ...``), is re-raised as a :class:`ConfigError` naming the config's keys
    (``path.radius: ...``): ``section.parameter``, or ``renames[parameter]`` where the key is
    named otherwise."""
    try:
        yield
    except ConfigError:
        raise
    except PfollowError as exc:
        text = exc.render(PARAMETER_KEYS)
        # a name that is a key already (``plant.torque_limits``) stays as it is; one dotted
        # within the section (``guard.dead_zone``) is prefixed like a plain parameter
        if (
            isinstance(exc, InvalidParameter)
            and exc.names
            and all(name.split(".")[0] not in ExperimentConfig.model_fields for name in exc.names)
        ):
            keys = (renames.get(n, f"{section}.{n}") for n in exc.names)
            text = exc.renamed(keys, PARAMETER_KEYS)
        raise ConfigError(text) from exc


def load_robot(config: ExperimentConfig, base_dir: str | Path = ".") -> Robot:
    """The robot of ``config``. Relative paths resolve against ``base_dir``; on success the
    config is updated with the absolute paths, so the resolved config names its files."""
    return _robot_of(config.robot, config.robot, "robot", base_dir)


def _robot_of(source, rc: RobotConfig, key: str, base_dir: str | Path) -> Robot:
    """The robot of ``source`` (a section with ``urdf`` or ``example`` and ``package_dirs``,
    named ``key``) with the frame and locked joints of ``rc``, the config's ``robot``; the
    paths of ``source`` made absolute."""
    base_dir = Path(base_dir)
    path = None
    try:
        if source.urdf is not None:
            path = Path(source.urdf)
            if not path.is_absolute():
                path = base_dir / path
            path = path.resolve()
            dirs = [
                str((Path(d) if Path(d).is_absolute() else base_dir / d).resolve())
                for d in source.package_dirs
            ]
            robot = Robot.from_urdf(
                path, rc.frame, package_dirs=dirs, locked_joints=rc.locked_joints
            )
            source.urdf, source.package_dirs = str(path), dirs
            return robot
        return Robot.from_example(source.example, rc.frame, locked_joints=rc.locked_joints)
    except RobotNotFound as exc:
        where = f"{key}.urdf" if source.urdf is not None else f"{key}.example"
        what = f"file {str(path)!r} not found" if source.urdf is not None else str(exc)
        raise ConfigError(f"{where}: {what}") from exc
    except FrameNotFound as exc:
        raise ConfigError(f"robot.frame: {exc.render(PARAMETER_KEYS)}") from exc
    except PfollowError as exc:
        raise ConfigError(f"{key}: {exc.render(PARAMETER_KEYS)}") from exc


def plant_robot(config: ExperimentConfig, model: Robot, base_dir: str | Path) -> Robot:
    """The true arm before its payload: ``plant.robot`` (checked to have the model's joints),
    else the model itself."""
    section = config.plant.robot
    if section is None:
        return model
    robot = _robot_of(section, config.robot, "plant.robot", base_dir)
    joints, model_joints = list(robot.model.names[1:]), list(model.model.names[1:])
    if joints != model_joints or robot.nq != model.nq:
        raise ConfigError(
            f"plant.robot: its joints {joints} are not the model's {model_joints} (robot); "
            "the true arm must move as the model does"
        )
    return robot


def build_curve(config: ExperimentConfig, base_dir: str | Path = ".") -> Curve:
    """The path of ``config``, placed and with its frame (``path.frame``)."""
    pc = config.path
    if pc is None:
        raise ConfigError("path: required key is missing (a joint trajectory has no path)")
    with config_keys("path"):
        curve = schema.kinds("path")[pc.kind].build(pc, BuildContext(Path(base_dir)))
        if not _is_identity(pc.origin, pc.rotation):
            curve = Placed(curve, pc.origin, pc.rotation)
        if pc.frame == "parallel":
            return ParallelTransport(curve)
        curve.check_frame()
        return curve


def _is_identity(origin, rotation) -> bool:
    """Whether a placement (origin, roll-pitch-yaw or matrix) leaves the curve where it is."""
    return not any(origin) and bool(np.allclose(rotation_matrix(rotation), np.eye(3), atol=0.0))


def build_obstacles(config: ExperimentConfig) -> tuple[Obstacle, ...]:
    """The obstacles of the config's ``scene`` (none without one)."""
    if config.scene is None:
        return ()
    obstacles = []
    for k, oc in enumerate(config.scene.obstacles):
        key = f"scene.obstacles[{k}]"
        with config_keys(key, rotation=f"{key}.orientation"):
            obstacle = Obstacle(
                oc.kind, oc.position, oc.orientation, oc.radius, oc.size, oc.length, oc.name
            )
            obstacles.append(obstacle)
    return tuple(obstacles)
