"""A circle, a helix of zero pitch."""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from ...schema import PathSection, register
from .helix import Helix


class Circle(Helix):
    """r(s) = (a cos(s/a), a sin(s/a), 0) about the world z axis; c = 1/a, tau = 0.

    Args:
        radius: a [m], > 0. Place it elsewhere with :class:`~pfollow.path.curves.Placed`.
    """

    def __init__(self, radius: float = 1.0):
        super().__init__(radius=radius, pitch=0.0)

    def __repr__(self) -> str:
        return f"Circle(radius={self.radius:g})"


class CirclePath(PathSection):
    """``path.kind: circle``: a circle about the z axis of its placement."""

    kind: Literal["circle"]
    radius: float = Field(1.0, gt=0)


register("path", CirclePath, lambda c, ctx: Circle(radius=c.radius))
