"""The recorded time series, declared once: each one's name, per-sample shape, unit and
meaning. Both engines allocate and assemble their samples from it, the recording writes,
reads and validates it, and the tests check that :class:`~pfollow.SimulationResult` and
:class:`~pfollow.Recording` carry each one (docs/recording.md documents them)."""

from __future__ import annotations

import inspect
import math
from typing import NamedTuple

from ..interface import KINEMATIC_OUTPUTS
from .signals import Sig, resolve


class Series(NamedTuple):
    name: str
    shape: tuple
    """Per sample: () for a scalar, else sizes, "nq", "nv" or "k" standing for the arm's
    configuration size, its joints and the number of unknown parameters (a recorded output of
    the kinematic stage is sized by "nv" or by numbers, not "task")."""
    unit: str
    doc: str


RECORDED = (
    Series(Sig.T, (), "s", "time"),
    Series(Sig.Q, ("nq",), "rad, m", "joint positions"),
    Series(Sig.V, ("nv",), "rad/s, m/s", "joint velocities"),
    Series(Sig.U, ("nv",), "N m, N", "commanded torques"),
    *(Series(o.name, o.shape, o.unit, o.doc) for o in KINEMATIC_OUTPUTS if o.recorded),
    Series(Sig.A_HAT, ("k",), "parameter units", "parameter estimates"),
)
"""What a simulation records at every recorded sample, in this order: the state, the
command, the kinematic stage's outputs marked ``recorded`` in their table
(:data:`pfollow.interface.KINEMATIC_OUTPUTS`) and the estimates."""

RECORDED_OUTPUTS = tuple(o for o in KINEMATIC_OUTPUTS if o.recorded)
"""The kinematic stage's outputs that are recorded series."""


def width(shape: tuple, sizes: dict[str, int]) -> int:
    """Numbers per sample of a per-sample shape."""
    return math.prod(resolve(shape, sizes))


def with_recorded_series(cls):
    """Give a class, before ``@dataclass`` makes it a record, one ``np.ndarray`` field per
    series of :data:`RECORDED` (N samples first, then the series' shape), first and in the
    table's order, before its own fields: how :class:`~pfollow.SimulationResult` and
    :class:`~pfollow.Recording` hold the series without repeating the declaration."""
    own = dict(inspect.get_annotations(cls))
    clash = sorted(set(own) & {sr.name for sr in RECORDED})
    if clash:
        raise TypeError(f"{cls.__name__} declares the recorded series {clash} itself")
    cls.__annotations__ = {**{sr.name: "np.ndarray" for sr in RECORDED}, **own}
    return cls
