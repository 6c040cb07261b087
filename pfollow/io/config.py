"""The experiment configuration: a YAML file validated against a pydantic schema.

Every section forbids unknown keys. Values that depend on the robot (the length of q0, the
size of Kd, frame names) are checked when the experiment is built
(:func:`pfollow.io.experiment.build_experiment`). See docs/config.md for the keys.
"""

from __future__ import annotations

import re
import reprlib
from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any, Literal, TypeAlias, Union, get_args

import yaml
from pydantic import (
    BaseModel,
    Field,
    PrivateAttr,
    ValidationError,
    field_validator,
    model_validator,
)

from .. import (
    control,  # noqa: F401 - importing a family registers its kinds
    schema,
)
from ..exceptions import PfollowError
from ..model.collision import MAX_EXTENT, OBSTACLE_SIZES
from ..path import curves, timing  # noqa: F401 - importing a family registers its kinds
from ..planning import governor, time_optimal  # noqa: F401 - register their timing.kind
from ..schema import GainValue, Matrix3, PerJoint, Rotation, Section

Gain = GainValue

MAX_FILE_BYTES = 1_000_000
"""The largest configuration file read [bytes]."""
MAX_NODES = 100_000
"""The most values a configuration may hold once its YAML aliases are expanded."""


class ConfigError(PfollowError, ValueError):
    """A configuration file or value is invalid. The message names the file and the key."""


class RobotConfig(Section):
    """The arm: a URDF file or an example-robot-data name, and its end-effector frame."""

    urdf: str | None = None
    example: str | None = None
    frame: str
    package_dirs: list[str] = Field(default_factory=list)
    locked_joints: dict[str, float] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _one_source(self):
        if (self.urdf is None) == (self.example is None):
            raise ValueError("give exactly one of 'urdf' (a file) or 'example' (a robot name)")
        return self


def _union(family: str):
    """The discriminated union of the registered kinds of ``family`` (:mod:`pfollow.schema`)."""
    members = tuple(kind.schema for kind in schema.kinds(family).values())
    return Annotated[Union[members], Field(discriminator="kind")]  # noqa: UP007 - a runtime tuple


if TYPE_CHECKING:  # the kinds registered at run time: a checker sees any section
    PathConfig: TypeAlias = Any
    TimingConfig: TypeAlias = Any
    DynamicConfig: TypeAlias = Any
else:
    PathConfig = _union("path")
    TimingConfig = _union("timing")
    DynamicConfig = _union("controller.dynamic")
KIND_NAMES = frozenset(schema.all_kind_names())
"""Every registered ``kind``: pydantic puts them in error locations, which skip them."""


class OrientationConfig(Section):
    """A tool orientation to hold along the path (a 6-D task, for 6-joint arms)."""

    mode: Literal["constant", "path_frame"] = "path_frame"
    rotation: Rotation = (0.0, 0.0, 0.0)


class NullSpaceTermConfig(Section):
    """One term of a redundant arm's secondary objective (:mod:`pfollow.control.redundancy`):
    ``joint_limits`` (every joint towards the middle of its range, ``weight`` [rad/s, m/s] at a
    limit), ``posture`` (towards ``q``, ``weight`` [1/s]), ``manipulability`` (away from the
    tool position's singularities) or ``clearance`` (away from ``scene.obstacles``, within
    ``distance``)."""

    kind: Literal["joint_limits", "posture", "manipulability", "clearance"]
    weight: float = Field(default=1.0, ge=0, allow_inf_nan=False)
    q: list[float] | None = None
    """The posture [rad, m], one value per joint with one coordinate; ``posture`` only."""
    distance: float | None = Field(default=None, gt=0, allow_inf_nan=False)
    """The distance [m] within which an obstacle pushes (default 0.1); ``clearance`` only."""


class KinematicConfig(Section):
    """The kinematic controller (eq. 27)."""

    Kp: Gain = 1.0
    form: Literal["orthogonal", "paper"] = "orthogonal"
    offsets: tuple[float, float] = (0.0, 0.0)
    orientation: OrientationConfig | None = None
    null_space: list[NullSpaceTermConfig] | None = None
    """A redundant arm's secondary objective; None: ``joint_limits`` of weight 1; an empty
    list: none (the minimum-norm solution)."""
    damping: float = Field(default=0.0, ge=0, allow_inf_nan=False)
    """A redundant arm's right inverse damped by up to this lambda_max near a singularity."""
    damping_margin: float = Field(default=0.05, ge=0, allow_inf_nan=False)
    """The task Jacobian's row margin below which the damping is on."""


class TrajectoryConfig(Section):
    """A joint trajectory in place of ``path`` and ``timing`` (an excitation run): the finite
    Fourier series q_j(t) = c_j + sum_l a_jl/(l w) sin(l w t) - b_jl/(l w) cos(l w t),
    w = 2 pi / period (:class:`pfollow.model.fourier_trajectory.FourierTrajectory`;
    ``pfollow excite`` writes one)."""

    kind: Literal["fourier"] = "fourier"
    period: float = Field(gt=0)
    centre: Annotated[list[float], Field(min_length=1)]
    a: Annotated[list[list[float]], Field(min_length=1)]
    b: Annotated[list[list[float]], Field(min_length=1)]


class ControllerConfig(Section):
    kinematic: KinematicConfig = KinematicConfig()
    dynamic: DynamicConfig


class PayloadConfig(Section):
    """A rigid payload on the true robot, unknown to the controller's model."""

    mass: float = Field(ge=0)
    com: tuple[float, float, float] = (0.0, 0.0, 0.0)
    inertia: Annotated[Matrix3 | None, Field(description="a 3x3 matrix (3 rows of 3)")] = None
    frame: str | None = None


class FrictionConfig(Section):
    """Joint friction delta = viscous * v + coulomb * sign(v) (per joint, or one number)."""

    viscous: PerJoint | None = None
    coulomb: PerJoint | None = None
    smoothing: float = Field(0.0, ge=0)


class ExternalTorqueConfig(Section):
    """delta = amplitude sin(2 pi frequency t + phase) + offset (per joint)."""

    amplitude: PerJoint = 0.0
    frequency: float = Field(0.0, ge=0)
    phase: float = 0.0
    offset: PerJoint = 0.0


class PlantRobotConfig(Section):
    """The true arm's own URDF (or example), where it is not the controller's model: the same
    joints, frame and locked joints as ``robot``, other inertias (a model identified from
    runs, tried against the arm it was identified on)."""

    urdf: str | None = None
    example: str | None = None
    package_dirs: list[str] = Field(default_factory=list)

    @model_validator(mode="after")
    def _one_source(self):
        if (self.urdf is None) == (self.example is None):
            raise ValueError("give exactly one of 'urdf' (a file) or 'example' (a robot name)")
        return self


class MujocoConfig(Section):
    """``plant.mujoco``: MuJoCo's integrator and step (with ``plant.physics: mujoco``)."""

    integrator: Literal["RK4", "implicitfast", "Euler"] = "RK4"
    timestep: float | None = Field(None, gt=0)
    """MuJoCo's step [s], a divisor of simulation.dt; null: simulation.dt."""


MAX_DELAY_SAMPLES = 100_000  # pfollow.model.drive.MAX_DELAY (not imported: start-up)
"""The longest delay a drive may have [control periods] (its delay line is that long)."""


class SensorsConfig(Section):
    """``plant.sensors``: encoders and the velocity measurement (:mod:`pfollow.model.drive`)."""

    position_resolution: PerJoint | None = None
    """Encoder counts per turn (per metre for a prismatic joint); null: exact."""
    position_noise: PerJoint = 0.0
    velocity_noise: PerJoint = 0.0
    velocity: Literal["measured", "differentiated"] = "measured"
    velocity_cutoff: float = Field(100.0, gt=0)
    seed: Annotated[int, Field(ge=0)] = 0


class ActuatorConfig(Section):
    """``plant.actuator``: the drive's torque response."""

    bandwidth: float | None = Field(None, gt=0)
    """f_b [Hz] of a first-order torque response; null: instantaneous."""


class PlantConfig(Section):
    """The true robot: the controller's model (or ``robot``, an arm of its own) plus a payload
    and a structural disturbance."""

    robot: PlantRobotConfig | None = None
    payload: PayloadConfig | None = None
    friction: FrictionConfig | None = None
    external_torque: ExternalTorqueConfig | None = None
    torque_limits: Annotated[
        Literal["urdf", "none"] | Annotated[list[float], Field(min_length=1)],
        Field(description="'urdf', 'none' or a list of limits, one per joint [N m, N]"),
    ] = "none"
    joint_limits: Literal["urdf", "none"] = "urdf"
    armature: PerJoint | None = None
    """Rotor inertia per joint [kg m^2, kg] that the true arm has and the model does not."""
    sensors: SensorsConfig | None = None
    delay_samples: Annotated[int, Field(ge=0, le=MAX_DELAY_SAMPLES)] = 0
    """Control periods between a measurement and the torque computed from it."""
    actuator: ActuatorConfig | None = None
    physics: Literal["pinocchio", "mujoco"] = "pinocchio"
    """What integrates the true arm: Pinocchio's forward dynamics with the engine's
    integrator, or MuJoCo (``plant.mujoco``; sampled control)."""
    mujoco: MujocoConfig | None = None


class SimulationConfig(Section):
    duration: float = Field(gt=0)
    dt: float = Field(1e-3, gt=0)
    integrator: Literal["rk4", "euler"] = "rk4"
    control: Literal["continuous", "sampled"] = "continuous"
    engine: Literal["auto", "compiled", "pinocchio"] = "auto"
    compiler: Literal["auto", "required", "none"] = "auto"
    q0: list[float] | None = None
    v0: list[float] | None = None
    s0: float = 0.0


class OutputConfig(Section):
    path: str | None = None
    record_every: int = Field(default=1, ge=1)
    compression: Literal["none", "gzip"] = "none"


PositiveLength = Annotated[float, Field(gt=0, le=MAX_EXTENT, allow_inf_nan=False)]
"""A size of an obstacle [m] (at most :data:`pfollow.model.collision.MAX_EXTENT`)."""
Coordinate = Annotated[float, Field(ge=-MAX_EXTENT, le=MAX_EXTENT, allow_inf_nan=False)]


class ObstacleConfig(Section):
    """A fixed obstacle in the world frame (:class:`pfollow.model.collision.Obstacle`)."""

    kind: Literal["sphere", "box", "cylinder", "capsule"]
    name: str | None = None
    radius: PositiveLength | None = None
    """sphere, cylinder, capsule [m]."""
    size: tuple[PositiveLength, PositiveLength, PositiveLength] | None = None
    """box: its side lengths along its local x, y, z [m]."""
    length: PositiveLength | None = None
    """cylinder, capsule: along its local z [m] (a capsule's without its half-spheres)."""
    position: tuple[Coordinate, Coordinate, Coordinate] = (0.0, 0.0, 0.0)
    orientation: Rotation = (0.0, 0.0, 0.0)

    @model_validator(mode="after")
    def _its_sizes(self):
        wanted = OBSTACLE_SIZES[self.kind]
        for key in ("radius", "size", "length"):
            given = getattr(self, key) is not None
            if given and key not in wanted:
                raise ValueError(f"a {self.kind} has no {key!r}; it takes {' and '.join(wanted)}")
            if not given and key in wanted:
                raise ValueError(f"a {self.kind} needs {' and '.join(map(repr, wanted))} [m]")
        return self


class SceneConfig(Section):
    """Collisions along the path: the URDF's collision geometry and obstacles."""

    obstacles: list[ObstacleConfig] = Field(default_factory=list)
    self_collision: bool = True
    """Whether the arm's bodies are checked against each other too."""
    margin: float = Field(default=0.0, ge=0, le=MAX_EXTENT, allow_inf_nan=False)
    """The distance [m] at or below which two bodies count as in contact."""


class ExperimentConfig(Section):
    """A whole experiment, as read from one YAML file."""

    name: str | None = None
    description: str = ""
    robot: RobotConfig
    path: PathConfig | None = None
    timing: TimingConfig | None = None
    trajectory: TrajectoryConfig | None = None
    controller: ControllerConfig
    plant: PlantConfig = PlantConfig()
    simulation: SimulationConfig
    output: OutputConfig = OutputConfig()
    scene: SceneConfig | None = None
    """Collisions, checked by ``pfollow plan`` and ``check`` and recorded by a run; none
    without it."""
    _folder: Path | None = PrivateAttr(default=None)

    @property
    def folder(self) -> Path | None:
        """The folder of the file the configuration was read from (:func:`load_config`), an
        absolute path, against which its relative file names resolve; None for one made in
        Python (:func:`parse_config`), whose names resolve against the working folder."""
        return self._folder

    @model_validator(mode="after")
    def _one_reference(self):
        has_path = self.path is not None or self.timing is not None
        if self.trajectory is not None and has_path:
            raise ValueError(
                "give either 'path' and 'timing' (path following) or 'trajectory' (a joint "
                "trajectory), not both"
            )
        if self.trajectory is None and (self.path is None or self.timing is None):
            missing = [k for k in ("path", "timing") if getattr(self, k) is None]
            raise ValueError(
                f"missing {' and '.join(repr(k) for k in missing)}: a run follows a path "
                "with a timing law, or a joint 'trajectory'"
            )
        return self

    @field_validator("name")
    @classmethod
    def _file_name(cls, name: str | None) -> str | None:
        """The name makes the default recording's file name (runs/<name>.h5)."""
        if name is not None and (
            not name.strip()
            or len(name) > 200
            or name in (".", "..")
            or any(c in name for c in "/\\") or not name.isprintable()
        ):  # fmt: skip
            raise ValueError(
                "cannot be a file name: give 1-200 printable characters, no '/' or '\\'"
            )
        return name


# ----------------------------------------------------------------------------- loading
def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read a YAML mapping with the safe loader (no object construction): UTF-8 text of at
    most :data:`MAX_FILE_BYTES`, holding at most :data:`MAX_NODES` values once its aliases are
    expanded (a "billion laughs" is refused, not expanded)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"{path}: configuration file not found")
    raw = path.read_bytes()
    if len(raw) > MAX_FILE_BYTES:
        raise ConfigError(f"{path}: {len(raw)} bytes; a configuration is at most 1 MB")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{path}: not UTF-8 text: byte {raw[exc.start]:#04x} at offset {exc.start} "
            "(save the file as UTF-8)"
        ) from None
    data = safe_yaml(text, str(path))
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of keys at the top level")
    return data


def safe_yaml(text: str, source: str) -> Any:
    """``yaml.safe_load(text)``, refusing documents too big or too deep once expanded."""
    try:
        data = yaml.safe_load(text)
        size = _expanded_size(data, MAX_NODES)
    except yaml.YAMLError as exc:
        raise ConfigError(f"{source}: not valid YAML ({str(exc).splitlines()[0]})") from None
    except RecursionError:
        raise ConfigError(f"{source}: the YAML is nested too deeply") from None
    if size > MAX_NODES:
        raise ConfigError(
            f"{source}: the YAML expands to more than {MAX_NODES} values (nested aliases?) "
            "or refers to itself; a configuration is far smaller"
        )
    return data


def _expanded_size(data: Any, limit: int) -> int:
    """The number of values in ``data`` with every alias expanded, counted without expanding
    (a shared node is counted once per use); above ``limit`` the count stops at limit + 1,
    and a node that contains itself counts as limit + 1."""
    sizes: dict[int, int] = {}

    def size(node: Any) -> int:
        if not isinstance(node, dict | list):
            return 1
        key = id(node)
        if key in sizes:
            return sizes[key]
        sizes[key] = limit + 1  # seen again while counting it: it contains itself
        total = 1
        for child in node.items() if isinstance(node, dict) else node:
            total += size(child[1]) + 1 if isinstance(node, dict) else size(child)
            if total > limit:
                break
        sizes[key] = min(total, limit + 1)
        return sizes[key]

    return size(data)


_ITEM = re.compile(r"^(?P<key>[^\[\]]+)\[(?P<index>\d+)\]$")
"""A part of an override's key that names an item of a list: ``obstacles[0]``."""


def apply_overrides(data: dict[str, Any], overrides: list[str]) -> dict[str, Any]:
    """Apply ``KEY=VALUE`` overrides; KEY is dotted, an item of a list named ``key[k]``
    (``scene.obstacles[0].radius``); VALUE is parsed as YAML."""
    for item in overrides:
        key, sep, text = item.partition("=")
        if not sep or not key:
            raise ConfigError(
                f"--set {shown_value(item)}: expected KEY=VALUE, e.g. simulation.duration=20"
            )
        value = safe_yaml(text, f"--set {shown_value(item)}")
        parts: list[Any] = []
        for part in key.split("."):
            found = _ITEM.match(part)
            parts += [found["key"], int(found["index"])] if found else [part]
        node: Any = data
        for depth, part in enumerate(parts):
            if isinstance(part, int) and not (isinstance(node, list) and part < len(node)):
                where = _key([f"[{p}]" if isinstance(p, int) else p for p in parts[:depth]])
                size = len(node) if isinstance(node, list) else 0
                raise ConfigError(
                    f"--set {shown_value(item)}: {where} has {size} items; [{part}] is not one "
                    "of them"
                )
            if isinstance(part, str) and not isinstance(node, dict):
                where = _key([f"[{p}]" if isinstance(p, int) else p for p in parts[:depth]])
                raise ConfigError(
                    f"--set {shown_value(item)}: {where} is {shown_value(node)}, not a section"
                )
            if depth == len(parts) - 1:
                node[part] = value
            elif isinstance(part, str) and isinstance(parts[depth + 1], str):
                if not isinstance(node.get(part), dict):  # a new or replaced section
                    node[part] = {}
                node = node[part]
            else:  # the list an item of which the next part names (or an error there)
                node = node[part] if isinstance(part, int) else node.get(part)
    return data


def parse_config(data: dict[str, Any], source: str = "<config>") -> ExperimentConfig:
    """Validate a mapping; errors become one :class:`ConfigError` naming the key."""
    try:
        return ExperimentConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError(f"{source}: {_describe(exc, data)}") from None


def load_config(path: str | Path, overrides: Sequence[str] = ()) -> ExperimentConfig:
    """Read, override and validate the YAML configuration at ``path``; the configuration
    remembers the file's folder (:attr:`ExperimentConfig.folder`), so that
    :func:`~pfollow.io.experiment.build_experiment` resolves its relative file names (the
    URDF, a spline's points) against it, wherever the caller's working folder is."""
    data = apply_overrides(read_yaml(path), list(overrides))
    config = parse_config(data, str(path))
    if config.name is None:
        config.name = Path(path).stem
    config._folder = Path(path).absolute().parent
    return config


def _clean(loc) -> tuple[list[str], bool]:
    """Dotted-key parts of a pydantic location, without union tags and member types."""
    parts, in_union = [], False
    for p in loc:
        if isinstance(p, str) and (
            p in KIND_NAMES or "[" in p or p in {"float", "int", "str", "bool"}
        ):
            in_union = in_union or p not in KIND_NAMES
            continue
        parts.append(f"[{p}]" if isinstance(p, int) else str(p))
    return parts, in_union


def _key(parts: list[str]) -> str:
    """``scene.obstacles[0].radius`` from its parts (an item of a list as ``[k]``, as the
    library's own messages name it)."""
    return "".join(p if p.startswith("[") or not k else f".{p}" for k, p in enumerate(parts))


def _describe(exc: ValidationError, data: Any = None) -> str:
    """The first validation error as 'key: problem', listing valid keys for unknown ones. A
    value of the wrong shape is named by its key and shown whole (cut to 200 characters)."""
    errors = exc.errors()
    err = errors[0]
    parts, in_union = _clean(err["loc"])
    value = err.get("input")
    expected = _field_description(err["loc"])
    shape = err["type"] in {"missing", "too_short", "too_long"} and isinstance(err["loc"][-1], int)
    if expected and (in_union or shape):  # the whole value, under its own key
        while parts and parts[-1].startswith("["):
            parts.pop()
        value = _value_at(data, parts, value)
        key = _key(parts)
        return f"{key}: expected {expected} (got {shown_value(value)})"
    key = _key(parts) or "(top level)"
    shown = "" if isinstance(value, dict) else f" (got {shown_value(value)})"
    if err["type"] == "extra_forbidden":
        valid = _fields_at(err["loc"][:-1])
        return f"unknown key {key!r}; valid keys here: {', '.join(valid)}"
    if err["type"] == "missing":
        return f"{key}: required key is missing"
    if in_union:
        return f"{key}: expected {expected or 'a number or a list of numbers'}{shown}"
    if err["type"] == "union_tag_invalid":
        return f"{key}: {err['msg']}"
    return f"{key}: {err['msg'].removeprefix('Value error, ')}{shown}"


def shown_value(value: Any, limit: int = 200) -> str:
    """``repr(value)``, cut to about ``limit`` characters: messages never print a whole bad
    value (a huge list, an alias bomb's expansion)."""
    text = reprlib_repr(value)
    return text if len(text) <= limit else f"{text[:limit]}... ({len(text)} characters)"


def reprlib_repr(value: Any) -> str:
    """A repr that stops early on big containers (so that a huge value costs no time)."""
    r = reprlib.Repr()
    r.maxlist = r.maxtuple = r.maxdict = r.maxset = 12
    r.maxstring = r.maxother = 200
    r.maxlevel = 4
    return r.repr(value)


def _value_at(data: Any, parts: list[str], default: Any) -> Any:
    """The value at a dotted key of the raw config (``default`` if it is not there)."""
    node = data
    for part in parts:
        if isinstance(node, dict) and part in node:
            node = node[part]
        elif isinstance(node, list) and part.startswith("[") and int(part[1:-1]) < len(node):
            node = node[int(part[1:-1])]
        else:
            return default
    return node


def _field_description(loc) -> str | None:
    """The ``description`` of the schema field at a pydantic location (what it expects)."""
    model: Any = ExperimentConfig
    found = None
    for part in loc:
        if isinstance(part, str) and part in KIND_NAMES:
            continue
        fields = getattr(model, "model_fields", None)
        if not isinstance(part, str) or fields is None or part not in fields:
            break
        found = fields[part]
        model = _section_type(found.annotation, loc)
    if found is None:
        return None
    if found.description:
        return found.description
    described = [m.description for m in found.metadata if getattr(m, "description", None)]
    return described[0] if described else None


def _fields_at(loc) -> list[str]:
    model: Any = ExperimentConfig
    for part in loc:
        if isinstance(part, str) and part in KIND_NAMES:
            continue
        field = model.model_fields.get(part) if hasattr(model, "model_fields") else None
        if field is None:
            break
        model = _section_type(field.annotation, loc)
    return sorted(model.model_fields) if hasattr(model, "model_fields") else []


def _section_type(annotation, loc):
    candidates = [
        a for a in _flatten(annotation) if isinstance(a, type) and issubclass(a, BaseModel)
    ]
    for cand in candidates:
        kind = cand.model_fields.get("kind")
        if kind is not None and any(t in loc for t in get_args(kind.annotation)):
            return cand
    return candidates[0] if candidates else annotation


def _flatten(annotation):
    args = get_args(annotation)
    if not args:
        return [annotation]
    out = []
    for a in args:
        out.extend(_flatten(a))
    return out


def dump_config(config: ExperimentConfig) -> str:
    """The resolved configuration as YAML text."""
    return yaml.safe_dump(config.model_dump(mode="json"), sort_keys=False)
