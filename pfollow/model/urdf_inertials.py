"""A robot's bodies as the URDF's links, and a URDF rewritten with identified inertias.

Pinocchio gives each joint one body: the joint's child link and every link rigidly attached to
it (by fixed joints, and by joints that :meth:`pfollow.model.Robot.from_urdf` locked), summed
in the joint's frame. Identification estimates those sums. To write them back into a URDF,
each body is split into its **part**, the joint's child link (the one whose ``<inertial>`` is
rewritten), and its **known** links, the others, whose URDF inertias are kept as they are:
part = body - known. :func:`body_parts` makes that split from the URDF, checking that the
links add up to the model's bodies; :func:`urdf_with_inertials` writes the parts.

URDF's ``<inertial>``: the mass [kg], the centre of mass as ``<origin xyz>`` [m] in the link's
frame, and the inertia [kg m^2] about the centre of mass in the frame rotated by ``<origin
rpy>``. The rewritten elements have ``rpy="0 0 0"``: the inertia in the link's own axes.
"""

from __future__ import annotations

import io
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import ModelError
from .robot import Robot

__all__ = ["BodyPart", "body_parts", "link_inertias", "urdf_with_inertials"]

SUM_TOLERANCE = 1e-9
"""Largest difference [kg, kg m, kg m^2] between a body and the sum of its URDF links."""


@dataclass(frozen=True)
class BodyPart:
    """One body of a robot as URDF links."""

    joint: str
    """The joint that carries the body."""
    link: str
    """Its child link: the part whose ``<inertial>`` :func:`urdf_with_inertials` rewrites."""
    placement: pin.SE3
    """The link's frame in the joint's frame (the identity but for a reduced model's oddity)."""
    known: np.ndarray
    """The standard parameters (10, in the joint's frame) of the body's other links, kept."""
    others: tuple[str, ...]
    """Those links' names."""


def _floats(text: str | None, n: int, where: str) -> np.ndarray:
    try:
        values = np.array([float(x) for x in (text or " ".join(["0"] * n)).split()])
    except ValueError:
        values = np.array([])
    if values.shape != (n,) or not np.all(np.isfinite(values)):
        raise ModelError(f"{where}: expected {n} finite numbers, got {text!r}")
    return values


def _child(element: ET.Element, tag: str, where: str) -> ET.Element:
    found = element.find(tag)
    if found is None:
        raise ModelError(f"{where}: no <{tag}> element")
    return found


def _number(element: ET.Element, key: str, where: str, default: str | None = None) -> float:
    text = element.get(key, default)
    try:
        return float(text)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ModelError(f"{where}: <{element.tag} {key}={text!r}> is not a number") from None


def link_inertias(urdf: str | Path) -> dict[str, pin.Inertia]:
    """Each link's inertia in its own frame, from its ``<inertial>`` (links without one are
    left out)."""
    return _inertias(ET.parse(urdf).getroot(), urdf)


def _inertias(root: ET.Element, urdf: str | Path) -> dict[str, pin.Inertia]:
    out = {}
    for link in root.iter("link"):
        inertial = link.find("inertial")
        if inertial is None:
            continue
        name = str(link.get("name"))
        where = f"{urdf}: link {name!r}"
        origin = inertial.find("origin")
        xyz = _floats(None if origin is None else origin.get("xyz"), 3, where + " <origin xyz>")
        rpy = _floats(None if origin is None else origin.get("rpy"), 3, where + " <origin rpy>")
        mass = _number(_child(inertial, "mass", where), "value", where)
        e = _child(inertial, "inertia", where)
        k = {key: _number(e, key, where, "0") for key in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
        about_com = np.array([
            [k["ixx"], k["ixy"], k["ixz"]],
            [k["ixy"], k["iyy"], k["iyz"]],
            [k["ixz"], k["iyz"], k["izz"]],
        ])  # fmt: skip
        R = pin.rpy.rpyToMatrix(*rpy)
        out[name] = pin.Inertia(mass, xyz, R @ about_com @ R.T)
    return out


def _child_links(root: ET.Element) -> dict[str, str]:
    out = {}
    for joint in root.iter("joint"):
        child = joint.find("child")
        if child is not None:
            out[str(joint.get("name"))] = str(child.get("link"))
    return out


def body_parts(robot: Robot) -> list[BodyPart]:
    """The split of each body of ``robot`` into its joint's child link and the others, from
    the robot's URDF. Raises :class:`ModelError` when the robot has no URDF, a child link has
    no ``<inertial>`` element (add one: its values are then identified), or the URDF's links
    do not add up to the model's bodies."""
    if robot.urdf_path is None:
        raise ModelError(f"{robot.name}: the model has no URDF to rewrite")
    urdf = robot.urdf_path
    root = ET.parse(urdf).getroot()
    inertias, children = _inertias(root, urdf), _child_links(root)
    model = robot.model
    links_of: dict[int, list[pin.Frame]] = {j: [] for j in range(1, model.njoints)}
    for frame in model.frames:
        if frame.type == pin.FrameType.BODY and frame.parentJoint > 0:
            links_of[frame.parentJoint].append(frame)
    parts = []
    for j in range(1, model.njoints):
        joint = model.names[j]
        child = children.get(joint)
        if child is None or child not in inertias:
            raise ModelError(
                f"{urdf}: link {child!r} (the child of joint {joint!r}) has no <inertial> "
                "element to rewrite: add one (any mass; it is identified)"
            )
        frames = {f.name: f for f in links_of[j]}
        known, total, others = pin.Inertia.Zero(), pin.Inertia.Zero(), []
        for name, frame in frames.items():
            if name not in inertias:
                continue
            moved = frame.placement.act(inertias[name])
            total = total + moved
            if name != child:
                known = known + moved
                others.append(name)
        difference = total.toDynamicParameters() - model.inertias[j].toDynamicParameters()
        if np.abs(difference).max() > SUM_TOLERANCE * max(1.0, model.inertias[j].mass):
            raise ModelError(
                f"{urdf}: the links on joint {joint!r} ({', '.join(frames)}) do not add up to "
                f"the model's body (largest difference {np.abs(difference).max():.3g}): the "
                "URDF cannot be rewritten body by body"
            )
        placement = frames[child].placement if child in frames else pin.SE3.Identity()
        parts.append(BodyPart(joint, child, placement, known.toDynamicParameters(), tuple(others)))
    return parts


def _format(x: float) -> str:
    return f"{x:.12g}"


def urdf_with_inertials(
    robot: Robot, parameters: np.ndarray, parts: list[BodyPart] | None = None
) -> bytes:
    """``robot``'s URDF (as bytes, UTF-8) with each body's child link given the inertia that
    makes the body's standard parameters ``parameters`` (10 per body, joint frames, as
    :attr:`pfollow.model.Robot.standard_parameters`): the link's part = body - known links.
    Everything else of the file (other links, joints, visuals, comments) is kept. Raises
    :class:`ModelError` when a part has no positive mass (its inertia is not physical; an
    estimate from :func:`pfollow.model.consistent.identify_consistent` always has)."""
    parts = body_parts(robot) if parts is None else parts
    parameters = np.asarray(parameters, float)
    if parameters.shape != (10 * len(parts),):
        raise ModelError(f"expected {10 * len(parts)} parameters, got {parameters.shape}")
    parser = ET.XMLParser(target=ET.TreeBuilder(insert_comments=True, insert_pis=True))
    tree = ET.parse(str(robot.urdf_path), parser)
    links = {str(link.get("name")): link for link in tree.getroot().iter("link")}
    for k, part in enumerate(parts):
        own = parameters[10 * k : 10 * k + 10] - part.known
        if not own[0] > 0:
            raise ModelError(
                f"link {part.link!r}: the identified part has mass {own[0]:.6g} kg (must be > 0)"
            )
        inertia = part.placement.actInv(pin.Inertia.FromDynamicParameters(own))
        inertial = _child(links[part.link], "inertial", f"link {part.link!r}")
        for child in list(inertial):
            if child.tag in ("origin", "mass", "inertia"):
                inertial.remove(child)
        tail = inertial.text
        c, I = inertia.lever, inertia.inertia
        for tag, attrs in (
            ("origin", {"xyz": " ".join(map(_format, c)), "rpy": "0 0 0"}),
            ("mass", {"value": _format(inertia.mass)}),
            ("inertia", {
                "ixx": _format(I[0, 0]), "ixy": _format(I[0, 1]), "ixz": _format(I[0, 2]),
                "iyy": _format(I[1, 1]), "iyz": _format(I[1, 2]), "izz": _format(I[2, 2]),
            }),
        ):  # fmt: skip
            element = ET.SubElement(inertial, tag, attrs)
            element.tail = tail
        if len(inertial):
            inertial[-1].tail = links[part.link].text
    out = io.BytesIO()
    tree.write(out, encoding="utf-8", xml_declaration=True)
    return out.getvalue() + b"\n"
