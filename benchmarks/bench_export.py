"""Cost of one call of the exported C controller against the floor, in one run.

Exports the paper's first experiment (configs/paper/linear_one_param.yaml) and the UR5 6-D
example, builds each with the Makefile of the export (-O2, portable: no -march=native, as
for a robot's computer) and runs its ``make bench`` (20000 calls along a small motion, each
timed); the floor (one ``pin.rnea`` and one ``pin.aba`` per step from Python, the engines'
floor) is measured before and after on the same arm. Prints the median,
the 99.9th percentile and the worst call (on a shared machine without a real-time kernel the
worst is the operating system's preemption, not the code), and the median as a ratio to the
floor.

Run: python benchmarks/bench_export.py
"""

from __future__ import annotations

import re
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_step import floor_step

from pfollow.export import write_export
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = {
    "paper RTR, adaptive (a5)": ROOT / "configs" / "paper" / "linear_one_param.yaml",
    "UR5 6-D, adaptive (10 parameters)": ROOT / "configs" / "examples" / "ur5_pose_payload.yaml",
}


def main() -> None:
    for label, path in CONFIGS.items():
        experiment = build_experiment(load_config(path), path.parent)
        model = experiment.plant.robot.model
        with tempfile.TemporaryDirectory() as tmp:
            folder = write_export(experiment, tmp).folder
            floors = [floor_step(20000, model)]
            runs = []
            for _ in range(3):
                out = subprocess.run(["make", "-s", "-C", folder, "bench"], capture_output=True,
                                     text=True, check=True).stdout  # fmt: skip
                found = re.search(r"worst ([\d.]+) us, 99.9th percentile ([\d.]+) us, "
                                  r"median ([\d.]+) us", out)  # fmt: skip
                runs.append(tuple(float(found.group(k)) for k in (3, 2, 1)))
                floors.append(floor_step(20000, model))
        floor = statistics.median(floors) * 1e6
        median = statistics.median(r[0] for r in runs)
        tail = max(r[1] for r in runs)
        worst = max(r[2] for r in runs)
        print(f"{label:34s}: median {median:5.2f} us = {median / floor:4.2f} x floor "
              f"({floor:.2f} us), 99.9 % {tail:5.2f} us, worst {worst:6.1f} us")  # fmt: skip


if __name__ == "__main__":
    main()
