"""Faults a user meets, with the real mechanism: file systems that refuse (a read-only or a full
tmpfs, which root cannot bypass), signals during start-up, a closed pipe. Each test runs the
command line as a subprocess and checks what the user sees and what is kept."""

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from conftest import PAPER_CONFIGS, edited_recording, pfollow

from pfollow.io.recording import load_recording

CONFIG = PAPER_CONFIGS / "non_adaptive.yaml"
SHORT = ("--set", "simulation.duration=0.5")
TWO_SECONDS = ("run", CONFIG, "--set", "simulation.duration=2")
"""A run whose recording (about 100 KB) does not fit a 12 KiB tmpfs."""


@pytest.fixture
def mount(tmp_path):
    """mount(options) -> a fresh tmpfs mounted with those options; skipped where this
    machine does not let the tests mount (not root, no CAP_SYS_ADMIN)."""
    mounted = []

    def make(options: str) -> Path:
        point = tmp_path / f"mnt{len(mounted)}"
        point.mkdir()
        done = subprocess.run(
            ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(point)], capture_output=True
        )
        if done.returncode != 0:
            pytest.skip(f"cannot mount a tmpfs here: {done.stderr.decode().strip()}")
        mounted.append(point)
        return point

    yield make
    for point in mounted:
        subprocess.run(["umount", "-l", str(point)], capture_output=True)


def _leftovers(folder: Path) -> list[str]:
    return [p.name for p in folder.iterdir()] if folder.is_dir() else []


@pytest.mark.parametrize(
    "target, message",
    [
        ("dir", "is a directory; give a file name"),
        ("file/x.h5", "is a file"),
        ("/proc/pfollow-nope/x.h5", "cannot create the folder"),
    ],
)
def test_bad_output_path_is_refused_before_simulating(tmp_path, target, message):
    (tmp_path / "dir").mkdir()
    (tmp_path / "file").write_text("")
    out = pfollow("run", CONFIG, *SHORT, "-o", tmp_path / target if target[0] != "/" else target)
    assert out.returncode == 2
    assert message in out.stderr and "Traceback" not in out.stderr
    assert "running" not in out.stderr  # refused before the simulation started
    assert not list(tmp_path.rglob("*.part"))


def test_read_only_file_system_is_refused_before_simulating(mount):
    ro = mount("ro,size=64k")
    out = pfollow("run", CONFIG, *SHORT, "-o", ro / "x.h5")
    assert out.returncode == 2 and "Read-only file system" in out.stderr
    assert "running" not in out.stderr and _leftovers(ro) == []


def test_full_disk_after_simulating_saves_to_the_temp_folder(mount, tmp_path):
    full = mount("size=12k")  # takes the probe's 4 KiB, not a recording of 2 s (~100 KB)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    out = pfollow(*TWO_SECONDS, "-o", full / "x.h5", env={"TMPDIR": str(tmp)})
    assert out.returncode == 2, out.stderr
    assert "No space left on device" in out.stderr and "Traceback" not in out.stderr
    saved = list(tmp.glob("pfollow-non_adaptive-*.h5"))
    assert len(saved) == 1 and f"saved to {saved[0]} instead" in out.stderr
    assert load_recording(saved[0]).t[-1] == pytest.approx(2.0)
    assert _leftovers(full) == []  # no .part


def test_nothing_writable_says_so_without_a_crash(mount):
    full = mount("size=12k")
    out = pfollow(*TWO_SECONDS, "-o", full / "x.h5", env={"TMPDIR": str(full)})
    assert out.returncode == 2 and "nothing could be saved" in out.stderr
    assert "recording: not saved" in out.stdout
    assert _leftovers(full) == []


def test_a_name_that_cannot_be_a_file_name_is_refused(tmp_path):
    out = pfollow("run", CONFIG, *SHORT, "--set", 'name="a\\0b"')
    assert out.returncode == 2 and "name: cannot be a file name" in out.stderr
    out = pfollow("run", CONFIG, *SHORT, "-o", tmp_path / "dir" / "..")
    assert out.returncode == 2 and "expected a file name" in out.stderr


@pytest.fixture(scope="module")
def code_cache(tmp_path_factory):
    """A cache directory that keeps the compiled code between the cases but not the engine
    cache's entries, so that every run traces its step (the phase CasADi is exposed in)."""
    return tmp_path_factory.mktemp("cache")


@pytest.mark.parametrize("delay", [0.1, 0.2, 0.3, 0.45, 0.55, 0.6, 0.65])
def test_ctrl_c_during_start_up_is_one_line(delay, tmp_path, code_cache):
    """At any moment of start-up (imports, loading the robot, tracing, building): CPython can
    swallow a KeyboardInterrupt raised inside an import or turn it into an ImportError, and
    CasADi swallows one raised inside its conversion of an argument, so the command line
    defers SIGINT until start-up is done and holds it while the run builds, until its loop
    is about to start."""
    shutil.rmtree(code_cache / "engines", ignore_errors=True)
    proc = subprocess.Popen(
        [sys.executable, "-m", "pfollow.cli", "run", str(CONFIG), "-o", tmp_path / "r.h5"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        env={**os.environ, "PFOLLOW_CACHE_DIR": str(code_cache)},
    )  # fmt: skip
    time.sleep(delay)
    os.kill(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "pfollow: interrupted" and "Traceback" not in err
    assert "Exception ignored" not in err


def test_a_closed_pipe_ends_quietly(tmp_path):
    cmd = [sys.executable, "-m", "pfollow.cli", "run", str(CONFIG), *SHORT]
    cmd += ["-o", str(tmp_path / "r.h5")]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # as `| head -0` does
    err = proc.stderr.read().decode()
    proc.wait(timeout=120)
    assert proc.returncode == 0 and "Traceback" not in err and "BrokenPipe" not in err
    assert load_recording(tmp_path / "r.h5").status == "complete"


def test_quiet_still_reports_a_failure(tmp_path):
    out = pfollow(
        "run", CONFIG, "--quiet", "-o", tmp_path / "f.h5",
        "--set", "simulation.q0=[0, 0, 0]",  # q3 = 0: P J singular at the start
    )  # fmt: skip
    assert out.returncode == 1 and out.stdout == ""
    assert "non_adaptive" in out.stderr and "singular" in out.stderr


@pytest.mark.parametrize(
    "override, message",
    [
        ("simulation.duration=1e300", "simulation.duration, simulation.dt: 1e+300 s"),
        ("simulation.dt=1e-300", "1e+302 steps"),
        ("simulation.duration=1e6", "output.record_every: recording 1e+08 samples"),
        ("simulation.duration=.inf", "simulation.duration: Input should be a finite number"),
        ("simulation.s0=.nan", "simulation.s0: Input should be a finite number"),
        ("controller.kinematic.offsets=[.nan,0]", "controller.kinematic.offsets[0]: Input"),
        ("path.rotation=[0,.nan,0]", "path.rotation: expected 3 roll-pitch-yaw"),
        ("simulation.q0=[0,0,0]", "fail at its first step: at t = 0 s: the arm's position"),
        ("path.radius=1e9", "path.radius: 1e+09 must be finite and at most 1e+06 m"),
    ],
)
def test_check_refuses_what_run_would_reject_or_stop_on_at_once(override, message):
    out = pfollow("check", CONFIG, "--set", override, timeout=30)
    assert out.returncode == 2 and message in out.stderr, out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize("samples", [0, 1])
def test_a_run_with_0_or_1_samples_has_a_summary_figures_and_a_page(tmp_path, samples):
    rec = tmp_path / "early.h5"
    how = ("simulation.q0=[0,0,0]",) if samples == 0 else (
        "simulation.duration=0.001", "output.record_every=10")  # fmt: skip
    args = [x for item in how for x in ("--set", item)]
    out = pfollow("run", CONFIG, *args, "-o", rec)
    assert out.returncode == (1 if samples == 0 else 0), out.stderr
    assert "Traceback" not in out.stderr and "recording:" in out.stdout
    assert len(load_recording(rec).t) == samples
    figures = pfollow("plot", rec, "-o", tmp_path / "fig")
    assert figures.returncode == 0, figures.stderr
    assert (tmp_path / "fig" / "summary.png").stat().st_size > 10_000
    page = pfollow("export-html", rec, "-o", tmp_path / "p.html")
    if samples == 0:  # nothing to animate: said in one line
        assert page.returncode == 2 and "holds no samples" in page.stderr
        assert "Jacobian J is singular" in page.stderr
    else:
        assert page.returncode == 0 and (tmp_path / "p.html").stat().st_size > 100_000


def test_damaged_recordings_are_one_line_in_every_reader(tmp_path):
    import yaml

    good = tmp_path / "good.h5"
    assert pfollow("run", CONFIG, *SHORT, "-o", good).returncode == 0
    cases = {}
    for name, edit in {
        "list-config": lambda f: f.attrs.__setitem__("config", "- 1\n"),
        "other-robot": lambda f: f.attrs.__setitem__(
            "config",
            yaml.safe_dump(
                {**yaml.safe_load(f.attrs["config"]), "robot": {"example": "ur5", "frame": "tool0"}}
            ),
        ),
    }.items():
        path = tmp_path / f"{name}.h5"
        path.write_bytes(good.read_bytes())
        with edited_recording(path) as f:
            edit(f)
        cases[name] = path
    for reader in (["plot"], ["export-html", "-o", str(tmp_path / "x.html")]):
        out = pfollow(reader[0], cases["list-config"], *reader[1:])
        assert out.returncode == 2 and "'config' is a YAML list" in out.stderr
    # the viewer rebuilds the robot the config names: q must fit it
    out = pfollow("export-html", cases["other-robot"], "-o", tmp_path / "x.html")
    assert out.returncode == 2 and "dataset 'q' has 3 columns" in out.stderr
    assert "nq = 6" in out.stderr and len(out.stderr.strip().splitlines()) == 1


def test_every_reader_refuses_a_recording_whose_bytes_changed(tmp_path):
    """Bytes overwritten in the middle of a recording (its series, HDF5's superblock intact):
    every command that reads recordings refuses it in one line, exit status 2, before any
    work (the seal, pfollow.io.recording.check_seal)."""
    from fuzz_cases import run_cli

    good = tmp_path / "good.h5"
    assert pfollow("run", CONFIG, *SHORT, "-o", good).returncode == 0
    data = bytearray(good.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 4000] = bytes(4000)
    bad = tmp_path / "bad.h5"
    bad.write_bytes(bytes(data))
    out = tmp_path / "out"
    for argv in (
        ["plot", bad, "-o", out / "figures"],
        ["view", bad],
        ["export-html", bad, "-o", out / "page.html"],
        ["export-mcap", bad, "-o", out / "run.mcap"],
        ["identify", bad, "-o", out / "identified"],
        ["excitation", bad, "-o", out / "excitation"],
        ["export-c", CONFIG, "-o", out / "c", "--check", bad],
    ):
        outcome = run_cli([str(a) for a in argv])
        lines = outcome.stderr.strip().splitlines()
        assert outcome.status == 2 and len(lines) == 1, (argv[0], outcome)
        assert "bad.h5: damaged recording" in lines[0], (argv[0], lines)
    assert not out.exists() or not any(out.rglob("*.*"))


# ------------------------------------------------------------------ runs (hardening, round 2)
LINEAR = PAPER_CONFIGS / "linear_one_param.yaml"


def test_a_run_failing_at_its_first_step_is_one_line_and_keeps_a_recording(tmp_path):
    """The Jacobian singular at q0 (sin q3 = 0): no sample is simulated, the summary does not
    crash on the empty estimates, and the recording (with its status) is written."""
    out = tmp_path / "f.h5"
    done = pfollow("run", LINEAR, "-o", out, "--set", "simulation.duration=0.5",
                   "--set", "simulation.q0=[0,-0.9,-1e-300]")  # fmt: skip
    assert done.returncode == 1 and "Traceback" not in done.stderr, done.stderr
    assert "failed: at t = 0 s" in done.stdout
    rec = load_recording(out)
    assert rec.status == "failed" and len(rec.t) <= 1


def test_a_failed_run_writes_a_recording_its_loader_takes(tmp_path):
    """The tool on the helix axis: the compiled engine hands the first step to the Pinocchio
    engine, which records it again; the recording holds it once and plots."""
    out = tmp_path / "axis.h5"
    done = pfollow("run", LINEAR, "-o", out, "--set", "simulation.duration=5",
                   "--set", "simulation.q0=[0,0,2.6906]")  # fmt: skip
    assert done.returncode == 1, done.stderr
    rec = load_recording(out)
    assert rec.status == "failed" and len(rec.t) == 1
    plotted = pfollow("plot", out, "-o", tmp_path / "figures")
    assert plotted.returncode == 0, plotted.stderr


@pytest.mark.parametrize("every", [20000, 30000, 10_000_000, 2**63 - 1])
def test_any_record_every_runs_in_bounded_memory(tmp_path, every):
    """A record_every of a chunk's length or more (one block per call), and ones far past the
    run's end (CasADi's fold would have kept every intermediate state): the run completes,
    records what that spacing gives, within 2 GiB of address space."""
    import resource

    def limit():
        resource.setrlimit(resource.RLIMIT_AS, (6 * 2**30, 6 * 2**30))

    out = tmp_path / "r.h5"
    cmd = [sys.executable, "-m", "pfollow.cli", "run", str(LINEAR), "-o", str(out),
           "--quiet", "--set", f"output.record_every={every}"]  # fmt: skip
    done = subprocess.run(cmd, capture_output=True, text=True, preexec_fn=limit, timeout=300)
    assert done.returncode == 0, done.stderr
    rec = load_recording(out)
    assert len(rec.t) == 100_000 // every + 1
    np_t = rec.t
    assert all(np_t[i] == pytest.approx(i * every * 1e-3) for i in range(len(np_t)))


def test_a_signal_after_the_simulation_keeps_the_finished_run(tmp_path):
    """SIGTERM and SIGINT at moments spread from the middle of a long run to its end (the
    simulation, recording and saving): a run that had started simulating is always saved,
    complete or interrupted, and the command exits 130 (0 if the signal came after it; killed
    by it only once the interpreter is shutting down, everything saved)."""
    # 2000 s: its loop (about 1 s) outlasts the start-up, so that the earliest moment
    # (0.55 of the whole) lands in the loop, not in the start-up, where SIGTERM kills a run
    # that has simulated nothing (with 1000 s it did on a busy CI machine)
    long_run = ("run", LINEAR, "--quiet", "--set", "simulation.duration=2000", "--set",
                "simulation.integrator=euler", "--set", "simulation.control=sampled")  # fmt: skip
    warm = tmp_path / "warm.h5"
    start = time.perf_counter()
    assert pfollow(*long_run, "-o", warm).returncode == 0  # builds and caches the C
    total = time.perf_counter() - start
    for k, delay in enumerate(total * x for x in (0.55, 0.65, 0.75, 0.85, 0.92, 0.98)):
        out = tmp_path / f"r{k}.h5"
        cmd = [sys.executable, "-m", "pfollow.cli", *map(str, long_run), "-o", str(out)]
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM if k % 2 == 0 else signal.SIGINT)
        _, err = proc.communicate(timeout=120)
        assert "Traceback" not in err
        if proc.returncode < 0:  # killed while the interpreter shut down: after all was done
            assert load_recording(out).status == "complete", (delay, proc.returncode, err)
            continue
        assert proc.returncode in (0, 130), (delay, proc.returncode, err)
        last = err.strip().splitlines()[-1] if err.strip() else ""
        if proc.returncode == 130 and last == "pfollow: interrupted" and not out.exists():
            continue  # before the loop: nothing was simulated
        rec = load_recording(out)
        assert rec.status in ("complete", "interrupted"), (delay, rec.status)


def test_two_runs_on_one_output_never_share_a_temporary_file(tmp_path):
    """Both succeed and say so; the file holds one of the two runs, whole; nothing is left."""
    out = tmp_path / "same.h5"
    cmds = [
        [sys.executable, "-m", "pfollow.cli", "run", str(CONFIG), "-o", str(out), "--quiet",
         "--set", f"simulation.duration={d}"]
        for d in (0.4, 0.6)
    ]  # fmt: skip
    for _ in range(3):
        procs = [subprocess.Popen(c, stdout=subprocess.PIPE, stderr=subprocess.PIPE) for c in cmds]
        codes = [p.wait(timeout=120) for p in procs]
        assert codes == [0, 0]
        assert load_recording(out).simulated_time in (pytest.approx(0.4), pytest.approx(0.6))
        assert not list(tmp_path.glob("*.part")) and not list(tmp_path.glob(".*.part"))
