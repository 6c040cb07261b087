"""Timing laws s_d(t): the desired arc length along the path against time."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import NamedTuple


class TimingSample(NamedTuple):
    """s_d and its time derivatives at one instant."""

    s: float
    """s_d(t) [m]."""
    s_dot: float
    """ds_d/dt [m/s]."""
    s_ddot: float
    """d^2 s_d/dt^2 [m/s^2]."""


class TimingLaw(ABC):
    """A twice-differentiable s_d(t)."""

    @abstractmethod
    def __call__(self, t: float) -> TimingSample:
        """s_d, its rate and its acceleration at time t [s]."""


def held_at_ends(sample: TimingSample, s_min: float, s_max: float) -> TimingSample:
    """``sample`` held at an end of a finite path [s_min, s_max] once it is reached (speed and
    acceleration zero there)."""
    if sample.s >= s_max:
        return TimingSample(s_max, 0.0, 0.0)
    if sample.s <= s_min:
        return TimingSample(s_min, 0.0, 0.0)
    return sample
