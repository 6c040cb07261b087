"""Timing laws s_d(t) with their first and second derivatives."""

from .base import TimingLaw, TimingSample
from .polynomial import Polynomial

__all__ = ["Polynomial", "TimingLaw", "TimingSample"]
