"""Timing laws beyond polynomials: constant speed, trapezoidal speed, quintic rest to rest."""

from __future__ import annotations

import math
from typing import Literal

import casadi as ca
from pydantic import Field

from ...exceptions import InvalidParameter
from ...schema import Section, register
from .base import TimingLaw


def _positive(name: str, value: float) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0):
        raise InvalidParameter(f"{value!r} must be a finite number > 0", name=name)
    return value


class ConstantSpeed(TimingLaw):
    """s_d(t) = s0 + speed t.

    Args:
        speed: [m/s], any finite number (negative runs backwards along the path).
        s0: s_d(0) [m].
    """

    def __init__(self, speed: float, s0: float = 0.0):
        self.speed, self.s0 = float(speed), float(s0)
        if not (math.isfinite(self.speed) and math.isfinite(self.s0)):
            raise InvalidParameter("must be finite numbers", name=("speed", "s0"))

    def expression(self, t):
        return self.s0 + self.speed * t


class Trapezoidal(TimingLaw):
    """Rest to rest over ``distance`` with speed and acceleration limits.

    Accelerates at ``a_max`` to ``v_max``, cruises, decelerates at ``a_max`` and stops at
    s0 + distance (a triangular profile when the distance is too short to reach v_max); then
    holds. The acceleration is discontinuous at the switching times, so theta_ddot_ref is too.

    Args:
        distance: [m] > 0. v_max: [m/s] > 0. a_max: [m/s^2] > 0. s0: start [m].
    """

    def __init__(self, distance: float, v_max: float, a_max: float, s0: float = 0.0):
        self.distance = _positive("distance", distance)
        self.v_max = _positive("v_max", v_max)
        self.a_max = _positive("a_max", a_max)
        self.s0 = float(s0)
        v_peak = min(self.v_max, math.sqrt(self.distance * self.a_max))
        self.v_peak = v_peak
        self.t_acc = v_peak / self.a_max
        self.t_cruise = (self.distance - v_peak * self.t_acc) / v_peak
        self.duration = 2 * self.t_acc + self.t_cruise

    def expression(self, t):
        a, v, ta, tc, T = self.a_max, self.v_peak, self.t_acc, self.t_cruise, self.duration
        r = T - t
        s = ca.if_else(t < T, self.s0 + self.distance - 0.5 * a * r * r, self.s0 + self.distance)
        s = ca.if_else(t < ta + tc, self.s0 + 0.5 * v * ta + v * (t - ta), s)
        s = ca.if_else(t < ta, self.s0 + 0.5 * a * t * t, s)
        return ca.if_else(t <= 0.0, self.s0, s)


class Quintic(TimingLaw):
    """Rest to rest from s0 to s1 in ``duration``: s = s0 + (s1 - s0)(10 x^3 - 15 x^4 + 6 x^5),
    x = t / duration, with zero speed and acceleration at both ends; holds s1 afterwards.

    Args:
        s0, s1: start and end [m]. duration: [s] > 0.
    """

    def __init__(self, s0: float, s1: float, duration: float):
        self.s0, self.s1 = float(s0), float(s1)
        self.duration = _positive("duration", duration)

    def expression(self, t):
        x = ca.fmin(ca.fmax(t / self.duration, 0.0), 1.0)
        return self.s0 + (self.s1 - self.s0) * x**3 * (10 - 15 * x + 6 * x * x)


class ConstantSpeedTiming(Section):
    """``timing.kind: constant_speed``: s_d = s0 + speed t."""

    kind: Literal["constant_speed"]
    speed: float
    s0: float = 0.0


class TrapezoidalTiming(Section):
    """``timing.kind: trapezoidal``: accelerate, cruise, decelerate over ``distance``."""

    kind: Literal["trapezoidal"]
    distance: float = Field(gt=0)
    v_max: float = Field(gt=0)
    a_max: float = Field(gt=0)
    s0: float = 0.0


class QuinticTiming(Section):
    """``timing.kind: quintic``: from s0 to s1 in ``duration``, at rest at both ends."""

    kind: Literal["quintic"]
    s0: float = 0.0
    s1: float
    duration: float = Field(gt=0)


register("timing", ConstantSpeedTiming, lambda c, ctx: ConstantSpeed(c.speed, c.s0))
register(
    "timing",
    TrapezoidalTiming,
    lambda c, ctx: Trapezoidal(c.distance, c.v_max, c.a_max, c.s0),
)
register("timing", QuinticTiming, lambda c, ctx: Quintic(c.s0, c.s1, c.duration))
