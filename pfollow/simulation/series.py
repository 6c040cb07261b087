"""The recorded time series, declared once: each one's name, per-sample shape, unit and
meaning. Both engines allocate and assemble their samples from it, the recording writes,
reads and validates it, and the tests check that :class:`~pfollow.SimulationResult` and
:class:`~pfollow.Recording` carry each one (docs/recording.md documents them)."""

from __future__ import annotations

import math
from typing import NamedTuple


class Series(NamedTuple):
    name: str
    shape: tuple
    """Per sample: () for a scalar, else sizes, "nq", "nv" or "k" standing for the arm's
    configuration size, its joints and the number of unknown parameters."""
    unit: str
    doc: str


RECORDED = (
    Series("t", (), "s", "time"),
    Series("q", ("nq",), "rad, m", "joint positions"),
    Series("v", ("nv",), "rad/s, m/s", "joint velocities"),
    Series("u", ("nv",), "N m, N", "commanded torques"),
    Series("xi", (3,), "m", "path coordinates (s, q2, q3)"),
    Series("xi_d", (3,), "m", "desired path coordinates (s_d, q2d, q3d)"),
    Series("theta_dot_ref", ("nv",), "rad/s, m/s", "the kinematic stage's output"),
    Series("a_hat", ("k",), "parameter units", "parameter estimates"),
    Series("p", (3,), "m", "tool position"),
    Series("r", (3,), "m", "foot point r(s) on the path"),
    Series("rotation", (3, 3), "-", "path frame [T, U1, U2] at the foot point (columns)"),
    Series("orientation_error", (3,), "rad", "log3(R_d^T R) of a 6-D task, zeros otherwise"),
)
"""What a simulation records at every recorded sample, in this order."""


def resolve(shape: tuple, sizes: dict[str, int]) -> tuple[int, ...]:
    """A per-sample shape (:attr:`Series.shape`) in numbers, for the sizes {"nq": ..,
    "nv": .., "k": ..}."""
    return tuple(sizes[d] if isinstance(d, str) else d for d in shape)


def width(shape: tuple, sizes: dict[str, int]) -> int:
    """Numbers per sample of a per-sample shape."""
    return math.prod(resolve(shape, sizes))
