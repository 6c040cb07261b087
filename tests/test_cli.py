"""The command line, run as a user runs it: a subprocess, exit statuses, files left behind."""

import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import PAPER_CONFIGS, ROOT, paper_config_dict, pfollow, write_config

from pfollow.io.recording import load_recording

CONFIG = PAPER_CONFIGS / "linear_one_param.yaml"


def test_help_has_examples():
    for cmd in ("run", "plot", "check"):
        out = pfollow(cmd, "--help")
        assert out.returncode == 0 and "example: pfollow " + cmd in out.stdout


def test_the_parser_imports_nothing_heavy():
    """``pfollow --help`` starts in a tenth of a second because building the parser imports
    none of the numerical stack (an import at the top of a command's module, excite's config,
    once made it 0.6 s)."""
    code = (
        "import sys; from pfollow.cli.parser import build_parser; build_parser(); "
        "heavy = ('numpy', 'casadi', 'pinocchio', 'pydantic', 'scipy', 'h5py', 'yaml'); "
        "print([m for m in heavy if m in sys.modules])"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.strip() == "[]", (done.stdout, done.stderr)


def test_a_command_collects_garbage_rarely_and_restores_the_collector():
    """A command's imports leave some 10^5 long-lived objects; at Python's default threshold
    the collector walked them about 120 times before ``check`` began (0.03-0.04 s). During
    :func:`pfollow.cli.command_line.main` it runs a hundred times more rarely, and afterwards the
    previous thresholds are back."""
    code = (
        "import gc, sys; before = gc.get_threshold(); runs = []; "
        "gc.callbacks.append(lambda phase, info: runs.append(1) if phase == 'start' else None); "
        "from pfollow.cli.command_line import main; imported = len(runs); "
        f"status = main(['check', {str(CONFIG)!r}]); "
        "print(status, len(runs) - imported, gc.get_threshold() == before, file=sys.stderr)"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    status, runs, restored = done.stderr.split()[-3:]
    assert (status, restored) == ("0", "True"), done.stderr
    assert int(runs) <= 5, f"{runs} collections during the command (about 120 at 700)"


def test_check_prints_resolved_config():
    out = pfollow("check", CONFIG, "--set", "simulation.duration=7")
    assert out.returncode == 0
    assert "duration: 7" in out.stdout and "unknown parameters: ['a5']" in out.stdout


def test_run_and_plot(tmp_path):
    rec_path = tmp_path / "run.h5"
    out = pfollow("run", CONFIG, "--set", "simulation.duration=0.5", "-o", rec_path)
    assert out.returncode == 0, out.stderr
    assert "real-time factor" in out.stdout and "estimate a5" in out.stdout
    assert "final path errors" in out.stdout
    rec = load_recording(rec_path)
    assert rec.status == "complete" and rec.t[-1] == pytest.approx(0.5)
    figs = tmp_path / "figs"
    out = pfollow("plot", rec_path, "-o", figs)
    assert out.returncode == 0, out.stderr
    names = sorted(p.name for p in figs.iterdir())
    assert names == ["errors.png", "estimates.png", "path.png", "summary.png", "torques.png"]
    assert all((figs / n).stat().st_size > 10_000 for n in names)


@pytest.mark.parametrize(
    ("mutate", "message"),
    [
        (lambda d: d["controller"]["dynamic"].update(Kd=-1), "controller.dynamic.Kd"),
        (lambda d: d.update(extra=1), "unknown key 'extra'"),
        (lambda d: d["robot"].update(frame="hand"), "robot.frame"),
        (lambda d: d["simulation"].update(q0=[1, 2]), "simulation.q0"),
    ],
)
def test_bad_input_one_line_exit_2(tmp_path, mutate, message):
    data = paper_config_dict()
    mutate(data)
    path = write_config(tmp_path, data)
    out = pfollow("run", path)
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("pfollow: error: ") and message in lines[0]
    assert "Traceback" not in out.stderr


def test_missing_files_exit_2(tmp_path):
    out = pfollow("run", tmp_path / "nope.yaml")
    assert out.returncode == 2 and "configuration file not found" in out.stderr
    out = pfollow("plot", tmp_path / "nope.h5")
    assert out.returncode == 2 and "recording not found" in out.stderr


def test_debug_shows_traceback(tmp_path):
    out = pfollow("--debug", "run", tmp_path / "nope.yaml")
    assert out.returncode != 0 and "Traceback" in out.stderr


def test_diverged_run_exits_1_and_keeps_the_file(tmp_path):
    rec_path = tmp_path / "div.h5"
    out = pfollow(
        "run",
        CONFIG,
        "--set",
        "simulation.dt=0.05",
        "--set",
        "simulation.integrator=euler",
        "--set",
        "controller.dynamic.Kd=5000",
        "-o",
        rec_path,
    )
    assert out.returncode == 1
    rec = load_recording(rec_path)
    assert rec.status == "failed" and len(rec.t) >= 1


def test_ctrl_c_keeps_what_was_simulated(tmp_path):
    """On the Pinocchio engine (the compiled one finishes this run before the signal; its own
    SIGINT test is in test_engines_compiled.py)."""
    rec_path = tmp_path / "int.h5"
    cmd = ["run", str(CONFIG), "-o", str(rec_path), "--set", "simulation.engine=pinocchio"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "pfollow.cli", *cmd],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    line = proc.stderr.readline()  # "pfollow: running ..." once the simulation starts
    assert "running" in line
    time.sleep(1.5)
    os.kill(proc.pid, signal.SIGINT)
    proc.wait(timeout=60)
    assert proc.returncode == 130
    rec = load_recording(rec_path)
    assert rec.status == "interrupted"
    assert 0.1 < rec.t[-1] < 90 and len(rec.t) > 10


def test_ctrl_c_after_the_command_ends_the_process_quietly():
    """The entry point flushes the command's output, and a Ctrl-C once the command is over
    (while the interpreter shuts down, where a KeyboardInterrupt is a traceback from
    threading._shutdown) ends the process at once: exit status 130, the output kept, no
    traceback. Here the signal is sent right after the command returns, deterministically."""
    code = (
        "import os, signal, sys, time; from pfollow.cli.command_line import entry; "
        f"sys.argv = ['pfollow', 'inspect', {str(ROOT / 'urdf' / 'rtr.urdf')!r}]; "
        "status = entry(); os.kill(os.getpid(), signal.SIGINT); time.sleep(5); "
        "print('not reached')"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert done.returncode == 130, (done.returncode, done.stderr)
    assert "joint2: prismatic" in done.stdout and "not reached" not in done.stdout
    assert done.stderr == ""
