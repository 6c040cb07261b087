"""Structural disturbances delta: forces missing from the controller's model (eq. 4).

The plant obeys M a + C v + D + delta = u. Each disturbance knows a bound A with
||delta||_2 <= A (Assumption 1, eq. 5), ``math.inf`` where none holds for all states.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Sequence

import casadi as ca
import numpy as np

from ..constants import constant
from ..validation import nonnegative_vector, per_joint_vector


class Disturbance(ABC):
    """delta(t, q, v) [N m, N], given by its expression (:meth:`symbolic`); the numbers
    (:meth:`__call__`) are that expression evaluated."""

    _function: ca.Function | None = None

    @abstractmethod
    def symbolic(self, t, q, v):
        """delta(t, q, v) as a CasADi expression of the symbols t [s], q and v."""

    @property
    @abstractmethod
    def bound(self) -> float:
        """A with ||delta|| <= A for all t, q, v (Assumption 1); inf if unbounded."""

    def __call__(self, t: float, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """The disturbance torque at time t [s] and state (q, v)."""
        q, v = np.asarray(q, dtype=float), np.asarray(v, dtype=float)
        if self._function is None or self._function.size1_in(1) != len(q):
            ts, qs, vs = ca.SX.sym("t"), ca.SX.sym("q", len(q)), ca.SX.sym("v", len(v))
            expr = ca.SX(self.symbolic(ts, qs, vs))
            self._function = ca.Function("pfollow_disturbance", [ts, qs, vs], [expr])
        return np.asarray(self._function(float(t), q, v), dtype=float).ravel()


class ViscousFriction(Disturbance):
    """delta = b v, b >= 0 per joint [N m s/rad, N s/m]. Bounded only if |v_i| <= v_max_i."""

    def __init__(self, coefficients, nv: int, v_max: Sequence[float] | float | None = None):
        self.coefficients = nonnegative_vector(coefficients, nv, "coefficients")
        self.v_max = None if v_max is None else nonnegative_vector(v_max, nv, "v_max")

    def symbolic(self, t, q, v):
        return constant(self.coefficients, "coefficients") * v

    @property
    def bound(self) -> float:
        if self.v_max is None:
            return math.inf
        return float(np.linalg.norm(self.coefficients * self.v_max))


class CoulombFriction(Disturbance):
    """delta = f_c sign(v) per joint [N m, N]; ``smoothing`` eps > 0 uses tanh(v/eps)."""

    def __init__(self, levels, nv: int, smoothing: float = 0.0):
        self.levels = nonnegative_vector(levels, nv, "levels")
        self.smoothing = float(nonnegative_vector(smoothing, 1, "smoothing")[0])

    def symbolic(self, t, q, v):
        if self.smoothing > 0.0:
            smoothing = constant(self.smoothing, "smoothing")
            return constant(self.levels, "levels") * ca.tanh(v / smoothing)
        return constant(self.levels, "levels") * ca.sign(v)

    @property
    def bound(self) -> float:
        return float(np.linalg.norm(self.levels))


class SinusoidalTorque(Disturbance):
    """delta = amplitude sin(2 pi f t + phase) + offset per joint; bounded by construction."""

    def __init__(self, amplitude, nv: int, frequency: float = 0.0, phase: float = 0.0, offset=0.0):
        self.amplitude = per_joint_vector(amplitude, nv, "amplitude")
        self.offset = per_joint_vector(offset, nv, "offset")
        self.frequency = float(frequency)
        self.phase = float(phase)

    @property
    def bound(self) -> float:
        return float(np.linalg.norm(np.abs(self.amplitude) + np.abs(self.offset)))

    def symbolic(self, t, q, v):
        wave = ca.sin(2 * math.pi * self.frequency * t + self.phase)
        return constant(self.amplitude, "amplitude") * wave + constant(self.offset, "offset")


class DisturbanceSum(Disturbance):
    """The sum of several disturbances; its bound is the sum of their bounds."""

    def __init__(self, terms: Sequence[Disturbance]):
        self.terms = list(terms)

    def symbolic(self, t, q, v):
        return sum((d.symbolic(t, q, v) for d in self.terms), ca.DM.zeros(v.shape[0]))

    @property
    def bound(self) -> float:
        return float(sum(d.bound for d in self.terms))
