"""The sweep file: a base configuration, axes over its dotted keys, metrics and what to keep.

```yaml
base: ../paper/linear_one_param.yaml   # a config file (relative to this file) or a mapping
fixed: {simulation.duration: 20.0}     # keys set at every point
combine: product                       # product | zip
axes:
  controller.kinematic.Kp: {grid: [0.05, 0.5, 5.0]}
  plant.payload.mass: {uniform: [0.0, 2.0], samples: 20, seed: 1}
metrics: [rms_path_error, final_path_error, max_torque, status]
keep: summary                          # summary | recordings
```
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from ..io.config import ConfigError, apply_overrides, parse_config, read_yaml
from .metrics import METRICS

RANDOM = ("uniform", "normal", "log_uniform", "choice")
"""The random axis kinds; each takes ``samples`` and ``seed``."""


class Axis(BaseModel):
    """One axis: exactly one of ``grid`` (the values), ``uniform`` / ``log_uniform``
    ([low, high]), ``normal`` ([mean, std]) or ``choice`` (the values drawn from), the random
    ones with ``samples`` and ``seed``."""

    model_config = ConfigDict(extra="forbid")

    grid: list[Any] | None = Field(None, min_length=1)
    uniform: tuple[float, float] | None = None
    log_uniform: tuple[float, float] | None = None
    normal: tuple[float, float] | None = None
    choice: list[Any] | None = Field(None, min_length=1)
    samples: int | None = Field(None, ge=1, le=1_000_000)
    seed: int = 0

    @model_validator(mode="after")
    def _one_kind(self) -> Axis:
        given = [k for k in ("grid", *RANDOM) if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError(
                f"give exactly one of grid, {', '.join(RANDOM)} (got {given or 'none'})"
            )
        if given[0] == "grid" and self.samples is not None:
            raise ValueError("samples: only for the random axes")
        if given[0] != "grid" and self.samples is None:
            raise ValueError(f"samples: required with {given[0]}")
        if self.log_uniform is not None and not 0 < self.log_uniform[0] < self.log_uniform[1]:
            raise ValueError("log_uniform: needs 0 < low < high")
        bounds = getattr(self, given[0]) if given[0] in ("uniform", "log_uniform", "normal") else ()
        if not all(math.isfinite(x) for x in bounds):
            raise ValueError(f"{given[0]}: {list(bounds)} must be finite numbers")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise ValueError("uniform: needs low < high")
        if self.normal is not None and not self.normal[1] > 0:
            raise ValueError("normal: needs a standard deviation > 0")
        return self

    @property
    def kind(self) -> str:
        return next(k for k in ("grid", *RANDOM) if getattr(self, k) is not None)


class SweepSpec(BaseModel):
    """A validated sweep file (see the module's text)."""

    model_config = ConfigDict(extra="forbid")

    base: str | dict[str, Any]
    fixed: dict[str, Any] = Field(default_factory=dict)
    """Dotted keys set at every point, before the axes."""
    axes: dict[str, Axis] = Field(min_length=1)
    combine: Literal["product", "zip"] = "product"
    metrics: list[str] = Field(default_factory=lambda: list(METRICS)[:4], min_length=1)
    keep: Literal["summary", "recordings"] = "summary"

    @model_validator(mode="after")
    def _known_metrics(self) -> SweepSpec:
        unknown = [m for m in self.metrics if m not in METRICS]
        if unknown:
            raise ValueError(f"metrics: {unknown} are not among {sorted(METRICS)}")
        return self


class Sweep(BaseModel):
    """A sweep ready to run: its spec, the base configuration as a mapping, and the folder
    relative paths in that configuration resolve from."""

    spec: SweepSpec
    base: dict[str, Any]
    base_dir: Path
    source: str


def load_sweep_file(path: str | Path) -> Sweep:
    """Read and validate a sweep file; every problem is one :class:`ConfigError` naming the
    key (an axis over a key the configuration does not have names the key and the valid
    ones, as ``pfollow run --set`` does)."""
    path = Path(path)
    data = read_yaml(path)
    try:
        spec = SweepSpec.model_validate(data)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = ".".join(str(x) for x in err["loc"]) or "sweep"
        raise ConfigError(f"{path}: {where}: {err['msg']}") from None
    count = point_count(spec)
    if count > MAX_POINTS:
        raise ConfigError(
            f"{path}: axes: the sweep has {count:.4g} points ({spec.combine} of the axes), more "
            f"than {MAX_POINTS}; split it into several sweeps or draw fewer samples"
        )
    base, base_dir = read_base(spec.base, spec.fixed, path)
    sweep = Sweep(spec=spec, base=base, base_dir=base_dir, source=str(path))
    first = {key: first_value(axis) for key, axis in spec.axes.items()}
    try:  # every axis names a key the configuration accepts, with a value of its kind
        parse_config(with_values(base, first), f"{path} (axes at their first values)")
        for key, axis in spec.axes.items():  # and every value it takes (up to a bound)
            for value in checked_values(axis)[1:MAX_CHECKED_VALUES]:
                parse_config(with_values(base, {**first, key: value}),
                             f"{path} (axes.{key} = {value!r})")  # fmt: skip
    except ConfigError as exc:
        raise ConfigError(str(exc)) from None
    return sweep


MAX_POINTS = 100_000
"""The most points one sweep may have (counted before any is built)."""


def point_count(spec: SweepSpec) -> int:
    """How many points the sweep has, from the axes' lengths alone (a product is not built to
    be counted); for ``zip``, the common length (a mismatch is refused when the points are
    made)."""
    lengths = [len(a.grid) if a.grid is not None else a.samples or 0 for a in spec.axes.values()]
    if spec.combine == "zip":
        return max(lengths, default=0)
    return math.prod(lengths)


MAX_CHECKED_VALUES = 1000
"""The most values of one axis checked against the configuration up front."""


def checked_values(axis: Axis) -> list[Any]:
    """The values to check of an axis: a grid's or a choice's distinct values, a range's
    two ends."""
    kind = axis.kind
    if kind in ("grid", "choice"):
        seen, out = set(), []
        for value in getattr(axis, kind):
            key = repr(value)
            if key not in seen:
                seen.add(key)
                out.append(value)
        return out
    low, high = getattr(axis, kind)
    return [float(low)] if kind == "normal" else [float(low), float(high)]


def read_base(base: str | dict, fixed: dict, path: Path) -> tuple[dict, Path]:
    """(the base configuration with the ``fixed`` keys set, the folder its relative paths
    resolve from): ``base`` is a file relative to ``path``'s folder, or a mapping."""
    if isinstance(base, str):
        base_path = (path.parent / base).resolve()
        data, base_dir = read_yaml(base_path), base_path.parent
    else:
        data, base_dir = dict(base), path.parent.resolve()
    return with_values(data, fixed), base_dir


def with_absolute_paths(config: dict[str, Any], base_dir: Path) -> dict[str, Any]:
    """A copy of the configuration mapping with its file names (``robot.urdf``,
    ``robot.package_dirs``, a spline's ``path.points`` file) made absolute from
    ``base_dir``, so that it reads the same files wherever it is written."""
    data = copy.deepcopy(config)

    def absolute(name: str) -> str:
        return str(name if Path(name).is_absolute() else (base_dir / name).resolve())

    robot = data.get("robot")
    if isinstance(robot, dict):
        if isinstance(robot.get("urdf"), str):
            robot["urdf"] = absolute(robot["urdf"])
        if isinstance(robot.get("package_dirs"), list):
            robot["package_dirs"] = [absolute(d) if isinstance(d, str) else d
                                     for d in robot["package_dirs"]]  # fmt: skip
    path = data.get("path")
    if isinstance(path, dict) and isinstance(path.get("points"), str):
        path["points"] = absolute(path["points"])
    return data


def first_value(axis: Axis) -> Any:
    """A representative value of the axis (its first grid value, else its low end)."""
    kind = axis.kind
    if kind in ("grid", "choice"):
        return getattr(axis, kind)[0]
    return float(getattr(axis, kind)[0])


def with_values(base: dict[str, Any], values: dict[str, Any]) -> dict[str, Any]:
    """A deep copy of the configuration mapping ``base`` with the dotted keys set. A key may
    end in ``[i]`` to set one entry of a list (``controller.dynamic.initial_estimates[0]``);
    the list must be in the base configuration."""
    data = copy.deepcopy(base)
    plain = {}
    for key, value in values.items():
        match = re.fullmatch(r"(.+)\[(\d+)\]", key)
        if match is None:
            plain[key] = value
            continue
        node: Any = data
        path = match.group(1).split(".")
        for part in path:
            node = node.get(part) if isinstance(node, dict) else None
        index = int(match.group(2))
        if not isinstance(node, list) or index >= len(node):
            raise ConfigError(
                f"axes: {key}: {match.group(1)} is not a list of more than {index} entries in "
                "the base configuration"
            )
        node[index] = value
    return apply_overrides(data, [f"{key}={_yaml(value)}" for key, value in plain.items()])


def _yaml(value: Any) -> str:
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()
