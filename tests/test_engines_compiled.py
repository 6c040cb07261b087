"""The compiled engine against the Pinocchio engine: same samples, same failures."""

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import PAPER_CONFIGS, ROOT

from pfollow import Diverged, SingularConfiguration, load_recording
from pfollow.engines import codegen
from pfollow.engines.events import JOINT_EVENTS
from pfollow.exceptions import EngineError, ModelError
from pfollow.io.config import ConfigError, load_config
from pfollow.io.experiment import build_experiment

CONFIGS = sorted(p for p in (ROOT / "configs").glob("*/*.yaml") if p.parent.name != "sweeps")


def _pinocchio_only(path: Path) -> bool:
    """A config whose plant only the pinocchio engine steps: MuJoCo or a drive."""
    plant = yaml.safe_load(path.read_text()).get("plant") or {}
    drive = ("sensors", "delay_samples", "actuator")
    return plant.get("physics") == "mujoco" or any(plant.get(k) for k in drive)


PINOCCHIO_ONLY = [p for p in CONFIGS if _pinocchio_only(p)]
CONFIGS = [p for p in CONFIGS if not _pinocchio_only(p)]
SERIES = ("q", "v", "a_hat", "u", "xi", "xi_d", "theta_dot_ref", "p", "r", "rotation",
          "orientation_error")  # fmt: skip


def both(path: Path, overrides=(), duration: float = 2.0):
    """(pinocchio result, compiled result) of ``path`` with ``overrides``."""
    results = []
    for engine in ("pinocchio", "compiled"):
        sets = [f"simulation.duration={duration}", f"simulation.engine={engine}", *overrides]
        results.append(build_experiment(load_config(path, sets), path.parent).run())
    return results


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_engines_agree_on_every_config(path):
    """Every shipped config: q, v, a_hat (and every other series) to 1e-8 over 2 s (20 s on
    the paper's helix; benchmarks/engine_agreement.py runs the full durations)."""
    ref, fast = both(path, duration=20.0 if path.parent.name == "paper" else 2.0)
    assert fast.engine.name == "compiled" and ref.engine.name == "pinocchio"
    assert fast.engine.handovers == 0  # the native projection always converged
    assert (fast.status, len(fast.t)) == (ref.status, len(ref.t)) == ("complete", len(ref.t))
    np.testing.assert_array_equal(fast.t, ref.t)
    for key in SERIES:
        np.testing.assert_allclose(getattr(fast, key), getattr(ref, key), rtol=0, atol=1e-8)
    assert np.ptp(ref.q, axis=0).max() > 1e-3  # the arm moved
    if ref.a_hat.size:
        assert np.ptp(ref.a_hat, axis=0).max() > 1e-6  # the estimates moved
    for event in JOINT_EVENTS:
        if getattr(ref, event.flags) is not None:
            np.testing.assert_array_equal(getattr(fast, event.flags), getattr(ref, event.flags))
            np.testing.assert_allclose(getattr(fast, event.time), getattr(ref, event.time))


@pytest.mark.parametrize("path", PINOCCHIO_ONLY, ids=lambda p: p.stem)
def test_a_config_only_the_pinocchio_engine_steps_is_refused_by_the_compiled_one(path):
    """MuJoCo and a drive run on the pinocchio engine: ``auto`` selects it and says why,
    ``compiled`` is one line naming simulation.engine."""
    with pytest.raises(ConfigError, match="simulation.engine: 'compiled' does not step a"):
        build_experiment(load_config(path, ["simulation.engine=compiled"]), path.parent)
    exp = build_experiment(load_config(path, ["simulation.duration=0.01"]), path.parent)
    res = exp.run(progress=None)
    assert res.engine.name == "pinocchio" and "the pinocchio engine steps" in res.engine.fallback


def test_virtual_machine_gives_the_same_run():
    path = PAPER_CONFIGS / "linear_two_params.yaml"
    sets = ["simulation.integrator=euler", "simulation.control=sampled"]
    c = both(path, sets)[1]
    vm = build_experiment(
        load_config(
            path,
            [
                *sets,
                "simulation.duration=2",
                "simulation.engine=compiled",
                "simulation.compiler=none",
            ],
        ),
        path.parent,
    ).run()
    assert c.engine.backend == "c" and vm.engine.backend == "casadi-vm"
    np.testing.assert_allclose(vm.q, c.q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(vm.a_hat, c.a_hat, rtol=0, atol=1e-10)


def test_torque_limits_saturate_alike():
    """UR5 with tight torque limits: the same saturated samples and times per joint."""
    path = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    ref, fast = both(path, ["plant.torque_limits=[60, 60, 10]"], duration=1.0)
    assert ref.saturated.any()
    np.testing.assert_array_equal(fast.saturated, ref.saturated)
    np.testing.assert_allclose(fast.saturation_time, ref.saturation_time)
    np.testing.assert_allclose(fast.saturation_start, ref.saturation_start)


NUMBER = re.compile(r"-?\d+(\.\d*)?(e[-+]?\d+)?")
EULER = ["simulation.integrator=euler", "simulation.control=sampled"]
FAILURES = {
    # dt Kd far above the arm's inertia: the damping loop of semi-implicit Euler diverges;
    # a joint passes 1e3 rad/s at 7 ms, before the foot point is lost (at 9 ms)
    "diverging": (["controller.dynamic.Kd=50000", *EULER], Diverged, 0.007),
    # the tool starts where J is singular (sin q3 = 0)
    "singular-J": (["simulation.q0=[0.0, -0.9, 0.0]"], SingularConfiguration, 0.0),
}


@pytest.mark.parametrize("case", FAILURES)
def test_failures_are_the_same(case):
    """The same typed error with the same message at the same time, and every sample up
    to it."""
    overrides, error, when = FAILURES[case]
    ref, fast = both(PAPER_CONFIGS / "non_adaptive.yaml", overrides, duration=5.0)
    assert ref.status == fast.status == "failed"
    assert type(ref.error) is error and type(fast.error) is error
    assert fast.error.time == ref.error.time == pytest.approx(when, abs=1e-9)
    # the same message but for the digits of a diverged point (they differ at 1e-12)
    assert NUMBER.sub("#", str(fast.error)) == NUMBER.sub("#", str(ref.error))
    assert len(fast.t) == len(ref.t)
    if len(ref.t):
        np.testing.assert_allclose(fast.q, ref.q, rtol=0, atol=1e-8)


def test_cache_and_concurrent_builds(tmp_path):
    """Two processes building the same function at once both succeed, leave one library
    and no temporary files (the compiler's probe, written by both, is one file); a third
    loads it from the cache."""
    code = (
        "import casadi as ca, sys; from pfollow.engines.codegen import build; "
        "x = ca.SX.sym('x'); b = build(ca.Function('pfollow_t', [x], [ca.sin(x) * 2]), True); "
        "print(b.cached, float(b.function(0.5)))"
    )
    env = {**os.environ, "PFOLLOW_CACHE_DIR": str(tmp_path)}
    procs = [
        subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=120)[0].split() for p in procs]
    assert all(p.returncode == 0 for p in procs)
    assert all(abs(float(o[1]) - 2 * np.sin(0.5)) < 1e-15 for o in outs)
    # the compiler's -march=native probe, kept once; the stamp of the folder's last pruning
    kept = {"toolchains.json", "pruned-at"}
    assert {f.name for f in tmp_path.iterdir() if not f.name.endswith(".so")} <= kept
    assert len(list(tmp_path.glob("pfollow_t-*.so"))) == 1
    third = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert third.stdout.split()[0] == "True"


def test_native_and_portable_builds_are_cached_apart(tmp_path, monkeypatch):
    """Code for this processor (-march=native) and portable code are two libraries, and they
    compute the same values to rounding."""
    import casadi as ca

    cc = codegen.find_compiler()
    monkeypatch.setenv("PFOLLOW_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x", 3)
    fn = ca.Function("pfollow_n", [x], [ca.sin(x[0]) * x[1] + x[2] * ca.sqrt(x[0] * x[1])])
    native = codegen.build(fn, True)
    monkeypatch.setenv("PFOLLOW_NATIVE", "0")
    portable = codegen.build(fn, True)
    assert "-march=native" not in portable.flags
    target = codegen._native_probe(cc)[0]
    if target:  # the compiler accepts -march=native
        assert native.flags.startswith("-march=native") and f"({target})" in native.flags
        assert native.library != portable.library and not portable.cached
    arg = np.array([0.7, 1.3, -0.4])
    expected = np.sin(0.7) * 1.3 - 0.4 * np.sqrt(0.7 * 1.3)
    for b in (native, portable):
        assert abs(float(b.function(arg)) - expected) < 1e-15


def test_build_without_compiler(monkeypatch):
    monkeypatch.setenv("PFOLLOW_CC", "none")
    assert codegen.find_compiler() is None
    with pytest.raises(EngineError, match="no C compiler"):
        codegen.build(__import__("casadi").Function(), use_compiler=True)


def test_model_mismatch_is_refused(rtr, monkeypatch):
    """A symbolic model that disagrees with Pinocchio: compiled refuses, auto falls back."""
    from pfollow.engines import arm as arm_module

    path = PAPER_CONFIGS / "non_adaptive.yaml"
    real = arm_module.check_against_pinocchio

    def strict(arm, **kw):
        return real(arm, tolerance=-1.0)  # every mismatch, even 0, is too large

    monkeypatch.setattr(arm_module, "check_against_pinocchio", strict)
    exp = build_experiment(load_config(path, ["simulation.duration=0.01"]), path.parent)
    exp.simulator.engine = "compiled"
    with pytest.raises(ModelError, match="disagrees with Pinocchio"):
        exp.run()
    exp.simulator.engine, exp.simulator._compiled = "auto", None
    assert exp.run().engine.name == "pinocchio"


def test_ctrl_c_keeps_what_the_compiled_engine_simulated(tmp_path):
    rec_path = tmp_path / "int.h5"
    config = str(PAPER_CONFIGS / "non_adaptive.yaml")
    sets = ["simulation.engine=compiled", "simulation.duration=20000", "output.record_every=1000"]
    cmd = [sys.executable, "-m", "pfollow.cli", "run", config, "-o", str(rec_path)]
    for item in [*sets, *EULER]:
        cmd += ["--set", item]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert "running" in proc.stderr.readline()
    time.sleep(4.0)  # tracing and building (about 1 s), then about 1000 s simulated a second
    os.kill(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    assert proc.returncode == 130
    rec = load_recording(rec_path)
    assert rec.status == "interrupted" and rec.engine.name == "compiled"
    assert rec.engine.backend == "c" and isinstance(rec.engine.cached, bool)
    assert rec.engine.build_time > 0.0  # loading, at least
    assert (rec.engine.symbolic_time > 0.0) == rec.engine.traced  # 0 when the cache had it
    assert 0.0 <= rec.engine.model_mismatch < 1e-12
    assert 1.0 < rec.t[-1] < 20000


def test_a_second_run_does_not_subtract_the_first_runs_build():
    config = load_config(PAPER_CONFIGS / "non_adaptive.yaml", ["simulation.duration=0.5"])
    config.simulation.engine = "compiled"
    exp = build_experiment(config, PAPER_CONFIGS)
    first, second = exp.run(), exp.run()
    assert first.wall_time > 0 and second.wall_time > 0
    np.testing.assert_array_equal(first.q, second.q)


def test_other_gains_and_payload_reuse_the_built_code(tmp_path, monkeypatch):
    """Gains, estimates' gain and the payload are inputs of the generated code
    (pfollow.constants): a second configuration that differs only in them loads the first
    one's library, and still agrees with the pinocchio engine."""
    monkeypatch.setenv("PFOLLOW_CACHE_DIR", str(tmp_path))
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    fixed = ["simulation.integrator=euler", "simulation.control=sampled"]
    first = ["controller.kinematic.Kp=0.05", "controller.dynamic.Kd=100", "plant.payload.mass=0"]
    other = ["controller.kinematic.Kp=0.2", "controller.dynamic.Kd=40",
             "controller.dynamic.Gamma=200", "plant.payload.mass=0.7"]  # fmt: skip
    a = both(path, [*fixed, *first], duration=2.0)[1]
    ref, b = both(path, [*fixed, *other], duration=2.0)
    assert a.engine.cached is False and b.engine.cached is True
    assert np.abs(b.q - a.q).max() > 1e-3  # other numbers, another run
    for key in ("q", "v", "a_hat", "u"):
        np.testing.assert_allclose(getattr(b, key), getattr(ref, key), rtol=0, atol=1e-8)


def test_a_cache_write_that_fails_leaves_nothing(tmp_path):
    """A cache file is whole or absent: a write that fails midway (a full disk) leaves
    neither the target nor its temporary file; one that succeeds leaves the target alone."""
    from pfollow.cache import keep_in_cache

    def full_disk(f):
        f.write(b"half a file")
        raise OSError(28, "No space left on device")

    assert keep_in_cache(tmp_path / "entry.json", full_disk) is False
    assert list(tmp_path.iterdir()) == []
    assert keep_in_cache(tmp_path / "entry.json", lambda f: f.write(b"{}")) is True
    assert [p.name for p in tmp_path.iterdir()] == ["entry.json"]
    assert (tmp_path / "entry.json").read_bytes() == b"{}"
