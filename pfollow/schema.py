"""The building blocks of the configuration schema, and the registry of ``kind``s (at the
ground of the package, below every family that registers a kind: pydantic only).

Each path, timing law and dynamic law that a config can name by ``kind`` registers, in its
own module, its schema (a :class:`Section` with ``kind: Literal[...]``) and a builder that
turns a validated section into the object (:func:`register`). :mod:`pfollow.io.config`
assembles the discriminated unions from the registry, and :mod:`pfollow.io.experiment` builds
through it: adding a kind touches its own file, its schema and its docs, nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any, Literal, get_args

from pydantic import BaseModel, ConfigDict, Field

__all__ = [
    "FAMILIES",
    "BuildContext",
    "DynamicSection",
    "GainValue",
    "Kind",
    "Matrix3",
    "PathSection",
    "PerJoint",
    "Rotation",
    "Section",
    "Vector3",
    "all_kind_names",
    "kinds",
    "register",
]

GainValue = Annotated[
    float | list[float] | list[list[float]],
    Field(description="a number, a list of numbers (a diagonal) or a matrix (a list of rows)"),
]
"""A positive scalar, a vector of positive numbers (diagonal) or a symmetric positive
definite matrix."""
Vector3 = tuple[float, float, float]
Matrix3 = tuple[Vector3, Vector3, Vector3]
Rotation = Annotated[
    Vector3 | Matrix3,
    Field(description="3 roll-pitch-yaw angles [rad] or a 3x3 rotation matrix (3 rows of 3)"),
]
PerJoint = Annotated[
    float | Annotated[list[float], Field(min_length=1)],
    Field(description="a number (every joint) or a list of numbers, one per joint"),
]


class Section(BaseModel):
    """A config section: unknown keys and non-finite numbers are refused."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


class PathSection(Section):
    """What every ``path`` kind has: its placement and its frame."""

    origin: Vector3 = (0.0, 0.0, 0.0)
    rotation: Rotation = (0.0, 0.0, 0.0)
    frame: Literal["frenet", "parallel"] = "frenet"


class DynamicSection(Section):
    """What every ``controller.dynamic`` kind has."""

    Kd: GainValue | None = None
    backstepping: bool = False


@dataclass(frozen=True)
class BuildContext:
    """What a builder may need besides its section."""

    base_dir: Path
    """The config file's folder: relative file names resolve against it."""
    model: Any = None
    """The controller's :class:`~pfollow.Robot` (for dynamic laws)."""


@dataclass(frozen=True)
class Kind:
    family: str
    """``path``, ``timing`` or ``controller.dynamic``: the section that names it."""
    name: str
    """The value of ``kind``."""
    schema: type[Section]
    build: Callable[[Any, BuildContext], Any]
    """(validated section, context) -> the object (a Curve, a TimingLaw, ...)."""


FAMILIES = ("path", "timing", "controller.dynamic")
_KINDS: dict[str, dict[str, Kind]] = {family: {} for family in FAMILIES}


def register(family: str, schema: type[Section], build: Callable[[Any, BuildContext], Any]):
    """Register a ``kind`` of ``family``: its schema (whose ``kind`` field is a Literal of
    the name) and its builder. Registered at import of the module that defines the class,
    before :mod:`pfollow.io.config` assembles its schema."""
    if family not in _KINDS:
        raise ValueError(f"unknown family {family!r}; families: {FAMILIES}")
    (name,) = get_args(schema.model_fields["kind"].annotation)
    _KINDS[family][name] = Kind(family, name, schema, build)


def kinds(family: str) -> dict[str, Kind]:
    """The registered kinds of ``family`` by name."""
    return dict(_KINDS[family])


def all_kind_names() -> set[str]:
    """Every registered ``kind`` (pydantic puts them in error locations)."""
    return {name for family in _KINDS.values() for name in family}
