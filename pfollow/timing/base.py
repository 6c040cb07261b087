"""Timing laws s_d(t): the desired arc length along the path against time."""

from __future__ import annotations

import math
from abc import ABC
from typing import Any, NamedTuple

import casadi as ca

from ..exceptions import NoSymbolicForm


class TimingSample(NamedTuple):
    """s_d and its time derivatives at one instant."""

    s: float
    """s_d(t) [m]."""
    s_dot: float
    """ds_d/dt [m/s]."""
    s_ddot: float
    """d^2 s_d/dt^2 [m/s^2]."""


class TimingLaw(ABC):  # noqa: B024 - a subclass gives expression() or __call__()
    """A twice-differentiable s_d(t). Subclasses give s_d(t) as a CasADi expression
    (:meth:`expression`); its rate and acceleration follow by automatic differentiation on
    both engines. They may override :meth:`__call__` with a closed form for speed."""

    _ad_sample: ca.Function | None = None

    def __call__(self, t: float) -> TimingSample:
        """s_d, its rate and its acceleration at time t [s]: by default :meth:`symbolic`
        evaluated numerically (one CasADi function, built on first use)."""
        if self._ad_sample is None:
            if type(self).expression is TimingLaw.expression:
                raise TypeError(
                    f"{type(self).__name__} defines neither expression(t) nor __call__(t): "
                    "a timing law needs one of them"
                )
            sym = ca.SX.sym("t")
            self._ad_sample = ca.Function("pfollow_timing", [sym], list(self.symbolic(sym)))
        return TimingSample(*(float(x) for x in self._ad_sample(float(t))))

    def expression(self, t: Any) -> Any:
        """s_d(t) as a CasADi expression of the symbol t [s]; its derivatives follow by
        automatic differentiation (:meth:`symbolic`). Laws without one raise
        :class:`NoSymbolicForm`, and the compiled engine cannot run them."""
        raise NoSymbolicForm(self)

    def symbolic(self, t: Any) -> TimingSample:
        """s_d, ds_d/dt and d^2 s_d/dt^2 as CasADi expressions of the SX symbol t."""
        s = self.expression(t)
        s_dot = ca.jacobian(s, t)
        return TimingSample(s, s_dot, ca.jacobian(s_dot, t))


def held_at_ends_symbolic(sample: TimingSample, s_min: float, s_max: float) -> TimingSample:
    """:func:`held_at_ends` on CasADi expressions (``if_else`` for the branches)."""
    s, s_dot, s_ddot = sample
    for end, past in ((s_max, s >= s_max), (s_min, s <= s_min)):
        if math.isfinite(end):
            s, s_dot, s_ddot = (
                ca.if_else(past, end, s),
                ca.if_else(past, 0.0, s_dot),
                ca.if_else(past, 0.0, s_ddot),
            )
    return TimingSample(s, s_dot, s_ddot)


def held_at_ends(sample: TimingSample, s_min: float, s_max: float) -> TimingSample:
    """``sample`` held at an end of a finite path [s_min, s_max] once it is reached (speed and
    acceleration zero there)."""
    if sample.s >= s_max:
        return TimingSample(s_max, 0.0, 0.0)
    if sample.s <= s_min:
        return TimingSample(s_min, 0.0, 0.0)
    return sample
