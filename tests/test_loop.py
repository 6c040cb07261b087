"""The loop's parts that both engines share (pfollow.engines.loop): the integrators against
closed forms, each part on numbers and on CasADi expressions alike (the compiled engine's
trace and the pinocchio engine's numbers use the same code), the health check's cases and
its typed errors."""

import math

import casadi as ca
import numpy as np
import pytest

from pfollow.engines.loop import (
    NUMERIC,
    check_state,
    count_events,
    diverged,
    euler_step,
    rk4_step,
    warm_start,
)
from pfollow.engines.stability import MAX_JOINT_SPEED
from pfollow.exceptions import Diverged, NonFiniteState


def _add(q, dq):
    return q + dq


def test_rk4_is_the_classical_method_on_the_harmonic_oscillator():
    """q'' = -q with a' = q (the controller's state driven by the arm's): one RK4 step of
    (q, v, a) multiplies it by the degree-4 Taylor polynomial of exp(h A),
    A = [[0, 1, 0], [-1, 0, 0], [1, 0, 0]], in every component, the state's rate too."""
    h = 0.1
    A = np.array([[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    T = sum(np.linalg.matrix_power(h * A, k) / math.factorial(k) for k in range(5))
    q, v, a = np.array([0.7]), np.array([-0.2]), np.array([0.4])

    def slopes(t, qq, vv, aa):
        return -qq, qq

    q1, v1, a1 = rk4_step(h, 0.0, q, v, a, -q, q, slopes, _add)
    np.testing.assert_allclose(np.r_[q1, v1, a1], T @ [0.7, -0.2, 0.4], rtol=0, atol=1e-15)


def test_euler_is_semi_implicit():
    q1, v1, a1 = euler_step(0.1, np.array([1.0]), np.array([2.0]), np.array([3.0]),
                            np.array([-4.0]), np.array([5.0]), _add)  # fmt: skip
    assert (v1[0], q1[0], a1[0]) == (2.0 - 0.4, 1.0 + 0.1 * 1.6, 3.5)


def test_each_part_is_the_same_on_numbers_and_expressions(rng):
    """The same code traced as CasADi expressions and run on numpy gives identical numbers."""
    n = 3
    q, v, a = (ca.SX.sym(x, n) for x in "qva")
    acc, rate, t = ca.SX.sym("acc", n), ca.SX.sym("rate", n), ca.SX.sym("t")

    def slopes(tt, qq, vv, aa):
        return -qq * tt + vv, aa * vv

    f = ca.Function("f", [t, q, v, a, acc, rate],
                    [*rk4_step(1e-2, t, q, v, a, acc, rate, slopes, _add),
                     *euler_step(1e-2, q, v, a, acc, rate, _add)])  # fmt: skip
    x = [0.3, *(rng.normal(size=n) for _ in range(5))]
    numbers = [*rk4_step(1e-2, *x, slopes, _add), *euler_step(1e-2, *x[1:], _add)]
    for symbolic, numeric in zip(f(*x), numbers, strict=True):
        np.testing.assert_array_equal(np.array(symbolic).ravel(), numeric)
    assert warm_start(1.5, 0.25, 0.1) == 1.5 + 0.25 * 0.1


@pytest.mark.parametrize(
    ("v", "bad"),
    [([0.1, -0.2], False), ([math.nan, 0.0], True), ([math.inf, 0.0], True),
     ([0.0, -1.01 * MAX_JOINT_SPEED], True), ([0.0, MAX_JOINT_SPEED], False)],
)  # fmt: skip
def test_the_health_check_on_numbers_and_expressions(v, bad):
    q, a = np.zeros(2), np.zeros(1)
    assert bool(diverged(q, np.array(v), a, NUMERIC)) is bad
    sq, sv, sa = ca.SX.sym("q", 2), ca.SX.sym("v", 2), ca.SX.sym("a", 1)
    f = ca.Function("f", [sq, sv, sa], [diverged(sq, sv, sa)])
    assert bool(float(f(q, v, a))) is bad
    assert bool(diverged(np.array([math.nan, 0.0]), np.zeros(2), a, NUMERIC))


def test_check_state_raises_the_typed_errors(rtr):
    cause = lambda: "likely cause: test"  # noqa: E731
    check_state(rtr, 1.0, np.zeros(3), np.ones(3), np.zeros(0), cause)
    with pytest.raises(NonFiniteState, match="NaN or infinite") as info:
        check_state(rtr, 1.0, np.zeros(3), np.array([0, math.nan, 0]), np.zeros(0), cause)
    assert info.value.time == 1.0
    v = np.array([0.0, 0.0, 2 * MAX_JOINT_SPEED])
    with pytest.raises(Diverged, match=f"joint {rtr.velocity_names[2]!r}.*likely cause: test"):
        check_state(rtr, 2.0, np.zeros(3), v, np.zeros(0), cause)


def test_event_counting_on_numbers_and_expressions():
    count, first = np.array([0.0, 2.0, 1.0]), np.array([-1.0, 0.5, -1.0])
    flag = np.array([1.0, 1.0, 0.0])
    c, f = count_events(count, first, flag, 0.75, NUMERIC)
    np.testing.assert_array_equal(c, [1.0, 3.0, 1.0])
    np.testing.assert_array_equal(f, [0.75, 0.5, -1.0])
    sc, sf, sflag, st = ca.SX.sym("c", 3), ca.SX.sym("f", 3), ca.SX.sym("g", 3), ca.SX.sym("t")
    fn = ca.Function("e", [sc, sf, sflag, st], list(count_events(sc, sf, sflag, st)))
    for symbolic, numeric in zip(fn(count, first, flag, 0.75), (c, f), strict=True):
        np.testing.assert_array_equal(np.array(symbolic).ravel(), numeric)
