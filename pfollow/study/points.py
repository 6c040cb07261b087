"""The points of a sweep: every combination (``product``) or the i-th values together
(``zip``) of its axes, random axes drawn from their own seeded generators."""

from __future__ import annotations

import itertools
from collections.abc import Iterable
from typing import Any

import numpy as np

from ..io.config import ConfigError
from .spec import Axis, SweepSpec


def axis_values(axis: Axis) -> list[Any]:
    """The values of one axis, in order (reproducible: a random axis has its own seed)."""
    if axis.grid is not None:  # (exactly one kind is given: Axis checks it)
        return list(axis.grid)
    rng = np.random.default_rng(axis.seed)
    n = axis.samples or 0  # (required by Axis with every random kind)
    if axis.uniform is not None:
        return rng.uniform(*axis.uniform, n).tolist()
    if axis.log_uniform is not None:
        low, high = np.log(axis.log_uniform)
        return np.exp(rng.uniform(low, high, n)).tolist()
    if axis.normal is not None:
        return rng.normal(*axis.normal, n).tolist()
    choice = axis.choice or []
    return [choice[i] for i in rng.integers(0, len(choice), n)]


def sweep_points(spec: SweepSpec) -> list[dict[str, Any]]:
    """Every point of the sweep, as {dotted key: value}, in a fixed order (a point's index
    is its identity, so that a resumed sweep knows what is done)."""
    keys = list(spec.axes)
    values = [axis_values(spec.axes[k]) for k in keys]
    if spec.combine == "zip":
        lengths = {k: len(v) for k, v in zip(keys, values, strict=True)}
        if len(set(lengths.values())) != 1:
            raise ConfigError(f"combine: zip needs axes of one length, got {lengths}")
        combos: Iterable[tuple[Any, ...]] = zip(*values, strict=True)
    else:
        combos = itertools.product(*values)
    return [dict(zip(keys, combo, strict=True)) for combo in combos]
