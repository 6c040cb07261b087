"""Polynomial timing law; covers the paper's eqs. (61) and (71)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Literal

from pydantic import Field

from ...exceptions import InvalidParameter
from ...schema import Section, register
from .base import TimingLaw


class Polynomial(TimingLaw):
    """s_d(t) = sum_i c_i t^i.

    Args:
        coefficients: (c_0, c_1, ...) in [m], [m/s], [m/s^2], ...

    The paper's linear law (eq. 61) is ``Polynomial([0, 0.1])``; its square law (eq. 71) is
    ``Polynomial([0, 0.1, -0.0001])``.
    """

    def __init__(self, coefficients: Sequence[float]):
        coeffs = [float(c) for c in coefficients]
        if not coeffs or not all(math.isfinite(c) for c in coeffs):
            raise InvalidParameter(
                f"{list(coefficients)!r} must be a non-empty list of numbers", name="coefficients"
            )
        self.coefficients = tuple(coeffs)
        self._reversed = tuple(reversed(coeffs))

    def expression(self, t):
        s = 0.0
        for c in self._reversed:
            s = s * t + c
        return s

    def __repr__(self) -> str:
        return f"Polynomial({list(self.coefficients)})"


class PolynomialTiming(Section):
    """``timing.kind: polynomial``: s_d(t) = sum_i c_i t^i."""

    kind: Literal["polynomial"]
    coefficients: list[float] = Field(min_length=1)


register("timing", PolynomialTiming, lambda c, ctx: Polynomial(c.coefficients))
