"""Constants lifted to inputs: the same values as baked in, the same structure."""

import casadi as ca
import numpy as np

from pfollow.constants import constant, lift_constants


def test_outside_a_lift_a_constant_is_its_value():
    value = np.array([[2.0, 0.0], [0.0, 3.0]])
    out = constant(value, "Kd")
    assert isinstance(out, ca.DM)
    np.testing.assert_array_equal(np.asarray(out), value)


def test_a_lifted_constant_keeps_its_zeros_and_its_value():
    rng = np.random.default_rng(3)
    value = np.diag([2.0, 5.0, 0.5])
    x = ca.SX.sym("x", 3)
    baked = ca.Function("baked", [x], [constant(value, "Kd") @ x])
    with lift_constants() as lifted:
        K = constant(value, "Kd")
        again = constant(value, "Kd")  # the same object: the same symbol
        expr = K @ x
    assert ca.is_equal(again, K) and lifted.names == ["Kd"]
    assert lifted.symbols.numel() == 3  # the diagonal only
    np.testing.assert_array_equal(lifted.values, [2.0, 5.0, 0.5])
    assert ca.SX(K)[0, 1].is_zero()  # off-diagonal zeros stay literal
    lifted_fn = ca.Function("lifted", [x, lifted.symbols], [expr])
    assert lifted_fn.n_instructions() <= baked.n_instructions() + 3  # three symbol reads
    for _ in range(5):
        arg = rng.normal(size=3)
        np.testing.assert_allclose(
            np.asarray(lifted_fn(arg, lifted.values)).ravel(), value @ arg, rtol=1e-15
        )
        # other numbers with the same zero pattern, through the same function
        other = np.array([7.0, 1.0, 4.0])
        np.testing.assert_allclose(
            np.asarray(lifted_fn(arg, other)).ravel(), other * arg, rtol=1e-15
        )


def test_equal_values_in_different_objects_are_different_inputs():
    with lift_constants() as lifted:
        constant(np.ones(2), "a")
        constant(np.ones(2), "a")
    assert lifted.symbols.numel() == 4 and lifted.names == ["a", "a"]


def test_lifts_do_not_leak():
    with lift_constants():
        pass
    assert isinstance(constant(1.0, "x"), ca.DM)


def test_a_lifted_value_is_recognised():
    from pfollow.constants import lifted_value

    value = np.arange(3.0)
    with lift_constants():
        symbol = constant(value, "pi")
        np.testing.assert_array_equal(lifted_value(symbol), value)
        assert lifted_value(ca.SX.sym("x", 3)) is None
    assert lifted_value(symbol) is None


def test_the_pinocchio_engine_still_measures_m_c_g_for_the_models_parameters():
    """The computed-torque law on the model's (lifted) parameters is M a + C v + g from
    Pinocchio's crba, Coriolis and gravity, not the regressor."""
    from conftest import PAPER_CONFIGS

    from pfollow.engines.evaluators import ControllerFunctions
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    path = PAPER_CONFIGS / "non_adaptive.yaml"
    exp = build_experiment(load_config(path), path.parent)
    functions = ControllerFunctions(exp.simulator.controller, exp.simulator.plant)
    assert not functions.dynamic.uses_regressor
    assert "M" in functions.dynamic.measurement.views
