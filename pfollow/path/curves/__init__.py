"""Curves r(s) by arc length, their moving frames, and projection onto them."""

from .base import Curve, PathPoint
from .circle import Circle
from .helix import Helix
from .line import Line
from .parallel_transport import ParallelTransport
from .placement import Placed, rotation_matrix
from .projection import foot_point, project
from .spline import Spline

__all__ = [
    "Circle",
    "Curve",
    "Helix",
    "Line",
    "ParallelTransport",
    "PathPoint",
    "Placed",
    "Spline",
    "foot_point",
    "project",
    "rotation_matrix",
]
