"""Curves r(s) by arc length, their moving frames, and projection onto them."""

from .base import Curve, PathPoint
from .helix import Helix
from .projection import project

__all__ = ["Curve", "Helix", "PathPoint", "project"]
