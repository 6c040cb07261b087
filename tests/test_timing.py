import casadi as ca
import numpy as np
import pytest
from finite_difference import derivative

from pfollow import InvalidParameter, Polynomial
from pfollow.path.timing import held_at_ends


def test_paper_laws():
    lin, sq = Polynomial([0, 0.1]), Polynomial([0, 0.1, -0.0001])
    assert lin(37.0) == pytest.approx((3.7, 0.1, 0.0))
    assert sq(50.0) == pytest.approx((5.0 - 0.25, 0.1 - 0.01, -0.0002))


def test_derivatives_against_fd():
    law = Polynomial([0.3, -0.2, 0.05, 0.01, -0.002])
    for t in (0.0, 1.3, 4.0):
        assert law(t).s_dot == pytest.approx(derivative(lambda x: law(x).s, t), abs=1e-9)
        assert law(t).s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t), abs=1e-9)


def test_bad_coefficients():
    with pytest.raises(InvalidParameter, match="^coefficients: "):
        Polynomial([])
    with pytest.raises(InvalidParameter):
        Polynomial([0.0, float("nan")])


from pfollow.path.timing import ConstantSpeed, Quintic, Trapezoidal  # noqa: E402

LAWS = [
    Polynomial([0.3, -0.2, 0.05]),
    ConstantSpeed(0.25, s0=1.0),
    Trapezoidal(2.0, v_max=0.5, a_max=0.4),
    Trapezoidal(0.2, v_max=0.5, a_max=0.4),  # too short to reach v_max: triangular
    Quintic(0.5, 3.0, duration=4.0),
]


@pytest.mark.parametrize("law", LAWS, ids=lambda law: type(law).__name__)
def test_profile_derivatives(law):
    for t in (0.37, 1.3, 2.2, 3.1):
        assert law(t).s_dot == pytest.approx(derivative(lambda x: law(x).s, t, 1e-5), abs=1e-8)
        assert law(t).s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t, 1e-5), abs=1e-6)


def test_trapezoidal_limits_and_end():
    law = Trapezoidal(2.0, v_max=0.5, a_max=0.4)
    ts = np.linspace(0, law.duration + 1, 2001)
    samples = [law(t) for t in ts]
    assert max(x.s_dot for x in samples) == pytest.approx(0.5)
    assert max(abs(x.s_ddot) for x in samples) == pytest.approx(0.4)
    assert law(law.duration + 0.5) == (2.0, 0.0, 0.0)
    tri = Trapezoidal(0.2, v_max=0.5, a_max=0.4)
    assert tri.v_peak == pytest.approx(np.sqrt(0.2 * 0.4)) and tri.t_cruise == pytest.approx(0.0)
    assert tri(tri.duration).s == pytest.approx(0.2)


def test_quintic_is_rest_to_rest():
    law = Quintic(0.5, 3.0, duration=4.0)
    assert law(0.0) == (0.5, 0.0, 0.0) and law(4.0) == (3.0, 0.0, 0.0)
    assert law(2.0).s == pytest.approx(1.75) and law(2.0).s_ddot == pytest.approx(0.0, abs=1e-12)
    for t in (1e-6, 4.0 - 1e-6):
        assert abs(law(t).s_dot) < 1e-9 and abs(law(t).s_ddot) < 1e-4


def test_profile_validation():
    with pytest.raises(InvalidParameter, match="^v_max: "):
        Trapezoidal(1.0, v_max=0.0, a_max=1.0)
    with pytest.raises(InvalidParameter, match="^duration: "):
        Quintic(0.0, 1.0, duration=-1.0)


SYMBOLIC_LAWS = {
    "polynomial": Polynomial([0.3, -0.2, 0.05, 0.01, -0.002]),
    "constant-speed": ConstantSpeed(-0.07, 1.5),
    "trapezoidal": Trapezoidal(2.0, 0.5, 0.8, s0=0.25),
    "triangular": Trapezoidal(0.1, 0.5, 0.8),  # v_max is never reached
    "quintic": Quintic(0.5, 2.5, 4.0),
}


@pytest.mark.parametrize("name", SYMBOLIC_LAWS)
def test_symbolic_form_is_the_law(name):
    """s_d, s_d' and s_d'' of the compiled engine (expression + automatic differentiation)
    equal the law's own, before the start, across every switching time and after the end."""
    law = SYMBOLIC_LAWS[name]
    t = ca.SX.sym("t")
    f = ca.Function("sd", [t], list(law.symbolic(t)))
    for tt in np.linspace(-1.0, 9.0, 157):
        got = [float(x) for x in f(tt)]
        assert got == pytest.approx(tuple(law(float(tt))), abs=1e-12), tt


def test_held_at_ends():
    """s_d = 0.5 t on [0, 2] m: held at 0 before t = 0 and at 2 after t = 4 s; at the ends
    themselves the law's own rate (the walk's dq/ds at a finite path's end is the path's: held
    there, it was 0 and toppra's last interval bent)."""
    law = ConstantSpeed(0.5)
    t = ca.SX.sym("t")
    f = ca.Function("sd", [t], list(held_at_ends(law.symbolic(t), 0.0, 2.0)))
    expected = {-1.0: (0.0, 0.0, 0.0), 0.0: (0.0, 0.5, 0.0), 0.5: (0.25, 0.5, 0.0),
                3.9: (1.95, 0.5, 0.0), 4.0: (2.0, 0.5, 0.0), 4.001: (2.0, 0.0, 0.0),
                7.0: (2.0, 0.0, 0.0)}  # fmt: skip
    for tt, sample in expected.items():
        assert [float(x) for x in f(tt)] == pytest.approx(sample, abs=1e-15)
