"""Cost per control step as a user pays it: the wall time of the whole ``pfollow run``
command (start-up, build or cache, simulation, recording, summary) of a long run minus a short
one, per step of the difference, against the floor of bench_step.py (one rnea, one aba and an
Euler step in a Python loop) measured alternately in the same run, and the fixed cost (the
short run's wall time). The RTR is the paper's first run under sampled control with the Euler
integrator (the configuration bench_step.py times); the UR5 is the 6-D example
(configs/examples/ur5_pose_payload.yaml). Each is timed with every step recorded
(``output.record_every: 1``, the default) and every tenth, and their ratio printed; with
``--engine pinocchio`` the loop in Python. The Panda is the 7-joint example
(configs/examples/panda_redundant.yaml: a 3-D path, the joint-limit objective, the adaptive
law), against the floor of its own 7-joint model. Goals (issue 36): 0.06 x floor (RTR), 0.2 x
floor (UR5), at most 1.5 x between record_every 1 and 10; the pinocchio engine at most 2 x
floor; (issue 33) the Panda at most 0.5 x floor.

Run: python benchmarks/bench_end_to_end.py [--repeats 3] [--engine compiled|pinocchio]
[--case RTR|UR5|Panda ...]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pinocchio as pin
from bench_step import floor_step

ROOT = Path(__file__).resolve().parents[1]
CASES = {
    "RTR, paper run, sampled Euler": (
        ROOT / "configs" / "paper" / "linear_one_param.yaml",
        ["simulation.integrator=euler", "simulation.control=sampled"], (100.0, 2000.0),
        ROOT / "urdf" / "rtr.urdf",
    ),
    "UR5 6-D example": (
        ROOT / "configs" / "examples" / "ur5_pose_payload.yaml", [], (5.0, 180.0), None,
    ),
    "Panda 7 joints, joint-limit objective, adaptive": (
        ROOT / "configs" / "examples" / "panda_redundant.yaml", [], (5.0, 180.0), None,
    ),
}  # fmt: skip


def wall(config: Path, overrides: list[str], duration: float, out: Path) -> float:
    sets = [x for o in [*overrides, f"simulation.duration={duration}"] for x in ("--set", o)]
    cmd = [sys.executable, "-m", "pfollow", "run", str(config), "-o", str(out), *sets]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t0


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--engine", choices=("compiled", "pinocchio"), default="compiled")
    parser.add_argument("--case", nargs="*", help="the cases whose label starts so (all)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "run.h5"
        for label, (config, overrides, (short, long), urdf) in CASES.items():
            if args.case and not any(label.startswith(c) for c in args.case):
                continue
            model = None
            if urdf is None:
                from pfollow.io.experiment import build_configured

                model = build_configured(config, []).plant.robot.model
            else:
                model = pin.buildModelFromUrdf(str(urdf))
            if args.engine == "pinocchio":  # shorter: the loop in Python
                short, long = short / 20, long / 20
            overrides = [*overrides, f"simulation.engine={args.engine}"]
            per_every = {}
            for every in (1, 10):
                sets = [*overrides, f"output.record_every={every}"]
                wall(config, sets, short, out)  # built, cached
                per_step, fixed, floors = [], [], []
                for _ in range(args.repeats):
                    floors.append(floor_step(20000, model))
                    a = wall(config, sets, short, out)
                    b = wall(config, sets, long, out)
                    steps = round((long - short) / 1e-3)
                    per_step.append((b - a) / steps)
                    fixed.append(a)
                f, s = statistics.median(floors), statistics.median(per_step)
                per_every[every] = s / f
                head = f"{label}, {args.engine}, record_every {every}"
                print(f"{head}: {s * 1e6:.2f} us/step end to end = {s / f:.3f} x floor "
                      f"({f * 1e6:.2f} us); a {short:g}-s run's wall time "
                      f"{statistics.median(fixed):.2f} s (medians of {args.repeats})")  # fmt: skip
            print(f"{label}, {args.engine}: record_every 1 / 10 = "
                  f"{per_every[1] / per_every[10]:.2f}")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
