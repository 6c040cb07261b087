"""The simulation loop's parts, written once for both engines: what a loop is configured with
(:class:`LoopSettings`), the integrators (:func:`euler_step`, :func:`rk4_step`), the warm
start of the projection (:func:`warm_start`), the state's health (:func:`diverged`,
:func:`check_state`) and the joint events' counting (:func:`count_events`).

Each is written on operations that numbers (numpy, the pinocchio engine) and CasADi
expressions (the compiled engine's traced step) share, or takes them as :class:`Ops`, so that
the two engines step by the same formulas in the same order (their runs agree to rounding)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

import casadi as ca
import numpy as np

from ..exceptions import Diverged, NonFiniteState
from .protocols import ControllerProtocol, PlantProtocol
from .stability import MAX_JOINT_SPEED

__all__ = [
    "NUMERIC",
    "SYMBOLIC",
    "LoopSettings",
    "Ops",
    "check_state",
    "count_events",
    "diverged",
    "euler_step",
    "rk4_step",
    "warm_start",
]


@dataclass(frozen=True)
class LoopSettings:
    """What an engine's loop is configured with (:class:`~pfollow.Simulator` makes it)."""

    plant: PlantProtocol
    """The plant stepped (:class:`~pfollow.Plant`)."""
    controller: ControllerProtocol
    """The cascade that commands it (:class:`~pfollow.control.PathFollowingController`)."""
    dt: float
    """The step [s]."""
    integrator: str
    """``rk4`` or ``euler`` (semi-implicit)."""
    control: str
    """``continuous`` (the controller at every RK4 stage) or ``sampled`` (held over a step)."""
    use_compiler: bool | None = None
    """True to require a C compiler, False for CasADi's virtual machine, None where found."""
    likely_cause: Callable[[], str] = lambda: ""
    """Why a run would diverge (the damping against its bound), for the error's message."""
    cache_key: str = ""
    """A description of every input of the trace (the configuration and the contents of the
    files it names), under which the compiled engine keeps what it built between processes
    (:mod:`pfollow.engines.engine_cache`); empty: nothing is kept."""


class Ops(NamedTuple):
    """The operations the loop's checks use, on numbers or on CasADi expressions."""

    fabs: Callable
    total: Callable
    largest: Callable
    where: Callable
    both: Callable


NUMERIC = Ops(np.abs, np.sum, np.max, np.where, np.logical_and)
SYMBOLIC = Ops(ca.fabs, ca.sum1, ca.mmax, ca.if_else, ca.logic_and)


def euler_step(dt: float, q, v, a, acc, rate, integrate: Callable) -> tuple:
    """Semi-implicit Euler: v+ = v + dt acc, q+ = q (+) dt v+, a+ = a + dt rate."""
    v_new = v + dt * acc
    return integrate(q, dt * v_new), v_new, a + dt * rate


def rk4_step(dt: float, t, q, v, a, acc, rate, slopes: Callable, integrate: Callable) -> tuple:
    """Classical Runge-Kutta on (q, v, a) from the first slope (acc, rate) at t;
    ``slopes(t, q, v, a)`` -> (acc, rate) gives the other three (the controller held over the
    step under sampled control, evaluated at each stage under continuous control)."""
    h = 0.5 * dt
    v2 = v + h * acc
    acc2, r2 = slopes(t + h, integrate(q, h * v), v2, a + h * rate)
    v3 = v + h * acc2
    acc3, r3 = slopes(t + h, integrate(q, h * v2), v3, a + h * r2)
    v4 = v + dt * acc3
    acc4, r4 = slopes(t + dt, integrate(q, dt * v3), v4, a + dt * r3)
    c = dt / 6.0
    q_new = integrate(q, c * (v + 2 * v2 + 2 * v3 + v4))
    v_new = v + c * (acc + 2 * acc2 + 2 * acc3 + acc4)
    a_new = a + c * (rate + 2 * r2 + 2 * r3 + r4)
    return q_new, v_new, a_new


def warm_start(s, s_dot, elapsed):
    """Where the projection starts ``elapsed`` [s] after the foot point s of rate s_dot:
    s + s_dot elapsed, off by O(elapsed^2) (the next step's, an RK4 stage's)."""
    return s + s_dot * elapsed


def diverged(q, v, a, ops: Ops = SYMBOLIC):
    """1 (True) where the state is not finite or a joint is faster than
    :data:`~pfollow.engines.stability.MAX_JOINT_SPEED` (a sum is NaN or infinite if any
    term is)."""
    finite = ops.fabs(ops.total(q) + ops.total(v) + ops.total(a)) < math.inf
    return ops.both(finite, ops.largest(ops.fabs(v)) <= MAX_JOINT_SPEED) == 0


def check_state(
    robot, t: float, q: np.ndarray, v: np.ndarray, a: np.ndarray, likely_cause: Callable[[], str]
) -> None:
    """Raise :class:`Diverged` (:class:`NonFiniteState` for NaN or infinity) if the state at
    time t [s] of ``robot`` (float arrays) has :func:`diverged`, naming the fastest joint."""
    speed2 = v.dot(v)  # |v|^2 <= MAX^2 and a finite sum: healthy (the every-step fast path)
    if speed2 <= MAX_JOINT_SPEED**2 and math.isfinite(speed2 + q.dot(q) + a.dot(a)):
        return
    if not diverged(q, v, a, NUMERIC):
        return
    if not (np.isfinite(q).all() and np.isfinite(v).all() and np.isfinite(a).all()):
        raise NonFiniteState(t, "the state diverged (NaN or infinite)", likely_cause())
    j = int(np.argmax(np.abs(v)))
    name, unit = robot.velocity_names[j], robot.velocity_units[j]
    raise Diverged(
        t,
        f"the state grows without bound: joint {name!r} moves at {abs(v[j]):.3g} "
        f"{unit}/s, beyond {MAX_JOINT_SPEED:g}",
        likely_cause(),
    )


def count_events(count, first, flag, t, ops: Ops = SYMBOLIC) -> tuple:
    """(count + flag, first time): a joint event's per-joint step count and the first time
    [s] it was flagged, -1 while never (times are >= 0)."""
    return count + flag, ops.where(ops.both(first < 0, flag > 0.5), t, first)
