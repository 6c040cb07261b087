"""Timing laws s_d(t) with their first and second derivatives."""

from .base import TimingLaw, TimingSample, held_at_ends
from .polynomial import Polynomial
from .profiles import ConstantSpeed, Quintic, Trapezoidal

__all__ = [
    "ConstantSpeed",
    "Polynomial",
    "Quintic",
    "TimingLaw",
    "TimingSample",
    "Trapezoidal",
    "held_at_ends",
]
