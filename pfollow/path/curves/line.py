"""A straight segment."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import casadi as ca
import numpy as np

from ...exceptions import InvalidParameter
from ...schema import PathSection, Vector3, register
from .base import Curve, check_lengths


class Line(Curve):
    """r(s) = start + s u, s in [0, |end - start|], u the unit direction.

    Its curvature is zero: the Serret-Frenet frame is undefined, use
    :class:`~pfollow.path.curves.ParallelTransport`.

    Args:
        start, end: end points [m].
    """

    def __init__(self, start: Sequence[float], end: Sequence[float]):
        self.start = np.asarray(start, dtype=float)
        self.end = np.asarray(end, dtype=float)
        if self.start.shape != (3,) or self.end.shape != (3,):
            raise InvalidParameter("expected three coordinates each", name=("start", "end"))
        check_lengths("start", self.start)
        check_lengths("end", self.end)
        length = float(np.linalg.norm(self.end - self.start))
        if length <= 0.0:
            raise InvalidParameter("the two points must differ", name=("start", "end"))
        self.direction = (self.end - self.start) / length
        self.s_min, self.s_max = 0.0, length
        self.projection_window = length

    def expression(self, s):
        return ca.DM(self.start) + s * ca.DM(self.direction)

    def __repr__(self) -> str:
        return f"Line({self.start.tolist()}, {self.end.tolist()})"


class LinePath(PathSection):
    """``path.kind: line``: a straight segment; needs ``frame: parallel`` (no curvature)."""

    kind: Literal["line"]
    start: Vector3
    end: Vector3


register("path", LinePath, lambda c, ctx: Line(c.start, c.end))
