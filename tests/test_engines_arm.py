"""The symbolic rigid-body model: against Pinocchio, the RTR's closed form and identities."""

import casadi as ca
import numpy as np
import pytest
import rtr_closed_form as cf
from conftest import random_rtr_state
from finite_difference import derivative

from pfollow import ModelError, Robot
from pfollow.engines.arm import SymbolicArm, check_against_pinocchio


@pytest.fixture(scope="module")
def rtr_arm(rtr) -> SymbolicArm:
    return SymbolicArm(rtr)


@pytest.fixture(scope="module")
def kinova() -> Robot:
    return Robot.from_example("kinova", "j2s6s200_end_effector")


def _functions(arm: SymbolicArm):
    q, v = ca.SX.sym("q", arm.nq), ca.SX.sym("v", arm.nv)
    pi = ca.DM(arm.parameters)
    zero = ca.DM.zeros(arm.nv)
    p, J, drift = arm.tool_jacobian(q, v)
    M = arm.mass_matrix(q, pi)
    g = arm.rnea(q, zero, zero, pi)
    C = arm.coriolis_matrix(q, v, pi)
    return {
        "p": ca.Function("p", [q], [p]),
        "J": ca.Function("J", [q, v], [J]),
        "drift": ca.Function("drift", [q, v], [drift]),
        "M": ca.Function("M", [q], [M]),
        "C": ca.Function("C", [q, v], [C]),
        "g": ca.Function("g", [q], [g]),
    }


@pytest.mark.parametrize("name", ["rtr", "ur5", "kinova"])
def test_agrees_with_pinocchio(name, request):
    robot = request.getfixturevalue(name)
    check = check_against_pinocchio(SymbolicArm(robot), samples=6, seed=3)
    assert set(check.mismatches) == {
        "p", "J", "dJ/dt v", "M", "C", "g", "forward dynamics", "regressor", "energy"
    }  # fmt: skip
    assert check.worst[1] < 1e-12


def test_closed_form_rtr(rtr_arm, rng):
    """Paper eqs. (56)-(59), corrected (tests/rtr_closed_form.py): an independent check."""
    f = _functions(rtr_arm)
    for _ in range(5):
        q, v = random_rtr_state(rng)
        np.testing.assert_allclose(np.array(f["p"](q)).ravel(), cf.position(q), atol=1e-13)
        np.testing.assert_allclose(np.array(f["J"](q, v))[:3], cf.jacobian(q), atol=1e-13)
        np.testing.assert_allclose(np.array(f["M"](q)), cf.mass_matrix(q), atol=1e-12)
        np.testing.assert_allclose(np.array(f["C"](q, v)), cf.coriolis_matrix(q, v), atol=1e-12)
        np.testing.assert_allclose(np.array(f["g"](q)).ravel(), cf.gravity(q), atol=1e-12)


def test_identities_on_continuous_joints(kinova, rng):
    """On the Kinova (q holds (cos, sin) pairs): M_dot = C + C^T along the motion, and
    d/dt (J v) at constant v is the drift, both by finite differences of q (+) t v."""
    arm = SymbolicArm(kinova)
    f = _functions(arm)
    q0 = kinova.integrate(kinova.neutral(), rng.uniform(-1, 1, 6))
    v = rng.normal(size=6)

    def along(t):
        return kinova.integrate(q0, t * v)

    Mdot = derivative(lambda t: np.array(f["M"](along(t))), 0.0)
    C = np.array(f["C"](q0, v))
    np.testing.assert_allclose(Mdot, C + C.T, atol=1e-8)
    Jv_dot = derivative(lambda t: np.array(f["J"](along(t), v)) @ v, 0.0)
    np.testing.assert_allclose(Jv_dot, np.array(f["drift"](q0, v)).ravel(), atol=1e-8)


def test_check_refuses_a_wrong_model(rtr):
    """A symbolic model off by 1 % in one mass is refused, naming the quantity."""
    arm = SymbolicArm(rtr)
    arm.parameters[20] *= 1.01  # link3.m
    with pytest.raises(ModelError, match=r"disagrees with Pinocchio on .*relative error"):
        check_against_pinocchio(arm)


def test_check_sees_a_wrong_joint_after_a_right_one(rtr):
    """The traced check is reused per kinematic structure: an arm whose joint placement
    differs is traced anew and refused, after the right arm passed."""
    import dataclasses

    check_against_pinocchio(SymbolicArm(rtr))
    arm = SymbolicArm(rtr)
    joint = arm.joints[1]
    moved = joint.translation + np.array([0.0, 0.0, 0.01])
    arm.joints[1] = dataclasses.replace(joint, translation=moved)
    with pytest.raises(ModelError, match=r"disagrees with Pinocchio on (p|energy) "):
        check_against_pinocchio(arm)
