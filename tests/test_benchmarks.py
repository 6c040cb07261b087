"""The benchmarks' fused bound measures pfollow's own arithmetic (it cannot drift)."""

import importlib.util

from conftest import ROOT

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment


def _fused_step():
    spec = importlib.util.spec_from_file_location(
        "fused_step", ROOT / "benchmarks" / "fused_step.py"
    )
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_fused_loop_reproduces_pfollow():
    config_path = ROOT / "configs" / "paper" / "linear_one_param.yaml"
    config = load_config(config_path, ["simulation.integrator=euler", "simulation.control=sampled"])
    experiment = build_experiment(config, config_path.parent)
    fused = _fused_step()
    assert fused.check(experiment, steps=500) < 1e-12
    v = fused.run_fused(experiment, 500)[2]
    assert abs(v).max() > 1e-3  # the arm moved: the comparison is not between two rests
