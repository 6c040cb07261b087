"""Cost of planning: ``pfollow plan`` on the UR5 helix over its 20-s run, and the time-optimal
law's solve at 200 grid points, against a floor measured in the same process.

The floor is the bare loop of one ``pin.rnea`` and one ``pin.aba`` per step on the RTR
(bench_step.py); each figure is printed in seconds and as the number of floor steps it costs.
The goals (issue: feasible paths) are under 1 s each on one core. Measured:

- the plan in the library (``Experiment.plan()``, its walk functions built anew each time),
  alone and with building the experiment (loading the URDF);
- the whole command ``pfollow plan`` as a user runs it (start-up, build, walk, JSON, figures);
- the time-optimal solve: toppra with speed and torque constraints at 200 grid points plus the
  control-rate check (``solve_time_optimal``), and ``TimeOptimal.prepare`` (walk included).

Run: python benchmarks/bench_plan.py [--repeats R]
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_step import floor_step

from pfollow.io.experiment import build_configured
from pfollow.planning import JointPathFunctions, TimeOptimal, solve_time_optimal, walk_path

ROOT = Path(__file__).resolve().parents[1]
UR5 = ROOT / "configs" / "examples" / "ur5_position.yaml"
UR5_TIME_OPTIMAL = ROOT / "configs" / "examples" / "ur5_time_optimal.yaml"


def timed(f, repeats: int) -> float:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    floor = statistics.median(floor_step(20000) for _ in range(5))

    experiment = build_configured(str(UR5), [])
    experiment.plan()  # warm: imports, first CasADi functions

    def build_and_plan():
        return build_configured(str(UR5), []).plan()

    t_plan = timed(experiment.plan, args.repeats)
    t_build_plan = timed(build_and_plan, args.repeats)
    points = len(experiment.plan().path)

    def command():
        with tempfile.TemporaryDirectory() as out:
            done = subprocess.run(
                [sys.executable, "-m", "pfollow.cli", "plan", str(UR5), "-o", out],
                capture_output=True,
                env={**os.environ, "MPLBACKEND": "Agg"},
            )
            assert done.returncode == 0, done.stderr

    t_command = timed(command, max(3, args.repeats // 2))

    to = build_configured(str(UR5_TIME_OPTIMAL), [])
    law, stage = to.timing, to.controller.kinematic
    path = walk_path(JointPathFunctions(stage), to.q0, 0.0, law.distance, law.distance / 200)

    def solve():
        return solve_time_optimal(path, stage.robot, law.limits, 1e-3, 0.0, 0.0, *law.margins)

    t_solve = timed(solve, args.repeats)

    def prepare():
        fresh = TimeOptimal(law.distance, grid=200)
        fresh.prepare(stage, to.q0, 0.0, 1e-3)  # the walk, and the solve unless cached

    t_prepare = timed(prepare, args.repeats)

    print(f"floor: {floor * 1e6:.2f} us per step (rnea + aba on the RTR)")
    rows = [
        (f"plan of a built experiment (UR5 helix, 20-s run, {points} points)", t_plan),
        ("the same with building the experiment (loading the UR5)", t_build_plan),
        ("pfollow plan, whole command (start-up, walk, JSON, 3 figures)", t_command),
        ("time-optimal solve, 200 grid points (toppra + control-rate check)", t_solve),
        ("TimeOptimal.prepare (walk 200 points + cached solve)", t_prepare),
    ]
    for name, seconds in rows:
        goal = (
            ""
            if "prepare" in name
            else ("  (goal < 1 s)" if seconds < 1 else "  (goal 1 s: MISSED)")
        )
        print(f"{name}: {seconds:.3f} s = {seconds / floor:,.0f} floor steps{goal}")


if __name__ == "__main__":
    main()
