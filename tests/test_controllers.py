"""Dynamic controllers (eqs. 32, 36-37, 49) and their closed-loop behaviour on the RTR."""

import numpy as np
import pytest
from conftest import random_rtr_state
from test_extending import PDGravity

from pfollow import (
    AdaptiveController,
    ComputedTorque,
    CoulombFriction,
    Helix,
    InvalidParameter,
    KinematicController,
    PaperRTRParameters,
    PathFollowingController,
    Plant,
    Polynomial,
    RobustController,
    Simulator,
    StandardParameters,
    lyapunov_v2,
    lyapunov_v3,
    lyapunov_weighted,
)

Q0 = np.array([0.0, -0.9, 1.5])


def _kin(rtr, Kp=1.0):
    return KinematicController(rtr, Helix(), Polynomial([0.0, 0.1]), Kp=Kp)


def test_computed_torque_eq32(rtr, rng):
    kin, dyn = _kin(rtr), ComputedTorque(rtr, Kd=[10.0, 20.0, 30.0])
    for _ in range(5):
        q, v = random_rtr_state(rng)
        q = Q0 + 0.05 * (q - q.mean())
        ref = kin.reference(1.0, q, v, 0.0)
        u, rate = dyn.torque(q, v, ref, np.zeros(0))
        tr, ar = ref.theta_dot_ref, ref.theta_ddot_ref
        expected = (
            rtr.mass_matrix(q) @ ar
            + rtr.coriolis_matrix(q, v) @ tr
            + rtr.gravity_torque(q)
            - np.diag([10.0, 20.0, 30.0]) @ (v - tr)
        )
        np.testing.assert_allclose(u, expected, atol=1e-9)
        assert rate.shape == (0,)


def test_backstepping_term(rtr, rng):
    kin = _kin(rtr)
    q, v = Q0 + 0.01, rng.normal(size=3)
    ref = kin.reference(0.5, q, v, 0.0)
    u0, _ = ComputedTorque(rtr, 5.0).torque(q, v, ref, np.zeros(0))
    u1, _ = ComputedTorque(rtr, 5.0, backstepping=True).torque(q, v, ref, np.zeros(0))
    np.testing.assert_allclose(u1 - u0, -ref.task_jacobian.T @ ref.e_xi, atol=1e-12)


def test_a_new_dynamic_law_from_the_readme(rtr, rng):
    kin, pd = _kin(rtr), PDGravity(rtr, Kd=[10.0, 20.0, 30.0])
    q, v = Q0 + 0.02, rng.normal(size=3)
    ref = kin.reference(0.5, q, v, 0.0)
    u, rate = pd.torque(q, v, ref, np.zeros(0))
    expected = rtr.gravity_torque(q) - np.diag([10.0, 20.0, 30.0]) @ (v - ref.theta_dot_ref)
    np.testing.assert_allclose(u, expected, atol=1e-10)
    assert rate.shape == (0,)
    # the same through the simulator's list path (from rest: e_dot = -theta_dot_ref)
    result = Simulator(Plant(rtr), PathFollowingController(kin, pd), dt=1e-3).run(Q0, 1.0)
    assert result.ok, result.message
    np.testing.assert_allclose(
        result.u[0], rtr.gravity_torque(Q0) + np.diag([10.0, 20.0, 30.0]) @ result.theta_dot_ref[0]
    )


def test_gains_are_read_only_and_a_new_gain_takes_effect(rtr, rng):
    """The hot loop reads list copies of the gains: an in-place change, which would leave them
    stale, raises; assigning a new gain refreshes them."""
    kin = _kin(rtr)
    dyn = AdaptiveController(PaperRTRParameters(rtr, ["a5"]), Kd=10.0, Gamma=5.0)
    with pytest.raises(ValueError, match="read-only"):
        dyn.Kd[0, 0] = 5.0
    with pytest.raises(ValueError, match="read-only"):
        kin.Kp *= 2
    q, v = Q0 + 0.01, rng.normal(size=3)
    ref = kin.reference(0.5, q, v, 0.0)
    u1, rate1 = dyn.torque(q, v, ref, [40.0])
    dyn.Kd, dyn.Gamma = 30.0 * np.eye(3), 2 * dyn.Gamma
    u2, rate2 = dyn.torque(q, v, ref, [40.0])
    np.testing.assert_allclose(u2 - u1, -20.0 * (v - ref.theta_dot_ref), atol=1e-12)
    np.testing.assert_allclose(rate2, 2 * rate1, rtol=1e-14)
    kin.Kp = 2 * kin.Kp
    faster = kin.reference(0.5, q, v, 0.0)
    assert np.abs(faster.theta_dot_ref - ref.theta_dot_ref).max() > 1e-3


@pytest.mark.parametrize("phi", [0.0, 0.1])
def test_switching_is_sign_or_saturation(rtr, rng, phi):
    """sign(e_dot) (eq. 49) or sat(e_dot / phi); a NaN stays NaN, as in numpy."""
    robust = RobustController(
        PaperRTRParameters(rtr, ["a5"]), Gamma=1.0, Ks=2.0, boundary_layer=phi
    )
    e = np.r_[rng.normal(scale=0.2, size=20), 0.0, np.nan]
    expected = np.clip(e / phi, -1.0, 1.0) if phi else np.sign(e)
    np.testing.assert_array_equal(robust.switching(e), expected)
    # and in the torque: u = (the adaptive law's u) - Ks switching(e_dot)
    kin = _kin(rtr)
    q, v = Q0 + 0.01, rng.normal(size=3)
    ref = kin.reference(0.5, q, v, 0.0)
    adaptive = AdaptiveController(PaperRTRParameters(rtr, ["a5"]), Gamma=1.0)
    u_adaptive, rate_adaptive = adaptive.torque(q, v, ref, [40.0])
    u, rate = robust.torque(q, v, ref, [40.0])
    switch = robust.switching(v - ref.theta_dot_ref)
    np.testing.assert_allclose(u, u_adaptive - 2.0 * switch, atol=1e-12)
    np.testing.assert_allclose(rate, rate_adaptive, rtol=1e-15)


@pytest.mark.parametrize("unknown", [["a5"], ["a4", "a5"]])
def test_adaptive_with_true_estimates_is_computed_torque(rtr, rng, unknown):
    par = PaperRTRParameters(rtr, unknown)
    Gamma = np.diag([3.0, 800.0][-len(unknown) :])
    adaptive = AdaptiveController(par, Kd=50.0, Gamma=Gamma)
    kin = _kin(rtr)
    q, v = Q0 + 0.02, rng.normal(size=3)
    ref = kin.reference(0.3, q, v, 0.0)
    a = par.values(rtr)
    u, rate = adaptive.torque(q, v, ref, a)
    u_ct, _ = ComputedTorque(rtr, 50.0).torque(q, v, ref, np.zeros(0))
    np.testing.assert_allclose(u, u_ct, atol=1e-9)
    Y1 = par.regressor(q, v, ref.theta_dot_ref, ref.theta_ddot_ref)
    np.testing.assert_allclose(rate, -Gamma @ Y1.T @ (v - ref.theta_dot_ref), atol=1e-9)  # eq. 37


def test_gain_validation(rtr):
    par = PaperRTRParameters(rtr, ["a4", "a5"])
    with pytest.raises(InvalidParameter, match="^Kd: "):
        ComputedTorque(rtr, Kd=0.0)
    with pytest.raises(InvalidParameter, match="^Gamma: .*symmetric"):
        AdaptiveController(par, Gamma=[[1.0, 2.0], [0.0, 1.0]])
    with pytest.raises(InvalidParameter, match="^Gamma: .*positive definite"):
        AdaptiveController(par, Gamma=[[1.0, 2.0], [2.0, 1.0]])
    with pytest.raises(InvalidParameter, match="Gamma: required for the unknown parameters"):
        AdaptiveController(par)
    with pytest.raises(InvalidParameter, match="initial_estimates"):
        AdaptiveController(par, Gamma=1.0, initial_estimates=[1.0])
    with pytest.raises(InvalidParameter, match="^Ks: "):
        RobustController(par, Gamma=1.0, Ks=0.0)


def _simulate(rtr, dyn, kin=None, duration=4.0, v0=None, plant=None, dt=1e-3, **kw):
    kin = kin or _kin(rtr)
    sim = Simulator(plant or Plant(rtr), PathFollowingController(kin, dyn), dt, **kw)
    res = sim.run(Q0, duration, v0=v0)
    assert res.ok, res.message
    return res


def test_non_adaptive_error_decays_exponentially(rtr):
    """Starting with e_dot = 0, e_dot stays 0 and e_xi(t) = exp(-Kp t) e_xi(0) (eq. 29)."""
    Kp = np.array([0.5, 1.0, 2.0])
    kin = _kin(rtr, Kp)
    v0 = kin.reference(0.0, Q0, np.zeros(3), 0.0).theta_dot_ref
    res = _simulate(rtr, ComputedTorque(rtr, Kd=100.0), kin, 4.0, v0=v0)
    expected = res.e_xi[0] * np.exp(-np.outer(res.t, Kp))
    np.testing.assert_allclose(res.e_xi, expected, atol=1e-8)
    assert np.abs(res.e_dot).max() < 1e-8
    assert np.abs(res.e_xi[0]).min() > 1e-2  # the test starts genuinely off the path


def test_adaptive_one_parameter_converges(rtr):
    par = PaperRTRParameters(rtr, ["a5"])
    dyn = AdaptiveController(par, Kd=100.0, Gamma=5000.0, initial_estimates=[50.0])
    res = _simulate(rtr, dyn, _kin(rtr, 0.5), duration=15.0, dt=2e-3)
    a_tilde = res.a_hat[:, 0] - par.values(rtr)[0]
    assert abs(a_tilde[0]) > 40
    assert abs(a_tilde[-1]) < 1e-3 * abs(a_tilde[0])
    assert np.abs(res.e_xi[-1]).max() < 5e-3 * np.abs(res.e_xi[0]).max()


def _aligned_start(rtr, kin, gain=1.0):
    """v0 = theta_dot_ref + gain (PJ)^-1 e_xi: the cross term e_xi^T P J e_dot is large."""
    ref = kin.reference(0.0, Q0, np.zeros(3), 0.0)
    return ref.theta_dot_ref + gain * np.linalg.solve(ref.task_jacobian, ref.e_xi)


def test_v2_needs_the_backstepping_term(rtr):
    """The paper drops e_xi^T P J e_dot from V2_dot: without the term V2 can increase."""
    kin = _kin(rtr, 0.05)
    v0 = _aligned_start(rtr, kin)
    without = _simulate(rtr, ComputedTorque(rtr, Kd=1.0), kin, 0.5, v0=v0)
    with_term = _simulate(rtr, ComputedTorque(rtr, Kd=1.0, backstepping=True), kin, 0.5, v0=v0)
    assert np.diff(lyapunov_v2(without, rtr)).max() > 1e-6
    V = lyapunov_v2(with_term, rtr)
    assert np.diff(V).max() < 1e-12 * V[0]
    assert V[-1] < 0.99 * V[0]


def test_a_weighted_v_decreases_without_the_backstepping_term(rtr):
    """Correction 4 completed: the paper's law without the backstepping term, on the run of
    test_v2_needs_the_backstepping_term, where V2 rises. W = lambda V1 + e_dot^T M e_dot / 2
    has W' = -lambda kp |e_xi|^2 + lambda e_xi^T P J e_dot - kd |e_dot|^2, negative definite
    where lambda < 4 kp kd / ||P J||^2: with half that bound (||P J|| its largest along the
    run) W never increases; with lambda eight times the bound it does."""
    kin = _kin(rtr, 0.05)
    v0 = _aligned_start(rtr, kin)
    res = _simulate(rtr, ComputedTorque(rtr, Kd=1.0), kin, 0.5, v0=v0)
    norms = [
        np.linalg.norm(kin.reference(t, q, v, s).task_jacobian, 2)
        for t, q, v, s in zip(res.t, res.q, res.v, res.xi[:, 0], strict=True)
    ]
    bound = 4 * 0.05 * 1.0 / max(norms) ** 2
    W = lyapunov_weighted(res, rtr, 0.5 * bound)
    assert np.diff(W).max() < 1e-12 * W[0]
    assert W[-1] < 0.99 * W[0]
    assert np.diff(lyapunov_weighted(res, rtr, 8 * bound)).max() > 0


def test_v2_non_increasing_with_backstepping(rtr):
    kin = _kin(rtr, [0.5, 1.0, 2.0])
    res = _simulate(
        rtr, ComputedTorque(rtr, Kd=20.0, backstepping=True), kin, 3.0, v0=[0.4, -0.3, 0.5]
    )
    V = lyapunov_v2(res, rtr)
    assert np.diff(V).max() < 1e-12 * V[0]
    assert V[-1] < 0.1 * V[0]


def test_v3_non_increasing_adaptive_with_backstepping(rtr):
    par = PaperRTRParameters(rtr, ["a4", "a5"])
    Gamma = np.diag([2.0, 800.0])
    dyn = AdaptiveController(
        par, Kd=20.0, Gamma=Gamma, initial_estimates=[30.0, 60.0], backstepping=True
    )
    kin = _kin(rtr, 0.5)
    res = _simulate(rtr, dyn, kin, 3.0, v0=_aligned_start(rtr, kin))
    V = lyapunov_v3(res, rtr, par.values(rtr), Gamma)
    assert np.diff(V).max() < 1e-10 * V[0]
    assert V[-1] < 0.9 * V[0]


def test_robust_controller_rejects_bounded_friction(rtr):
    """Coulomb friction of bound A; Ks = A + eps drives e_dot to 0 (eq. 55); the boundary
    layer trades that for a small residual and much less chattering."""
    friction = CoulombFriction([8.0, 15.0, 8.0], 3)
    plant = Plant(rtr, friction)
    Ks = friction.bound + 1.0
    none = StandardParameters(rtr, [])
    kin = _kin(rtr)
    plain = _simulate(
        rtr,
        ComputedTorque(rtr, Kd=20.0),
        kin,
        3.0,
        plant=plant,
        integrator="euler",
        control="sampled",
    )
    robust = _simulate(
        rtr,
        RobustController(none, Kd=20.0, Ks=Ks),
        kin,
        3.0,
        plant=plant,
        integrator="euler",
        control="sampled",
    )
    layer = _simulate(
        rtr,
        RobustController(none, Kd=20.0, Ks=Ks, boundary_layer=0.05),
        kin,
        3.0,
        plant=plant,
        integrator="euler",
        control="sampled",
    )
    tail = slice(-1000, None)
    e_plain = np.abs(plain.e_dot[tail]).max()
    assert np.abs(robust.e_dot[tail]).max() < 0.05 * e_plain
    assert np.abs(layer.e_dot[tail]).max() < 0.5 * e_plain
    chatter = lambda r: np.abs(np.diff(r.u[tail], axis=0)).sum()  # noqa: E731
    assert chatter(layer) < 0.1 * chatter(robust)
