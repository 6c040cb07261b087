"""``pfollow inspect``: what a URDF arm is made of, and whether it is fit to simulate.

yourdfpy gives the URDF-level view (joints, limits, mesh files); Pinocchio gives the model
(masses, inertias, degrees of freedom). The two are independent parsers, and the tests use
yourdfpy's forward kinematics to check Pinocchio's on every example robot.
"""

from __future__ import annotations

import logging
from collections.abc import Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import InvalidInertia, ModelError
from ..model.inertia import body_names, check_inertia, check_urdf_inertials
from ..model.meshes import resolve_mesh
from ..model.robot import Robot, check_arm
from ..model.urdf_files import locate_urdf
from ..model.urdf_native import native_call


@dataclass
class JointInfo:
    name: str
    kind: str
    parent: str
    child: str
    axis: tuple[float, float, float] | None
    lower: float | None
    upper: float | None
    effort: float | None
    velocity: float | None


@dataclass
class BodyInfo:
    name: str
    mass: float
    com: tuple[float, float, float]
    principal_moments: tuple[float, float, float]


@dataclass
class Inspection:
    """What :func:`inspect_robot` found; ``problems`` is empty for a sound file."""

    urdf: Path
    nq: int
    nv: int
    joints: list[JointInfo]
    bodies: list[BodyInfo]
    frames: list[str]
    meshes: list[tuple[str, str | None]]
    """(URI in the URDF, resolved file or None)."""
    problems: list[str] = field(default_factory=list)

    def format(self) -> str:
        lines = [
            f"{self.urdf}",
            f"  degrees of freedom: nv = {self.nv} (nq = {self.nq})",
            "  joints:",
        ]
        for j in self.joints:
            lim = ""
            if j.kind in ("revolute", "prismatic", "continuous"):
                rng = "" if j.lower is None else f"[{j.lower:g}, {j.upper:g}]"
                lim = f" limits {rng or '(none)'} effort {j.effort} velocity {j.velocity}"
            axis = "" if j.axis is None else f" axis {list(j.axis)}"
            lines.append(f"    {j.name}: {j.kind} {j.parent} -> {j.child}{axis}{lim}")
        lines.append(
            "  bodies (mass [kg], centre of mass [m] in the joint frame, principal moments "
            "[kg m^2]):"
        )
        for b in self.bodies:
            lines.append(f"    {b.name}: {b.mass:g}, {_vec(b.com)}, {_vec(b.principal_moments)}")
        lines.append(f"  total mass: {sum(b.mass for b in self.bodies):g} kg")
        lines.append(f"  frames: {', '.join(self.frames)}")
        found = sum(1 for _, f in self.meshes if f)
        lines.append(f"  meshes: {found} of {len(self.meshes)} resolved")
        if self.problems:
            lines.append(f"  {len(self.problems)} problem(s):")
            lines.extend(f"    - {p}" for p in self.problems)
        else:
            lines.append(
                "  checks: a controllable arm (fixed base, 3 or 6 joints), meshes resolvable, "
                "inertias physically valid, effort limits present"
            )
        return "\n".join(lines)


def _vec(x) -> str:
    return "[" + ", ".join(f"{float(v):.4g}" for v in x) + "]"


@contextmanager
def _captured_log(name: str):
    """The messages that the logger ``name`` gives meanwhile, as a list, kept off stderr:
    yourdfpy logs lxml's complaints about a big file ("Comment too big found", "Using
    different parsing approach.") before it parses the file another way, and only a failure
    is the user's business (its reason then joins the one line)."""
    logger = logging.getLogger(name)
    said: list[str] = []

    class Keep(logging.Handler):
        def emit(self, record: logging.LogRecord) -> None:
            said.append(record.getMessage())

    handler, propagate = Keep(), logger.propagate
    logger.addHandler(handler)
    logger.propagate = False
    try:
        yield said
    finally:
        logger.removeHandler(handler)
        logger.propagate = propagate


def _vector3(values) -> tuple[float, float, float]:
    x, y, z = (float(v) for v in values)
    return x, y, z


def inspect_robot(robot: str, package_dirs: Sequence[str] = ()) -> Inspection:
    """Inspect the URDF file or example-robot-data robot ``robot``."""
    import yourdfpy  # deferred, start-up: yourdfpy only when used

    urdf, dirs = locate_urdf(robot)
    dirs = [*package_dirs, *dirs]
    problems: list[str] = []
    try:
        check_urdf_inertials(urdf)
    except InvalidInertia as exc:
        problems.append(str(exc))
    with _captured_log("yourdfpy") as said:
        try:
            desc = yourdfpy.URDF.load(str(urdf), build_scene_graph=False, load_meshes=False)
        except Exception as exc:  # yourdfpy raises several kinds on malformed files
            reason = "; ".join([*said, str(exc)])
            raise ModelError(f"{urdf}: not a valid URDF ({reason})") from exc
    joints = []
    for j in desc.robot.joints:
        lim = j.limit
        joints.append(
            JointInfo(
                j.name,
                j.type,
                j.parent,
                j.child,
                None if j.axis is None or j.type == "fixed" else _vector3(j.axis),
                None if lim is None or lim.lower is None else float(lim.lower),
                None if lim is None or lim.upper is None else float(lim.upper),
                None if lim is None or lim.effort is None else float(lim.effort),
                None if lim is None or lim.velocity is None else float(lim.velocity),
            )
        )
        if (
            j.type in ("revolute", "prismatic", "continuous")
            and j.mimic is None
            and (lim is None or lim.effort is None or not lim.effort > 0)
        ):
            problems.append(
                f"joint {j.name!r} has no effort limit (plant.torque_limits: urdf needs one)"
            )
    meshes = []
    for link in desc.robot.links:
        for item in [*link.visuals, *link.collisions]:
            mesh = item.geometry.mesh if item.geometry is not None else None
            if mesh is not None:
                found = resolve_mesh(mesh.filename, urdf, dirs)
                meshes.append((mesh.filename, found))
                if found is None:
                    problems.append(
                        f"link {link.name!r}: mesh {mesh.filename!r} not found "
                        f"(package directories: {dirs})"
                    )
    try:
        model = native_call("Pinocchio cannot build a model from it",
                            lambda: pin.buildModelFromUrdf(str(urdf)))  # fmt: skip
    except ModelError as exc:
        problems.append(str(exc))
        return Inspection(urdf, 0, 0, joints, [], [], meshes, problems)
    bodies = []
    for j, name in zip(range(1, model.njoints), body_names(model), strict=True):
        inertia = model.inertias[j]
        try:
            check_inertia(name, inertia)
        except InvalidInertia as exc:
            problems.append(str(exc))
        moments = np.linalg.eigvalsh(0.5 * (inertia.inertia + inertia.inertia.T))
        bodies.append(
            BodyInfo(
                name, float(inertia.mass), tuple(inertia.lever.tolist()), tuple(moments.tolist())
            )
        )
    frames = [
        f.name for f in model.frames if f.type in (pin.FrameType.BODY, pin.FrameType.OP_FRAME)
    ]
    try:  # the verdict of Robot (and so of check and run) on the whole arm
        check_arm(model, urdf.stem)
    except ModelError as exc:
        if str(exc) not in problems:  # a body's inertia is listed already
            problems.append(str(exc))
    return Inspection(urdf, model.nq, model.nv, joints, bodies, frames, meshes, problems)


def identifiability_report(robot: str, package_dirs: Sequence[str] = ()) -> str:
    """The base parameters of ``robot`` (:func:`pfollow.model.identifiability.base_parameters`)
    as text: the rank, each identifiable combination, the parameters that act in none."""
    from ..model.identifiability import base_parameters  # deferred, start-up: scipy only when used

    urdf, dirs = locate_urdf(robot)
    model = native_call(f"{urdf}: not a valid URDF", lambda: pin.buildModelFromUrdf(str(urdf)))
    frame = model.frames[len(model.frames) - 1].name  # any frame: the dynamics do not care
    arm = Robot.load(robot, frame, [*package_dirs, *dirs])
    base = base_parameters(arm)
    lines = [
        f"  identifiable: {base.rank} combinations of the {len(base.names)} standard parameters "
        "(base parameters: QR with column pivoting of the regressor over random states)",
        *(f"    beta_{i} = {c}" for i, c in enumerate(base.combinations)),
        f"  in no combination (no motion sees them): {', '.join(base.unidentifiable) or 'none'}",
    ]
    return "\n".join(lines)
