"""The adaptation guards (projection, dead zone, leakage): their formulas, what they keep of
the Lyapunov argument, and closed-loop runs on both engines."""

import casadi as ca
import numpy as np
import pytest
from conftest import ROOT, random_rtr_state

from pfollow import (
    AdaptiveController,
    Helix,
    KinematicController,
    PathFollowingController,
    Plant,
    Polynomial,
    Simulator,
    StandardParameters,
    lyapunov_v3,
)
from pfollow.control import CompositeAdaptiveController
from pfollow.control.guard import AdaptationGuard, Projection
from pfollow.exceptions import InvalidParameter
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

Q0 = np.array([0.0, -0.9, 1.5])
UNKNOWN = ["link3.mc_x", "link3.m"]
GUARDED = ROOT / "configs" / "examples" / "ur5_payload_guarded.yaml"


def _kin(rtr, Kp=0.5):
    return KinematicController(rtr, Helix(), Polynomial([0.0, 0.1]), Kp=Kp)


def _law(rtr, guard=None, cls=AdaptiveController, **kw):
    par = StandardParameters(rtr, UNKNOWN)
    args = dict(Kd=20.0, Gamma=np.diag([20.0, 2.0]), initial_estimates=[5.0, 12.0], guard=guard)
    return par, cls(par, **{**args, **kw})


def _guard_function(guard: AdaptationGuard, nominal, initial, Gamma):
    """The resolved guard as a function (rate, a_hat, e_dot) -> guarded rate."""
    g = guard.resolve([f"p{i}" for i in range(len(nominal))], nominal, initial, Gamma)
    k = len(nominal)
    y, a, e = ca.SX.sym("y", k), ca.SX.sym("a", k), ca.SX.sym("e", 3)
    f = ca.Function("guard", [y, a, e], [g.symbolic_rate(y, a, e)])
    return g, lambda *args: np.asarray(f(*args), float).ravel()


@pytest.mark.parametrize("cls", [AdaptiveController, CompositeAdaptiveController])
def test_the_guarded_rate_is_each_formula_on_the_law_s_rate(rtr, rng, cls):
    """On random states, the guarded law's d a_hat/dt against the unguarded one's, by the
    formulas written out in numpy: zero inside the dead zone and unchanged outside; minus
    sigma (a_hat - a_0) with leakage; the outward part scaled by 1 - f in the layer."""
    kin = _kin(rtr)
    par, plain = _law(rtr, cls=cls)
    a0 = par.model_values
    dead = _law(rtr, AdaptationGuard(dead_zone=0.3), cls=cls)[1]
    leak = _law(rtr, AdaptationGuard(leakage=0.7), cls=cls)[1]
    box = Projection({"link3.m": (4.0, 14.0)}, boundary_layer=0.2)  # layer: 1 kg inside
    proj = _law(rtr, AdaptationGuard(box), cls=cls)[1]
    k = 2
    inside = outside = scaled = 0
    for _ in range(40):
        q, v = random_rtr_state(rng)
        q = Q0 + 0.1 * (q - q.mean())
        ref = kin.reference(0.5, q, v, 0.0)
        a_hat = np.array([rng.normal(), rng.uniform(3.9, 14.1)])
        x = np.concatenate([a_hat, plain.initial_internal_state(q, v)])  # a filter's states
        _, rate = plain.torque(q, v, ref, x)
        e = np.linalg.norm(v - ref.theta_dot_ref)
        _, r_dead = dead.torque(q, v, ref, x)
        expected = rate[:k] * (e > 0.3)
        np.testing.assert_allclose(r_dead[:k], expected, rtol=1e-12, atol=1e-12)
        inside += e <= 0.3
        outside += e > 0.3
        _, r_leak = leak.torque(q, v, ref, x)
        np.testing.assert_allclose(r_leak[:k], rate[:k] - 0.7 * (a_hat - a0), rtol=1e-12)
        _, r_proj = proj.torque(q, v, ref, x)
        y, m = rate[1], a_hat[1]
        f_lo, f_hi = (5.0 - m) / 1.0, (m - 13.0) / 1.0
        if f_lo > 0 and y < 0:
            y, scaled = y * (1 - f_lo), scaled + 1
        elif f_hi > 0 and y > 0:
            y, scaled = y * (1 - f_hi), scaled + 1
        np.testing.assert_allclose(r_proj[:k], [rate[0], y], rtol=1e-12, atol=1e-300)
        np.testing.assert_array_equal(r_proj[k:], rate[k:])  # a filter's states unguarded
        np.testing.assert_array_equal(r_dead[k:], rate[k:])
    assert inside and outside and scaled  # every branch was taken


def test_the_projection_keeps_the_box_invariant_and_v3_s_inequality(rng):
    """The projection's three properties on random rates: at a bound the outward rate is
    zero (the box is invariant), inward rates pass unchanged, and with a diagonal Gamma and
    the true value in the inner box a_tilde^T Gamma^-1 (Proj(y) - y) <= 0 (what keeps V3's
    argument); one-sided bounds alike."""
    nominal = np.array([2.0, -1.0, 0.5])
    guard = AdaptationGuard(Projection({"p0": (1.0, 3.0), "p1": (None, 0.0), "p2": (0.0, None)}))
    Gamma = np.diag([0.5, 2.0, 3.0])
    g, f = _guard_function(guard, nominal, nominal, Gamma)
    np.testing.assert_allclose(g.layer_lower[[0, 2]], [0.1, 0.05])  # half width; to the start
    np.testing.assert_allclose(g.layer_upper[:2], [0.1, 0.1])
    e = np.ones(3)
    for bound, i, outward in ((1.0, 0, -1.0), (3.0, 0, 1.0), (0.0, 1, 1.0), (0.0, 2, -1.0)):
        a = nominal.copy()
        a[i] = bound
        y = rng.normal(size=3)
        y[i] = outward * abs(y[i])
        out = f(y, a, e)
        assert out[i] == 0.0
        y[i] = -y[i]  # inward
        assert f(y, a, e)[i] == y[i]
    inner_lo = np.array([1.1, -np.inf, 0.05])
    inner_hi = np.array([2.9, -0.1, np.inf])
    worst = -np.inf
    for _ in range(2000):
        a_true = np.clip(nominal + rng.normal(size=3), inner_lo, inner_hi)
        a = np.array([rng.uniform(1.0, 3.0), rng.uniform(-0.2, 0.0), rng.uniform(0.0, 0.2)])
        y = rng.normal(size=3)
        change = f(y, a, e) - y
        worst = max(worst, (a - a_true) @ np.linalg.solve(Gamma, change))
    assert worst <= 0.0


def test_bad_guards_are_refused(rtr):
    with pytest.raises(InvalidParameter, match=r"guard.dead_zone: -1.0 must be"):
        AdaptationGuard(dead_zone=-1.0)
    with pytest.raises(InvalidParameter, match=r"guard.leakage: nan must be"):
        AdaptationGuard(leakage=float("nan"))
    with pytest.raises(InvalidParameter, match=r"link3.m: \[2.0, 1.0\] is not an interval"):
        Projection({"link3.m": (2.0, 1.0)})
    with pytest.raises(InvalidParameter, match=r"boundary_layer: 0.0 must be in \(0, 1\]"):
        Projection(boundary_layer=0.0)
    with pytest.raises(InvalidParameter, match=r"\['link3.I_xx'\] are not estimates of this law;"
                       r" they are \['link3.mc_x', 'link3.m'\]"):  # fmt: skip
        _law(rtr, AdaptationGuard(Projection({"link3.I_xx": (0.0, 1.0)})))
    with pytest.raises(InvalidParameter, match=r"link3.m = 12 not in \[0, 10\]"):
        _law(rtr, AdaptationGuard(Projection({"link3.m": (0.0, 10.0)})))
    with pytest.raises(InvalidParameter, match="a projection needs a diagonal Gamma"):
        _law(rtr, AdaptationGuard(Projection({"link3.m": (0.0, 20.0)})),
             Gamma=[[20.0, 1.0], [1.0, 2.0]])  # fmt: skip
    from pfollow import RobustController

    with pytest.raises(InvalidParameter, match="guard: the law has no unknown parameters"):
        RobustController(StandardParameters(rtr, []), guard=AdaptationGuard(leakage=1.0))
    par = StandardParameters(rtr, ["link3.mc_y"])  # nominal 0: a fraction has no room
    with pytest.raises(InvalidParameter, match="around the nominal value 0 of link3.mc_y"):
        AdaptiveController(par, Gamma=1.0, initial_estimates="nominal",
                           guard=AdaptationGuard(Projection(fraction=0.5)))  # fmt: skip


def _run(rtr, law, duration=4.0, engine="pinocchio", **kw):
    sim = Simulator(Plant(rtr), PathFollowingController(_kin(rtr), law), 1e-3, engine=engine, **kw)
    res = sim.run(Q0, duration)
    assert res.ok, res.message
    return res


def test_a_box_without_the_truth_holds_on_both_engines(rtr):
    """The true mass (20 kg) lies above the box's 18 kg: unguarded, the estimate passes the
    bound (to 25.6 kg); guarded, it stops at it (to round-off) and both engines agree."""
    par, plain = _law(rtr)
    assert par.values(rtr)[1] == 20.0
    free = _run(rtr, plain).a_hat.reshape(-1, 2)[:, 1]
    guard = AdaptationGuard(Projection({"link3.m": (None, 18.0)}))  # layer 0.6 kg (from 12)
    kept = [_run(rtr, _law(rtr, guard)[1], engine=e).a_hat.reshape(-1, 2) for e in
            ("pinocchio", "compiled")]  # fmt: skip
    assert free.max() > 25.0
    assert 17.4 < kept[0][:, 1].max() <= 18.0 + 1e-9
    np.testing.assert_allclose(kept[1], kept[0], rtol=0, atol=1e-9)


def test_v3_still_does_not_increase_under_projection(rtr):
    """With backstepping and the true values inside the inner box, V3 along the projected
    law does not increase (the projection's term is <= 0), while the projection acts."""
    par, plain = _law(rtr, backstepping=True)
    a_true = par.values(rtr)
    free = _run(rtr, plain, 3.0).a_hat.reshape(-1, 2)
    # a box whose layer the free estimate enters: its bound just beyond the free path
    lo = np.minimum(free.min(0), a_true) - 0.05 * np.ptp(free, 0)
    hi = np.maximum(free.max(0), a_true) + 0.05 * np.ptp(free, 0)
    box = Projection(dict(zip(UNKNOWN, zip(lo, hi, strict=True), strict=True)), boundary_layer=0.5)
    g = AdaptationGuard(box).resolve(
        UNKNOWN, par.model_values, plain.initial_estimates(), plain.Gamma
    )
    assert np.all(a_true > lo + g.layer_lower) and np.all(a_true < hi - g.layer_upper)
    res = _run(rtr, _law(rtr, AdaptationGuard(box), backstepping=True)[1], 3.0)
    kept = res.a_hat.reshape(-1, 2)
    assert np.abs(kept - free).max() > 1e-3 * np.ptp(free)  # the projection acted
    V = lyapunov_v3(res, rtr, a_true, plain.Gamma)
    assert np.diff(V).max() < 1e-10 * V[0]


def test_a_dead_zone_wider_than_the_error_stops_adaptation_and_a_narrow_one_does_not(rtr):
    """Sampled Euler: an estimate changes over a step exactly when |e_dot| at its start
    exceeds Delta; a Delta above the run's largest |e_dot| keeps a_hat(0)."""
    _, plain = _law(rtr)
    free = _run(rtr, plain, 1.0, integrator="euler", control="sampled")
    e = np.linalg.norm(free.e_dot, axis=1)
    delta = float(np.median(e))
    for width, moves in ((10.0 * e.max(), False), (delta, True)):
        res = _run(rtr, _law(rtr, AdaptationGuard(dead_zone=width))[1], 1.0,
                   integrator="euler", control="sampled")  # fmt: skip
        a = res.a_hat.reshape(-1, 2)
        e = np.linalg.norm(res.e_dot, axis=1)
        changed = np.any(np.diff(a, axis=0) != 0, axis=1)
        np.testing.assert_array_equal(changed, e[:-1] > width)
        assert changed.any() == moves


def test_leakage_pulls_toward_the_nominal_values(rtr):
    """With sigma large against the adaptation, the estimates stay near a_0 where the free
    law moves far away; with sigma small, the run is close to the free law's."""
    par, plain = _law(rtr)
    a0 = par.model_values
    free = _run(rtr, plain).a_hat.reshape(-1, 2)
    strong = _run(rtr, _law(rtr, AdaptationGuard(leakage=50.0))[1]).a_hat.reshape(-1, 2)
    weak = _run(rtr, _law(rtr, AdaptationGuard(leakage=1e-4))[1]).a_hat.reshape(-1, 2)
    start = np.abs(plain.initial_estimates() - a0)
    assert np.all(np.abs(strong[-1] - a0) < 0.2 * np.abs(free[-1] - a0) + start * 0.02)
    np.testing.assert_allclose(weak, free, atol=1e-3 * np.abs(free).max())


def test_the_guarded_example_keeps_its_box(tmp_path):
    """configs/examples/ur5_payload_guarded.yaml: every estimate within its box over the run,
    the mis-excited x first moment held at its bound instead of -0.49 kg m."""
    exp = build_experiment(load_config(GUARDED, ["simulation.duration=10"]))
    law = exp.controller.dynamic
    g = law.resolved_guard
    res = exp.run(progress=None)
    a = res.a_hat.reshape(len(res.t), -1)
    assert np.all(a >= g.lower - 1e-9) and np.all(a <= g.upper + 1e-9)
    i = law.estimate_names.index("forearm_link.mc_x")
    assert a[:, i].min() < -0.29
