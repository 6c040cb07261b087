"""Rows and in-place buffers (pfollow/engines/rows.py): the sampled evaluation against
CasADi's own map, to the bit."""

import casadi as ca
import numpy as np
import pytest

from pfollow.engines.rows import BufferedFunction, evaluate_samples


def _function():
    t = ca.SX.sym("t")
    return ca.Function("f", [t], [ca.sin(3 * t) * ca.exp(-t), t**3 - 2 * t], ["t"], ["a", "b"])


@pytest.mark.parametrize("n", [0, 1, 5, 1024, 2500])
def test_evaluate_samples_equals_one_map(n):
    f = _function()
    samples = np.random.default_rng(n).uniform(-2.0, 2.0, n)
    got = evaluate_samples(f, samples, chunk=1024)
    assert [len(g) for g in got] == [n, n]
    if n:
        want = [np.asarray(w, float).ravel() for w in f.map(n)(samples[None, :])]
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)  # the same VM, the same bits
        np.testing.assert_allclose(got[1], samples**3 - 2 * samples, rtol=1e-12, atol=1e-15)


def test_evaluate_samples_refuses_non_scalar_functions():
    x = ca.SX.sym("x", 2)
    with pytest.raises(ValueError, match="scalars in and out"):
        evaluate_samples(ca.Function("g", [x], [x]), np.zeros(3))


def test_buffered_function_writes_its_outputs_in_place():
    f = _function()
    buffers = {"t": np.array([0.7])}
    evaluate = BufferedFunction(f, buffers)
    evaluate()
    a, b = (float(v) for v in f(0.7))
    assert buffers["a"][0] == a and buffers["b"][0] == b
    buffers["t"][0] = -1.5
    evaluate()
    assert np.isclose(buffers["b"][0], (-1.5) ** 3 + 3.0, rtol=1e-15)
