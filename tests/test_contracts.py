"""One contract test per extension point, run over every kind the registry holds
(:mod:`pfollow.schema`): a kind registered without an example here fails the first test, so
no shipped implementation skips its contract.

- paths: unit speed, the frame equations dQ/ds = Q Omega and the curvature rates by finite
  differences, and the symbolic frame equal to the numeric one;
- timing laws: s_dot and s_ddot by finite differences, the symbolic form equal;
- dynamic laws: the symbolic torque and estimate rate (the compiled engine's) equal to the
  numeric ones (the Pinocchio engine's) at random states.
"""

import casadi as ca
import numpy as np
import pytest
from conftest import ROOT, random_rtr_state
from finite_difference import derivative, frame_equation_errors

from pfollow import Helix, KinematicController, ParallelTransport, Polynomial
from pfollow.engines.arm import SymbolicArm
from pfollow.exceptions import NoSymbolicForm
from pfollow.schema import BuildContext, kinds

EXAMPLES = {
    "path": {
        "helix": {"radius": 0.7, "pitch": 0.5},
        "circle": {"radius": 0.6},
        "line": {"start": [0.1, -0.2, 0.3], "end": [1.0, 0.5, 1.2]},
        "spline": {"points": [[1, 0, 0], [0.8, 0.6, 0.1], [0.3, 0.9, 0.25], [-0.2, 0.9, 0.4],
                              [-0.6, 0.6, 0.5], [-0.8, 0.1, 0.55]]},
    },
    "timing": {
        "polynomial": {"coefficients": [0.1, 0.2, -0.01]},
        "constant_speed": {"speed": 0.3, "s0": 0.2},
        "trapezoidal": {"distance": 1.0, "v_max": 0.4, "a_max": 0.5},
        "quintic": {"s1": 1.5, "duration": 4.0},
    },
    "controller.dynamic": {
        "non_adaptive": {"Kd": [10.0, 20.0, 30.0], "backstepping": True},
        "adaptive": {"unknown": ["link3"], "Gamma": 2.0, "initial_estimates": "nominal"},
        "robust": {"unknown": ["link2.m"], "Gamma": 1.0, "Ks": 3.0, "boundary_layer": 0.05},
    },
}  # fmt: skip


def _build(family: str, name: str, model=None):
    kind = kinds(family)[name]
    section = kind.schema.model_validate({"kind": name, **EXAMPLES[family][name]})
    return kind.build(section, BuildContext(ROOT, model))


@pytest.mark.parametrize("family", sorted(EXAMPLES))
def test_every_registered_kind_has_a_contract_example(family):
    assert set(kinds(family)) == set(EXAMPLES[family])


@pytest.mark.parametrize("name", sorted(EXAMPLES["path"]))
def test_path_contract(name):
    curve = _build("path", name)
    if name == "line":  # no curvature: the parallel-transport frame
        curve = ParallelTransport(curve)
    lo = curve.s_min if np.isfinite(curve.s_min) else -2.0
    hi = curve.s_max if np.isfinite(curve.s_max) else 2.0
    samples = np.linspace(lo + 0.1 * (hi - lo), hi - 0.1 * (hi - lo), 5)
    for s in samples:
        assert np.linalg.norm(curve.derivatives(s, 1)[1]) == pytest.approx(1.0, abs=1e-9)
        frame_error, rate_error = frame_equation_errors(curve, s)
        assert frame_error < 1e-7 and rate_error < 1e-6, (s, frame_error, rate_error)
    try:
        sym = ca.SX.sym("s")
        pt = curve.symbolic_frame(sym)
    except NoSymbolicForm:
        return  # runs on the Pinocchio engine only (docs/extending.md)
    f = ca.Function("frame", [sym], [pt.position, pt.rotation, ca.vertcat(*pt.curvatures)])
    for s in samples:
        r, Q, k = (np.asarray(x, float) for x in f(s))
        ref = curve.frame(float(s))
        np.testing.assert_allclose(r.ravel(), ref.position, atol=1e-12)
        np.testing.assert_allclose(Q, ref.rotation, atol=1e-12)
        np.testing.assert_allclose(k.ravel(), ref.curvatures, atol=1e-12)


@pytest.mark.parametrize("name", sorted(EXAMPLES["timing"]))
def test_timing_contract(name):
    law = _build("timing", name)
    t_sym = ca.SX.sym("t")
    f = ca.Function("law", [t_sym], list(law.symbolic(t_sym)))
    for t in (0.3, 1.1, 2.7):  # inside the pieces of the piecewise laws
        sample = law(t)
        assert sample.s_dot == pytest.approx(derivative(lambda x: law(x).s, t, 1e-4), abs=1e-8)
        assert sample.s_ddot == pytest.approx(derivative(lambda x: law(x).s_dot, t, 1e-4), abs=1e-7)
        np.testing.assert_allclose([float(x) for x in f(t)], sample, atol=1e-12)


@pytest.mark.parametrize("name", sorted(EXAMPLES["controller.dynamic"]))
def test_dynamic_law_contract(name, rtr, rng):
    """The two forms of a dynamic law (numeric for the Pinocchio engine, symbolic for the
    compiled one) give the same torque and estimate rate."""
    law = _build("controller.dynamic", name, rtr)
    kinematic = KinematicController(rtr, Helix(), Polynomial([0, 0.1]), Kp=0.5)
    arm = SymbolicArm(rtr)
    k = law.n_estimates
    t, s = ca.SX.sym("t"), ca.SX.sym("s")
    q, v, a = ca.SX.sym("q", 3), ca.SX.sym("v", 3), ca.SX.sym("a", k)
    ref = kinematic.symbolic(arm, t, q, v, s)
    u, rate = law.symbolic(arm, q, v, ref, a)
    f = ca.Function("law", [t, q, v, a, s], [u, rate])
    for _ in range(4):
        qn, vn = random_rtr_state(rng)
        a_hat = law.initial_estimates() + rng.normal(scale=0.1, size=k)
        numeric = kinematic.reference(0.5, qn, vn, 0.0)
        u_num, rate_num = law.torque(qn, vn, numeric, a_hat)
        u_sym, rate_sym = (np.asarray(x, float).ravel() for x in f(0.5, qn, vn, a_hat, numeric.s))
        np.testing.assert_allclose(u_sym, u_num, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(rate_sym, rate_num, rtol=1e-9, atol=1e-9)
