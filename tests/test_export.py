"""The exported C controller, built with the system compiler and driven from C harnesses:
against recordings of the pinocchio engine, in closed loop with the simulated arm, under
sanitizers with bad input; its symbols, its build files and its command line."""

import re
import shutil
import subprocess

import numpy as np
import pytest
from conftest import PAPER_CONFIGS, ROOT, pfollow

from pfollow.engines.codegen import find_compiler
from pfollow.exceptions import InvalidParameter, NoSymbolicForm
from pfollow.export import STATUS_BITS, closed_loop, controller_export, replay, run_replay
from pfollow.export.check import SANITIZE_FLAGS, STRICT_FLAGS
from pfollow.export.writer import write_export
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result

pytestmark = pytest.mark.skipif(find_compiler() is None, reason="needs a C compiler")

UR5_POSE = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"
PANDA_REDUNDANT = ROOT / "configs" / "examples" / "panda_redundant.yaml"
CONFIGS = [*sorted(PAPER_CONFIGS.glob("*.yaml")), UR5_POSE, PANDA_REDUNDANT]
SAMPLED = [
    "simulation.integrator=euler", "simulation.control=sampled", "output.record_every=1",
    "simulation.engine=pinocchio",
]  # fmt: skip


def experiment(path, overrides=()):
    return build_experiment(load_config(path, list(overrides)), path.parent)


def recorded(path, duration, overrides=SAMPLED):
    """(experiment, recording) of a pinocchio-engine run of ``path``."""
    exp = experiment(path, [*overrides, f"simulation.duration={duration}"])
    result = exp.run()
    assert result.status == "complete", result.message
    return exp, recording_from_result(result, exp)


@pytest.mark.parametrize("path", CONFIGS, ids=lambda p: p.stem)
def test_export_reproduces_the_recorded_torques_and_estimates(path, tmp_path):
    """Every paper config, the UR5 6-D example and the 7-joint Panda (redundant: the right
    inverse and the null-space motion in C), exported and built with -std=c99 -Wall
    -Wextra -Werror, driven over a recording of every step of the pinocchio engine (sampled
    control, semi-implicit Euler) with its estimates carried from the first sample: torques
    and estimates agree to 1e-9 at every sample."""
    exp, rec = recorded(path, 1.0 if path in (UR5_POSE, PANDA_REDUNDANT) else 3.0)
    export = write_export(exp, tmp_path / "export", config=str(path))
    check = replay(export, rec, STRICT_FLAGS)
    assert check.carried and check.samples == len(rec.t)
    assert check.max_torque_error <= 1e-9, check
    assert np.nan_to_num(check.max_estimate_error, nan=0.0) <= 1e-9, check
    assert np.all(check.statuses == 0)
    assert np.ptp(rec.u, axis=0).max() > 1e-3  # the torques moved
    if rec.a_hat.size:
        assert np.ptp(rec.a_hat, axis=0).max() > 1e-6  # and the estimates
        assert check.max_estimate_error == check.max_estimate_error  # compared, not NaN


def test_a_wrong_gain_is_seen(tmp_path):
    """The comparison can fail: the export of another Gamma disagrees with the recording."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    _, rec = recorded(path, 1.0)
    other = experiment(path, [*SAMPLED, "controller.dynamic.Gamma=700"])
    check = replay(write_export(other, tmp_path / "e"), rec)
    assert check.max_estimate_error > 1e-6 and not check.agrees()


def test_sample_by_sample_on_a_continuous_rk4_recording(tmp_path):
    """A recording of the paper's own set-up (continuous control, RK4, every 10th step):
    each sample's torque from its recorded state and estimate."""
    path = PAPER_CONFIGS / "linear_two_params.yaml"
    exp, rec = recorded(path, 3.0, ["simulation.engine=pinocchio"])
    check = replay(write_export(exp, tmp_path / "e"), rec)
    assert not check.carried and check.samples == len(rec.t)
    assert check.max_torque_error <= 1e-9


COMPOSITE = ROOT / "configs" / "examples" / "ur5_payload_composite.yaml"
GOVERNED = ROOT / "configs" / "examples" / "ur5_governed.yaml"
GOVERNED_SEGMENT = ROOT / "configs" / "examples" / "ur5_governed_line.yaml"
GOVERNED_SPLINE = ROOT / "configs" / "examples" / "rtr_spline_governed.yaml"
GUARDED = ROOT / "configs" / "examples" / "ur5_payload_guarded.yaml"


@pytest.mark.parametrize(
    "path",
    [PAPER_CONFIGS / "robust_friction.yaml", UR5_POSE, COMPOSITE, GOVERNED, GOVERNED_SEGMENT,
     GOVERNED_SPLINE, GUARDED],
    ids=lambda p: p.stem,
)  # fmt: skip
def test_closed_loop_with_the_plant_reproduces_the_run(path, tmp_path):
    """The export in a C loop with the simulated arm (the compiled engine's plant, with its
    friction or payload): the run of the pinocchio engine, to 1e-8 (the governed law's
    s_d and s_d' are states of the export, after the estimates)."""
    duration = 3.0 if path.parent.name == "paper" else 1.0
    exp, rec = recorded(path, duration)
    export = write_export(exp, tmp_path / "e", with_plant=True)
    loop = closed_loop(export, len(rec.t))
    np.testing.assert_allclose(loop["t"], rec.t, rtol=0, atol=1e-12)
    for key in ("q", "v", "u"):
        np.testing.assert_allclose(loop[key], getattr(rec, key), rtol=0, atol=1e-8)
    estimates = rec.a_hat.reshape(len(rec.t), -1)  # the loop's state may hold a law's filters
    np.testing.assert_allclose(loop["x"][:, : estimates.shape[1]], estimates, atol=1e-8)
    assert np.all(loop["status"] == 0) and np.ptp(rec.q, axis=0).max() > 1e-3


def test_closed_loop_on_mujoco_s_c_library_reproduces_the_python_run(tmp_path):
    """The export in a C loop with MuJoCo's C library, as the wheel ships it (the UR5 example
    with its unknown payload on ``plant.physics: mujoco``, 1 kHz): the Python run on the
    MuJoCo plant (the pinocchio engine calling MuJoCo's Python binding) to 1e-9, although the
    estimates and the torques move by far more."""
    payload = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    exp, rec = recorded(payload, 1.0, [*SAMPLED, "plant.physics=mujoco"])
    export = write_export(exp, tmp_path / "e", with_plant=True)
    assert (tmp_path / "e" / "pfollow_plant.mjb").is_file() and export.plant_flags
    loop = closed_loop(export, len(rec.t))
    for key in ("q", "v", "u"):
        np.testing.assert_allclose(loop[key], getattr(rec, key), rtol=0, atol=1e-9)
    estimates = rec.a_hat.reshape(len(rec.t), -1)
    np.testing.assert_allclose(loop["x"], estimates, rtol=0, atol=1e-9)
    assert np.ptp(estimates, axis=0).max() > 1e-3 and np.all(loop["status"] == 0)


def test_bad_input_returns_a_status_under_sanitizers(tmp_path):
    """NaN and infinite inputs and a state far off the path: a status word, finite torques,
    the estimates held, and no report from AddressSanitizer or UBSan."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    export = write_export(experiment(path), tmp_path / "e")
    ctl = export.controller
    q0, a0, s0 = ctl.q0, ctl.initial_state, ctl.s_hint
    nan = float("nan")
    cases = {
        "healthy": (0.0, q0, np.zeros(3), a0, s0),
        "nan q": (0.0, q0 + np.array([0.0, nan, 0.0]), np.zeros(3), a0, s0),
        "inf v": (0.0, q0, np.array([np.inf, 0.0, 0.0]), a0, s0),
        "nan t": (nan, q0, np.zeros(3), a0, s0),
        "nan estimate": (0.0, q0, np.zeros(3), a0 * nan, s0),
        "nan hint": (0.0, q0, np.zeros(3), a0, nan),
        "far off": (0.0, np.array([3.0, -40.0, 25.0]), np.zeros(3), a0, s0),
        "huge speed": (0.0, q0, np.full(3, 1e300), a0, s0),
    }
    rows = np.array([np.concatenate([[t], q, v, a, [s]]) for t, q, v, a, s in cases.values()])
    out = run_replay(export, rows, carried=False, flags=(*STRICT_FLAGS, *SANITIZE_FLAGS))
    u, a_next, status = out[:, :3], out[:, 3], out[:, -1].astype(int)
    status = dict(zip(cases, status, strict=True))
    assert status["healthy"] == 0
    for name in ("nan q", "inf v", "nan t", "nan estimate", "nan hint"):
        assert status[name] & 4, name  # non-finite input
    # the exact words: 1 the projection, 4 a non-finite input, 16 a non-finite output (a NaN
    # input makes the torque NaN too; 1e300 rad/s makes C(q, v) v overflow)
    assert {name: int(word) for name, word in status.items()} == {
        "healthy": 0, "nan q": 1 | 4 | 16, "inf v": 4 | 16, "nan t": 4 | 16,
        "nan estimate": 4 | 16, "nan hint": 1 | 4 | 16, "far off": 1, "huge speed": 16,
    }  # fmt: skip
    assert np.all(np.isfinite(u))
    header = (export.folder / "pfollow.h").read_text()
    holding = int(re.search(r"#define pfollow_HOLDING (\d+)u", header).group(1))
    assert holding == 1 | 2 | 4 | 16  # the bits that hold the state, as the header says
    bad = [i for i, name in enumerate(cases) if status[name] & holding]
    held = rows[bad, 7]
    np.testing.assert_array_equal(a_next[bad][np.isfinite(held)], held[np.isfinite(held)])
    assert set(STATUS_BITS) == {1, 2, 4, 8, 16}


def test_torque_limit_bit(tmp_path):
    """A limit below the torque the controller asks for sets bit 8, and only that bit."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    exp = experiment(path, ["plant.torque_limits=[1.0, 1.0, 1.0]"])
    export = write_export(exp, tmp_path / "e")
    ctl = export.controller
    row = np.concatenate([[0.0], ctl.q0, np.zeros(3), ctl.initial_state, [ctl.s_hint]])
    out = run_replay(export, row[None, :], carried=False)
    assert np.abs(out[0, :3]).max() > 1.0 and int(out[0, -1]) == 8


@pytest.mark.parametrize("path", [PAPER_CONFIGS / "square_two_params.yaml", GOVERNED],
                         ids=lambda p: p.stem)  # fmt: skip
def test_symbols_carry_the_prefix_and_there_is_no_writable_state(path, tmp_path):
    """No global state, no libc (so no allocation) beyond libm; the governed law's ceiling
    (a B-spline table) and interval problem too."""
    export = write_export(experiment(path), tmp_path / "e", prefix="arm7")
    obj = tmp_path / "arm7.o"
    cc = find_compiler()
    subprocess.run([cc, *STRICT_FLAGS, "-c", export.folder / "arm7.c", "-o", obj], check=True)
    nm = subprocess.run(["nm", obj], capture_output=True, text=True, check=True).stdout
    symbols = [line.split() for line in nm.splitlines() if line.strip()]
    defined = [(kind, name) for *_, kind, name in symbols if kind.upper() != "U"]
    exported = [name for kind, name in defined if kind.isupper()]
    assert all(name.startswith("arm7_") for name in exported), exported
    functions = sorted(name for kind, name in defined if kind == "T")
    assert functions == ["arm7_init", "arm7_status_text", "arm7_step"], functions
    # the API alone: CasADi's entry points and helpers (arm7_eval*, arm7_casadi_*) are static
    writable = [name for kind, name in defined if kind in "bBdDcC"]
    assert writable == [], writable  # no global state: only code and read-only tables
    imported = {name for *_, kind, name in symbols if kind == "U"}
    # libm, and of libc at most the memory fills of CasADi's B-spline evaluation (a
    # table-timed or governed law): no allocation, no I/O
    assert imported and imported <= _libm_symbols(cc) | {"memset", "memcpy"}, imported
    assert not imported & {"malloc", "calloc", "realloc", "free", "printf", "fprintf"}
    header = (export.folder / "arm7.h").read_text()
    assert "arm7_controller" in header and "#define arm7_NC " in header


def _libm_symbols(cc) -> set[str]:
    libm = subprocess.run([cc, "-print-file-name=libm.so.6"], capture_output=True, text=True)
    nm = subprocess.run(["nm", "-D", "--defined-only", libm.stdout.strip()],
                        capture_output=True, text=True, check=True)  # fmt: skip
    return {line.split()[-1].split("@")[0] for line in nm.stdout.splitlines() if line.strip()}


def test_make_bench_and_cmake(tmp_path):
    """The Makefile builds the library and its benchmark; CMake builds the same."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    folder = write_export(experiment(path), tmp_path / "e").folder
    out = subprocess.run(["make", "-C", folder, "bench"], capture_output=True, text=True)
    assert out.returncode == 0, out.stderr
    found = re.search(r"pfollow_step: 20000 calls, worst ([\d.]+) us", out.stdout)
    assert found and float(found.group(1)) > 0
    assert "(0 with a status bit)" in out.stdout
    if shutil.which("cmake"):
        build = tmp_path / "build"
        for cmd in (["cmake", "-S", folder, "-B", build], ["cmake", "--build", build]):
            proc = subprocess.run(cmd, capture_output=True, text=True)
            assert proc.returncode == 0, proc.stdout + proc.stderr
        assert (build / "pfollow_bench").exists()


def test_a_stage_without_symbolic_form_is_refused():
    from pfollow.model.parametrization import Parametrization

    exp = experiment(PAPER_CONFIGS / "linear_two_params.yaml")
    par = exp.simulator.controller.dynamic.parametrization
    opaque = type("Opaque", (type(par),), {"symbolic_torque": Parametrization.symbolic_torque})
    par.__class__ = opaque
    with pytest.raises(NoSymbolicForm):
        controller_export(exp)


def test_a_bad_prefix_is_refused(tmp_path):
    with pytest.raises(InvalidParameter, match="--prefix: 'strange' must be"):
        write_export(experiment(PAPER_CONFIGS / "non_adaptive.yaml"), tmp_path, prefix="strange")


def test_command_line(tmp_path):
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    sets = [arg for s in [*SAMPLED, "simulation.duration=1"] for arg in ("--set", s)]
    rec = tmp_path / "run.h5"
    assert pfollow("run", path, *sets, "-o", rec).returncode == 0
    out = pfollow("export-c", path, *sets, "-o", tmp_path / "e", "--check", rec)
    assert out.returncode == 0, out.stderr
    assert "state carried from the first sample" in out.stdout and "agree to 1e-09" in out.stdout
    assert (tmp_path / "e" / "pfollow.h").exists() and (tmp_path / "e" / "README.md").exists()
    written = pfollow("export-c", path, "-o", tmp_path / "w", env={"PFOLLOW_CC": "none"})
    assert written.returncode == 0 and (tmp_path / "w" / "pfollow.c").exists()  # no compiler
    no_cc = pfollow("export-c", path, "-o", tmp_path / "f", "--check", rec,
                    env={"PFOLLOW_CC": "none"})  # fmt: skip
    assert no_cc.returncode == 2
    assert no_cc.stderr.strip().splitlines() == [
        "pfollow: error: no C compiler found (cc, gcc or clang; or set $CC) for the check"
    ]
    bad = pfollow("export-c", path, "-o", tmp_path / "g", "--prefix", "9lives")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1
    assert "--prefix: '9lives'" in bad.stderr


def test_the_docs_control_loop_compiles_and_runs(tmp_path):
    """docs/export-c.md's example loop, against robot functions that replay a motion."""
    text = (ROOT / "docs" / "export-c.md").read_text()
    loop = re.search(r"## A control loop\n\n```c\n(.*?)```", text, re.S).group(1)
    export = write_export(experiment(PAPER_CONFIGS / "linear_one_param.yaml"), tmp_path / "e")
    (tmp_path / "loop.c").write_text(loop)
    (tmp_path / "robot.c").write_text(
        '#include "pfollow.h"\n#include <math.h>\n'
        "static long k;\n"
        "int robot_read(double *q, double *v) {\n"
        "    int j;\n    if (k >= 200) return 1;\n"
        "    for (j = 0; j < pfollow_NQ; ++j) q[j] = pfollow_q0[j] + 1e-3 * sin(1e-3 * k);\n"
        "    for (j = 0; j < pfollow_NV; ++j) v[j] = 1e-3 * cos(1e-3 * k);\n"
        "    ++k;\n    return 0;\n}\n"
        "void robot_command(const double *u) { (void) u; }\n"
        "void robot_wait_period(void) {}\n"
        "void robot_brake(void) {}\n"
    )
    cc = find_compiler()
    exe = tmp_path / "loop"
    sources = [export.folder / "pfollow.c", tmp_path / "robot.c", tmp_path / "loop.c"]
    subprocess.run([cc, *STRICT_FLAGS, f"-I{export.folder}", *sources, "-lm", "-o", exe],
                   check=True)  # fmt: skip
    assert subprocess.run([exe]).returncode == 0


def test_one_absurd_sample_does_not_derail_the_next(tmp_path):
    """A sample with v = 1e200 (flagged), then the arm at rest: the foot-point guess was
    held, so the very next sample is healthy again (it took 760 samples when the guess
    jumped to s + s_dot period = 1e197)."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    export = write_export(experiment(path), tmp_path / "e")
    ctl = export.controller
    rest = np.concatenate([[0.0], ctl.q0, np.zeros(3), ctl.initial_state, [ctl.s_hint]])
    absurd = rest.copy()
    absurd[4:7] = 1e200
    rows = np.array([absurd] + [rest] * 5)
    rows[:, 0] = np.arange(len(rows)) * ctl.period
    out = run_replay(export, rows, carried=True, flags=(*STRICT_FLAGS, *SANITIZE_FLAGS))
    status = out[:, -1].astype(int)
    assert status[0] != 0 and np.all(status[1:] == 0), status
    assert np.all(np.isfinite(out[:, :3])) and np.abs(out[1:, :3]).max() < 1e4


def test_bad_output_prefix_and_foreign_recordings_are_refused_first(tmp_path):
    """-o a file or under a file, a 300-character prefix, --check with a recording of another
    configuration: one line, exit status 2, and nothing written."""
    config = PAPER_CONFIGS / "linear_one_param.yaml"
    a_file = tmp_path / "file"
    a_file.write_text("")
    other = tmp_path / "other.h5"
    assert pfollow("run", PAPER_CONFIGS / "linear_two_params.yaml", "-o", other, "--quiet",
                   "--set", "simulation.duration=0.2").returncode == 0  # fmt: skip
    for args, expected in (
        (["-o", a_file], "is a file, not a folder"),
        (["-o", a_file / "sub"], "cannot create the folder"),
        (["-o", tmp_path / "p", "--prefix", "p" * 300], "at most 64"),
        (["-o", tmp_path / "c", "--check", other], "another configuration"),
    ):
        done = pfollow("export-c", config, *args)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert not list((tmp_path / "c").glob("*.c"))  # refused before writing


@pytest.mark.parametrize(
    ("overrides", "mode", "expected"),
    [([], "auto", "zero"), (["plant.torque_limits=[5.0, 5.0, 5.0]"], "auto", "clip"),
     ([], "zero", "zero"), ([], "raw", "raw")],
)  # fmt: skip
def test_the_torque_without_a_trustworthy_reference_is_safe_by_default(
    tmp_path, overrides, mode, expected
):
    """A state 40 m off the path (bits 1 or 2): u is 0, or clipped to the configured limits,
    unless the export is asked for the law's raw torque (which is large there)."""
    path = PAPER_CONFIGS / "linear_one_param.yaml"
    export = write_export(experiment(path, overrides), tmp_path / "e", unhealthy_torque=mode)
    ctl = export.controller
    far = np.concatenate([[0.0], [3.0, -40.0, 25.0], np.zeros(3), ctl.initial_state,
                          [ctl.s_hint]])  # fmt: skip
    out = run_replay(export, far[None, :], carried=False)
    u, status = out[0, :3], int(out[0, -1])
    assert status & (1 | 2), status
    if expected == "zero":
        assert np.all(u == 0.0)
    elif expected == "clip":
        assert np.abs(u).max() <= 5.0 and np.abs(u).max() > 0
    else:
        assert np.abs(u).max() > 5.0


def test_clip_without_limits_is_refused(tmp_path):
    done = pfollow("export-c", PAPER_CONFIGS / "linear_one_param.yaml", "-o", tmp_path / "e",
                   "--unhealthy-torque", "clip")  # fmt: skip
    assert done.returncode == 2 and "plant.torque_limits" in done.stderr


def test_the_export_builds_without_sincos_and_on_a_second_libc(tmp_path):
    """GCC at -O2 may fuse sin and cos into glibc's sincos; with -fno-builtin the object calls
    sin and cos alone and gives the same numbers; built and linked statically against musl
    (a second C library), the replay agrees with glibc's to 1e-9."""
    import shutil

    path = PAPER_CONFIGS / "linear_one_param.yaml"
    export = write_export(experiment(path), tmp_path / "e", prefix="arm")
    ctl = export.controller
    rows = np.array([
        np.concatenate([[k * ctl.period], ctl.q0 + 0.01 * k, np.zeros(3), ctl.initial_state,
                        [ctl.s_hint]])
        for k in range(50)
    ])  # fmt: skip
    reference = run_replay(export, rows, carried=True)
    cc = find_compiler()
    obj = tmp_path / "arm.o"
    subprocess.run([cc, *STRICT_FLAGS, "-fno-builtin", "-c", export.folder / "arm.c", "-o", obj],
                   check=True)  # fmt: skip
    nm = subprocess.run(["nm", obj], capture_output=True, text=True, check=True).stdout
    imported = {line.split()[-1] for line in nm.splitlines() if " U " in line}
    assert "sincos" not in imported and {"sin", "cos"} <= imported, imported
    plain = run_replay(export, rows, carried=True, flags=(*STRICT_FLAGS, "-fno-builtin"))
    np.testing.assert_allclose(plain, reference, rtol=1e-12, atol=1e-12)
    if shutil.which("musl-gcc") is None:
        pytest.skip("musl-gcc is not installed (Debian package musl-tools; .ci/run installs it)")
    musl = run_replay(export, rows, carried=True, flags=(*STRICT_FLAGS, "-static"), cc="musl-gcc")
    np.testing.assert_allclose(musl, reference, rtol=1e-9, atol=1e-9)
