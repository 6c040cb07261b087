"""Collision distances of an arm: its URDF's collision geometry and obstacles in the world,
through Pinocchio's ``GeometryModel`` and coal (issue 33, item 3).

The pairs checked are the arm's bodies against each other (``self_collision``) and against
every obstacle. A pair of bodies is left out where they cannot touch but through their joint:
geometry on the same body (or on bodies welded by a locked or fixed joint), on the two sides
of one joint, or a pair the robot's SRDF disables (``<disable_collisions>``, where one is
shipped beside the URDF, as example-robot-data does for the Panda).

Each mesh is replaced by its convex hull (coal's qhull), so that a distance is one GJK query
(the Panda's 92 pairs: 0.09 ms a configuration instead of 4.6 ms on the meshes' BVH). The hull
contains the mesh: a distance is never larger than the mesh's own, and a contact is never
missed (the Panda's collision meshes are convex already; a concave one is padded).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any, NamedTuple

import casadi as ca
import coal
import numpy as np
import pinocchio as pin

from ..exceptions import InvalidParameter, ModelError
from ..path.curves.placement import rotation_matrix
from .robot import Robot
from .urdf_files import reduced_model, srdf_path
from .urdf_native import native_call

__all__ = [
    "MAX_EXTENT", "OBSTACLE_KINDS", "OBSTACLE_SIZES", "CollisionModel", "CollisionPair",
    "CoveringSphere", "Obstacle", "covering_spheres",
]  # fmt: skip

MAX_EXTENT = 1000.0
"""The largest size and the farthest position of an obstacle [m] (coal's GJK loses its
precision beyond, and no arm reaches there)."""
OBSTACLE_SIZES = {
    "sphere": ("radius",), "box": ("size",), "cylinder": ("radius", "length"),
    "capsule": ("radius", "length"),
}  # fmt: skip
"""The sizes each obstacle shape takes: a sphere its ``radius``, a box its ``size`` (its three
side lengths), a cylinder and a capsule their ``radius`` and ``length`` along their local z
axis (a capsule's ``length`` is its cylinder's, without the two half-spheres)."""
OBSTACLE_KINDS = tuple(OBSTACLE_SIZES)
"""The obstacle shapes (:data:`OBSTACLE_SIZES`)."""


@dataclass(frozen=True)
class Obstacle:
    """A fixed obstacle in the world frame.

    Args:
        kind: one of :data:`OBSTACLE_KINDS`.
        position: its centre [m], in the world frame.
        rotation: its orientation: roll-pitch-yaw [rad] or a 3x3 matrix (local to world).
        radius: sphere, cylinder, capsule [m].
        size: box: the side lengths along its local x, y, z [m].
        length: cylinder, capsule: along its local z [m].
        name: a label for reports (default ``obstacle <k>`` from the scene).
    """

    kind: str
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    rotation: tuple = (0.0, 0.0, 0.0)
    radius: float | None = None
    size: tuple[float, float, float] | None = None
    length: float | None = None
    name: str | None = None

    def __post_init__(self):
        if self.kind not in OBSTACLE_KINDS:
            raise InvalidParameter(
                f"{self.kind!r} is not an obstacle kind; choose one of "
                + ", ".join(repr(k) for k in OBSTACLE_KINDS),
                name="kind",
            )
        wanted = OBSTACLE_SIZES[self.kind]
        for key in ("radius", "size", "length"):
            value = getattr(self, key)
            if key not in wanted and value is not None:
                raise InvalidParameter(
                    f"a {self.kind} has no {key}; it takes {' and '.join(wanted)}", name=key
                )
            if key in wanted:
                values = None if value is None else np.atleast_1d(np.asarray(value, float))
                count = 3 if key == "size" else 1
                if values is None or values.shape != (count,):
                    raise InvalidParameter(
                        f"a {self.kind} needs {key} ({'3 side lengths' if count == 3 else 'a'}"
                        f" number{'s' if count == 3 else ''} > 0 [m]), got {value!r}",
                        name=key,
                    )
                if not np.all(np.isfinite(values) & (values > 0) & (values <= MAX_EXTENT)):
                    raise InvalidParameter(f"{value!r} must be > 0 and <= {MAX_EXTENT:g} [m]",
                                           name=key)  # fmt: skip
        p = np.asarray(self.position, float)
        if p.shape != (3,) or not np.all(np.isfinite(p) & (np.abs(p) <= MAX_EXTENT)):
            raise InvalidParameter(
                f"{self.position!r} is not 3 numbers within +-{MAX_EXTENT:g} [m]", name="position"
            )
        rotation_matrix(self.rotation)  # validated: rpy or an orthonormal matrix

    @property
    def placement(self) -> pin.SE3:
        """Its pose in the world frame."""
        return pin.SE3(rotation_matrix(self.rotation), np.asarray(self.position, float))

    def shape(self) -> coal.CollisionGeometry:
        """Its coal shape, centred at its local origin."""
        if self.kind == "sphere":
            return coal.Sphere(float(self.radius or 0))
        if self.kind == "box":
            return coal.Box(*map(float, self.size))  # type: ignore[arg-type]
        cls = coal.Cylinder if self.kind == "cylinder" else coal.Capsule
        return cls(float(self.radius or 0), float(self.length or 0))

    def signed_distance(self, x) -> Any:
        """The signed distance [m] of the point x (world frame; a CasADi column or 3
        numbers) to the obstacle: > 0 outside, < 0 inside, its gradient a unit vector almost
        everywhere. Exact for every kind; the norms are smoothed by 1e-9 m so that the
        gradient is finite at a centre (where it is any direction)."""
        R = rotation_matrix(self.rotation)
        local = ca.DM(R.T) @ (x - ca.DM(np.asarray(self.position, float)))
        if self.kind == "sphere":
            return _norm(local) - float(self.radius or 0)
        if self.kind == "capsule":
            half = 0.5 * float(self.length or 0)
            axial = ca.fmin(ca.fmax(local[2], -half), half)
            return _norm(ca.vertcat(local[0], local[1], local[2] - axial)) - float(self.radius or 0)
        if self.kind == "box":
            gap = ca.fabs(local) - ca.DM(0.5 * np.asarray(self.size, float))
        else:  # cylinder: radial and axial gaps
            gap = ca.vertcat(
                _norm(local[:2]) - float(self.radius or 0),
                ca.fabs(local[2]) - 0.5 * float(self.length or 0),
            )
        inside = gap[0]
        for k in range(1, gap.shape[0]):
            inside = ca.fmax(inside, gap[k])
        return _norm(ca.fmax(gap, 0.0)) + ca.fmin(inside, 0.0)


class CollisionPair(NamedTuple):
    """Two things whose distance is checked: bodies of the arm (by their link name) or
    obstacles (by their name)."""

    first: str
    second: str
    obstacle: bool
    """Whether ``second`` is an obstacle."""

    @property
    def label(self) -> str:
        """``panda_link7 / box``."""
        return f"{self.first} / {self.second}"


class CollisionModel:
    """The collision geometry of ``robot`` with ``obstacles``, and the distances of its pairs.

    Args:
        robot: the arm (its URDF's ``<collision>`` elements, reduced as the model is).
        obstacles: fixed obstacles in the world frame.
        self_collision: whether the arm's bodies are checked against each other.

    Raises :class:`ModelError` when the URDF has no collision geometry.
    """

    def __init__(
        self, robot: Robot, obstacles: Sequence[Obstacle] = (), self_collision: bool = True
    ):
        self.robot = robot
        self.obstacles = tuple(obstacles)
        geometry = _robot_geometry(robot)
        if not len(geometry.geometryObjects):
            raise ModelError(
                f"{robot.urdf_path or robot.name}: the URDF has no collision geometry "
                "(<collision> elements); collisions need it (scene: remove it, or give "
                "another URDF)"
            )
        _convex_hulls(geometry)
        model = robot.model
        n_robot = len(geometry.geometryObjects)
        names = [_body_name(model, o) for o in geometry.geometryObjects]
        labels = [o.name or f"obstacle {k + 1}" for k, o in enumerate(self.obstacles)]
        if len(set(labels)) != len(labels):
            raise InvalidParameter(f"the names {labels} are not unique", name="obstacles")
        for label, obstacle in zip(labels, self.obstacles, strict=True):
            geometry.addGeometryObject(
                pin.GeometryObject(f"obstacle:{label}", 0, 0, obstacle.placement, obstacle.shape())
            )
            names.append(label)
        if self_collision:
            geometry.addAllCollisionPairs()  # then those that cannot touch are removed
            srdf = srdf_path(robot)
            if srdf is not None:
                native_call(
                    f"{srdf}: not a valid SRDF",
                    lambda: pin.removeCollisionPairs(model, geometry, str(srdf)),
                )
        kept = []
        for cp in list(geometry.collisionPairs) if self_collision else []:
            a, b = geometry.geometryObjects[cp.first], geometry.geometryObjects[cp.second]
            if cp.first < n_robot and cp.second < n_robot and not _adjacent(model, a, b):
                kept.append((cp.first, cp.second))
        kept += [(i, n_robot + k) for k in range(len(self.obstacles)) for i in range(n_robot)]
        geometry.removeAllCollisionPairs()
        for i, j in kept:
            geometry.addCollisionPair(pin.CollisionPair(i, j))
        self.geometry = geometry
        groups: dict[CollisionPair, int] = {}  # a body of several shapes: one pair per body
        for i, j in kept:
            groups.setdefault(CollisionPair(names[i], names[j], j >= n_robot), len(groups))
        self.pairs: tuple[CollisionPair, ...] = tuple(groups)
        """Every pair of bodies checked, in the order of :meth:`distances`."""
        self._group = np.array(
            [groups[CollisionPair(names[i], names[j], j >= n_robot)] for i, j in kept], int
        )
        self._data = model.createData()
        self._geometry_data = pin.GeometryData(geometry)

    @property
    def obstacle_pairs(self) -> np.ndarray:
        """The indices of the pairs with an obstacle."""
        return np.flatnonzero([p.obstacle for p in self.pairs])

    def distances(self, q: np.ndarray) -> np.ndarray:
        """The distance of every pair of bodies at ``q`` [m]: the smallest over their shapes
        (0 or less in contact: coal's signed distance, minus the penetration depth)."""
        pin.computeDistances(
            self.robot.model, self._data, self.geometry, self._geometry_data, np.asarray(q, float)
        )
        out = np.full(len(self.pairs), math.inf)
        raw = [r.min_distance for r in self._geometry_data.distanceResults]
        np.minimum.at(out, self._group, raw)
        return out

    def distances_along(self, qs: np.ndarray) -> np.ndarray:
        """:meth:`distances` at each row of ``qs`` (N x pairs) [m]."""
        out = np.empty((len(qs), len(self.pairs)))
        for k, q in enumerate(qs):
            out[k] = self.distances(q)
        return out

    def obstacle_clearance(self, qs: np.ndarray) -> np.ndarray:
        """The smallest distance of the arm to any obstacle at each row of ``qs`` [m] (inf
        without obstacles); the obstacles' pairs only are computed."""
        model, data = self.robot.model, self._data
        geometry, gdata = self.geometry, self._geometry_data
        first = self.obstacle_pairs
        pairs = np.flatnonzero(np.isin(self._group, first))
        out = np.full(len(qs), math.inf)
        for k, q in enumerate(np.asarray(qs, float)):
            pin.updateGeometryPlacements(model, data, geometry, gdata, q)
            for index in pairs:
                d = pin.computeDistance(geometry, gdata, int(index)).min_distance
                out[k] = min(out[k], d)
        return out


def _robot_geometry(robot: Robot) -> pin.GeometryModel:
    """The URDF's collision geometry, reduced like the model."""
    if robot.urdf_path is None:
        raise ModelError(f"{robot.name}: no URDF file to read the collision geometry from")
    urdf = robot.urdf_path
    full = native_call(f"{urdf}: not a valid URDF", lambda: pin.buildModelFromUrdf(urdf))
    try:
        geometry = pin.buildGeomFromUrdf(
            full, urdf, pin.GeometryType.COLLISION, package_dirs=robot.package_dirs
        )
    except (ValueError, RuntimeError) as exc:
        raise ModelError(f"{urdf}: cannot load the collision geometry ({exc})") from exc
    if robot.locked_joints:
        _, geometry = reduced_model(full, robot.locked_joints, geometry)
    return geometry


def _convex_hulls(geometry: pin.GeometryModel) -> None:
    """Each mesh of ``geometry`` replaced by its convex hull, in place."""
    for obj in geometry.geometryObjects:
        mesh = obj.geometry
        if isinstance(mesh, coal.BVHModelBase):
            mesh.buildConvexHull(True, "Qt")
            obj.geometry = mesh.convex


def _body_name(model: pin.Model, obj: pin.GeometryObject) -> str:
    """The link a geometry object belongs to (its parent frame's name)."""
    frame = model.frames[obj.parentFrame]
    return str(frame.name)


def _adjacent(model: pin.Model, a: pin.GeometryObject, b: pin.GeometryObject) -> bool:
    """Whether two bodies move together or on the two sides of one joint."""
    i, j = a.parentJoint, b.parentJoint
    return i == j or model.parents[i] == j or model.parents[j] == i


def _norm(x) -> Any:
    """|x|, smoothed by 1e-9 m so that its gradient is finite at 0 (CasADi)."""
    return ca.sqrt(ca.sumsqr(x) + 1e-18)


class CoveringSphere(NamedTuple):
    """A sphere that moves with a body, one of those covering its collision geometry."""

    joint: int
    """The joint whose frame carries it (the body's)."""
    centre: np.ndarray
    """Its centre in that joint's frame [m]."""
    radius: float
    """[m]."""
    body: str


def covering_spheres(
    robot: Robot, geometry: pin.GeometryModel | None = None
) -> tuple[CoveringSphere, ...]:
    """Spheres that cover each moving body's collision shapes (those of ``geometry``, a
    :attr:`CollisionModel.geometry` of ``robot``; by default read from its URDF, each mesh
    as its convex hull): each shape's bounding box in its own frame, cut along its longest
    side into n slabs no longer than the box is wide (n = ceil(half length / rho), rho the
    half diagonal of the other two sides), each slab in the sphere through its corners
    (radius sqrt(rho^2 + (half length / n)^2)). A sphere holds
    its slab, so a sphere's distance to an obstacle is never larger than the body's. Shapes on
    the base (joint 0) are left out: they do not move. Raises :class:`ModelError` without
    collision geometry."""
    if geometry is None:
        geometry = _robot_geometry(robot)
        _convex_hulls(geometry)
    out = []
    for obj in geometry.geometryObjects:
        if obj.parentJoint == 0:  # the base, and the obstacles of a collision model
            continue
        shape = obj.geometry
        shape.computeLocalAABB()
        lo, hi = np.asarray(shape.aabb_local.min_, float), np.asarray(shape.aabb_local.max_, float)
        centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
        axis = int(np.argmax(half))
        rho = float(np.hypot(*np.delete(half, axis)))
        n = max(1, math.ceil(half[axis] / max(rho, 1e-6)))
        slab = half[axis] / n
        radius = math.hypot(rho, slab)
        for k in range(n):
            local = centre.copy()
            local[axis] = lo[axis] + (2 * k + 1) * slab
            centre_in_joint = np.asarray(obj.placement.act(local), float)
            body = _body_name(robot.model, obj)
            out.append(CoveringSphere(int(obj.parentJoint), centre_in_joint, radius, body))
    if not out and not len(geometry.geometryObjects):
        raise ModelError(f"{robot.urdf_path or robot.name}: the URDF has no collision geometry")
    return tuple(out)
