"""Partial parametrisations: tau_known + Y1 a reproduces the model (eq. 3)."""

import numpy as np
import pytest
import rtr_closed_form as cf
from conftest import random_rtr_state

from pfollow import PaperRTRParameters, ParameterNotFound, StandardParameters


def _full(rtr, q, v, vr, ar):
    return rtr.mass_matrix(q) @ ar + rtr.coriolis_matrix(q, v) @ vr + rtr.gravity_torque(q)


@pytest.mark.parametrize(
    "make",
    [
        lambda r: PaperRTRParameters(r, ["a5"]),
        lambda r: PaperRTRParameters(r, ["a4", "a5"]),
        lambda r: StandardParameters(r, "all"),
        lambda r: StandardParameters(r, "link3"),
        lambda r: StandardParameters(r, ["link3.mc_x"], scales=[9.81]),
        lambda r: StandardParameters(r, []),
    ],
)
def test_split_is_exact(rtr, rng, make):
    par = make(rtr)
    a = par.values(rtr)
    for _ in range(10):
        q, v = random_rtr_state(rng)
        vr, ar = rng.normal(size=3), rng.normal(size=3)
        tau0, Y1 = par.evaluate(q, v, vr, ar)
        assert Y1.shape == (3, par.size)
        np.testing.assert_allclose(tau0 + Y1 @ a, _full(rtr, q, v, vr, ar), atol=1e-10)
        np.testing.assert_allclose(Y1, par.regressor(q, v, vr, ar), atol=1e-12)


def test_paper_one_parameter_eq62_64(rtr, rng):
    par = PaperRTRParameters(rtr, ["a5"])
    assert par.values(rtr) == pytest.approx([0.5 * 9.81 * 20 * 1.0])
    q, v = random_rtr_state(rng)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    tau0, Y1 = par.evaluate(q, v, vr, ar)
    np.testing.assert_allclose(Y1[:, 0], [0, 0, np.cos(q[2])], atol=1e-15)  # eq. 64
    D0 = np.array([0.0, (cf.M2 + cf.M3) * cf.G, 0.0])
    expected = cf.mass_matrix(q) @ ar + cf.coriolis_matrix(q, v) @ vr + D0
    np.testing.assert_allclose(tau0, expected, atol=1e-9)


def test_paper_two_parameters_eq67_70(rtr, rng):
    par = PaperRTRParameters(rtr, ["a4", "a5"])
    assert par.values(rtr) == pytest.approx([40.0, 98.1])
    q, v = random_rtr_state(rng)
    vr, ar = rng.normal(size=3), rng.normal(size=3)
    tau0, Y1 = par.evaluate(q, v, vr, ar)
    np.testing.assert_allclose(Y1, [[0, 0], [ar[1] + 9.81, 0], [0, np.cos(q[2])]], atol=1e-15)
    M0 = cf.mass_matrix(q) - np.diag([0.0, cf.M2 + cf.M3, 0.0])  # D0 = 0 (eq. 68)
    np.testing.assert_allclose(tau0, M0 @ ar + cf.coriolis_matrix(q, v) @ vr, atol=1e-9)


def test_full_parametrisation_has_no_known_part(rtr, rng):
    par = StandardParameters(rtr, "all")
    q, v = random_rtr_state(rng)
    tau0, _ = par.evaluate(q, v, rng.normal(size=3), rng.normal(size=3))
    np.testing.assert_allclose(tau0, 0.0, atol=1e-12)
    assert par.size == 30


def test_scaled_standard_parameter_is_paper_a5_value(rtr):
    par = StandardParameters(rtr, ["link3.mc_x"], scales=[9.81])
    assert par.values(rtr) == pytest.approx([98.1])


def test_unknown_names_list_choices(rtr):
    with pytest.raises(ParameterNotFound, match="link3.mc_x"):
        StandardParameters(rtr, ["link9.m"])
    with pytest.raises(ParameterNotFound, match="'a4'"):
        PaperRTRParameters(rtr, ["a6"])


def test_friction_columns_are_the_measured_velocity(rtr, rng):
    """FrictionParameters: the regressor's friction columns are diag(v) and diag(tanh(v /
    eps)) of the measured v (not of v_ref), after the inner parametrisation's columns, which
    are unchanged; the known part is unchanged (the model has no friction)."""
    from pfollow.model.parametrization import FrictionParameters

    inner = StandardParameters(rtr, ["link3.m", "link3.mc_x"])
    par = FrictionParameters(inner, ("viscous", "coulomb"), smoothing=0.05)
    assert par.estimate_names[2:] == tuple(
        f"{j}.{kind}" for kind in ("viscous", "coulomb") for j in rtr.velocity_names
    )
    for _ in range(5):
        q, v = random_rtr_state(rng)
        v_ref, a_ref = rng.normal(size=(2, 3))
        known, Y1 = par.evaluate(q, v, v_ref, a_ref)
        known_inner, Y_inner = inner.evaluate(q, v, v_ref, a_ref)
        np.testing.assert_allclose(known, known_inner, atol=1e-12)
        np.testing.assert_allclose(Y1[:, :2], Y_inner, atol=1e-12)
        np.testing.assert_allclose(Y1[:, 2:5], np.diag(v), atol=1e-12)
        np.testing.assert_allclose(Y1[:, 5:], np.diag(np.tanh(v / 0.05)), atol=1e-12)
    sign = FrictionParameters(inner, ("coulomb",))
    v = np.array([0.3, -0.2, 0.0])
    np.testing.assert_allclose(sign.regressor(np.zeros(3), v, 2 * v, v)[:, 2:], np.diag(np.sign(v)))


def test_friction_is_refused_when_not_a_kind(rtr):
    from pfollow.exceptions import InvalidParameter
    from pfollow.model.parametrization import FrictionParameters

    inner = StandardParameters(rtr, ["link3.m"])
    with pytest.raises(InvalidParameter, match="friction: 'dry' is not one of"):
        FrictionParameters(inner, ("dry",))
    with pytest.raises(InvalidParameter, match="smoothing: -1.0 must be"):
        FrictionParameters(inner, ("coulomb",), smoothing=-1.0)


def test_with_friction_v3_does_not_increase(rtr):
    """The adaptive law with backstepping on a plant with viscous and smoothed Coulomb
    friction, the friction estimated (the plant's smoothing): V3 (eq. 44) with a_tilde over
    the inertial and the friction estimates does not increase. A friction column of the
    wrong sign, or of v_ref instead of v, breaks it."""
    from pfollow import CoulombFriction, DisturbanceSum, Helix, Plant, Polynomial, ViscousFriction
    from pfollow.control import AdaptiveController, KinematicController, PathFollowingController
    from pfollow.model.parametrization import FrictionParameters
    from pfollow.simulation.lyapunov import lyapunov_v3
    from pfollow.simulation.simulator import Simulator

    friction = DisturbanceSum([ViscousFriction([2.0, 20.0, 1.0], 3),
                               CoulombFriction([1.0, 10.0, 0.5], 3, smoothing=0.05)])  # fmt: skip
    plant = Plant(rtr, friction)
    par = FrictionParameters(StandardParameters(rtr, ["link3.m"]), ("viscous", "coulomb"), 0.05)
    Gamma = np.diag([2.0, *[5.0] * 6])
    law = AdaptiveController(par, Kd=20.0, Gamma=Gamma, initial_estimates=np.zeros(7),
                             backstepping=True)  # fmt: skip
    kin = KinematicController(rtr, Helix(), Polynomial([0.0, 0.1]), Kp=0.5)
    sim = Simulator(plant, PathFollowingController(kin, law), 1e-3)
    result = sim.run(np.array([0.0, -0.9, 1.5]), 3.0)
    V = lyapunov_v3(result, rtr, par.true_values(plant), Gamma)
    assert V[0] > 1.0  # the estimates start far from the truth
    assert np.diff(V).max() < 1e-6 * V[0]
    assert V[-1] < 0.9 * V[0]


def test_the_standard_estimate_of_many_samples_is_the_symbolic_one(ur5, rng):
    """standard_estimate over rows (a matrix product where the parameters are affine in the
    estimates, as for the standard parametrisation) equals symbolic_parameters evaluated row
    by row; the log-Cholesky form (not affine) goes through the same function."""
    import casadi as ca

    from pfollow.model.parametrization import LogCholeskyParameters

    for p in (StandardParameters(ur5, ["forearm_link", "wrist_1_link"]),
              LogCholeskyParameters(ur5, ["forearm_link"])):  # fmt: skip
        a = p.values(ur5) + rng.normal(scale=0.1, size=(5, p.size))
        sym = ca.SX.sym("a", p.size)
        one = ca.Function("one", [sym], [p.symbolic_parameters(sym)])
        expected = np.array([np.asarray(one(row)).ravel() for row in a])
        np.testing.assert_allclose(p.standard_estimate(a), expected, rtol=0, atol=1e-12)
        np.testing.assert_allclose(p.standard_estimate(a[0]), expected[0], rtol=0, atol=1e-12)
    assert StandardParameters(ur5, ["forearm_link"])._affine_parameters is not None
    assert LogCholeskyParameters(ur5, ["forearm_link"])._affine_parameters is None
