"""The README's extension examples, checked as every shipped implementation is: a curve given
only by r(s) (its frame and rates by automatic differentiation) and a timing law given only
by s_d(t), on both engines."""

import casadi as ca
import numpy as np
import pytest
from conftest import RTR_URDF
from finite_difference import derivative, frame_equation_errors

import pfollow as pf


class Stairs(pf.Curve):
    """A spiral staircase widening as it climbs: a circle's involute lifted at slope k."""

    s_min, projection_window = 0.6, 0.5

    def __init__(self, a=0.5, k=0.2):
        self.a, self.k = a, k

    def expression(self, s):
        sigma = s / np.sqrt(1 + self.k**2)  # arc length in the plane
        th = ca.sqrt(2 * sigma / self.a)  # the involute's sigma = a th^2 / 2
        x = self.a * (ca.cos(th) + th * ca.sin(th))
        y = self.a * (ca.sin(th) - th * ca.cos(th))
        return ca.vertcat(x, y, self.k * sigma)


class Easing(pf.TimingLaw):
    """s_d = s0 + v t (1 - exp(-t / tau)): a start that eases in."""

    def __init__(self, s0=0.6, v=0.05, tau=2.0):
        self.s0, self.v, self.tau = s0, v, tau

    def expression(self, t):
        return self.s0 + self.v * t * (1 - ca.exp(-t / self.tau))


def test_a_curve_given_by_r_s_has_its_frame_by_ad():
    curve = Stairs()
    for s in np.linspace(0.7, 1.5, 5):
        d = curve.derivatives(s, 1)[1]
        assert np.linalg.norm(d) == pytest.approx(1.0, abs=1e-14)  # by arc length
        frame_error, rate_error = frame_equation_errors(curve, s)
        assert frame_error <= 1e-8 and rate_error <= 1e-7
        ka = curve.frame(s).curvatures[0]
        # the involute's closed form: c = 1 / (a th (1 + k^2))
        th = np.sqrt(2 * s / np.sqrt(1 + curve.k**2) / curve.a)
        assert ka == pytest.approx(1 / (curve.a * th * (1 + curve.k**2)), rel=1e-12)


def test_a_timing_law_given_by_s_d_t_has_its_rates_by_ad():
    law = Easing()
    for t in (0.0, 0.5, 3.0):
        sample = law(t)
        assert sample.s_dot == pytest.approx(derivative(lambda x: law(x).s, t, 1e-4), abs=1e-9)
        assert sample.s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t, 1e-4), abs=1e-8)


def test_a_subclass_needs_its_expression():
    class Empty(pf.Curve):
        pass

    class Lawless(pf.DynamicController):
        pass

    with pytest.raises(TypeError, match="expression"):
        Empty()
    with pytest.raises(TypeError, match="symbolic_model_torque"):
        Lawless(pf.Robot.from_urdf(RTR_URDF, "tool"))


def test_both_engines_run_the_new_curve_and_timing_law():
    rtr = pf.Robot.from_urdf(RTR_URDF, "tool")
    curve = Stairs()
    q0 = np.array([0.45, -0.9, 1.5])
    runs = {}
    for engine in ("pinocchio", "compiled"):
        kinematic = pf.KinematicController(rtr, curve, Easing(), Kp=1.0)
        controller = pf.PathFollowingController(kinematic, pf.ComputedTorque(rtr, Kd=50.0))
        sim = pf.Simulator(pf.Plant(rtr), controller, 1e-3, "euler", "sampled", engine=engine)
        runs[engine] = sim.run(q0, 5.0, s0=0.8)
        assert runs[engine].ok, runs[engine].message
    assert runs["compiled"].engine.name == "compiled"
    np.testing.assert_allclose(runs["compiled"].q, runs["pinocchio"].q, atol=1e-8)
    e = runs["pinocchio"].xi - runs["pinocchio"].xi_d
    assert np.abs(e[-1]).max() < 0.05 * np.abs(e[0]).max()  # it follows the path


class PDGravity(pf.DynamicController):
    """The README's new dynamic law: u = D(q) - Kd e_dot (gravity compensation, damping)."""

    def symbolic_model_torque(self, arm, q, v, ref, a_hat, e_dot):
        zero = ca.DM.zeros(self.model.nv)
        return arm.rnea(q, zero, zero, ca.DM(arm.parameters)), ca.DM.zeros(0)


def test_both_engines_run_the_new_dynamic_law():
    rtr = pf.Robot.from_urdf(RTR_URDF, "tool")
    runs = {}
    for engine in ("pinocchio", "compiled"):
        kinematic = pf.KinematicController(rtr, pf.Helix(), pf.Polynomial([0, 0.1]), Kp=0.5)
        controller = pf.PathFollowingController(kinematic, PDGravity(rtr, Kd=100.0))
        sim = pf.Simulator(pf.Plant(rtr), controller, 1e-3, "rk4", "continuous", engine=engine)
        runs[engine] = sim.run([0.0, -0.9, 1.5], 3.0)
        assert runs[engine].ok, runs[engine].message
    assert runs["compiled"].engine.name == "compiled"
    np.testing.assert_allclose(runs["compiled"].q, runs["pinocchio"].q, atol=1e-8)
    np.testing.assert_allclose(
        runs["pinocchio"].u[0], rtr.gravity_torque(np.array([0.0, -0.9, 1.5]))
        + 100.0 * runs["pinocchio"].theta_dot_ref[0], atol=1e-9,
    )  # fmt: skip
