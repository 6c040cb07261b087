"""Where a robot's URDF is and how its joints are locked: the file of an example-robot-data
robot (without building it), a URDF path or a name, and the reference configuration that
``pin.buildReducedModel`` locks joints at. :class:`pfollow.model.Robot` loads through these."""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import ModelError, RobotNotFound, literal

__all__ = ["example_urdf", "locate_urdf", "lock_reference", "reduced_model", "srdf_path"]


def example_urdf(name: str) -> tuple[Path, list[str]]:
    """The URDF of an example-robot-data robot and the package directory its
    ``package://example-robot-data/...`` mesh URIs resolve from."""
    # deferred, start-up: example_robot_data.robots_loader only when used
    from example_robot_data.robots_loader import ROBOTS, RobotLoader, getModelPath

    if name not in ROBOTS:
        raise RobotNotFound(name, sorted(ROBOTS))
    loader = ROBOTS[name]
    if loader.urdf_filename and loader.__init__ is RobotLoader.__init__:
        # the file, as the loader's constructor finds it, without the constructor's building
        # of the robot and its meshes (0.6 s for the UR5, of which pfollow uses nothing)
        relative = os.path.join(loader.path, loader.urdf_subpath, loader.urdf_filename)
        model_path = loader.model_path or getModelPath(relative)
    else:  # a loader of its own making: construct it
        built = loader()
        relative, model_path = built.df_path, built.model_path
    return Path(model_path, relative).resolve(), [
        os.path.normpath(os.path.join(model_path, "..", ".."))
    ]


def locate_urdf(robot: str | os.PathLike) -> tuple[Path, list[str]]:
    """(URDF path, package directories) for a URDF file or an example-robot-data name."""
    path = Path(robot)
    if path.suffix.lower() == ".urdf" or path.is_file():
        if not path.is_file():
            raise RobotNotFound(str(path))
        return path.resolve(), [str(path.resolve().parent)]
    return example_urdf(str(robot))


def lock_reference(model: pin.Model, locked: Mapping[str, float]) -> tuple[list[int], np.ndarray]:
    """Joint ids and the reference configuration for ``pin.buildReducedModel``."""
    names = [model.names[j] for j in range(1, model.njoints)]
    q_ref = pin.neutral(model)
    ids = []
    for name, value in locked.items():
        if not model.existJointName(name):
            raise ModelError(
                "{locked_joints}: "
                + literal(f"no joint {name!r}; joints: {', '.join(map(repr, names))}"),
                mentions=("locked_joints",),
            )
        j = model.getJointId(name)
        joint = model.joints[j]
        value = float(value)
        if joint.nq == 1:
            q_ref[joint.idx_q] = value
        elif joint.nq == 2 and joint.nv == 1:  # continuous: (cos, sin)
            q_ref[joint.idx_q : joint.idx_q + 2] = (np.cos(value), np.sin(value))
        else:
            raise ModelError(
                "{locked_joints}: "
                + literal(f"joint {name!r} of kind {joint.shortname()} cannot be locked at one "
                          "value"),
                mentions=("locked_joints",),
            )  # fmt: skip
        ids.append(j)
    return sorted(ids), q_ref


def reduced_model(model: pin.Model, locked: Mapping[str, float], geometry=None):
    """``pin.buildReducedModel`` with the ``locked`` joints fixed at their values: the reduced
    model, or (model, geometry) with a ``geometry`` model reduced alike. A locked joint named
    as a link (the SO-100's joint and link ``gripper``) is renamed ``<name>_joint`` first:
    Pinocchio's reduction cannot tell their frames apart."""
    ids, q_ref = lock_reference(model, locked)
    model = pin.Model(model)
    bodies = {f.name for f in model.frames if f.type == pin.FrameType.BODY}
    for j in ids:
        name = model.names[j]
        if name in bodies:
            model.names[j] = f"{name}_joint"
            for i, frame in enumerate(model.frames):
                if frame.type == pin.FrameType.JOINT and frame.name == name:
                    frame.name = f"{name}_joint"
                    model.frames[i] = frame
    if geometry is None:
        return pin.buildReducedModel(model, ids, q_ref)
    return pin.buildReducedModel(model, geometry, ids, q_ref)


def srdf_path(robot) -> Path | None:
    """The SRDF beside a robot's URDF, as example-robot-data and ROS description packages lay
    them out (``<package>/srdf/<name>.srdf`` for ``<package>/urdf/<name>.urdf``); None where
    there is none (or the robot has no URDF)."""
    if robot.urdf_path is None:
        return None
    urdf = Path(robot.urdf_path)
    srdf = urdf.parent.parent / "srdf" / f"{urdf.stem}.srdf"
    return srdf if srdf.is_file() else None
