"""How physically consistent an estimated body stayed over a run: a small record, apart so
that reading a recording needs nothing heavy."""

from __future__ import annotations

from typing import NamedTuple

__all__ = ["Consistency"]


class Consistency(NamedTuple):
    """How physically consistent an estimated body stayed over a run
    (:meth:`Parametrization.consistency`)."""

    first: float
    """The first time [s] its pseudo-inertia was not positive semi-definite, NaN if never."""
    total: float
    """The total time [s] it was not."""
    lowest: float
    """The lowest lambda_min of its pseudo-inertia [kg m^2] (NaN where not recorded)."""
    lowest_at: float
    """The time [s] of that lowest margin."""
