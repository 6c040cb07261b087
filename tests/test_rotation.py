"""pfollow.rotation against Pinocchio and against its own identities: exp(log R) = R,
log(exp w) = w, vee(skew x) = x, skew(a) b = a x b, Rodrigues by (cos, sin), and log3's
derivative (Jlog3), at the identity too, where the closed forms are 0 / 0."""

import casadi as ca
import numpy as np
import pinocchio as pin
import pytest

from pfollow.rotation import axis_rotation, exp3, log3, skew, vee

ANGLES = [3.0, 2.0, 0.3, 1e-2, 1e-3, 1e-7, 0.0]

R = ca.SX.sym("R", 3, 3)
W = ca.SX.sym("w", 3)
LOG = ca.Function("log", [R], [log3(R), ca.jacobian(log3(R), ca.vec(R))])
EXP = ca.Function("exp", [W], [exp3(W), ca.jacobian(ca.vec(exp3(W)), W)])


def _axes(rng, n=5):
    for _ in range(n):
        axis = rng.normal(size=3)
        yield axis / np.linalg.norm(axis)


@pytest.mark.parametrize("angle", ANGLES)
def test_log3_and_its_derivative_are_pinocchios(angle, rng):
    """log3 and d log3 (R exp3(e delta)) / de = Jlog3(R) delta."""
    for axis in _axes(rng):
        R0 = pin.exp3(angle * axis)
        delta = rng.normal(size=3)
        value, jac = (np.asarray(x) for x in LOG(R0))
        np.testing.assert_allclose(value.ravel(), pin.log3(R0), atol=1e-13)
        along = jac @ (R0 @ pin.skew(delta)).reshape(-1, order="F")
        np.testing.assert_allclose(along, pin.Jlog3(R0) @ delta, atol=1e-9)


@pytest.mark.parametrize("angle", ANGLES)
def test_exp3_is_pinocchios_and_log3_inverts_it(angle, rng):
    """exp3(w) = pin.exp3(w), log3(exp3(w)) = w, exp3(log3(R)) = R, and exp3's derivative
    against central differences (h = 1e-6)."""
    for axis in _axes(rng):
        w = angle * axis
        R0, jac = (np.asarray(x) for x in EXP(w))
        np.testing.assert_allclose(R0, pin.exp3(w), atol=1e-14)
        np.testing.assert_allclose(np.asarray(LOG(R0)[0]).ravel(), w, atol=1e-12)
        np.testing.assert_allclose(np.asarray(EXP(pin.log3(R0))[0]), R0, atol=1e-14)
        h = 1e-6
        fd = np.column_stack([
            (np.asarray(EXP(w + h * e)[0]) - np.asarray(EXP(w - h * e)[0])).ravel(order="F")
            / (2 * h) for e in np.eye(3)
        ])  # fmt: skip
        np.testing.assert_allclose(jac, fd, atol=1e-8)


def test_skew_vee_and_the_cross_product(rng):
    for _ in range(5):
        a, b = rng.normal(size=3), rng.normal(size=3)
        S = np.asarray(skew(ca.DM(a)))
        np.testing.assert_array_equal(S, -S.T)
        np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-15)
        np.testing.assert_array_equal(np.asarray(vee(ca.DM(S))).ravel(), a)
        M = rng.normal(size=(3, 3))  # of any matrix, the vector of its skew part
        np.testing.assert_allclose(np.asarray(vee(ca.DM(M))).ravel(), pin.unSkew(0.5 * (M - M.T)))


@pytest.mark.parametrize("angle", ANGLES)
def test_axis_rotation_by_cos_and_sin_is_exp3(angle, rng):
    for axis in _axes(rng, 3):
        R0 = np.asarray(axis_rotation(axis, np.cos(angle), np.sin(angle)))
        np.testing.assert_allclose(R0, pin.exp3(angle * axis), atol=1e-15)
