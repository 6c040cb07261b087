"""The engine cache (pfollow/engines/engine_cache.py): a warm run of an unchanged
configuration reuses the trace and its code and gives the same numbers bit for bit; any
change to what the trace depends on (a value of the configuration, the content of a file it
names) traces anew; an entry that cannot be read is a miss, not a failure."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import RTR_URDF, paper_config_dict

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment, engine_key
from pfollow.simulation import Simulator


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv("PFOLLOW_CACHE_DIR", str(folder))
    return folder


def _config(urdf=RTR_URDF, duration=2.0, **dynamic):
    data = paper_config_dict()
    data["robot"]["urdf"] = str(urdf)
    data["simulation"]["duration"] = duration
    data["simulation"]["engine"] = "compiled"
    data["controller"]["dynamic"].update(dynamic)
    return data


def _run(data, base_dir="."):
    exp = build_experiment(parse_config(data, "t"), base_dir)
    return exp, exp.run(progress=None)


def test_a_warm_run_reuses_the_trace_and_agrees_bit_for_bit(cache):
    _, cold = _run(_config())
    _, warm = _run(_config())
    assert cold.ok and warm.ok
    assert cold.engine.traced and not warm.engine.traced
    assert warm.engine.symbolic_time == 0.0 and warm.engine.cached
    assert warm.engine.model_mismatch == cold.engine.model_mismatch
    for name in ("t", "q", "v", "u", "a_hat", "xi", "theta_dot_ref"):
        np.testing.assert_array_equal(getattr(warm, name), getattr(cold, name), err_msg=name)
    assert len(list((cache / "engines").glob("*.json"))) == 1


def test_a_changed_value_or_file_traces_anew(cache, tmp_path):
    urdf = tmp_path / "rtr.urdf"
    urdf.write_text(RTR_URDF.read_text())
    _, first = _run(_config(urdf))
    _, gain = _run(_config(urdf, Kd=[20.0, 20.0, 20.0]))
    assert first.engine.traced and gain.engine.traced
    assert not np.array_equal(first.u, gain.u)
    # the same configuration, the URDF edited in place: one link heavier
    text = urdf.read_text()
    heavier = text.replace('<mass value="', '<mass value="1', 1)
    assert heavier != text
    urdf.write_text(heavier)
    _, edited = _run(_config(urdf))
    assert edited.engine.traced
    assert not np.array_equal(first.u, edited.u)
    urdf.write_text(text)  # and back: the first entry again
    _, again = _run(_config(urdf))
    assert not again.engine.traced
    np.testing.assert_array_equal(again.u, first.u)


def test_a_broken_entry_is_a_miss(cache):
    _, cold = _run(_config())
    for entry in (cache / "engines").glob("*.json"):
        entry.write_text(entry.read_text()[:40])
    _, broken = _run(_config())
    assert broken.ok and broken.engine.traced
    np.testing.assert_array_equal(broken.u, cold.u)
    for entry in (cache / "engines").glob("*.json"):  # rewritten whole, the library gone
        record = json.loads(entry.read_text())
        for chunk in record["chunks"].values():
            (cache / chunk["file"]).unlink(missing_ok=True)
    _, rebuilt = _run(_config())
    assert rebuilt.ok and rebuilt.engine.traced
    np.testing.assert_array_equal(rebuilt.u, cold.u)


def test_the_virtual_machine_keeps_its_function_too(cache):
    data = _config()
    data["simulation"]["compiler"] = "none"
    _, cold = _run(data)
    _, warm = _run(data)
    assert cold.engine.backend == warm.engine.backend == "casadi-vm"
    assert cold.engine.traced and not warm.engine.traced
    np.testing.assert_array_equal(warm.u, cold.u)
    data["controller"]["dynamic"]["Kd"] = [20.0, 20.0, 20.0]  # another entry, the same code
    _, other = _run(data)
    assert other.engine.traced and not np.array_equal(other.u, cold.u)
    assert len(list((cache / "engines").glob("*.json"))) == 2
    assert len(list((cache / "engines").glob("*.casadi"))) == 1


def test_a_simulator_built_in_python_keeps_nothing(cache):
    exp, _ = _run(_config())
    sim = Simulator(exp.plant, exp.controller, 1e-3, engine="compiled")
    for _ in range(2):
        assert sim.run(exp.q0, 0.2).engine.traced
        sim = Simulator(exp.plant, exp.controller, 1e-3, engine="compiled")


def test_the_key_names_every_file_and_refuses_a_robot_without_one(tmp_path):
    exp, _ = _run(_config(duration=0.01))
    key = engine_key(exp.config, ".", (exp.model, exp.plant.robot))
    assert key == engine_key(exp.config, ".", (exp.model, exp.plant.robot))
    moved = tmp_path / "rtr.urdf"
    moved.write_text(RTR_URDF.read_text() + "\n")
    exp2, _ = _run(_config(moved, duration=0.01))
    assert engine_key(exp2.config, ".", (exp2.model, exp2.plant.robot)) != key
    renamed = _config(duration=0.01)
    renamed["name"], renamed["output"] = "another", {"record_every": 5, "compression": "gzip"}
    exp3, _ = _run(renamed)
    assert engine_key(exp3.config, ".", (exp3.model, exp3.plant.robot)) == key
    longer, _ = _run(_config(duration=0.02))
    assert engine_key(longer.config, ".", (longer.model, longer.plant.robot)) != key
    exp.model.urdf_path = None
    assert engine_key(exp.config, ".", (exp.model, exp.plant.robot)) == ""
