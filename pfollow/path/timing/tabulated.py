"""A timing law given by a table: constant path acceleration between knots (a time-optimal
profile's form, as TOPP-RA's ``ParametrizeConstAccel`` gives it)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import BSpline

import casadi as ca

from ...exceptions import InvalidParameter
from ..curves.table import bspline
from .base import TimingLaw

__all__ = ["PiecewiseQuadratic"]


class PiecewiseQuadratic(TimingLaw):
    """s_d(t) through the knots (t_i, s_i, s_dot_i) with a constant acceleration on each
    interval: s_d and s_d' continuous, s_d'' piecewise constant. Before the first knot and
    after the last, s_d goes on at the end's speed (held where it is 0).

    Both engines and generated code evaluate it as a degree-2 B-spline with one knot per
    table knot (exact: a C1 piecewise quadratic is such a spline).

    Args:
        t: knot times [s], increasing.
        s: s_d at the knots [m].
        s_dot: s_d' at the knots [m/s]; s_{i+1} - s_i must equal (s_dot_i + s_dot_{i+1}) / 2
            (t_{i+1} - t_i), which constant acceleration implies (to 1e-9 relative).
    """

    def __init__(self, t, s, s_dot):
        t, s, s_dot = (np.asarray(x, dtype=float).ravel() for x in (t, s, s_dot))
        if not (len(t) == len(s) == len(s_dot) >= 2) or not np.all(np.isfinite(np.r_[t, s, s_dot])):
            raise InvalidParameter(
                "expected as many finite values, at least 2", name=("t", "s", "s_dot")
            )
        dt = np.diff(t)
        if np.any(dt <= 0):
            raise InvalidParameter("the knot times must increase", name="t")
        chord = 0.5 * (s_dot[1:] + s_dot[:-1]) * dt
        if not np.allclose(np.diff(s), chord, rtol=1e-9, atol=1e-12 * max(1.0, np.abs(s).max())):
            raise InvalidParameter("not the constant-acceleration integral of s_dot", name="s")
        self.t, self.s, self.s_dot = t, s, s_dot
        self.s_ddot = np.diff(s_dot) / dt
        """The acceleration on each interval [m/s^2]."""
        self._spline = None

    @property
    def duration(self) -> float:
        """t_N - t_0 [s]."""
        return float(self.t[-1] - self.t[0])

    def sample(self, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(s_d, s_d', s_d'') at ``times`` [s] (numpy, for checks and figures)."""
        times = np.asarray(times, dtype=float)
        k = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, len(self.t) - 2)
        inside = (times >= self.t[0]) & (times <= self.t[-1])
        acc = np.where(inside, self.s_ddot[k], 0.0)
        start = np.where(times < self.t[0], 0, np.where(times > self.t[-1], len(self.t) - 1, k))
        tau = times - self.t[start]
        s = self.s[start] + self.s_dot[start] * tau + 0.5 * acc * tau * tau
        return s, self.s_dot[start] + acc * tau, acc

    def spline(self) -> BSpline:
        """The degree-2 B-spline equal to s_d on [t_0, t_N]: knots at the table's knots, its
        coefficients fitted by least squares to two samples per interval (exact to
        round-off, since s_d lies in the spline's space)."""
        from scipy.interpolate import make_lsq_spline  # deferred, start-up: scipy.interpolate

        knots = np.r_[self.t[0], self.t[0], self.t, self.t[-1], self.t[-1]]
        mid = 0.5 * (self.t[1:] + self.t[:-1])
        x = np.sort(np.r_[self.t, mid])
        return make_lsq_spline(x, self.sample(x)[0], knots, k=2)

    def expression(self, t):
        if self._spline is None:
            self._spline = bspline("pfollow_timing_table", self.spline())
        t0, t1 = self.t[0], self.t[-1]
        inner = self._spline(t)
        before = self.s[0] + self.s_dot[0] * (t - t0)
        after = self.s[-1] + self.s_dot[-1] * (t - t1)
        return ca.if_else(t < t0, before, ca.if_else(t > t1, after, inner))
