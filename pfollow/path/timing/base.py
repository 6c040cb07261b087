"""Timing laws s_d(t): the desired arc length along the path against time."""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import casadi as ca
import numpy as np


class TimingSample(NamedTuple):
    """s_d and its time derivatives at one instant, as floats or as CasADi expressions (a
    law's ``symbolic``)."""

    s: Any
    """s_d(t) [m]."""
    s_dot: Any
    """ds_d/dt [m/s]."""
    s_ddot: Any
    """d^2 s_d/dt^2 [m/s^2]."""


class TimingLaw(ABC):
    """A twice-differentiable s_d(t), given by its expression (:meth:`expression`): the rate
    and acceleration follow by automatic differentiation, and the numbers (:meth:`__call__`)
    are those expressions evaluated, on both engines alike."""

    _sample: ca.Function | None = None
    state_names: tuple[str, ...] = ()
    """A governed law's states (:class:`pfollow.planning.Governed`: s_d and s_d'), which the
    controller integrates with its own; empty for a law of time alone."""

    @abstractmethod
    def expression(self, t: Any) -> Any:
        """s_d(t) [m] as a CasADi expression of the SX symbol t [s]."""

    def symbolic(self, t: Any) -> TimingSample:
        """s_d, ds_d/dt and d^2 s_d/dt^2 as CasADi expressions of the SX symbol t."""
        s = self.expression(t)
        s_dot = ca.jacobian(s, t)
        return TimingSample(s, s_dot, ca.jacobian(s_dot, t))

    def planned(self, t: Any) -> TimingSample:
        """s_d(t) and its derivatives as planned before the run, as CasADi expressions of the
        SX symbol t: :meth:`symbolic` for a law of time alone; a governed law's offline
        profile (what ``pfollow plan`` walks and the number :meth:`__call__` gives)."""
        return self.symbolic(t)

    def at_time(self, expressions: list, t: Any) -> list:
        """``expressions`` of the kinematic stage, traced with :meth:`symbolic`, made
        expressions of the run's time t: the identity for a law of time alone (a governed
        law's :meth:`symbolic` has a clock of its own, set to t here)."""
        return expressions

    def held(self, sample: TimingSample, s_min: float, s_max: float) -> TimingSample:
        """``sample`` (:meth:`symbolic`'s) on a path [s_min, s_max] [m]: held at an end once it
        has passed it (:func:`held_at_ends`). A law that comes to rest at its end by itself
        (:class:`pfollow.planning.Governed`) returns it as it is."""
        return held_at_ends(sample, s_min, s_max)

    def initial_state(self) -> np.ndarray:
        """The values of :attr:`state_names` at t = 0 (empty for a law of time alone)."""
        return np.zeros(0)

    def prepare(self, stage: Any, q0: Any, s0_hint: float = 0.0, dt: float = 1e-3) -> None:
        """Fit the law to the arm and path it times, once the kinematic stage ``stage``
        exists, for a run from q0 with control period dt [s] (``s0_hint``: where the
        projection of q0 starts looking [m]). Most laws depend on time alone and do nothing;
        the time-optimal law (:class:`pfollow.planning.TimeOptimal`) solves its profile here."""
        return None

    def __call__(self, t: float) -> TimingSample:
        """s_d [m], its rate [m/s] and its acceleration [m/s^2] at time t [s]: :meth:`planned`
        evaluated (one CasADi function, built on first use)."""
        if self._sample is None:
            sym = ca.SX.sym("t")
            self._sample = ca.Function("pfollow_timing", [sym], list(self.planned(sym)))
        return TimingSample(*(float(x) for x in self._sample(float(t))))


def held_at_ends(sample: TimingSample, s_min: float, s_max: float) -> TimingSample:
    """``sample`` (CasADi expressions) held at an end of a finite path [s_min, s_max] once it
    has passed it: s_d at the end, its speed and acceleration zero. At the end itself the law's
    own rates are kept, so that the joint path's derivatives there (the walk's dq/ds and
    d2q/ds2, which the time-optimal law interpolates) are the path's, not zero."""
    s, s_dot, s_ddot = sample
    for end, past in ((s_max, s > s_max), (s_min, s < s_min)):
        if math.isfinite(end):
            s, s_dot, s_ddot = (
                ca.if_else(past, end, s),
                ca.if_else(past, 0.0, s_dot),
                ca.if_else(past, 0.0, s_ddot),
            )
    return TimingSample(s, s_dot, s_ddot)
