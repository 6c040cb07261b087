"""The simulator: integrators, control modes, and keeping what was simulated on failure."""

import numpy as np
import pytest

from pfollow import (
    ComputedTorque,
    Helix,
    InvalidParameter,
    KinematicController,
    NonFiniteState,
    PathFollowingController,
    Plant,
    Polynomial,
    SimulationError,
    Simulator,
    SingularConfiguration,
)

Q0 = np.array([0.0, -0.9, 1.5])


def _sim(rtr, dt, Kd=20.0, kinematics="orthogonal", Kp=1.0, **kw):
    kin = KinematicController(rtr, Helix(), Polynomial([0, 0.1]), Kp=Kp, kinematics=kinematics)
    return Simulator(Plant(rtr), PathFollowingController(kin, ComputedTorque(rtr, Kd=Kd)), dt, **kw)


@pytest.mark.parametrize(
    ("integrator", "control", "order"),
    [("rk4", "continuous", 4), ("euler", "sampled", 1), ("euler", "continuous", 1)],
)
def test_convergence_order(rtr, integrator, control, order):
    """Halving dt divides the error by about 2^order."""

    def final(dt):
        res = _sim(rtr, dt, integrator=integrator, control=control).run(
            Q0, 0.4, v0=[0.3, 0.2, -0.2]
        )
        return np.concatenate([res.q[-1], res.v[-1]])

    ref = final(1e-4)
    e1, e2 = (np.abs(final(dt) - ref).max() for dt in (8e-3, 4e-3))
    assert 2**order * 0.6 < e1 / e2 < 2**order * 1.6


def test_sampled_rk4_holds_the_torque(rtr):
    cont = _sim(rtr, 4e-3).run(Q0, 0.2, v0=[0.3, 0.2, -0.2])
    held = _sim(rtr, 4e-3, control="sampled").run(Q0, 0.2, v0=[0.3, 0.2, -0.2])
    diff = np.abs(cont.q[-1] - held.q[-1]).max()
    assert 1e-9 < diff < 1e-3


def test_divergence_keeps_the_samples(rtr):
    res = _sim(rtr, 0.05, Kd=5000.0, integrator="euler").run(Q0, 5.0)
    assert res.status == "failed"
    assert isinstance(res.error, SimulationError)
    assert 0.0 < res.error.time < 5.0
    assert len(res) >= 2 and res.t[-1] <= res.error.time
    assert np.all(np.isfinite(res.q))
    assert "t = " in res.message


def test_non_finite_state_is_typed(rtr):
    res = _sim(rtr, 0.05, Kd=5000.0, integrator="euler").run(Q0, 5.0)
    assert isinstance(res.error, (NonFiniteState, SingularConfiguration, SimulationError))


def test_paper_form_fails_at_the_goal_and_ours_does_not(rtr):
    """The paper's P is singular when the tool reaches the path (q2 = 0).

    From e_dot = 0, q2 = q2(0) exp(-Kp t) hits the singularity margin c |q2| = 1e-6 at
    t = ln(c q2(0) / 1e-6) / Kp = 1.93 s.
    """
    sim = _sim(rtr, 2e-3, Kp=5.0, kinematics="paper")
    v0 = sim.controller.kinematic.reference(0.0, Q0, np.zeros(3), 0.0).theta_dot_ref
    paper = sim.run(Q0, 4.0, v0=v0)
    assert paper.status == "failed" and isinstance(paper.error, SingularConfiguration)
    q2_0 = paper.xi[0, 1]
    assert paper.error.time == pytest.approx(np.log(0.5 * q2_0 / 1e-6) / 5.0, abs=0.01)
    # the compiled engine (the paper's form has its symbolic form too): the same run, the
    # same typed error at the same step
    compiled = _sim(rtr, 2e-3, Kp=5.0, kinematics="paper", engine="compiled").run(Q0, 4.0, v0=v0)
    assert compiled.engine.name == "compiled"
    assert isinstance(compiled.error, SingularConfiguration)
    assert compiled.error.time == paper.error.time and str(compiled.error) == str(paper.error)
    np.testing.assert_allclose(compiled.q, paper.q, atol=1e-10)
    ortho = _sim(rtr, 2e-3, Kp=5.0).run(Q0, 4.0, v0=v0)
    assert ortho.ok and np.abs(ortho.e_xi[-1, 1:]).max() < 1e-6


def test_interrupt_keeps_the_samples(rtr):
    def stop(t):
        if t >= 0.1:
            raise KeyboardInterrupt

    res = _sim(rtr, 1e-3).run(Q0, 2.0, progress=stop)
    assert res.status == "interrupted"
    assert res.t[-1] == pytest.approx(0.1)
    assert len(res) == 101


def test_record_every(rtr):
    res = _sim(rtr, 1e-3).run(Q0, 0.1, record_every=10)
    assert len(res) == 11 and res.t[-1] == pytest.approx(0.1)


def test_bad_arguments(rtr):
    with pytest.raises(InvalidParameter, match="^integrator: "):
        _sim(rtr, 1e-3, integrator="rk45")
    with pytest.raises(InvalidParameter, match="^control: "):
        _sim(rtr, 1e-3, control="hybrid")
    with pytest.raises(InvalidParameter, match="^dt: "):
        _sim(rtr, -1.0)
    with pytest.raises(InvalidParameter, match="^q0: "):
        _sim(rtr, 1e-3).run([0.0, 1.0], 1.0)


@pytest.mark.parametrize("engine", ["pinocchio", "compiled"])
def test_position_limits_are_watched_not_enforced(tmp_path, engine):
    """The RTR with joint 1 limited to [-0.2, 0.2] rad follows the helix anyway (q1 turns with
    the path): the limit is reported per sample, per joint in time and first time."""
    from conftest import RTR_URDF, paper_config_dict

    from pfollow.io.config import parse_config
    from pfollow.io.experiment import build_experiment

    tight = tmp_path / "rtr_tight.urdf"
    tight.write_text(
        RTR_URDF.read_text().replace('lower="-12.5664" upper="12.5664"', 'lower="-0.2" upper="0.2"')
    )
    data = paper_config_dict("non_adaptive")
    data["robot"]["urdf"] = str(tight)
    data["simulation"].update(duration=4.0, engine=engine)
    data["output"] = {"record_every": 1}
    result = build_experiment(parse_config(data)).run()
    assert result.ok
    q1 = result.q[:, 0]
    outside = np.abs(q1) > 0.2
    assert outside.any() and not outside.all()
    np.testing.assert_array_equal(result.beyond_limits[:, 0], outside)
    assert not result.beyond_limits[:, 1:].any()
    # counted at every step (dt = 1 ms; every step is a sample here), first time exact
    assert result.limit_time[0] == pytest.approx(1e-3 * outside[:-1].sum(), abs=1e-12)
    assert result.limit_start[0] == pytest.approx(result.t[np.argmax(outside)], abs=1e-12)
    assert np.isnan(result.limit_start[1:]).all() and not result.limit_time[1:].any()
    data["plant"] = {"joint_limits": "none"}
    assert build_experiment(parse_config(data)).run().beyond_limits is None
