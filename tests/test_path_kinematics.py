"""Path coordinates and the two forms of xi_dot = P p_dot + R (eqs. 19-22)."""

import numpy as np
import pytest
from finite_difference import derivative

from pfollow import Helix, OrthogonalKinematics, PaperKinematics, path_coordinates
from pfollow.path.kinematics import xi_rate

HELIX = Helix()


def _point(s, q2, q3):
    pt = HELIX.frame(s)
    return pt.position + q2 * pt.rotation[:, 1] + q3 * pt.rotation[:, 2]


def test_coordinates_roundtrip(rng):
    for _ in range(20):
        xi = np.array([rng.uniform(-5, 5), *rng.uniform(-0.9, 0.9, 2)])
        coords = path_coordinates(HELIX, _point(*xi), xi[0] + 0.1)
        np.testing.assert_allclose(coords.xi, xi, atol=1e-11)
        assert coords.h == pytest.approx(1 - 0.5 * xi[1], abs=1e-12)


def test_xi_rate_against_fd(rng):
    for _ in range(20):
        xi = np.array([rng.uniform(-5, 5), *rng.uniform(-0.9, 0.9, 2)])
        p, p_dot = _point(*xi), rng.normal(size=3)
        coords = path_coordinates(HELIX, p, xi[0])
        fd = derivative(lambda h: path_coordinates(HELIX, p + h * p_dot, xi[0]).xi, 0.0)
        np.testing.assert_allclose(xi_rate(coords, p_dot), fd, atol=1e-8)
        P = OrthogonalKinematics().matrix(coords)
        np.testing.assert_allclose(P @ p_dot, fd, atol=1e-8)
        assert np.linalg.det(P) == pytest.approx(1 / coords.h, rel=1e-12)


def test_paper_form_is_the_same_relation(rng):
    """With r_dot = T s_dot, eqs. (19)-(21) give the actual xi_dot and the same p_dot_ref."""
    paper, ortho = PaperKinematics(), OrthogonalKinematics()
    for _ in range(20):
        xi = np.array([rng.uniform(-5, 5), *rng.uniform(0.05, 0.9, 2) * rng.choice([-1, 1], 2)])
        coords = path_coordinates(HELIX, _point(*xi), xi[0])
        p_dot = rng.normal(size=3)
        xi_dot = xi_rate(coords, p_dot)
        np.testing.assert_allclose(
            paper.matrix(coords) @ p_dot + paper.drift(coords, xi_dot[0]), xi_dot, atol=1e-12
        )
        w = rng.normal(size=3)
        np.testing.assert_allclose(
            paper.tool_velocity(coords, w), ortho.tool_velocity(coords, w), atol=1e-10
        )
        c = coords.point.curvatures[0]
        assert np.linalg.det(paper.matrix(coords)) == pytest.approx(
            -1 / (c * xi[1]), rel=1e-10
        )  # eq. 26


def test_paper_form_conditioning_blows_up_on_the_path():
    """cond(P_paper) grows like 1/q2 as the tool reaches the path; the orthogonal P stays O(1)."""
    paper, ortho = PaperKinematics(), OrthogonalKinematics()
    conds = []
    for q2 in (1e-1, 1e-2, 1e-3, 1e-4, 1e-5):
        coords = path_coordinates(HELIX, _point(1.0, q2, 0.02), 1.0)
        conds.append((np.linalg.cond(paper.matrix(coords)), np.linalg.cond(ortho.matrix(coords))))
    paper_c, ortho_c = np.array(conds).T
    assert np.all(np.diff(paper_c) > 0)
    assert paper_c[-1] / paper_c[0] > 0.5e4  # 10^4 smaller q2 -> ~10^4 worse conditioning
    assert paper_c[-1] > 1e5
    assert np.all(ortho_c < 1.5) and np.ptp(ortho_c) < 0.1
    assert paper.singularity_margin(path_coordinates(HELIX, _point(1.0, 0.0, 0.02), 1.0)) < 1e-15
