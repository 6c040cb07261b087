"""Curves: the helix of eq. (60), its Serret-Frenet frame (eqs. 7-11) and the projection."""

import math

import numpy as np
import pytest
from finite_difference import derivative

from pfollow import Helix, InvalidParameter, ProjectionError, project
from pfollow.curves.base import Curve

PAPER = Helix(radius=1.0, pitch=2 * math.pi)


def test_paper_helix_eq60():
    for s in np.linspace(-3, 7, 11):
        a = s / math.sqrt(2)
        np.testing.assert_allclose(PAPER.position(s), [math.cos(a), math.sin(a), a], atol=1e-15)
        Q = PAPER.frame(s).rotation
        T = np.array([-math.sin(a), math.cos(a), 1]) / math.sqrt(2)
        N = np.array([-math.cos(a), -math.sin(a), 0])
        B = np.array([math.sin(a), -math.cos(a), 1]) / math.sqrt(2)
        np.testing.assert_allclose(Q, np.column_stack((T, N, B)), atol=1e-15)
    pt = PAPER.frame(1.0)
    assert pt.curvatures == pytest.approx((0.5, 0.0, 0.5), abs=1e-15)


@pytest.mark.parametrize("helix", [PAPER, Helix(0.4, 0.3), Helix(2.0, -1.5)])
def test_unit_speed_and_orthonormal_frame(helix):
    for s in np.linspace(-5, 5, 9):
        d1 = derivative(helix.position, s)
        assert np.linalg.norm(d1) == pytest.approx(1.0, abs=1e-9)
        Q = helix.frame(s).rotation
        np.testing.assert_allclose(Q.T @ Q, np.eye(3), atol=1e-14)
        assert np.linalg.det(Q) == pytest.approx(1.0, abs=1e-14)
        np.testing.assert_allclose(Q[:, 0], d1, atol=1e-9)


@pytest.mark.parametrize("helix", [PAPER, Helix(0.4, 0.3), Helix(2.0, -1.5)])
def test_serret_frenet_equations(helix):
    """dQ/ds = Q Omega with Omega = [[0,-c,0],[c,0,-tau],[0,tau,0]] (eq. 11 transposed)."""
    for s in np.linspace(-4, 4, 7):
        pt = helix.frame(s)
        c, _, tau = pt.curvatures
        Omega = np.array([[0, -c, 0], [c, 0, -tau], [0, tau, 0]])
        dQ = derivative(lambda x: helix.frame(x).rotation, s)
        np.testing.assert_allclose(dQ, pt.rotation @ Omega, atol=1e-9)


def test_generic_frenet_matches_analytic_helix():
    helix = Helix(0.7, 1.3)
    for s in np.linspace(-2, 2, 5):
        generic, analytic = Curve.frame(helix, s), helix.frame(s)
        np.testing.assert_allclose(generic.rotation, analytic.rotation, atol=1e-14)
        np.testing.assert_allclose(generic.curvatures, analytic.curvatures, atol=1e-14)
        np.testing.assert_allclose(generic.curvature_rates, 0.0, atol=1e-14)


def test_helix_derivatives_against_fd():
    helix = Helix(0.7, 1.3)
    for order in range(1, 5):
        for s in (-1.0, 0.3, 2.0):
            fd = derivative(lambda x, k=order: helix.derivatives(x, k - 1)[k - 1], s, 1e-3)
            np.testing.assert_allclose(helix.derivatives(s, order)[order], fd, atol=1e-9)


def test_invalid_helix():
    with pytest.raises(InvalidParameter, match="path.radius"):
        Helix(radius=-1.0)


def test_projection_recovers_foot_point(rng):
    for _ in range(50):
        s = rng.uniform(-10, 10)
        pt = PAPER.frame(s)
        q2, q3 = rng.uniform(-0.8, 0.8, 2)  # inside the radius of curvature 1/c = 2
        p = pt.position + q2 * pt.rotation[:, 1] + q3 * pt.rotation[:, 2]
        found = project(PAPER, p, s + rng.uniform(-0.3, 0.3))
        assert found == pytest.approx(s, abs=1e-10)
        pf = PAPER.frame(found)
        assert abs(pf.rotation[:, 0] @ (p - pf.position)) < 1e-12


def test_projection_from_a_far_hint_uses_the_search():
    pt = PAPER.frame(2.0)
    p = pt.position + 0.3 * pt.rotation[:, 1]
    assert project(PAPER, p, 2.0 + 3.5) == pytest.approx(2.0, abs=1e-10)


def test_projection_failure_is_typed():
    class Segment(Curve):
        s_min, s_max, projection_window = 0.0, 1.0, 1.0

        def derivatives(self, s, order):
            return [np.array([s, 0.0, 0.0]), np.array([1.0, 0, 0])] + [np.zeros(3)] * (order - 1)

    with pytest.raises(ProjectionError, match="beyond an end"):
        project(Segment(), np.array([3.0, 1.0, 0.0]), 0.5)
