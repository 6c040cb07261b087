"""The composite adaptive law: its prediction error, its Lyapunov function, its errors."""

import numpy as np
import pytest
from conftest import ROOT

from pfollow import Helix, Plant, Polynomial, StandardParameters
from pfollow.control import (
    AdaptiveController,
    CompositeAdaptiveController,
    KinematicController,
    PathFollowingController,
)
from pfollow.exceptions import InvalidParameter
from pfollow.model.parametrization import PaperRTRParameters
from pfollow.simulation.lyapunov import lyapunov_v3
from pfollow.simulation.simulator import Simulator

Q0 = np.array([0.0, -0.9, 1.5])
UNKNOWN = ["link3.mc_x", "link3.m"]


def simulator(rtr, dyn, **kw):
    kin = KinematicController(rtr, Helix(), Polynomial([0.0, 0.1]), Kp=0.5)
    return Simulator(Plant(rtr), PathFollowingController(kin, dyn), 1e-3, **kw)


def composite(rtr, **kw):
    par = StandardParameters(rtr, UNKNOWN)
    args = dict(Kd=20.0, Gamma=np.diag([20.0, 2.0]), initial_estimates=[5.0, 12.0])
    return par, CompositeAdaptiveController(par, **{**args, **kw})


def test_v3_does_not_increase_and_falls_faster_than_the_plain_law(rtr):
    """With backstepping, V3 = V2 + a_tilde^T Gamma^-1 a_tilde / 2 does not increase along
    the composite law (its extra term is -kappa (W^T a_tilde)^2), and ends lower than along
    the plain law from the same start."""
    par, dyn = composite(rtr, backstepping=True, prediction_gain=5.0, filter_bandwidth=2.0)
    plain = AdaptiveController(par, Kd=20.0, Gamma=dyn.Gamma, initial_estimates=[5.0, 12.0],
                               backstepping=True)  # fmt: skip
    runs = [simulator(rtr, law).run(Q0, 4.0) for law in (dyn, plain)]
    V, V_plain = (lyapunov_v3(r, rtr, par.values(rtr), dyn.Gamma) for r in runs)
    assert np.diff(V).max() < 1e-9 * V[0]
    assert V[-1] < 0.9 * V_plain[-1]


def test_the_prediction_error_vanishes_at_the_true_parameters(rtr):
    """Started at the true parameters (and adapting with a negligible gain), the filtered
    power P and its prediction from the energy agree: eps = lambda (E0 - F0) + lambda
    (E1 - F)^T a - P ~ 0, although each term is large. A wrong energy, sign or filter would
    leave eps of the size of P."""
    par, dyn = composite(rtr, Gamma=1e-12, filter_bandwidth=3.0, prediction_gain=1.0)
    a_true = par.values(rtr)
    sim = simulator(rtr, dyn, integrator="euler", control="sampled")
    x0 = sim.controller.initial_state(Q0, np.zeros(3), a_true)
    out = sim.pinocchio_engine().run(Q0, np.zeros(3), x0, 0.07, 3000, 100)
    q, v, x = out.state[0], out.state[1], out.state[2]
    k = len(a_true)
    F, F0, P = x[k : 2 * k], x[2 * k], x[2 * k + 1]
    E = dyn.initial_internal_state(q, v)  # (E1, E0, 0) at the final state
    lam = dyn.filter_bandwidth
    eps = lam * (E[k] - F0) + lam * (E[:k] - F) @ a_true - P
    assert abs(P) > 1.0  # the arm did work: the terms are not all small
    assert abs(eps) < 2e-3 * abs(P)


def test_bad_keys_are_refused(rtr, ur5):
    par = StandardParameters(rtr, UNKNOWN)
    with pytest.raises(InvalidParameter, match="filter_bandwidth: 0.0 must be"):
        CompositeAdaptiveController(par, Gamma=1.0, filter_bandwidth=0.0)
    with pytest.raises(InvalidParameter, match="prediction_gain: -1.0 must be"):
        CompositeAdaptiveController(par, Gamma=1.0, prediction_gain=-1.0)
    with pytest.raises(InvalidParameter, match="not PaperRTRParameters"):
        CompositeAdaptiveController(PaperRTRParameters(rtr, ["a5"]), Gamma=1.0)
    from pfollow.model.parametrization import LogCholeskyParameters

    with pytest.raises(InvalidParameter, match="not LogCholeskyParameters"):  # not affine
        CompositeAdaptiveController(LogCholeskyParameters(ur5, ["wrist_3_link"]), Gamma=1.0)


def test_the_composite_twins_run_and_help_the_mass():
    """On the UR5 payload example the composite twin ends with a mass estimate ten times
    closer than the plain law's (docs/identification.md)."""
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    errors = []
    for name in ("ur5_payload", "ur5_payload_composite"):
        path = ROOT / "configs" / "examples" / f"{name}.yaml"
        exp = build_experiment(load_config(path), path.parent)
        res = exp.run()
        assert res.status == "complete"
        errors.append(abs(res.a_hat[-1, 0] - exp.a_true[0]))
    assert errors[1] < 0.2 * errors[0]


def test_with_friction_the_prediction_error_vanishes_at_the_true_parameters(rtr):
    """The plant's joints carry viscous and smoothed Coulomb friction. With the friction
    estimated (FrictionParameters, the plant's smoothing) and started at the truth, the power
    balance q_dot^T u = dE/dt + q_dot^T tau_f holds through the filters: eps ~ 0. Without
    the friction's share G^T f (the same run, the prediction of the plain composite law), eps
    is of the size of the dissipated power."""
    from pfollow import CoulombFriction, DisturbanceSum, ViscousFriction
    from pfollow.model.parametrization import FrictionParameters

    viscous, coulomb, eps_v = np.array([8.0, 60.0, 5.0]), np.array([6.0, 40.0, 4.0]), 0.05
    friction = DisturbanceSum([ViscousFriction(viscous, 3), CoulombFriction(coulomb, 3, eps_v)])
    plant = Plant(rtr, friction)
    par = FrictionParameters(StandardParameters(rtr, UNKNOWN), ("viscous", "coulomb"), eps_v)
    a_true = par.true_values(plant)
    np.testing.assert_allclose(a_true[2:], np.r_[viscous, coulomb])
    dyn = CompositeAdaptiveController(par, Kd=20.0, Gamma=1e-12, filter_bandwidth=3.0,
                                      prediction_gain=1.0, initial_estimates=a_true)  # fmt: skip
    filters = tuple(f"filter.dissipation[{n}]" for n in par.estimate_names[2:])
    assert dyn.state_names[-6:] == filters
    kin = KinematicController(rtr, Helix(), Polynomial([0.0, 0.1]), Kp=0.5)
    sim = Simulator(plant, PathFollowingController(kin, dyn), 1e-3, integrator="euler",
                    control="sampled")  # fmt: skip
    x0 = sim.controller.initial_state(Q0, np.zeros(3), a_true)
    out = sim.pinocchio_engine().run(Q0, np.zeros(3), x0, 0.07, 3000, 100)
    q, v, x = out.state[0], out.state[1], out.state[2]
    k = len(a_true)
    F, F0, P, G = x[k : 2 * k], x[2 * k], x[2 * k + 1], x[2 * k + 2 : 2 * k + 8]
    E = dyn.initial_internal_state(q, v)
    lam = dyn.filter_bandwidth
    rigid = lam * (E[k] - F0) + lam * (E[:k] - F) @ a_true
    dissipated = G @ a_true[2:]
    error = abs(rigid + dissipated - P)
    assert abs(dissipated) > 0.05 * abs(P)  # friction took a share of the work (10 %)
    assert error < 2e-3 * abs(P)
    assert abs(rigid - P) > 100 * error  # the plain prediction misses it


def test_under_plant_friction_the_composite_law_with_friction_completes():
    """ur5_payload_composite with 1 N m of Coulomb friction per joint in the plant diverges
    (the power balance then blames the inertial estimates); with the friction estimated it
    completes, with the first joint's Coulomb level within 20 % of the truth after 12 s."""
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    path = ROOT / "configs" / "examples" / "ur5_payload_composite.yaml"
    base = ["plant.friction={coulomb: 1.0}", "simulation.duration=12.0"]
    plain = build_experiment(load_config(path, base), path.parent).run()
    assert plain.status == "failed" and "grows without bound" in plain.message
    exp = build_experiment(load_config(path, [*base, "controller.dynamic.friction=[coulomb]"]),
                           path.parent)  # fmt: skip
    res = exp.run()
    assert res.status == "complete"
    assert exp.estimate_names[-3] == "shoulder_pan_joint.coulomb"
    assert res.a_hat[-1, -3] == pytest.approx(1.0, rel=0.2)
    assert res.a_hat[0, -3] == 0.0  # from zero
