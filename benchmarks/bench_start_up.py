"""Fixed costs of the command line as a user pays them: the wall time of ``pfollow --help``,
``pfollow check`` and ``pfollow run`` of the paper's first experiment, warm (run before: the
engine cache hands it the traced step and its code) and traced (a gain changed, so the step
is traced and checked again while its C, whose numbers are inputs, comes from the cache),
against a floor measured alternately in the same run: a Python that imports what any
pfollow command needs (numpy, Pinocchio, CasADi, pydantic, PyYAML, h5py) and does nothing.
These machines are shared and noisy: compare the ratios and the minima, not one run.
The commands run from a temporary folder (so ``-m pfollow`` is the installed package, as a
user runs it) with Python's bytecode cache on (``PYTHONDONTWRITEBYTECODE`` dropped: without
it every module is compiled from source at every start, 0.15-0.2 s).

Goals (issue 19): --help 0.2 s, check 0.4 s, a warm run 0.5 s.

Run: python benchmarks/bench_start_up.py [--repeats 7]
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper" / "linear_one_param.yaml"
FLOOR = "import numpy, pinocchio, casadi, pydantic, yaml, h5py"
GOALS = {"pfollow --help": 0.2, "pfollow check": 0.4, "pfollow run, warm": 0.5}


def commands(out: Path) -> dict[str, list[str]]:
    pfollow = [sys.executable, "-m", "pfollow"]
    run = [*pfollow, "run", str(CONFIG), "-o", str(out)]
    return {
        "floor (imports only)": [sys.executable, "-c", FLOOR],
        "pfollow --help": [*pfollow, "--help"],
        "pfollow check": [*pfollow, "check", str(CONFIG)],
        "pfollow run, warm": run,
        "pfollow run, traced": run,  # with a Kp of its own each time: see main
    }


def timed(cmd: list[str], env: dict, cwd: str) -> float:
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, env=env, capture_output=True, text=True, cwd=cwd)
    took = time.perf_counter() - t0
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(cmd)} failed: {proc.stderr.strip()[-300:]}")
    return took


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        env = {**os.environ, "PFOLLOW_CACHE_DIR": str(Path(tmp) / "cache")}
        env["PFOLLOW_PROGRESS"] = "0"
        env.pop("PYTHONDONTWRITEBYTECODE", None)
        cmds = commands(Path(tmp) / "r.h5")
        for cmd in cmds.values():  # the first build fills the cache; bytecode is written
            timed(cmd, env, tmp)
        times: dict[str, list[float]] = {name: [] for name in cmds}
        for k in range(args.repeats):
            for name, cmd in cmds.items():
                if name.endswith("traced"):
                    cmd = [*cmd, "--set", f"controller.kinematic.Kp={1.0 + 0.01 * (k + 1)}"]
                times[name].append(timed(cmd, env, tmp))
    floor = min(times["floor (imports only)"])
    print(f"{'command':28s} {'min [s]':>8s} {'median':>8s} {'min / floor':>12s} {'goal':>6s}")
    for name, ts in times.items():
        goal = f"{GOALS[name]:.1f}" if name in GOALS else ""
        print(
            f"{name:28s} {min(ts):8.3f} {statistics.median(ts):8.3f} "
            f"{min(ts) / floor:12.2f} {goal:>6s}"
        )


if __name__ == "__main__":
    main()
