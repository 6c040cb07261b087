"""Base parameters: the rank, the combinations, and that they reproduce the dynamics."""

import numpy as np
import pinocchio as pin
import pytest

from pfollow.exceptions import InvalidParameter
from pfollow.model.identifiability import base_parameters, stacked_regressor
from pfollow.model.parametrization import BaseParametrization


def _random_states(robot, rng, n):
    pin.seed(int(rng.integers(1 << 30)))
    for _ in range(n):
        q = pin.randomConfiguration(robot.model, -np.pi * np.ones(robot.nq),
                                    np.pi * np.ones(robot.nq))  # fmt: skip
        q = np.where(np.isfinite(q), q, 0.0)
        yield q, rng.normal(size=robot.nv), rng.normal(size=robot.nv)


def test_rtr_has_nine_identifiable_combinations(rtr):
    base = base_parameters(rtr)
    assert base.rank == 9 and len(base.names) == 30
    assert "link3.m + link2.m" in base.combinations  # both masses ride the prismatic joint
    assert "link1.m" in base.unidentifiable and "link2.I_xx" in base.unidentifiable


@pytest.mark.parametrize("name", ["rtr", "ur5"])
def test_base_parameters_reproduce_rnea(name, request, rng):
    """Y_1 beta = rnea(q, v, a) to 1e-10 on states the factorisation never saw, and the
    dependent columns are the combinations K of the pivots."""
    robot = request.getfixturevalue(name)
    base = base_parameters(robot)
    beta = base.values(robot.standard_parameters)
    for q, v, a in _random_states(robot, rng, 6):
        Y = robot.regressor(q, v, v, a)
        tau = pin.rnea(robot.model, robot.model.createData(), q, v, a)
        np.testing.assert_allclose(base.regressor(Y) @ beta, tau, rtol=0,
                                   atol=1e-10 * max(1.0, np.abs(tau).max()))  # fmt: skip
        np.testing.assert_allclose(Y[:, base.dependent], Y[:, base.independent] @ base.K,
                                   atol=1e-10 * max(1.0, np.abs(Y).max()))  # fmt: skip
    Y = stacked_regressor(robot, 40, seed=5)
    assert np.linalg.matrix_rank(base.regressor(Y)) == base.rank  # full column rank


def test_ur5_rank(ur5):
    assert base_parameters(ur5).rank == 36  # of 60: the 6R arm's known count


def test_known_parameters_leave_the_rest_identifiable(ur5):
    """With every other body known, all ten parameters of the UR5's last body are
    identifiable (so base = standard for the payload examples); two bodies regroup."""
    last = [n for n in ur5.parameter_names if n.startswith("wrist_3_link.")]
    assert base_parameters(ur5, last).rank == 10
    two = [n for n in ur5.parameter_names if n.split(".")[0] in ("wrist_2_link", "wrist_3_link")]
    assert base_parameters(ur5, two).rank < 20


def test_base_parametrization_adapts_on_the_combinations(rtr, rng):
    par = BaseParametrization(rtr, ["link2", "link3"])
    assert par.size == 9 and par.estimate_names[0].count(".") >= 1
    a_true = par.values(rtr)
    for q, v, a in _random_states(rtr, rng, 4):
        vr = rng.normal(size=3)
        tau0, Y1 = par.evaluate(q, v, vr, a)
        np.testing.assert_allclose(tau0 + Y1 @ a_true, rtr.reference_torque(q, v, vr, a),
                                   atol=1e-10)  # fmt: skip
    Y1s = np.vstack([par.evaluate(q, v, v, a)[1] for q, v, a in _random_states(rtr, rng, 20)])
    assert np.linalg.matrix_rank(Y1s) == par.size


def test_unknown_names_are_refused(rtr):
    with pytest.raises(InvalidParameter, match="not parameters of"):
        base_parameters(rtr, ["link9.m"])
