"""A redundant arm (pfollow.control.redundancy): the 7-joint Panda on a helix (3-D) and with a
tool orientation (6-D). theta_dot_ref moves the path coordinates at xi_dot_d - Kp e_xi exactly
(finite differences of xi along it), its null-space part is invisible to the task, and
theta_ddot_ref is its derivative along the motion; a run's task error decays as the paper's
e_xi' = -Kp e_xi, as the arm's with joints locked does, on both engines; the joint-limit
objective keeps the joints further from their limits than the minimum-norm solution; an arm
with fewer joints than its task, and a null space asked of an arm without one, are refused."""

import re

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest
import yaml
from conftest import ROOT
from finite_difference import derivative

from pfollow import Helix, KinematicController, Robot
from pfollow.control.pose import PoseKinematicController
from pfollow.control.redundancy import (
    Clearance,
    JointLimits,
    Manipulability,
    NullSpace,
    Posture,
    row_margin,
)
from pfollow.exceptions import InvalidParameter, UnsupportedRobot
from pfollow.io.config import ConfigError, load_config, parse_config
from pfollow.io.experiment import build_experiment
from pfollow.model.collision import Obstacle, covering_spheres
from pfollow.path.curves.placement import Placed
from pfollow.path.timing import ConstantSpeed

FINGERS = {"panda_finger_joint1": 0.02, "panda_finger_joint2": 0.02}
Q0 = np.array([0.0, -0.3156, 0.0, -2.313, 0.0, 1.7595, 0.7854])
"""The Panda with the tool on the helix's start (as pfollow finds it)."""
PANDA = ROOT / "configs" / "examples" / "panda_payload.yaml"


@pytest.fixture(scope="module")
def panda() -> Robot:
    return Robot.from_example("panda", "panda_hand_tcp", locked_joints=FINGERS)


def _helix() -> Placed:
    return Placed(Helix(0.4, 0.2), origin=[0.0, 0.0, 0.35])


def _xi(stage, q, s_hint) -> np.ndarray:
    return stage.reference(0.0, q, np.zeros(len(q)), s_hint).xi


BALL = Obstacle("sphere", (0.0, 0.0, 0.9), radius=0.19, name="ball")
"""The ball of configs/examples/panda_clearance.yaml: link 4 within 2 cm of it at Q0."""


@pytest.mark.parametrize(
    "terms",
    [(), (JointLimits(2.0),), (Posture(0.5, Q0),), (Manipulability(3.0),),
     (JointLimits(1.0), Clearance(1.0, [BALL], 0.1))],
    ids=["minimum_norm", "joint_limits", "posture", "manipulability", "clearance"],
)  # fmt: skip
def test_theta_dot_ref_moves_xi_as_the_paper_asks(panda, rng, terms):
    """d xi / dt along theta_dot_ref (central differences of the projected xi) equals
    xi_dot_d - Kp e_xi; theta_ddot_ref equals the derivative of theta_dot_ref along the
    motion."""
    stage = KinematicController(panda, _helix(), ConstantSpeed(0.05), Kp=[0.5, 1.0, 2.0],
                                null_space=NullSpace(terms))  # fmt: skip
    for _ in range(3):
        q, v = Q0 + rng.normal(scale=0.05, size=7), rng.normal(scale=0.3, size=7)
        t = rng.uniform(0, 2)
        ref = stage.reference(t, q, v, 0.0)
        w = ref.xi_dot_d - np.diag([0.5, 1.0, 2.0]) @ (ref.xi - ref.xi_d)
        xi_rate = derivative(lambda h: _xi(stage, q + h * ref.theta_dot_ref, ref.s), 0.0)
        np.testing.assert_allclose(xi_rate, w, atol=1e-7)
        np.testing.assert_allclose(ref.task_jacobian @ ref.theta_dot_ref, w, atol=1e-12)
        fd = derivative(lambda h: stage.reference(t + h, q + h * v, v, ref.s).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-7 * (1 + np.abs(fd).max()))
        assert 0 < ref.margins["jacobian"] <= 1


def test_the_null_space_motion_is_invisible_to_the_task(panda, rng):
    """theta_dot_ref with an objective minus without one lies in the null space of J: the
    tool does not move (J (I - J^# J) z = 0 to round-off), and it is not zero."""
    kw = {"Kp": 1.0}
    free = KinematicController(panda, _helix(), ConstantSpeed(0.05), null_space=NullSpace(()), **kw)
    held = KinematicController(panda, _helix(), ConstantSpeed(0.05), **kw)  # joint limits
    for _ in range(3):
        q, v = Q0 + rng.normal(scale=0.1, size=7), np.zeros(7)
        a, b = held.reference(0.0, q, v, 0.0), free.reference(0.0, q, v, 0.0)
        J = panda.tool_kinematics(q, v).jacobian
        motion = a.theta_dot_ref - b.theta_dot_ref
        assert np.linalg.norm(motion) > 1e-3
        assert np.linalg.norm(J @ motion) < 1e-13 * (1 + np.linalg.norm(motion))


def test_the_pose_task_of_a_7_joint_arm(panda, rng):
    stage = PoseKinematicController(panda, _helix(), ConstantSpeed(0.05), Kp=1.0,
                                    orientation="constant", rotation=[np.pi, 0.0, 0.0])  # fmt: skip
    for _ in range(2):
        q, v = Q0 + rng.normal(scale=0.05, size=7), rng.normal(scale=0.3, size=7)
        ref = stage.reference(0.2, q, v, 0.0)
        e = ref.task_error
        w = np.r_[ref.xi_dot_d, np.zeros(3)] - e
        np.testing.assert_allclose(ref.task_jacobian @ ref.theta_dot_ref, w, atol=1e-11)
        fd = derivative(lambda h: stage.reference(0.2 + h, q + h * v, v, ref.s).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-7 * (1 + np.abs(fd).max()))


def test_the_row_margin():
    """sqrt(det(A A^T)) / prod |A_i|: 1 for orthogonal rows, 0 for dependent ones."""
    import casadi as ca

    assert float(row_margin(ca.DM([[2.0, 0, 0, 0], [0, 0, 3.0, 0]]))) == pytest.approx(1.0)
    assert float(row_margin(ca.DM([[1.0, 2, 0], [2.0, 4, 0]]))) == pytest.approx(0.0, abs=1e-12)
    assert float(row_margin(ca.DM([[1.0, 0], [1.0, 1.0]]))) == pytest.approx(1 / np.sqrt(2))


def _panda_run(tmp_path, locked: dict, engine: str, **kinematic):
    """The Panda on the helix with the exact model (non-adaptive), the tool started 20 mm off
    the path in the normal plane (offsets), for 2 s."""
    data = yaml.safe_load(PANDA.read_text())
    data["robot"]["locked_joints"] = {**FINGERS, **locked}
    Kd = 30.0 if locked else [30.0, 30, 30, 30, 10, 10, 1.5]  # joint 7 is light
    data["controller"]["dynamic"] = {"kind": "non_adaptive", "Kd": Kd}
    data["controller"]["kinematic"].update(kinematic)
    data.pop("plant")
    data["simulation"].update(duration=2.0, engine=engine)
    data["simulation"].pop("q0", None)
    on_path = build_experiment(parse_config(data, str(PANDA)), PANDA.parent)  # finds q0
    data["simulation"]["q0"] = on_path.config.simulation.q0
    data["controller"]["kinematic"]["offsets"] = [0.02, 0.0]  # e2(0) = -0.02
    return build_experiment(parse_config(data, str(PANDA)), PANDA.parent).run(progress=None)


def test_a_redundant_run_converges_as_the_paper_says(tmp_path):
    """e2(t) = -0.02 exp(-Kp t) (Kp = 1; the dynamic stage tracks its reference at once) on
    the 7-joint arm as on the arm with four joints locked, both engines equal to round-off."""
    whole = _panda_run(tmp_path, {}, "compiled")
    python = _panda_run(tmp_path, {}, "pinocchio")
    four = {"panda_joint3": 0.0, "panda_joint5": 0.0, "panda_joint6": 1.8, "panda_joint7": 0.785}
    locked = _panda_run(tmp_path, four, "compiled")
    assert whole.ok and python.ok and locked.ok
    assert whole.q.shape[1] == 7 and locked.q.shape[1] == 3
    np.testing.assert_allclose(python.q, whole.q, atol=1e-10)
    for result in (whole, locked):
        e2 = result.e_xi[:, 1]
        expected = -0.02 * np.exp(-result.t)
        late = result.t > 0.5  # after the dynamic stage's transient
        np.testing.assert_allclose(e2[late], expected[late], atol=5e-4)


def test_the_joint_limit_objective_keeps_the_joints_from_their_limits(tmp_path, panda):
    """The smallest normalised distance to a limit at the end of a 2-s run, with the default
    objective against the minimum-norm solution (null_space: [])."""
    lo, hi = panda.model.lowerPositionLimit, panda.model.upperPositionLimit

    def margin(result):
        return float(np.min(np.minimum(result.q[-1] - lo, hi - result.q[-1]) / (hi - lo)))

    kept = _panda_run(tmp_path, {}, "compiled")
    free = _panda_run(tmp_path, {}, "compiled", null_space=[])
    assert kept.ok and free.ok
    assert margin(kept) > margin(free) + 0.01, (margin(kept), margin(free))


def test_too_few_joints_and_a_null_space_without_one_are_refused(panda):
    three = Robot.from_example("panda", "panda_hand_tcp", locked_joints={
        **FINGERS, "panda_joint3": 0.0, "panda_joint5": 0.0, "panda_joint6": 1.8,
        "panda_joint7": 0.785})  # fmt: skip
    with pytest.raises(InvalidParameter, match="it has no null space"):
        KinematicController(three, _helix(), ConstantSpeed(0.05), null_space=NullSpace())
    with pytest.raises(InvalidParameter, match="has 3 joints but a path with a tool orientation "
                                              "is a 6-D task: it needs at least 6"):  # fmt: skip
        PoseKinematicController(three, _helix(), ConstantSpeed(0.05))
    with pytest.raises(UnsupportedRobot, match="2 degrees of freedom; the smallest task"):
        Robot.from_example("panda", "panda_hand_tcp", locked_joints={
            **FINGERS, "panda_joint2": 0.0, "panda_joint3": 0.0, "panda_joint5": 0.0,
            "panda_joint6": 1.8, "panda_joint7": 0.785})  # fmt: skip


@pytest.mark.parametrize(("term", "message"), [
    ({"kind": "clearance"}, "null_space[0]: a clearance term keeps away from scene.obstacles"),
    ({"kind": "posture", "distance": 0.1}, "null_space[0].distance: only a clearance term"),
    ({"kind": "clearance", "distance": -0.1}, "null_space[0].distance: Input should be greater"),
    ({"kind": "posture"}, "null_space[0].q: a posture term needs q"),
    ({"kind": "posture", "q": [0.0, 1.0]}, "null_space[0].q: expected 7 values"),
    ({"kind": "joint_limits", "q": [0.0]}, "null_space[0].q: only a posture term takes q"),
])  # fmt: skip
def test_bad_null_space_terms_are_one_line_naming_the_key(term, message):
    flow = yaml.safe_dump([term], default_flow_style=True).strip()
    overrides = ["robot.locked_joints={panda_finger_joint1: 0.02, panda_finger_joint2: 0.02}",
                 f"controller.kinematic.null_space={flow}"]  # fmt: skip
    with pytest.raises(ConfigError, match=re.escape(message)):
        build_experiment(load_config(PANDA, overrides), PANDA.parent)


def _descent(panda, term) -> ca.Function:
    q = ca.SX.sym("q", panda.nq)
    return ca.Function("z", [q], [term.descent(panda, q)])


def test_the_manipulability_term_ascends_yoshikawa_s_measure(panda, rng):
    """z = weight grad m, m = sqrt(det(J J^T)) of Pinocchio's position Jacobian: finite
    differences of m along each joint."""
    term = Manipulability(3.0)
    z = _descent(panda, term)

    def m(q):
        J = panda.jacobian_position_world_aligned(q)
        return np.sqrt(np.linalg.det(J @ J.T))

    for _ in range(3):
        q = Q0 + rng.normal(scale=0.2, size=7)
        grad = [derivative(lambda h, i=i: m(q + h * np.eye(7)[i]), 0.0) for i in range(7)]
        np.testing.assert_allclose(np.asarray(z(q)).ravel(), 3.0 * np.array(grad), atol=1e-7)


def test_the_clearance_term_descends_its_potential(panda, rng):
    """z = -grad phi, phi = weight d0/3 sum_k (1 - d_k/d0)_+^3 with d_k = |c_k - c| - R - r_k
    for the covering spheres (centres by Pinocchio's forward kinematics) and the ball: finite
    differences of phi; zero where every sphere is beyond d0."""
    spheres = covering_spheres(panda)
    term = Clearance(2.0, [BALL], 0.1, spheres)
    z = _descent(panda, term)
    model, data = panda.model, panda.model.createData()
    centre = np.asarray(BALL.position)

    def phi(q):
        pin.forwardKinematics(model, data, q)
        total = 0.0
        for sp in spheres:
            c = data.oMi[sp.joint].act(sp.centre)
            d = np.linalg.norm(c - centre) - BALL.radius - sp.radius
            total += 2.0 * 0.1 / 3 * max(1 - d / 0.1, 0.0) ** 3
        return total

    active = 0
    for _ in range(4):
        q = Q0 + rng.normal(scale=0.1, size=7)
        grad = np.array([derivative(lambda h, i=i: phi(q + h * np.eye(7)[i]), 0.0, 1e-6)
                         for i in range(7)])  # fmt: skip
        np.testing.assert_allclose(np.asarray(z(q)).ravel(), -grad, atol=1e-6)
        active += np.abs(grad).max() > 1e-3
    assert active >= 2  # the ball is within reach of the term at most samples
    far = Clearance(2.0, [Obstacle("sphere", (3.0, 3.0, 3.0), radius=0.1)], 0.1, spheres)
    np.testing.assert_array_equal(np.asarray(_descent(panda, far)(Q0)).ravel(), 0.0)


def test_the_covering_spheres_hold_every_shape(panda):
    """Every vertex of each moving body's collision hull lies in one of its spheres."""
    from pfollow.model.collision import CollisionModel

    spheres = covering_spheres(panda)
    scene = CollisionModel(panda, [BALL])
    geometry = scene.geometry
    shared = covering_spheres(panda, geometry)  # the scene's geometry: the same spheres
    assert [(s.joint, s.radius, s.body) for s in shared] == [
        (s.joint, s.radius, s.body) for s in spheres
    ]
    np.testing.assert_array_equal([s.centre for s in shared], [s.centre for s in spheres])
    checked = 0
    for obj in geometry.geometryObjects:
        if obj.parentJoint == 0 or not hasattr(obj.geometry, "points"):
            continue
        points = np.asarray(obj.geometry.points())
        in_joint = (obj.placement.rotation @ points.T).T + obj.placement.translation
        own = [sp for sp in spheres if sp.joint == obj.parentJoint]
        gaps = np.min([np.linalg.norm(in_joint - sp.centre, axis=1) - sp.radius for sp in own],
                      axis=0)  # fmt: skip
        assert gaps.max() <= 1e-12
        checked += 1
    assert checked == 8  # the hulls of links 1-7 and the hand


def test_the_clearance_example_keeps_the_elbow_off_the_ball(tmp_path):
    """configs/examples/panda_clearance.yaml over its first 16 s (past the closest approach):
    its plan (which walks the run's own null-space flow) keeps every body at least 45 mm from
    the ball; without the clearance term link 4 goes 15 mm into it."""
    path = ROOT / "configs" / "examples" / "panda_clearance.yaml"
    overrides = ["simulation.duration=16"]
    plan = build_experiment(load_config(path, overrides), path.parent).plan()
    without = build_experiment(
        load_config(path, [*overrides, "controller.kinematic.null_space=[{kind: joint_limits}]"]),
        path.parent,
    ).plan()
    clear = min(d for p, (d, _) in plan.smallest_distances().items() if p.obstacle)
    hit = [e for e in without.events if e.kind == "collision"]
    assert clear > 0.045 and plan.feasible
    assert hit and hit[0].pair.first == "panda_link4"
    assert min(d for p, (d, _) in without.smallest_distances().items() if p.obstacle) < -0.015


def test_the_6d_panda_plan_is_finite_on_the_path():
    """configs/examples/panda_pose_payload.yaml (7 joints, a 6-D task): its plan walks the
    run's flow from a start on the path, where the orientation error is zero to rounding;
    every margin, speed and torque is finite (log3's acos, whose derivative is infinite at
    the identity, made them NaN there) and no limit is reached."""
    path = ROOT / "configs" / "examples" / "panda_pose_payload.yaml"
    plan = build_experiment(load_config(path, ["simulation.duration=3"]), path.parent).plan()
    assert len(plan.path) > 100 and plan.feasible
    for values in (*plan.path.margins.values(), plan.velocity, plan.torque):
        assert np.all(np.isfinite(values))
