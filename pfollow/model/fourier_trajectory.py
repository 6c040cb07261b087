"""A periodic joint trajectory as a finite Fourier series (Swevers et al. 1997): the
reference of an excitation run (:class:`~pfollow.control.trajectory.JointTrajectoryController`)
and what :func:`~pfollow.model.excitation_design.design_excitation` optimises.

Each joint moves on the series of the fundamental w = 2 pi / T,

    q_j(t) = c_j + sum_{l=1..L} a_jl / (l w) sin(l w t) - b_jl / (l w) cos(l w t),

so that v and a are closed forms and the motion is periodic.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import casadi as ca
import numpy as np

from ..exceptions import InvalidParameter

__all__ = ["FourierTrajectory"]


@dataclass(frozen=True)
class FourierTrajectory:
    """A periodic joint trajectory (the module's series), at rest at t = 0 and t = period."""

    period: float
    """T [s]."""
    centre: np.ndarray
    """c (nv) [rad, m]."""
    a: np.ndarray
    """(nv, L) sine coefficients [rad/s, m/s]."""
    b: np.ndarray
    """(nv, L) cosine coefficients [rad/s, m/s]."""

    def __post_init__(self):
        centre = np.atleast_1d(np.asarray(self.centre, float))
        a, b = np.atleast_2d(np.asarray(self.a, float)), np.atleast_2d(np.asarray(self.b, float))
        if not (math.isfinite(self.period) and self.period > 0):
            raise InvalidParameter(f"{self.period!r} must be a finite number > 0", name="period")
        for name, value in (("a", a), ("b", b)):
            if value.shape != (len(centre), a.shape[1]) or not np.isfinite(value).all():
                raise InvalidParameter(
                    f"shape {value.shape}: expected {len(centre)} rows (one per joint, as "
                    f"{{centre}}) of {a.shape[1]} finite coefficients (one per harmonic)",
                    name=name, mentions=("centre",),
                )  # fmt: skip
        if not np.isfinite(centre).all():
            raise InvalidParameter(f"{centre.tolist()} must be finite", name="centre")
        object.__setattr__(self, "period", float(self.period))
        object.__setattr__(self, "centre", centre)
        object.__setattr__(self, "a", a)
        object.__setattr__(self, "b", b)

    @property
    def nv(self) -> int:
        """The number of joints."""
        return len(self.centre)

    @classmethod
    def at_rest(cls, period: float, centre, a_free, b_free) -> FourierTrajectory:
        """The series with harmonics 2..L given (``a_free``, ``b_free``: nv x (L - 1)) and the
        first harmonic's set so that v(0) = 0 and a(0) = 0."""
        a_free, b_free = np.atleast_2d(a_free), np.atleast_2d(b_free)
        orders = np.arange(2, a_free.shape[1] + 2)
        a1 = -a_free.sum(axis=1, keepdims=True)
        b1 = -(b_free * orders).sum(axis=1, keepdims=True)
        return cls(float(period), np.asarray(centre, float), np.hstack([a1, a_free]),
                   np.hstack([b1, b_free]))  # fmt: skip

    def sample(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(q, v, a) at the times ``t`` [s] (N): each N x nv."""
        t = np.atleast_1d(np.asarray(t, float))
        w = 2.0 * math.pi / self.period
        orders = np.arange(1, self.a.shape[1] + 1)
        phase = w * orders[None, :] * t[:, None]  # N x L
        s, c = np.sin(phase), np.cos(phase)
        lw = w * orders
        q = self.centre + s @ (self.a / lw).T - c @ (self.b / lw).T
        v = c @ self.a.T + s @ self.b.T
        acc = -s @ (self.a * lw).T + c @ (self.b * lw).T
        return q, v, acc

    def symbolic(self, t: Any) -> tuple[Any, Any, Any]:
        """(q, v, a) as CasADi column expressions of the SX symbol t [s], the same series
        as :meth:`sample`."""
        w = 2.0 * math.pi / self.period
        q, v, acc = ca.SX(ca.DM(self.centre)), ca.SX.zeros(self.nv), ca.SX.zeros(self.nv)
        for col in range(self.a.shape[1]):
            lw = w * (col + 1)
            s, c = ca.sin(lw * t), ca.cos(lw * t)
            a, b = ca.DM(self.a[:, col]), ca.DM(self.b[:, col])
            q = q + (a * s - b * c) / lw
            v = v + a * c + b * s
            acc = acc + lw * (b * c - a * s)
        return q, v, acc

    def to_dict(self) -> dict[str, Any]:
        """The series as plain lists, as a configuration's ``trajectory`` section holds it."""
        return {
            "period": self.period, "centre": self.centre.tolist(), "a": self.a.tolist(),
            "b": self.b.tolist(),
        }  # fmt: skip
