"""Curves: the helix of eq. (60), its Serret-Frenet frame (eqs. 7-11) and the projection."""

import itertools
import math

import casadi as ca
import numpy as np
import pytest
from finite_difference import derivative, frame_equation_errors

from pfollow import InvalidParameter, ProjectionError
from pfollow.path.curves import (
    Circle,
    Helix,
    Line,
    ParallelTransport,
    Placed,
    Spline,
    project,
    rotation_matrix,
)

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


def test_frenet_frame_from_ad_is_the_helix_closed_form():
    """T = (-a sin, a cos, b)/L, N = (-cos, -sin, 0), B = (b sin, -b cos, a)/L, c = a/L^2,
    tau = b/L^2, constant: the frame by automatic differentiation of r(s) against it."""
    a, pitch = 0.7, 1.3
    b = pitch / (2 * math.pi)
    L = math.hypot(a, b)
    helix = Helix(a, pitch)
    for s in np.linspace(-2, 2, 5):
        sn, cs = math.sin(s / L), math.cos(s / L)
        T, N, B = (
            np.array([-a * sn, a * cs, b]) / L,
            [-cs, -sn, 0],
            np.array([b * sn, -b * cs, a]) / L,
        )
        pt = helix.frame(s)
        np.testing.assert_allclose(pt.rotation, np.column_stack((T, N, B)), atol=1e-14)
        np.testing.assert_allclose(pt.curvatures, (a / L**2, 0.0, b / L**2), atol=1e-14)
        np.testing.assert_allclose(pt.curvature_rates, 0.0, atol=1e-14)


def test_helix_derivatives_against_fd():
    helix = Helix(0.7, 1.3)
    for order in range(1, 5):
        for s in (-1.0, 0.3, 2.0):
            fd = derivative(lambda x, k=order: helix.derivatives(x, k - 1)[k - 1], s, 1e-3)
            np.testing.assert_allclose(helix.derivatives(s, order)[order], fd, atol=1e-9)


def test_invalid_helix():
    with pytest.raises(InvalidParameter, match="^radius: "):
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


def test_finite_curve_extends_along_its_end_tangents():
    """A tool past the end of a segment projects onto the tangent extension: s > s_max."""
    line = Line([0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    assert project(line, np.array([3.0, 1.0, 0.0]), 0.5) == pytest.approx(3.0, abs=1e-12)
    assert project(line, np.array([-0.5, 0.2, 0.0]), 0.5) == pytest.approx(-0.5, abs=1e-12)
    spline = Spline(np.c_[np.linspace(0, 2, 7), np.sin(np.linspace(0, 2, 7)), np.zeros(7)])
    end = spline.frame(spline.s_max)
    past = spline.frame(spline.s_max + 0.3)
    np.testing.assert_allclose(past.position, end.position + 0.3 * end.rotation[:, 0], atol=1e-12)
    np.testing.assert_allclose(past.rotation, end.rotation, atol=1e-15)
    assert past.curvatures == (0.0, 0.0, 0.0)


def test_projection_failure_is_typed():
    """At the centre of a circle every point of it is a foot point: no minimum to converge to."""
    with pytest.raises(ProjectionError, match="centre of curvature"):
        project(Circle(0.5), np.array([0.0, 0.0, 0.0]), 0.2)


SPLINE = Spline(
    np.c_[np.linspace(0, 3, 8), np.sin(2 * np.linspace(0, 3, 8)), 0.2 * np.linspace(0, 3, 8)]
)
SPLINE_CUBIC = Spline(np.c_[[0, 1, 2, 3, 4], [0, 1, 0, -1, 0], [0, 0.5, 1.0, 0.5, 0]])
CURVES = {
    "helix": PAPER,
    "circle": Circle(0.7),
    "line": Line([0.1, -0.2, 0.3], [1.0, 0.5, 1.2]),
    "spline5": SPLINE,
    "spline3": SPLINE_CUBIC,
    "placed_helix": Placed(Helix(0.4, 0.3), origin=[0.5, 0.1, 0.2], rotation=[0.3, -0.2, 1.0]),
}


def _samples(curve, n=6):
    lo = curve.s_min if np.isfinite(curve.s_min) else -4.0
    hi = curve.s_max if np.isfinite(curve.s_max) else 4.0
    return np.linspace(lo + 0.07 * (hi - lo), hi - 0.07 * (hi - lo), n)


@pytest.mark.parametrize("name", sorted(CURVES))
def test_arc_length_parametrisation(name):
    """|r'(s)| = 1, and a fine polyline's length agrees with s (to its own O(h^2) error)."""
    curve = CURVES[name]
    for s in _samples(curve):
        assert np.linalg.norm(curve.derivatives(s, 1)[1]) == pytest.approx(1.0, abs=1e-9)
        fd = derivative(curve.position, s, 1e-4)
        np.testing.assert_allclose(curve.derivatives(s, 1)[1], fd, atol=1e-9)
    a, b = _samples(curve, 2)
    grid = np.linspace(a, b, 4001)
    pts = np.array([curve.position(x) for x in grid])
    assert np.linalg.norm(np.diff(pts, axis=0), axis=1).sum() == pytest.approx(b - a, rel=1e-6)


def test_spline_length_is_accurate_to_1e9():
    from scipy.integrate import quad

    g = SPLINE._g
    exact, _ = quad(
        lambda u: np.linalg.norm(g(u, 1)),
        SPLINE._knots[0],
        SPLINE._knots[-1],
        limit=400,
        epsabs=1e-14,
        epsrel=1e-14,
    )
    assert SPLINE.s_max == pytest.approx(exact, rel=1e-9)


@pytest.mark.parametrize("name", ["spline5", "spline3"])
def test_spline_table_is_the_chord_spline_by_arc_length(name, rng):
    """r(s) (the quintic table in s) against g(u(s)), u(s) inverting the arc length by
    scipy's adaptive quadrature, between the table's samples; and |r'(s)| = 1."""
    from scipy.integrate import quad

    curve = CURVES[name]
    g, t = curve._g, curve._g.t
    for s in rng.uniform(0.0, curve.s_max, 20):
        u = float(curve.parameter(s))
        edges = [x for x in np.unique(t) if x < u] + [u]  # one polynomial piece at a time
        length = sum(
            quad(lambda x: np.linalg.norm(g(x, 1)), a, b, epsabs=1e-14, epsrel=1e-12)[0]
            for a, b in itertools.pairwise(edges)
        )
        assert length == pytest.approx(s, abs=1e-11)
        np.testing.assert_allclose(curve.position(s), g(u), atol=1e-10)
        assert np.linalg.norm(curve.derivatives(s, 1)[1]) == pytest.approx(1.0, abs=1e-7)


@pytest.mark.parametrize("name", ["spline5", "spline3"])
def test_spline_derivatives(name):
    curve = CURVES[name]
    for s in _samples(curve):
        for k in range(1, 4 if curve.degree == 5 else 3):
            fd = derivative(lambda x, k=k: curve.derivatives(x, k - 1)[k - 1], s, 1e-4)
            np.testing.assert_allclose(curve.derivatives(s, k)[k], fd, atol=1e-7)


@pytest.mark.parametrize("name", ["helix", "circle", "spline5", "placed_helix"])
def test_frenet_frame_equations(name):
    for s in _samples(CURVES[name]):
        frame_err, rate_err = frame_equation_errors(CURVES[name], s)
        assert frame_err < 1e-8 and rate_err < 1e-6


@pytest.mark.parametrize("name", sorted(CURVES))
def test_parallel_transport_frame_equations(name):
    """Bishop: dT/ds = k1 M1 + k2 M2, dM1/ds = -k1 T, dM2/ds = -k2 T (no twist)."""
    curve = ParallelTransport(CURVES[name])
    for s in _samples(curve):
        Q = curve.frame(s).rotation
        np.testing.assert_allclose(Q.T @ Q, np.eye(3), atol=1e-12)
        frame_err, rate_err = frame_equation_errors(curve, s)
        assert frame_err < 1e-7 and rate_err < 1e-6


def test_bishop_frame_on_the_helix_turns_at_minus_tau():
    """M1 = cos(phi) N + sin(phi) B with phi' = -tau: the closed form of the Bishop frame."""
    bishop = ParallelTransport(PAPER)
    for s in (-3.0, 0.0, 1.7, 6.2):
        Q, F = bishop.frame(s).rotation, PAPER.frame(s).rotation
        phi = np.arctan2(Q[:, 1] @ F[:, 2], Q[:, 1] @ F[:, 1])
        assert phi == pytest.approx(-0.5 * s, abs=1e-9)


def test_frenet_on_a_straight_line_names_the_parallel_frame():
    with pytest.raises(InvalidParameter, match="path.frame: parallel"):
        CURVES["line"].frame(0.5)
    with pytest.raises(InvalidParameter, match="path.frame: parallel"):
        Spline(np.c_[np.linspace(0, 4, 9), np.zeros(9), np.zeros(9)]).check_frame()


@pytest.mark.parametrize("name", ["spline5", "placed_helix", "line"])
def test_projection_on_general_curves(name, rng):
    curve = ParallelTransport(CURVES[name])
    for s in _samples(curve):
        Q = curve.frame(s).rotation
        p = curve.position(s) + Q[:, 1:] @ rng.uniform(-0.05, 0.05, 2)
        assert project(curve, p, s + 0.02) == pytest.approx(s, abs=1e-9)


def test_placement():
    inner = Helix(0.4, 0.3)
    placed = CURVES["placed_helix"]
    R = rotation_matrix([0.3, -0.2, 1.0])
    for s in (-1.0, 0.5):
        np.testing.assert_allclose(
            placed.position(s), R @ inner.position(s) + [0.5, 0.1, 0.2], atol=1e-14
        )
        np.testing.assert_allclose(
            placed.frame(s).rotation, R @ inner.frame(s).rotation, atol=1e-14
        )
    with pytest.raises(InvalidParameter, match="^rotation: "):
        rotation_matrix([[1, 0, 0], [0, 1, 0], [0, 0, -1]])


SYMBOLIC_CURVES = {
    "helix": Helix(0.45, 0.2),
    "circle": Circle(2.0),
    "placed helix": Placed(Helix(0.4, -0.2), [0.1, -0.2, 0.35], [0.3, -0.2, 1.1]),
}


@pytest.mark.parametrize("name", SYMBOLIC_CURVES)
def test_symbolic_frame_is_the_frame(name):
    """The compiled engine's frame (r(s) by expression, the rest by automatic
    differentiation) equals the curve's own, curvatures and their rates included."""
    curve = SYMBOLIC_CURVES[name]
    s = ca.SX.sym("s")
    pt = curve.symbolic_frame(s)
    f = ca.Function(
        "frame", [s], [pt.position, pt.rotation, ca.vertcat(*pt.curvatures),
                       ca.vertcat(*pt.curvature_rates)]
    )  # fmt: skip
    for sv in np.linspace(-3.0, 7.0, 11):
        ref = curve.frame(float(sv))
        r, Q, k, dk = (np.asarray(x, float) for x in f(sv))
        np.testing.assert_allclose(r.ravel(), ref.position, atol=1e-14)
        np.testing.assert_allclose(Q, ref.rotation, atol=1e-14)
        np.testing.assert_allclose(k.ravel(), ref.curvatures, atol=1e-14)
        np.testing.assert_allclose(dk.ravel(), ref.curvature_rates, atol=1e-14)


def test_symbolic_derivatives_extend_a_finite_curve():
    """Beyond a line's ends, r continues along the end tangent and higher derivatives are
    zero, as Curve.derivatives does."""
    line = Line([0.2, -0.1, 0.3], [1.0, 0.5, 0.3])
    s = ca.SX.sym("s")
    f = ca.Function("d", [s], line.symbolic_derivatives(s, 3))
    for sv in (-0.7, 0.0, 0.4, line.s_max, line.s_max + 1.3):
        for got, ref in zip(f(sv), line.derivatives(sv, 3), strict=True):
            np.testing.assert_allclose(np.asarray(got, float).ravel(), ref, atol=1e-15)


def test_a_csv_of_points_reads_its_header_and_refuses_a_bad_row(tmp_path):
    """A header row is skipped; a later row that is not three numbers is refused naming
    ``points``, the file and the row (it raised TypeError: the file's path was given as the
    parameter's name)."""
    good = tmp_path / "points.csv"
    good.write_text("x,y,z\n0,0,0\n1,1,0\n2,0,0\n3,1,0.5\n")
    assert Spline.from_csv(good).s_max > 3.0
    bad = tmp_path / "bad.csv"
    bad.write_text("x,y,z\n0,0,0\n1,a,0\n2,0,0\n3,1,0\n")
    with pytest.raises(InvalidParameter, match=r"bad.csv': row 3 is not three numbers") as info:
        Spline.from_csv(bad)
    assert info.value.names == ("points",)
