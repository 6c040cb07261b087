"""Per-joint events a run watches and reports: torque saturation, position limits.

Each is a flag per joint and step, recorded per sample (N x nv), with the time each joint
spent flagged (counted at every step) and when it was first flagged. One declaration serves
the plant (which computes the flags), both engines, the result, the recording and the
summary.
"""

from __future__ import annotations

from typing import NamedTuple


class JointEvent(NamedTuple):
    flags: str
    """The recorded per-sample flags (N x nv) and the plant's name for the event."""
    time: str
    """Per joint, the time spent flagged [s]."""
    start: str
    """Per joint, the first time it was flagged [s], NaN if never."""
    label: str
    """What the summary says of a flagged joint."""
    never: str
    """What the summary says when no joint was ever flagged."""


JOINT_EVENTS = (
    JointEvent("saturated", "saturation_time", "saturation_start", "torque saturated",
               "torque limits: never reached"),
    JointEvent("beyond_limits", "limit_time", "limit_start", "beyond its position limits",
               "position limits: never exceeded"),
)  # fmt: skip
"""Every event, in a fixed order."""
