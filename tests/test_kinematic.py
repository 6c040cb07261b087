"""The kinematic controller (eq. 27) and its time derivative theta_ddot_ref."""

import numpy as np
import pytest
from finite_difference import derivative

from pfollow import Helix, InvalidParameter, KinematicController, Polynomial, SingularConfiguration

Q0 = np.array([0.0, -0.9, 1.5])


def _controller(rtr, kinematics="orthogonal", Kp=(0.5, 1.0, 2.0), offsets=(0.0, 0.0)):
    return KinematicController(
        rtr, Helix(), Polynomial([0.05, 0.1, -0.003]), Kp=Kp, offsets=offsets, kinematics=kinematics
    )


def _states(rng, n=10):
    for _ in range(n):
        yield Q0 + rng.uniform(-0.05, 0.05, 3), rng.normal(scale=0.3, size=3), rng.uniform(0, 5)


def test_closed_loop_kinematics_eq28(rtr, rng):
    """With v = theta_dot_ref: xi_dot = xi_dot_d - Kp e_xi exactly (eq. 28)."""
    ctl = _controller(rtr, offsets=(0.01, -0.02))
    for q, _, t in _states(rng):
        ref = ctl.reference(t, q, np.zeros(3), 0.1)
        v = ref.theta_dot_ref
        xi_dot = derivative(lambda h: ctl.reference(t, q + h * v, v, ref.xi[0]).xi, 0.0)
        np.testing.assert_allclose(xi_dot, ref.xi_dot_d - ctl.Kp @ ref.e_xi, atol=1e-9)
        np.testing.assert_allclose(ref.task_jacobian @ v, xi_dot, atol=1e-9)


def test_theta_ddot_ref_is_the_derivative_along_the_flow(rtr, rng):
    ctl = _controller(rtr)
    for q, v, t in _states(rng):
        ref = ctl.reference(t, q, v, 0.1)
        fd = derivative(lambda h: ctl.reference(t + h, q + h * v, v, ref.xi[0]).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-8)


def test_both_forms_give_the_same_reference(rtr, rng):
    ortho, paper = _controller(rtr), _controller(rtr, "paper")
    for q, v, t in _states(rng):
        a, b = ortho.reference(t, q, v, 0.1), paper.reference(t, q, v, 0.1)
        np.testing.assert_allclose(a.theta_dot_ref, b.theta_dot_ref, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(a.theta_ddot_ref, b.theta_ddot_ref, rtol=1e-9, atol=1e-12)


def test_theta_ddot_ref_along_a_simulated_trajectory(rtr):
    """Finite differences of theta_dot_ref over a simulated closed-loop run."""
    from pfollow import ComputedTorque, PathFollowingController, Plant, Simulator

    kin = _controller(rtr)
    sim = Simulator(Plant(rtr), PathFollowingController(kin, ComputedTorque(rtr, Kd=20.0)), 1e-3)
    res = sim.run(Q0, 1.0, v0=[0.2, -0.1, 0.3])
    assert res.ok
    refs = [
        kin.reference(t, q, v, s) for t, q, v, s in zip(res.t, res.q, res.v, res.s, strict=True)
    ]
    tdr = np.array([r.theta_dot_ref for r in refs])
    tddr = np.array([r.theta_ddot_ref for r in refs])
    fd = (tdr[2:] - tdr[:-2]) / (2e-3)
    np.testing.assert_allclose(fd, tddr[1:-1], atol=2e-5 * np.abs(tddr).max() + 1e-6)


def test_singular_arm_is_a_typed_error(rtr):
    ctl = _controller(rtr)
    with pytest.raises(SingularConfiguration, match="Jacobian") as err:
        ctl.reference(1.25, np.array([0.0, 0.0, 0.0]), np.zeros(3), 0.0)  # link 3 horizontal
    assert err.value.time == 1.25


def test_paper_form_is_singular_on_the_path(rtr):
    ctl = _controller(rtr, "paper")
    ortho = _controller(rtr)
    # a configuration whose tool lies on the path: project and put it there via IK steps
    q = Q0.copy()
    for _ in range(30):
        ref = ortho.reference(0.0, q, np.zeros(3), 0.0)
        pt = ref.point
        err = rtr.tool_position(q) - pt.position
        q = q - np.linalg.solve(rtr.jacobian_position_world_aligned(q), err)
    with pytest.raises(SingularConfiguration, match="paper"):
        ctl.reference(0.0, q, np.zeros(3), 0.0)
    assert np.all(np.isfinite(ortho.reference(0.0, q, np.zeros(3), 0.0).theta_dot_ref))


def test_bad_gain_and_form(rtr):
    with pytest.raises(InvalidParameter, match="^Kp: "):
        _controller(rtr, Kp=-1.0)
    with pytest.raises(InvalidParameter, match="orthogonal"):
        _controller(rtr, kinematics="frenet")


@pytest.mark.parametrize("kind", ["spline", "line", "placed_helix"])
def test_theta_ddot_ref_with_parallel_transport(rtr, rng, kind):
    """The analytic derivative holds for the Bishop frame on general curves (k_a, k_b != 0)."""
    from pfollow.path.curves import Line, ParallelTransport, Placed, Spline
    from pfollow.path.timing import ConstantSpeed

    phi = np.linspace(0, 1.2, 8)
    curves = {
        "spline": Spline(np.c_[1.2 * np.cos(phi), 1.2 * np.sin(phi), 0.1 + 0.1 * np.sin(3 * phi)]),
        "line": Line([1.3, -0.3, 0.0], [1.1, 0.6, 0.4]),
        "placed_helix": Placed(Helix(1.1, 1.0), origin=[0.0, 0.0, -0.2], rotation=[0.05, 0.0, 0.3]),
    }
    curve = ParallelTransport(curves[kind])
    ctl = KinematicController(rtr, curve, ConstantSpeed(0.1, 0.2), Kp=[0.5, 1.0, 2.0])
    s0 = 0.3
    target = curve.position(s0) + curve.frame(s0).rotation[:, 1:] @ [0.02, -0.03]
    q = np.array([0.2, -0.8, 1.2])
    for _ in range(40):
        q = q - np.linalg.solve(
            rtr.jacobian_position_world_aligned(q), rtr.tool_position(q) - target
        )
    for _ in range(5):
        v, t = rng.normal(scale=0.3, size=3), rng.uniform(0, 3)
        ref = ctl.reference(t, q, v, s0)
        assert ref.xi[0] == pytest.approx(s0, abs=1e-9)
        fd = derivative(lambda h: ctl.reference(t + h, q + h * v, v, s0).theta_dot_ref, 0.0)
        np.testing.assert_allclose(ref.theta_ddot_ref, fd, atol=1e-7)
