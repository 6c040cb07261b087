"""Collision distances (pfollow.model.collision) and the plan's contacts along the path.

Checked against what pfollow does not compute: the closed-form distance of a sphere to the
RTR's cylindrical links, coal's own query on the same pair at Pinocchio's placements, the
meshes' own (BVH) distance for the Panda, and the SRDF's disabled pairs.
"""

import math

import casadi as ca
import coal
import numpy as np
import pinocchio as pin
import pytest
from conftest import RTR_URDF, paper_config_dict, pfollow, write_config

import pfollow as pf
from pfollow.exceptions import InvalidParameter, ModelError
from pfollow.io.config import ConfigError, load_config
from pfollow.io.display import summary_lines
from pfollow.io.experiment import build_configured, build_experiment
from pfollow.model.collision import CollisionModel, Obstacle
from pfollow.model.robot import Robot

L2, L3, R1, R2, R3 = 0.9, 1.0, 0.05, 0.045, 0.04  # rtr.urdf: link lengths, collision radii


def sphere_to_cylinder(c, a, b, r, R):
    """The distance of a sphere (centre c, radius R) to the solid cylinder of axis a -> b and
    radius r: the distance of c to the cylinder (radial, axial beyond its caps, or to the
    rim), minus R."""
    axis = (b - a) / np.linalg.norm(b - a)
    t = float((c - a) @ axis)
    rho = float(np.linalg.norm((c - a) - t * axis))
    h = max(0.0, t - np.linalg.norm(b - a), -t)
    if h == 0:
        return rho - r - R
    if rho <= r:
        return h - R
    return math.hypot(rho - r, h) - R


def rtr_link3(q):
    """Joint 3 and the tool of the RTR at q (eq. 59)."""
    c1, s1 = math.cos(q[0]), math.sin(q[0])
    joint3 = np.array([L2 * c1, L2 * s1, q[1]])
    tool = joint3 + L3 * np.array([c1 * math.cos(q[2]), s1 * math.cos(q[2]), math.sin(q[2])])
    return joint3, tool


@pytest.fixture(scope="module")
def ball():
    return Obstacle("sphere", (0.3, 1.2, 0.4), radius=0.15, name="ball")


@pytest.fixture(scope="module")
def rtr_scene(rtr, ball):
    return CollisionModel(rtr, [ball])


@pytest.fixture(scope="module")
def panda():
    return Robot.from_example(
        "panda", "panda_hand",
        locked_joints={"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02},
    )  # fmt: skip


def test_rtr_pairs(rtr_scene):
    """The column and link 3 (not adjacent), each link against the ball; link 1-2 and 2-3
    share a joint, and are left out."""
    labels = [p.label for p in rtr_scene.pairs]
    assert labels == ["link1 / link3", "link1 / ball", "link2 / ball", "link3 / ball"]
    assert [p.obstacle for p in rtr_scene.pairs] == [False, True, True, True]


def test_sphere_to_rtr_link_is_the_closed_form(rtr, rtr_scene, ball, rng):
    """Link 3's distance to the ball, at random configurations, is the closed form of a
    sphere against a cylinder (GJK's tolerance: 1e-6 m)."""
    k = [p.label for p in rtr_scene.pairs].index("link3 / ball")
    c = np.asarray(ball.position)
    for _ in range(50):
        q = rng.uniform([-np.pi, -0.5, -np.pi], [np.pi, 1.5, np.pi])
        a, b = rtr_link3(q)
        expected = sphere_to_cylinder(c, a, b, R3, ball.radius)
        assert rtr_scene.distances(q)[k] == pytest.approx(expected, abs=1e-6)


def _coal(placement: pin.SE3) -> coal.Transform3s:
    return coal.Transform3s(placement.rotation, placement.translation)


def test_distance_is_coal_s_own_query(panda):
    """Each pair's distance is coal's distance of the same two shapes at Pinocchio's
    placements (oMg), and the hull's distance is the mesh's own (the Panda's collision
    meshes are convex) or less."""
    box = Obstacle("box", (0.5, 0.4, 0.2), (0.3, -0.2, 0.5), size=(0.1, 0.2, 0.3), name="box")
    scene = CollisionModel(panda, [box])
    q = np.array([0.3, -0.5, 0.2, -2.0, 0.1, 1.6, 0.7])
    d = scene.distances(q)
    model, data = panda.model, panda.model.createData()
    geometry = scene.geometry
    gdata = pin.GeometryData(geometry)
    pin.updateGeometryPlacements(model, data, geometry, gdata, q)
    meshes = pin.buildGeomFromUrdf(
        pin.buildModelFromUrdf(panda.urdf_path), panda.urdf_path, pin.GeometryType.COLLISION,
        package_dirs=panda.package_dirs,
    )  # fmt: skip
    by_label = {p.label: j for j, p in enumerate(scene.pairs)}
    checked = 0
    for cp in geometry.collisionPairs:
        a, b = geometry.geometryObjects[cp.first], geometry.geometryObjects[cp.second]
        if not b.name.startswith("obstacle:"):
            continue
        request, result = coal.DistanceRequest(), coal.DistanceResult()
        own = coal.distance(
            a.geometry, _coal(gdata.oMg[cp.first]),
            b.geometry, _coal(gdata.oMg[cp.second]), request, result,
        )  # fmt: skip
        label = f"{model.frames[a.parentFrame].name} / box"
        assert d[by_label[label]] <= own + 1e-12
        if a.name.endswith("_0") and "finger" not in a.name:  # one shape per link: equal
            assert own > 0  # apart (in contact, a mesh's BVH gives no penetration depth)
            assert d[by_label[label]] == pytest.approx(own, abs=1e-9)
            mesh = meshes.geometryObjects[meshes.getGeometryId(a.name)].geometry
            result = coal.DistanceResult()
            on_mesh = coal.distance(
                mesh, _coal(gdata.oMg[cp.first]),
                b.geometry, _coal(gdata.oMg[cp.second]), request, result,
            )  # fmt: skip
            assert own <= on_mesh + 1e-9 and on_mesh - own < 1e-4
            checked += 1
    assert checked == 9  # panda_link0 .. panda_link7 and panda_hand


def test_srdf_and_adjacent_pairs_are_left_out(panda):
    """The Panda's SRDF disables hand / link3 ("Never"); adjacent links and the fingers,
    welded to the hand by the locked finger joints, are never paired."""
    labels = {p.label for p in CollisionModel(panda).pairs}
    assert labels, "the Panda has pairs to check"
    for left_out in ("panda_hand / panda_link3", "panda_link3 / panda_link4",
                     "panda_link7 / panda_hand", "panda_hand / panda_leftfinger"):  # fmt: skip
        a, b = left_out.split(" / ")
        assert left_out not in labels and f"{b} / {a}" not in labels
    assert "panda_link0 / panda_link7" in labels or "panda_link0 / panda_hand" in labels
    only_obstacles = CollisionModel(panda, [Obstacle("sphere", radius=0.1)], self_collision=False)
    assert all(p.obstacle for p in only_obstacles.pairs) and len(only_obstacles.pairs) == 11


@pytest.mark.parametrize(
    "obstacle",
    [Obstacle("sphere", (0.1, 0.2, 0.3), radius=0.2),
     Obstacle("box", (0.1, 0.2, 0.3), (0.3, 0.2, 0.1), size=(0.2, 0.4, 0.6)),
     Obstacle("cylinder", (0.0, 0.0, 0.5), (0.5, 0.0, 0.0), radius=0.1, length=0.4),
     Obstacle("capsule", (0.0, 0.0, 0.5), (0.0, 0.5, 0.0), radius=0.1, length=0.4)],
    ids=lambda o: o.kind,
)  # fmt: skip
def test_signed_distance_is_coal_s_outside_and_negative_inside(obstacle, rng):
    """The clearance term's symbolic distance of a point to each obstacle kind: coal's
    distance of a point (a sphere of 1e-6 m) outside, to 1e-9 m, its gradient a unit vector;
    at the centre, minus the distance to the nearest face."""
    x = ca.SX.sym("x", 3)
    d = obstacle.signed_distance(x)
    f = ca.Function("d", [x], [d, ca.gradient(d, x)])
    outside = 0
    for p in rng.uniform(-1.0, 1.5, (300, 3)):
        value, grad = (np.asarray(y).ravel() for y in f(p))
        own = coal.distance(
            coal.Sphere(1e-6), coal.Transform3s(np.eye(3), p), obstacle.shape(),
            _coal(obstacle.placement), coal.DistanceRequest(), coal.DistanceResult(),
        ) + 1e-6  # fmt: skip
        if own > 1e-6:
            assert value[0] == pytest.approx(own, abs=1e-9)
            assert np.linalg.norm(grad) == pytest.approx(1.0, abs=1e-6)
            outside += 1
    assert outside > 100
    depth = {"sphere": obstacle.radius, "box": min(obstacle.size or (0,)) / 2,
             "cylinder": min(obstacle.radius or 0, (obstacle.length or 0) / 2),
             "capsule": obstacle.radius}[obstacle.kind]  # fmt: skip
    at_centre = float(f(np.asarray(obstacle.position))[0])
    assert at_centre == pytest.approx(-depth, abs=2e-9)  # (the norms' smoothing: 1e-9 m)


def test_obstacle_clearance_is_the_smallest_obstacle_distance(rtr_scene, rng):
    qs = rng.uniform([-np.pi, -0.5, -np.pi], [np.pi, 1.5, np.pi], (20, 3))
    expected = rtr_scene.distances_along(qs)[:, rtr_scene.obstacle_pairs].min(axis=1)
    np.testing.assert_allclose(rtr_scene.obstacle_clearance(qs), expected, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, key, words",
    [
        ({"kind": "cone", "radius": 1.0}, "kind", "'sphere', 'box', 'cylinder', 'capsule'"),
        ({"kind": "sphere"}, "radius", "needs radius"),
        ({"kind": "sphere", "radius": -0.1}, "radius", "must be > 0"),
        ({"kind": "sphere", "radius": 1e300}, "radius", "<= 1000"),
        ({"kind": "sphere", "radius": 0.1, "position": (1e300, 0, 0)}, "position", "within"),
        ({"kind": "sphere", "radius": 0.1, "size": (1, 1, 1)}, "size", "has no size"),
        ({"kind": "box", "size": (1.0, 0.0, 1.0)}, "size", "must be > 0"),
        ({"kind": "box", "size": (1.0, 1.0)}, "size", "3 side lengths"),
        ({"kind": "capsule", "radius": 0.1}, "length", "needs length"),
        ({"kind": "sphere", "radius": 0.1, "position": (0, 0)}, "position", "3 numbers"),
        ({"kind": "sphere", "radius": 0.1, "rotation": ((1, 0, 0),) * 3}, "rotation", "rotation"),
    ],
)
def test_bad_obstacles(kwargs, key, words):
    with pytest.raises(InvalidParameter, match=words) as info:
        Obstacle(**kwargs)
    assert info.value.names == (key,)


def test_a_urdf_without_collision_geometry_is_refused(tmp_path):
    text = RTR_URDF.read_text()
    while "<collision>" in text:
        start, end = text.index("<collision>"), text.index("</collision>") + len("</collision>")
        text = text[:start] + text[end:]
    urdf = tmp_path / "bare.urdf"
    urdf.write_text(text)
    with pytest.raises(ModelError, match=r"bare.urdf: the URDF has no collision geometry"):
        CollisionModel(Robot.from_urdf(urdf, "tool"))


# ------------------------------------------------------------------ the plan along the path
def _rtr_config(tmp_path, scene: dict, duration: float = 40.0):
    data = paper_config_dict("linear_one_param")
    data["simulation"]["duration"] = duration
    data["scene"] = scene
    return write_config(tmp_path, data)


BALL_AT_S2 = {"kind": "sphere", "name": "ball", "radius": 0.1}


def _helix(s):
    return np.array([math.cos(s / math.sqrt(2)), math.sin(s / math.sqrt(2)), s / math.sqrt(2)])


def test_plan_reports_the_first_contact_where_the_closed_form_says(tmp_path):
    """A ball on the helix at s = 2 m: the plan's distances of link 3 to it are the closed
    form at every walked configuration, the first contact is the first walked point where
    the closed form is <= 0, and s_d = t/10 reaches it at t = 10 s."""
    ball = {**BALL_AT_S2, "position": _helix(2.0).tolist()}
    experiment = build_configured(_rtr_config(tmp_path, {"obstacles": [ball]}), [])
    plan = experiment.plan()
    k = [p.label for p in plan.pairs].index("link3 / ball")
    expected = [
        sphere_to_cylinder(_helix(2.0), *rtr_link3(q), R3, 0.1) for q in plan.path.q
    ]  # fmt: skip
    np.testing.assert_allclose(plan.distances[:, k], expected, atol=1e-6)
    contacts = [e for e in plan.events if e.kind == "collision"]
    first = min(contacts, key=lambda e: e.s)
    assert first.pair.label == "link3 / ball"
    i = int(np.flatnonzero(np.asarray(expected) <= 0)[0])
    assert first.s == pytest.approx(plan.path.s[i]) and 1.75 < first.s < 2.0
    assert first.t == pytest.approx(first.s / 0.1, rel=1e-6)
    assert "link3 and ball touch" in first.describe() and not plan.feasible
    smallest = plan.smallest_distances()
    assert min(d for p, (d, s) in smallest.items() if p.obstacle) < -0.05
    data = plan.to_dict()
    assert data["collisions"]["margin"] == 0.0
    assert len(data["samples"]["distances"]) == len(plan.path)


def test_contact_margin_moves_the_event_earlier(tmp_path):
    """With scene.margin = 0.2 m, the first event is where the distance falls to 0.2 m."""
    ball = {**BALL_AT_S2, "position": _helix(2.0).tolist()}
    plain = build_configured(_rtr_config(tmp_path, {"obstacles": [ball]}), []).plan()
    wide = {"obstacles": [ball], "margin": 0.2}
    margin = build_configured(_rtr_config(tmp_path, wide), []).plan()
    first = [min((e for e in p.events if e.kind == "collision"), key=lambda e: e.s)
             for p in (plain, margin)]  # fmt: skip
    assert first[1].s < first[0].s - 0.1 and first[1].value <= 0.2 < first[1].value + 0.05
    assert "come within 200 mm" in first[1].describe()


def test_a_clear_scene_is_feasible_and_a_run_records_its_clearance(tmp_path):
    """An obstacle away from the path: no event; the run records the smallest distance to
    it at each sample, the closed form of link 3 at the recorded q (the closest link)."""
    centre = np.array([-1.2, -1.2, 0.0])
    ball = {**BALL_AT_S2, "position": centre.tolist()}
    experiment = build_configured(_rtr_config(tmp_path, {"obstacles": [ball]}, 10.0), [])
    plan = experiment.plan()
    assert plan.feasible and "without contact" in plan.summary()
    rec = experiment.run(progress=None).recording()
    closed = [
        min(sphere_to_cylinder(centre, *rtr_link3(q), R3, 0.1),
            sphere_to_cylinder(centre, np.array([0, 0, -2.0]), np.array([0, 0, 8.0]), R1, 0.1),
            sphere_to_cylinder(centre, np.array([0, 0, q[1]]), rtr_link3(q)[0], R2, 0.1))
        for q in rec.q
    ]  # fmt: skip
    np.testing.assert_allclose(rec.clearance, closed, atol=1e-6)
    path = pf.save_recording(rec, tmp_path / "clear.h5")
    np.testing.assert_array_equal(pf.load_recording(path).clearance, rec.clearance)
    assert any("smallest distance to an obstacle" in line for line in summary_lines(rec))


def test_check_warns_and_strict_refuses_a_contact(tmp_path):
    ball = {**BALL_AT_S2, "position": _helix(2.0).tolist()}
    config = _rtr_config(tmp_path, {"obstacles": [ball]})
    done = pfollow("check", config)
    assert done.returncode == 0 and "link3 and ball touch" in done.stderr
    strict = pfollow("check", config, "--strict")
    assert strict.returncode == 2 and "link3 and ball touch" in strict.stderr
    assert len(strict.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "scene, words",
    [
        ({"obstacles": [{"kind": "sphere"}]}, r"scene.obstacles\[0\]: .*needs 'radius'"),
        ({"obstacles": [{"kind": "box", "radius": 1.0, "size": [1, 1, 1]}]}, "has no 'radius'"),
        ({"obstacles": [{"kind": "cone", "radius": 1.0}]}, r"scene.obstacles\[0\].kind"),
        ({"obstacles": [{"kind": "sphere", "radius": -1.0}]}, r"scene.obstacles\[0\].radius"),
        (
            {"obstacles": [{"kind": "sphere", "radius": 1.0, "orientation": [[2, 0, 0]] * 3}]},
            r"scene.obstacles\[0\].orientation",
        ),
        ({"margin": -0.1}, "scene.margin"),
        (
            {
                "obstacles": [
                    {"kind": "sphere", "radius": 0.1, "name": "a"},
                    {"kind": "sphere", "radius": 0.1, "name": "a"},
                ]
            },
            "scene.obstacles: ",
        ),
    ],
)
def test_bad_scene_keys(tmp_path, scene, words):
    with pytest.raises(ConfigError, match=words):
        build_experiment(load_config(_rtr_config(tmp_path, scene)))


def test_no_scene_no_collisions(tmp_path):
    """Without a scene nothing is computed: no pairs, no distances, no clearance."""
    experiment = build_configured(_rtr_config(tmp_path, None, 5.0), [])
    assert experiment.collisions is None
    assert experiment.plan().distances is None
