"""The registry of ``kind``s and the schema's building blocks moved to :mod:`pfollow.schema`
(below every family that registers a kind, so that registering imports nothing of io/); this
name is kept for code written against it."""

from ..schema import *  # noqa: F403
from ..schema import __all__  # noqa: F401
