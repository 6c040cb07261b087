"""Cost per control step of the paper's adaptive run against a floor, in one process.

The floor is the bare loop every simulator of this arm pays for: one ``pin.rnea`` and one
``pin.aba`` per step on the same URDF, with semi-implicit Euler. pfollow's step is the
paper's first experiment (configs/paper/linear_one_param.yaml) with sampled control and
semi-implicit Euler, recording as that config does (every 10th step). Two bounds are timed
beside it (see fused_step.py): the same step hand-fused into one pure-Python loop, checked to
reproduce pfollow's trajectory, and that loop's Pinocchio calls alone. All are measured
alternately, several times, and the ratios of the medians to the floor are printed: on a
shared, noisy machine the ratio is what carries over, not the absolute times. The real-time
factor of the continuous RK4 run (the paper's set-up) is measured too.

Run: python benchmarks/bench_step.py [--steps N] [--repeats R]
"""

from __future__ import annotations

import argparse
import platform
import statistics
import sys
import time
from pathlib import Path

import numpy as np
import pinocchio as pin

import pfollow
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

sys.path.insert(0, str(Path(__file__).resolve().parent))
from fused_step import check, pinocchio_only, run_fused

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper" / "linear_one_param.yaml"


def floor_step(steps: int, model: pin.Model | None = None) -> float:
    """The floor on ``model`` (default: the RTR of urdf/rtr.urdf)."""
    if model is None:
        model = pin.buildModelFromUrdf(str(ROOT / "urdf" / "rtr.urdf"))
    data = model.createData()
    q, v, zero = pin.neutral(model) + 0.1, np.zeros(model.nv), np.zeros(model.nv)
    dt = 1e-3
    t0 = time.perf_counter()
    for _ in range(steps):
        tau = pin.rnea(model, data, q, v, zero)
        a = pin.aba(model, data, q, v, tau)
        v = v + dt * a
        q = pin.integrate(model, q, dt * v)
    return (time.perf_counter() - t0) / steps


def paper_experiment(
    integrator: str = "euler",
    control: str = "sampled",
    steps: int = 0,
    engine: str = "pinocchio",
    compiler: str = "auto",
):
    overrides = [f"simulation.integrator={integrator}", f"simulation.control={control}"]
    overrides += [f"simulation.engine={engine}", f"simulation.compiler={compiler}"]
    if steps:
        overrides.append(f"simulation.duration={steps * 1e-3}")
    return build_experiment(load_config(CONFIG, overrides), CONFIG.parent)


def pfollow_step(
    steps: int, integrator: str = "euler", control: str = "sampled", engine: str = "pinocchio"
) -> float:
    """Wall time per step of one run; for the compiled engine the build (done once, cached)
    is not counted: ``result.wall_time`` is the simulation alone."""
    return _per_step(paper_experiment(integrator, control, steps, engine), steps)


def compiled_step(steps: int, compiler: str, integrator="euler", control="sampled") -> float:
    """The compiled engine per step: ``compiler`` ``auto`` (C) or ``none`` (CasADi's VM)."""
    return _per_step(paper_experiment(integrator, control, steps, "compiled", compiler), steps)


def _per_step(experiment, steps: int) -> float:
    result = experiment.run()
    if not result.ok:
        raise RuntimeError(result.message)
    return result.wall_time / steps


UR5_CONFIG = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"


def ur5_pose(steps: int, engine: str = "compiled"):
    """(seconds per step, experiment) of the UR5 6-D example (sampled, as configured)."""
    config = load_config(UR5_CONFIG, [f"simulation.engine={engine}"])
    steps = min(steps, round(config.simulation.duration / config.simulation.dt))  # its run
    config.simulation.duration = steps * config.simulation.dt
    experiment = build_experiment(config, UR5_CONFIG.parent)
    return _per_step(experiment, steps), experiment


def first_builds() -> None:
    """Build and run times of the README's first run (the paper's 100-s continuous RK4
    run) and of the UR5 6-D example, from an empty cache, then from the cache."""
    import os
    import tempfile

    with tempfile.TemporaryDirectory() as cache:
        os.environ["PFOLLOW_CACHE_DIR"] = cache
        try:
            for label, path in (("paper, 100 s, RK4", CONFIG), ("UR5 6-D, 20 s", UR5_CONFIG)):
                for attempt in ("first build", "from the cache"):
                    config = load_config(path, ["simulation.engine=compiled"])
                    t0 = time.perf_counter()
                    experiment = build_experiment(config, path.parent)
                    result = experiment.run()
                    total = time.perf_counter() - t0
                    info = result.engine
                    print(
                        f"{label:18s} {attempt:15s}: trace {info.symbolic_time:5.2f} s, "
                        f"build {info.build_time:5.2f} s, run {result.wall_time:5.3f} s "
                        f"({result.status}; {total:5.2f} s in all)"
                    )
        finally:
            del os.environ["PFOLLOW_CACHE_DIR"]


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
    parser.add_argument(
        "--governor-only",
        action="store_true",
        help="only the governed timing law's cost (docs/planning.md)",
    )
    args = parser.parse_args()
    if args.governor_only:
        governor_cost(args.steps, args.repeats)
        return

    print(
        f"machine: {cpu_name()}, {platform.python_implementation()} {platform.python_version()}, "
        f"numpy {np.__version__}, pinocchio {pin.__version__}, pfollow {pfollow.__version__}"
    )
    experiment = paper_experiment()
    print(f"fused loop reproduces pfollow's q to {check(experiment):.1e} after 2000 steps")
    floor_step(2000), pfollow_step(2000)  # warm-up
    compiled_step(args.steps, "auto"), compiled_step(args.steps, "none")  # builds, cached
    times: dict[str, list[float]] = {
        "floor": [], "pfollow": [], "fused": [], "pin": [], "c": [], "vm": []
    }  # fmt: skip
    for _ in range(args.repeats):
        times["floor"].append(floor_step(args.steps))
        times["pfollow"].append(pfollow_step(args.steps))
        # the compiled rows run longer, so that a run's fixed cost (printed below) is not
        # counted as cost per step: 10x and 5x the steps (100000 = the paper's whole run)
        times["c"].append(compiled_step(args.steps * 10, "auto"))
        times["vm"].append(compiled_step(args.steps * 5, "none"))
        times["fused"].append(run_fused(experiment, args.steps)[0])
        times["pin"].append(pinocchio_only(experiment, args.steps))
    med = {key: statistics.median(val) for key, val in times.items()}
    f = med["floor"]
    rows = [
        ("floor (rnea + aba + Euler)", "floor"),
        ("pinocchio engine, sampled, Euler", "pfollow"),
        ("compiled engine (C), sampled, Euler", "c"),
        ("compiled engine (CasADi VM), same", "vm"),
        ("bound: the same step hand-fused", "fused"),
        ("bound: its Pinocchio calls alone", "pin"),
    ]
    for label, key in rows:
        print(f"{label:38s}: {med[key] * 1e6:7.2f} us/step = {med[key] / f:5.2f} x floor")
    print(
        f"(medians of {args.repeats}; goals: pinocchio <= 4, compiled C <= 0.1, "
        "compiled VM <= 0.5 x floor)"
    )
    fixed = {
        b: statistics.median(compiled_step(10, b) * 10 for _ in range(5)) for b in ("auto", "none")
    }
    print(
        f"fixed cost of a compiled run (10 steps; a chunk of 20000 steps set up, the first "
        f"projection): C {fixed['auto'] * 1e3:.2f} ms, VM {fixed['none'] * 1e3:.2f} ms"
    )
    for label, engine in (("pinocchio", "pinocchio"), ("compiled", "compiled")):
        n = args.steps // 2 if engine == "pinocchio" else 100_000
        rk4 = (
            pfollow_step(n, "rk4", "continuous")
            if engine == "pinocchio"
            else compiled_step(n, "auto", "rk4", "continuous")
        )
        print(
            f"{label:9s} engine, continuous, RK4 : {rk4 * 1e6:7.2f} us/step = {rk4 / f:5.2f} x "
            f"floor, real-time factor at dt = 1 ms: {1e-3 / rk4:.1f}"
        )

    _, ur5_experiment = ur5_pose(1000)  # builds, cached
    ur5_model = ur5_experiment.plant.robot.model
    ur5: dict[str, list[float]] = {"floor": [], "compiled": [], "pinocchio": []}
    for _ in range(args.repeats):
        ur5["floor"].append(floor_step(args.steps, ur5_model))
        ur5["compiled"].append(ur5_pose(args.steps)[0])
        ur5["pinocchio"].append(ur5_pose(args.steps // 4, "pinocchio")[0])
    med = {key: statistics.median(val) for key, val in ur5.items()}
    for label, key in (("UR5 floor (rnea + aba + Euler)", "floor"),
                       ("UR5 6-D, compiled engine (C)", "compiled"),
                       ("UR5 6-D, pinocchio engine", "pinocchio")):  # fmt: skip
        print(
            f"{label:38s}: {med[key] * 1e6:7.2f} us/step = {med[key] / med['floor']:5.2f} x floor"
        )
    print("(goal: UR5 6-D compiled <= 0.5 x its floor)")
    first_builds()


GOVERNED_RTR = [
    "timing={kind: governed, speed: 0.1, distance: 8.0, torque_limits: urdf}",
]
"""The paper's run with s_d governed at its nominal 0.1 m/s (the RTR's URDF efforts)."""
OPTIMAL_RTR = ["timing={kind: time_optimal, distance: 8.0, torque_limits: urdf}"]
"""The same run timed offline: a table and a non-zero s_d'', as the governed law has (the
paper's linear law has s_d'' = 0, and CasADi drops every term it multiplies)."""
GOVERNED_UR5 = ROOT / "configs" / "examples" / "ur5_governed.yaml"


def _compiled_per_step(path: Path, overrides: list[str], steps: int) -> float:
    if path == GOVERNED_UR5:  # its 4-s run: beyond, s_d at 1.2 m/s leaves the reach
        steps = min(steps, 4000)
    overrides = [*overrides, "simulation.engine=compiled", f"simulation.duration={steps * 1e-3}"]
    overrides.append("output.record_every=10")  # as the paper's run: the step, not the rows
    config = load_config(path, overrides)
    return _per_step(build_experiment(config, path.parent), steps)


def governor_cost(steps: int, repeats: int) -> None:
    """The compiled step with the governed timing law against the same step with a law of
    time alone, each as a ratio to its arm's floor measured alternately in the same run:
    the paper's RTR run (sampled, Euler) and the UR5 governed example (against constant
    speed), and the RTR run timed offline (time-optimal). Goal: the governor adds at most
    20 %."""
    sampled = ["simulation.integrator=euler", "simulation.control=sampled"]
    ur5 = build_experiment(load_config(GOVERNED_UR5), GOVERNED_UR5.parent).plant.robot.model
    cases = {
        "RTR paper run, time law": (CONFIG, sampled, None),
        "RTR paper run, time-optimal": (CONFIG, [*sampled, *OPTIMAL_RTR], None),
        "RTR paper run, governed": (CONFIG, [*sampled, *GOVERNED_RTR], None),
        "UR5 example, constant speed": (GOVERNED_UR5, ["timing={kind: constant_speed, "
                                                       "speed: 1.2}"], ur5),
        "UR5 example, governed": (GOVERNED_UR5, [], ur5),
    }  # fmt: skip
    for path, overrides, _ in cases.values():  # build and cache every step function
        _compiled_per_step(path, overrides, 200)
    times: dict[str, list[float]] = {name: [] for name in cases}
    floors: dict[str, list[float]] = {"rtr": [], "ur5": []}
    for _ in range(repeats):
        floors["rtr"].append(floor_step(steps))
        floors["ur5"].append(floor_step(steps, ur5))
        for name, (path, overrides, _) in cases.items():
            times[name].append(_compiled_per_step(path, overrides, steps))
    floor = {key: statistics.median(val) for key, val in floors.items()}
    med = {name: statistics.median(val) for name, val in times.items()}
    for name, (_, _, model) in cases.items():  # per step: a shorter UR5 run is no bias
        f = floor["rtr" if model is None else "ur5"]
        print(f"{name:30s}: {med[name] * 1e6:7.2f} us/step = {med[name] / f:5.2f} x floor")
    pairs = (("RTR (against s_d = t/10)", "RTR paper run, time law", "RTR paper run, governed"),
             ("RTR (against time-optimal)", "RTR paper run, time-optimal",
              "RTR paper run, governed"),
             ("UR5 (against constant speed)", "UR5 example, constant speed",
              "UR5 example, governed"))  # fmt: skip
    for arm, plain, governed in pairs:
        print(
            f"{arm}: the governor adds {100 * (med[governed] / med[plain] - 1):+.1f} % "
            "to the compiled step (goal: at most +20 %)"
        )


if __name__ == "__main__":
    main()
