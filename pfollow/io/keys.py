"""The configuration's key for each library parameter that a message may point to
(:attr:`pfollow.exceptions.PfollowError.mentions`): the library names its own parameters, the
configuration layer and the command line name the keys a user writes."""

from __future__ import annotations

__all__ = ["PARAMETER_KEYS"]

PARAMETER_KEYS = {
    "locked_joints": "robot.locked_joints",
    "package_dirs": "robot.package_dirs",
    "orientation": "controller.kinematic.orientation",
    "engine": "simulation.engine",
    "record_every": "output.record_every",
}
"""Library parameter -> configuration key."""
