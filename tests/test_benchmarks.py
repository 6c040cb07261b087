"""The benchmarks' fused bound measures pfollow's own arithmetic (it cannot drift), and the
mutation list applies to the code as it is (a stale mutation measures nothing)."""

import importlib.util

from conftest import ROOT

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment


def _benchmark(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fused_loop_reproduces_pfollow():
    config_path = ROOT / "configs" / "paper" / "linear_one_param.yaml"
    config = load_config(config_path, ["simulation.integrator=euler", "simulation.control=sampled"])
    experiment = build_experiment(config, config_path.parent)
    fused = _benchmark("fused_step")
    assert fused.check(experiment, steps=500) < 1e-12
    v = fused.run_fused(experiment, 500)[2]
    assert abs(v).max() > 1e-3  # the arm moved: the comparison is not between two rests


def test_every_mutation_applies_to_the_code_once():
    """Each mutation of benchmarks/mutations.py finds its text exactly once in its module, and
    names test modules that exist."""
    mutations = _benchmark("mutations")
    assert len(mutations.MUTATIONS) >= 20
    for m in mutations.MUTATIONS:
        assert (ROOT / m.file).read_text().count(m.old) == 1, m.name
        assert m.old != m.new, m.name
        for test in m.tests.split():
            assert (ROOT / test).is_file(), (m.name, test)
