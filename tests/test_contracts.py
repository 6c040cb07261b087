"""One contract test per extension point, run over every kind the registry holds
(:mod:`pfollow.schema`): a kind registered without an example here fails the first test, so
no shipped implementation skips its contract.

- paths: unit speed, the frame equations dQ/ds = Q Omega and the curvature rates by finite
  differences, the symbolic frame equal to the numeric one, and theta_ddot_ref = d
  theta_dot_ref / dt along the motion on that path;
- timing laws: s_dot and s_ddot by finite differences, the symbolic form equal;
- kinematic stages (position, pose): theta_ddot_ref by finite differences along the motion;
- dynamic laws: with the model's own parameters, u + Kd e_dot = M a_r + C v_r + g (Y pi, by
  Pinocchio's rnea and C), less the law's own terms; the law on the compiled engine's arm
  (SymbolicArm) equal to the law on Pinocchio's numbers at random states;
- parametrisations: tau_0 + Y1 a = M a_r + C v_r + g at the true parameters a.
"""

import casadi as ca
import numpy as np
import pytest
from conftest import ROOT, random_rtr_state
from finite_difference import derivative, frame_equation_errors

import pfollow.io.config  # noqa: F401 - the registry as the config assembles it, every family
from pfollow import Helix, KinematicController, ParallelTransport, Polynomial
from pfollow.engines.arm import SymbolicArm
from pfollow.exceptions import NoSymbolicForm
from pfollow.model.parametrization import PARAMETRIZATIONS
from pfollow.schema import BuildContext, kinds

EXAMPLES = {
    "path": {
        "helix": {"radius": 0.7, "pitch": 0.5},
        "circle": {"radius": 0.6},
        "line": {"start": [0.1, -0.2, 0.3], "end": [1.0, 0.5, 1.2]},
        "spline": {"points": [[1, 0, 0], [0.8, 0.6, 0.1], [0.3, 0.9, 0.25], [-0.2, 0.9, 0.4],
                              [-0.6, 0.6, 0.5], [-0.8, 0.1, 0.55]]},
    },
    "timing": {
        "polynomial": {"coefficients": [0.1, 0.2, -0.01]},
        "constant_speed": {"speed": 0.3, "s0": 0.2},
        "trapezoidal": {"distance": 1.0, "v_max": 0.4, "a_max": 0.5},
        "quintic": {"s1": 1.5, "duration": 4.0},
        "time_optimal": {"distance": 3.0, "torque_limits": [100.0, 800.0, 200.0]},
        "governed": {"speed": 0.5, "distance": 3.0, "torque_limits": [100.0, 800.0, 200.0]},
    },
    "controller.dynamic": {
        "non_adaptive": {"Kd": [10.0, 20.0, 30.0], "backstepping": True},
        "adaptive": {"unknown": ["link3"], "Gamma": 2.0, "initial_estimates": "nominal"},
        "composite": {"unknown": ["link3.mc_x", "link3.m"], "Gamma": 2.0,
                      "initial_estimates": "nominal", "prediction_gain": 10.0},
        "robust": {"unknown": ["link2.m"], "Gamma": 1.0, "Ks": 3.0, "boundary_layer": 0.05},
    },
}  # fmt: skip


def _build(family: str, name: str, model=None):
    kind = kinds(family)[name]
    section = kind.schema.model_validate({"kind": name, **EXAMPLES[family][name]})
    return kind.build(section, BuildContext(ROOT, model))


@pytest.mark.parametrize("family", sorted(EXAMPLES))
def test_every_registered_kind_has_a_contract_example(family):
    assert set(kinds(family)) == set(EXAMPLES[family])


@pytest.mark.parametrize("name", sorted(EXAMPLES["path"]))
def test_path_contract(name):
    curve = _build("path", name)
    if name == "line":  # no curvature: the parallel-transport frame
        curve = ParallelTransport(curve)
    lo = curve.s_min if np.isfinite(curve.s_min) else -2.0
    hi = curve.s_max if np.isfinite(curve.s_max) else 2.0
    samples = np.linspace(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), 5)
    for s in samples:
        assert np.linalg.norm(curve.derivatives(s, 1)[1]) == pytest.approx(1.0, abs=1e-9)
        frame_error, rate_error = frame_equation_errors(curve, s)
        assert frame_error < 1e-7 and rate_error < 1e-6, (s, frame_error, rate_error)
    try:
        sym = ca.SX.sym("s")
        pt = curve.symbolic_frame(sym)
    except NoSymbolicForm:
        return  # runs on the Pinocchio engine only (docs/extending.md)
    f = ca.Function("frame", [sym], [pt.position, pt.rotation, ca.vertcat(*pt.curvatures)])
    for s in samples:
        r, Q, k = (np.asarray(x, float) for x in f(s))
        ref = curve.frame(float(s))
        np.testing.assert_allclose(r.ravel(), ref.position, atol=1e-12)
        np.testing.assert_allclose(Q, ref.rotation, atol=1e-12)
        np.testing.assert_allclose(k.ravel(), ref.curvatures, atol=1e-12)


RTR_ON_HELIX = np.array([0.0, -0.9949874377, 1.4706289057])
"""An RTR configuration with the tool on the paper's helix at s = 0."""


@pytest.mark.parametrize("name", sorted(EXAMPLES["timing"]))
def test_timing_contract(name, rtr):
    """Every law is prepared for the stage it times (a no-op for laws of time alone; the
    time-optimal and governed laws solve their profile), then s_dot and s_ddot agree with
    finite differences and the symbolic form of s_d as planned with the numbers (for a law
    of time alone, its symbolic form; the governed law's own contract, with its state, is in
    tests/test_governor.py)."""
    law = _build("timing", name)
    law.prepare(KinematicController(rtr, Helix(), law, Kp=1.0), RTR_ON_HELIX, 0.0, 1e-3)
    t_sym = ca.SX.sym("t")
    f = ca.Function("law", [t_sym], list(law.planned(t_sym)))
    if not law.state_names:
        np.testing.assert_allclose(
            [float(x) for x in f(0.7)],
            [float(x) for x in ca.Function("sym", [t_sym], list(law.symbolic(t_sym)))(0.7)],
            atol=0,
        )
    times = (0.3, 1.1, 2.7)
    knots = getattr(getattr(law, "profile", None), "timing", None)
    if knots is not None:  # a table: the midpoints of the pieces that hold these times
        k = np.searchsorted(knots.t, times) - 1
        inside = k < len(knots.t) - 1
        times = np.where(
            inside, 0.5 * (knots.t[k] + knots.t[np.minimum(k + 1, len(knots.t) - 1)]), times
        )
    for t in times:  # inside the pieces of the piecewise laws
        sample = law(t)
        assert sample.s_dot == pytest.approx(derivative(lambda x: law(x).s, t, 1e-4), abs=1e-8)
        assert sample.s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t, 1e-4), abs=1e-7)
        np.testing.assert_allclose([float(x) for x in f(t)], sample, atol=1e-12)


@pytest.mark.parametrize("name", sorted(EXAMPLES["controller.dynamic"]))
def test_dynamic_law_on_both_arms(name, rtr, rng):
    """A law traced on SymbolicArm (the compiled engine's) and evaluated on Pinocchio's
    numbers (the pinocchio engine's) gives the same torque and estimate rate."""
    law = _build("controller.dynamic", name, rtr)
    kinematic = KinematicController(rtr, Helix(), Polynomial([0, 0.1]), Kp=0.5)
    arm = SymbolicArm(rtr)
    k = law.n_states  # the estimates, then the law's internal states
    t, s = ca.SX.sym("t"), ca.SX.sym("s")
    q, v, a = ca.SX.sym("q", 3), ca.SX.sym("v", 3), ca.SX.sym("a", k)
    ref = kinematic.symbolic(arm, t, q, v, s)
    u, rate = law.symbolic(arm, q, v, ref, a)
    f = ca.Function("law", [t, q, v, a, s], [u, rate])
    for _ in range(4):
        qn, vn = random_rtr_state(rng)
        x0 = np.concatenate([law.initial_estimates(), law.initial_internal_state(qn, vn)])
        a_hat = x0 + rng.normal(scale=0.1, size=k)
        numeric = kinematic.reference(0.5, qn, vn, 0.0)
        u_num, rate_num = law.torque(qn, vn, numeric, a_hat)
        u_sym, rate_sym = (np.asarray(x, float).ravel() for x in f(0.5, qn, vn, a_hat, numeric.s))
        np.testing.assert_allclose(u_sym, u_num, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(rate_sym, rate_num, rtol=1e-9, atol=1e-9)


def _near_the_path(rtr, curve, s0, offset=(0.02, -0.03)):
    """A configuration whose tool is ``offset`` [m] off the path at s0, by Newton's method."""
    pt = curve.frame(s0)
    target = pt.position + pt.rotation[:, 1:] @ np.asarray(offset)
    q = np.array([np.arctan2(target[1], target[0]), target[2] - 0.5, 0.8])
    for _ in range(50):
        q = q - np.linalg.solve(
            rtr.jacobian_position_world_aligned(q), rtr.tool_position(q) - target
        )
    assert np.linalg.norm(rtr.tool_position(q) - target) < 1e-10
    return q


@pytest.mark.parametrize("name", sorted(EXAMPLES["path"]))
def test_theta_ddot_ref_on_every_path(name, rtr, rng):
    """theta_ddot_ref (automatic differentiation through the path's frame and its rates) is
    the derivative of theta_dot_ref along the motion (t + h, q + h v), by finite differences."""
    curve = _build("path", name)
    if name == "line":
        curve = ParallelTransport(curve)
    lo = curve.s_min if np.isfinite(curve.s_min) else 0.0
    hi = curve.s_max if np.isfinite(curve.s_max) else 2.0
    s0 = lo + 0.4 * (hi - lo)
    ctl = KinematicController(rtr, curve, Polynomial([s0, 0.1, 0.02]), Kp=[0.5, 1.0, 2.0])
    q = _near_the_path(rtr, curve, s0)
    for _ in range(3):
        v, t = rng.normal(scale=0.3, size=3), rng.uniform(0, 2)
        ref = ctl.reference(t, q, v, s0)
        fd = derivative(lambda h: ctl.reference(t + h, q + h * v, v, s0).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-7 * (1 + np.abs(fd).max()))


def test_theta_ddot_ref_of_the_pose_task(ur5, rng):
    from pfollow.control.pose import PoseKinematicController
    from pfollow.path.timing import ConstantSpeed

    ctl = PoseKinematicController(
        ur5, Helix(0.45, 0.2), ConstantSpeed(0.05), Kp=1.0, rotation=[2.35, -0.05, 2.9]
    )
    q0 = np.array([-0.2294, -1.0603, 1.9097, -1.5708, -1.5708, 0.0])
    for _ in range(3):
        q, v = q0 + rng.normal(scale=0.05, size=6), rng.normal(scale=0.3, size=6)
        ref = ctl.reference(0.3, q, v, 0.07)
        fd = derivative(
            lambda h: ctl.reference(0.3 + h, ur5.integrate(q, h * v), v, 0.07).theta_dot_ref, 0.0
        )
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-7 * (1 + np.abs(fd).max()))


@pytest.mark.parametrize("name", sorted(EXAMPLES["controller.dynamic"]))
def test_dynamic_law_realises_the_model_torque(name, rtr, rng):
    """With the estimates at the model's values, u = Y pi - Kd e_dot [- (P J)^T e_xi] [- Ks
    sat(e_dot)], with Y pi = M a_r + C v_r + g from Pinocchio's rnea and C."""
    law = _build("controller.dynamic", name, rtr)
    kinematic = KinematicController(rtr, Helix(), Polynomial([0, 0.1]), Kp=0.5)
    a_model = law.parametrization.model_values if law.n_estimates else np.zeros(0)
    for _ in range(4):
        q, v = random_rtr_state(rng)
        ref = kinematic.reference(0.5, q, v, 0.0)
        x = np.concatenate([a_model, law.initial_internal_state(q, v)])  # (a_hat, z)
        u, _ = law.torque(q, v, ref, x)
        e_dot = v - ref.theta_dot_ref
        expected = rtr.reference_torque(q, v, ref.theta_dot_ref, ref.theta_ddot_ref)
        expected -= law.Kd @ e_dot
        if law.backstepping:
            expected -= ref.task_jacobian.T @ ref.task_error
        if hasattr(law, "switching"):
            expected -= law.Ks * law.switching(e_dot)
        np.testing.assert_allclose(u, expected, rtol=1e-10, atol=1e-9)


@pytest.mark.parametrize("kind", sorted(PARAMETRIZATIONS))
def test_parametrisation_split_is_y_pi(kind, rtr, ur5, rng):
    """At the true values every parametrisation's torque is Y pi = M a_r + C v_r + g; an
    affine one is tau_0 + Y1 a. (The RTR's bodies are rods, whose pseudo-inertia is singular:
    log-Cholesky parameters need a body with volume, the UR5's wrist.)"""
    from pfollow.model.parametrization import make_parametrization

    robot = ur5 if kind == "log_cholesky" else rtr
    unknown = {
        "standard": ["link2", "link3.mc_x"], "paper_rtr": ["a4", "a5"],
        "base": ["link2", "link3"], "log_cholesky": ["wrist_2_link", "wrist_3_link"],
    }[kind]  # fmt: skip
    par = make_parametrization(kind, robot, unknown)
    a_true = par.values(robot)
    for _ in range(4):
        q = random_rtr_state(rng)[0] if robot is rtr else rng.uniform(-np.pi, np.pi, 6)
        v, vr, ar = (rng.normal(size=robot.nv) for _ in range(3))
        tau = par.torque(q, v, vr, ar, a_true)[0]  # at the true values: Y pi
        np.testing.assert_allclose(tau, robot.reference_torque(q, v, vr, ar), atol=1e-10)
        if kind != "log_cholesky":  # affine in the estimates: tau_0 + Y1 a
            tau0, Y1_0 = par.evaluate(q, v, vr, ar)
            np.testing.assert_allclose(tau0 + Y1_0 @ a_true, tau, atol=1e-10)


def test_both_arms_are_the_arm_a_stage_is_written_on(rtr):
    """The Arm protocol (pfollow/interface.py) is what a stage may ask: both engines' arms
    have every member, with the protocol's parameters; only the compiled engine's symbolic
    arm is a PlantArm (the pinocchio engine steps the plant with Pinocchio); and every arm
    operation that the stages' code calls on the arm it is given (control/, the
    parametrisations, the plant) is in the protocol, read from their source. The null-space
    terms whose gradients need the kinematics as expressions of q (clearance, manipulability)
    write them on a SymbolicArm of their own, named ``kinematics``, in one place."""
    import inspect
    import re

    from pfollow.engines.measured import MeasuredArm
    from pfollow.interface import Arm, PlantArm

    q, v = ca.SX.sym("q", 3), ca.SX.sym("v", 3)
    symbolic, measured = SymbolicArm(rtr), MeasuredArm(rtr, q, v)
    assert isinstance(symbolic, Arm) and isinstance(measured, Arm)
    assert isinstance(symbolic, PlantArm) and not isinstance(measured, PlantArm)
    members = {n for n, m in vars(Arm).items() if callable(m) and not n.startswith("_")}
    plant = {n for n, m in vars(PlantArm).items() if callable(m) and not n.startswith("_")}
    for arm, names in ((symbolic, members | plant), (measured, members)):
        for name in names:
            wanted = list(inspect.signature(getattr(PlantArm, name)).parameters)[1:]
            assert list(inspect.signature(getattr(arm, name)).parameters) == wanted, name
    called = set()
    package = ROOT / "pfollow"
    sources = [*(package / "control").glob("*.py"), *(package / "model/parametrization").glob(
        "*.py"), package / "model/plant.py"]  # fmt: skip
    for path in sources:
        called |= set(re.findall(r"\barm\.([a-z_]+)\b", path.read_text()))
    data = {"robot", "nq", "nv", "parameters"}
    assert called, "the scan found no arm calls"
    assert called <= members | plant | data, called - (members | plant | data)
    own = {path.name for path in sources if "SymbolicArm(" in path.read_text()}
    assert own == {"redundancy.py"}, own
