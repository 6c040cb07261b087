"""A circle, a helix of zero pitch."""

from __future__ import annotations

from .helix import Helix


class Circle(Helix):
    """r(s) = (a cos(s/a), a sin(s/a), 0) about the world z axis; c = 1/a, tau = 0.

    Args:
        radius: a [m], > 0. Place it elsewhere with :class:`~pfollow.curves.Placed`.
    """

    def __init__(self, radius: float = 1.0):
        super().__init__(radius=radius, pitch=0.0)

    def __repr__(self) -> str:
        return f"Circle(radius={self.radius:g})"
