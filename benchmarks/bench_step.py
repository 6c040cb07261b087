"""Cost per control step of the paper's adaptive run against a floor, in one process.

The floor is the bare loop every simulator of this arm pays for: one ``pin.rnea`` and one
``pin.aba`` per step on the same URDF, with semi-implicit Euler. pfollow's step is the
paper's first experiment (configs/paper/linear_one_param.yaml) with sampled control and
semi-implicit Euler, recording every step. Both are measured alternately, several times,
and the ratio of the medians is printed: on a shared, noisy machine the ratio is what
carries over, not the absolute times. The real-time factor of the continuous RK4 run (the
paper's set-up) is measured too.

Run: python benchmarks/bench_step.py [--steps N] [--repeats R]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pfollow
from pfollow.config import load_config
from pfollow.experiment import build_experiment

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper" / "linear_one_param.yaml"


def floor_step(steps: int) -> float:
    model = pin.buildModelFromUrdf(str(ROOT / "urdf" / "rtr.urdf"))
    data = model.createData()
    q, v, zero = np.array([0.0, -0.9, 1.5]), np.zeros(3), np.zeros(3)
    dt = 1e-3
    t0 = time.perf_counter()
    for _ in range(steps):
        tau = pin.rnea(model, data, q, v, zero)
        a = pin.aba(model, data, q, v, tau)
        v = v + dt * a
        q = q + dt * v
    return (time.perf_counter() - t0) / steps


def pfollow_step(steps: int, integrator: str = "euler", control: str = "sampled") -> float:
    config = load_config(
        CONFIG,
        [
            f"simulation.duration={steps * 1e-3}",
            f"simulation.integrator={integrator}",
            f"simulation.control={control}",
        ],
    )
    experiment = build_experiment(config, CONFIG.parent)
    t0 = time.perf_counter()
    result = experiment.run()
    elapsed = time.perf_counter() - t0
    if not result.ok:
        raise RuntimeError(result.message)
    return elapsed / steps


def cpu_name() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()

    print(
        f"machine: {cpu_name()}, {platform.python_implementation()} {platform.python_version()}, "
        f"numpy {np.__version__}, pinocchio {pin.__version__}, pfollow {pfollow.__version__}"
    )
    floor_step(2000), pfollow_step(2000)  # warm-up
    floors, ours = [], []
    for _ in range(args.repeats):
        floors.append(floor_step(args.steps))
        ours.append(pfollow_step(args.steps))
    f, o = statistics.median(floors), statistics.median(ours)
    print(
        f"floor (rnea + aba + Euler)          : {f * 1e6:7.2f} us/step (median of {args.repeats})"
    )
    print(f"pfollow adaptive, sampled, Euler    : {o * 1e6:7.2f} us/step")
    print(f"ratio pfollow / floor               : {o / f:7.2f}   (goal <= 4)")
    rk4 = pfollow_step(args.steps // 2, "rk4", "continuous")
    print(
        f"pfollow adaptive, continuous, RK4   : {rk4 * 1e6:7.2f} us/step "
        f"= {rk4 / f:.1f} x floor, real-time factor at dt = 1 ms: {1e-3 / rk4:.2f}"
    )


if __name__ == "__main__":
    main()
