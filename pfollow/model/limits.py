"""An arm's limits, per joint, as a plan checks them: position, velocity and torque."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter
from .robot import Robot

__all__ = ["JointLimits", "joint_limits", "per_joint_limits", "position_limits"]

UNBOUNDED = 1e30
"""A URDF limit at or above this is no limit (URDF writers use huge numbers for none)."""

_URDF_WORDS = {"effortLimit": "effort", "velocityLimit": "velocity"}


@dataclass(frozen=True)
class JointLimits:
    """Limits per velocity coordinate; NaN where a joint has none of that kind."""

    names: tuple[str, ...]
    """The joints, one per velocity coordinate."""
    lower: np.ndarray
    """Lower position limits [rad, m] (NaN: none, e.g. a continuous joint)."""
    upper: np.ndarray
    """Upper position limits [rad, m]."""
    q_index: np.ndarray
    """The configuration index of each velocity coordinate's position (-1 where the joint
    has no single position coordinate: a continuous joint's is (cos, sin))."""
    velocity: np.ndarray | None
    """Speed limits [rad/s, m/s], None where none is checked."""
    acceleration: np.ndarray | None
    """Acceleration limits [rad/s^2, m/s^2], None where none is checked."""
    torque: np.ndarray | None
    """Torque limits [N m, N], None where none is checked."""


def per_joint_limits(
    robot: Robot, spec: str | Sequence[float] | None, name: str, urdf_attribute: str | None
) -> np.ndarray | None:
    """Limits from ``spec``: None or ``"none"`` (no limit), ``"urdf"`` (the model's
    ``urdf_attribute``, e.g. ``effortLimit``), or one number > 0 per joint.

    Raises :class:`InvalidParameter` naming ``name`` for a bad list, or for ``"urdf"`` where
    the URDF has no usable limit for a joint.
    """
    if spec is None or (isinstance(spec, str) and spec == "none"):
        return None
    names = robot.velocity_names
    if isinstance(spec, str):
        if spec != "urdf" or urdf_attribute is None:
            allowed = "'urdf', 'none'" if urdf_attribute else "'none'"
            raise InvalidParameter(
                f"{spec!r} is not {allowed} or a list of {robot.nv} numbers", name=name
            )
        limits = np.asarray(getattr(robot.model, urdf_attribute), dtype=float).copy()
        bad = [
            n
            for n, x in zip(names, limits, strict=True)
            if not (math.isfinite(x) and 0 < x < UNBOUNDED)
        ]
        if bad:
            raise InvalidParameter(
                f"'urdf' but the URDF has no usable {_URDF_WORDS[urdf_attribute]} "
                f"limit for {bad}; give the limits as a list",
                name=name,
            )
        return limits
    try:
        limits = np.asarray(spec, dtype=float)
    except (TypeError, ValueError):
        limits = np.zeros(0)
    if limits.shape != (robot.nv,) or not np.all(np.isfinite(limits)) or np.any(limits <= 0):
        raise InvalidParameter(
            f"expected {robot.nv} numbers > 0 (joints {names}), got {spec!r}", name=name
        )
    return limits


def position_limits(robot: Robot) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The URDF's finite position limits per velocity coordinate (NaN where a joint has
    none: a continuous joint, or limits wider than 1e6), and the configuration index of each
    (see :attr:`JointLimits.q_index`)."""
    model = robot.model
    lower, upper, index = [], [], []
    for j in range(1, model.njoints):
        joint = model.joints[j]
        if joint.nv == 0:
            continue
        lo = float(model.lowerPositionLimit[joint.idx_q])
        hi = float(model.upperPositionLimit[joint.idx_q])
        bounded = joint.nq == 1 and math.isfinite(lo) and math.isfinite(hi) and lo < hi
        bounded = bounded and hi - lo < 1e6
        for _ in range(joint.nv):
            lower.append(lo if bounded else math.nan)
            upper.append(hi if bounded else math.nan)
            index.append(joint.idx_q if joint.nq == 1 else -1)
    return np.array(lower), np.array(upper), np.array(index, dtype=int)


def joint_limits(
    robot: Robot,
    velocity="urdf",
    torque="urdf",
    acceleration=None,
    names: tuple[str, str, str] = ("velocity_limits", "torque_limits", "acceleration_limits"),
) -> JointLimits:
    """The limits of ``robot`` as :func:`per_joint_limits` reads each spec (``names`` are
    the parameters that errors name)."""
    lower, upper, index = position_limits(robot)
    return JointLimits(
        tuple(robot.velocity_names),
        lower,
        upper,
        index,
        per_joint_limits(robot, velocity, names[0], "velocityLimit"),
        per_joint_limits(robot, acceleration, names[2], None),
        per_joint_limits(robot, torque, names[1], "effortLimit"),
    )
