"""Moved to :mod:`pfollow.engines.events` (below the engines that read it, so that the engines
import nothing of the simulation above them); this name is kept for code written against it."""

from ..engines.events import *  # noqa: F403
