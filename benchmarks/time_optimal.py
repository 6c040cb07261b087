"""The time-optimal timing law against the alternatives, for docs/planning.md.

For each shipped time-optimal example (the UR5 and the RTR on their helices, plant = model,
the tool starting on the path at rest):

- its traversal time, and toppra called directly on the same joint path (its own
  ``SplineInterpolator`` through the walk's waypoints) with the same limits and margins;
- the fastest constant speed that keeps the same hard limits (the URDF's joint speeds and
  efforts) in the same closed-loop simulation, found by bisection: a constant-speed law
  s_d = s0 + v t run until s_d reaches the end of the distance;
- the closed-loop ratios of the torques and joint speeds to their limits, sampled at every
  control step, on both engines.

Writes docs/figures/planning_<robot>.png (s_d' against time, and |u| / limit per joint, for the
time-optimal law and the fastest constant speed) unless --no-figures.

Run: python benchmarks/time_optimal.py [--no-figures]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin

from pfollow.io.experiment import build_configured
from pfollow.planning import JointPathFunctions, walk_path
from pfollow.planning.time_optimal import limit_ratios

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = {
    "ur5": ROOT / "configs" / "examples" / "ur5_time_optimal.yaml",
    "rtr": ROOT / "configs" / "examples" / "rtr_time_optimal.yaml",
}


def toppra_direct(experiment) -> float:
    """toppra on the walk's waypoints through its own spline, with the law's limits."""
    import toppra
    import toppra.algorithm
    import toppra.constraint as tc

    toppra.setup_logging("CRITICAL")
    law, stage = experiment.timing, experiment.controller.kinematic
    s0 = law.profile.timing.s[0]
    path = walk_path(JointPathFunctions(stage), experiment.q0, s0, s0 + law.distance,
                     law.distance / law.grid)  # fmt: skip
    v = law.margins[0] * law.limits.velocity
    tau = law.margins[2] * law.limits.torque
    model = stage.robot.model
    data = model.createData()
    constraints = [
        tc.JointVelocityConstraint(np.c_[-v, v]),
        tc.JointTorqueConstraint(lambda q, dq, ddq: pin.rnea(model, data, q, dq, ddq),
                                 np.c_[-tau, tau], np.zeros(model.nv),
                                 discretization_scheme=tc.DiscretizationType.Interpolation),
    ]  # fmt: skip
    spline = toppra.SplineInterpolator(path.s, path.q)
    algorithm = toppra.algorithm.TOPPRA(constraints, spline, gridpoints=path.s,
                                        parametrizer="ParametrizeConstAccel")  # fmt: skip
    return float(algorithm.compute_trajectory(0.0, 0.0).duration)


def constant_speed_run(config: Path, speed: float, s0: float, distance: float):
    """The same run with s_d = s0 + speed t until s_d reaches s0 + distance."""
    experiment = build_configured(str(config), [
        f"timing={{kind: constant_speed, speed: {float(speed)!r}, s0: {float(s0)!r}}}",
        f"simulation.duration={float(distance / speed)!r}",
        "simulation.compiler=none",  # the VM: no build for each speed of the bisection
        "plant.torque_limits=none",  # measured against the limits, not clipped
    ])  # fmt: skip
    return experiment, experiment.run()


def fastest_constant_speed(config: Path, limits, s0: float, distance: float):
    """Bisection on the speed: the largest whose closed loop keeps |u| <= tau_lim and
    |v| <= v_lim at every control step."""

    def within(speed: float) -> bool:
        _, result = constant_speed_run(config, speed, s0, distance)
        ratios = limit_ratios(limits, result.v, result.u)
        return result.ok and max(r.max() for r in ratios.values()) <= 1.0

    lo, hi = 1e-3, 10.0
    while not within(lo):
        lo /= 4
    for _ in range(30):
        mid = np.sqrt(lo * hi)
        lo, hi = (mid, hi) if within(mid) else (lo, mid)
        if hi / lo < 1.002:
            break
    return lo


def _speeds_torques(result):
    return result.v, result.u


def figure(name: str, experiment, result, constant, speed: float, out: Path) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    lim = experiment.timing.limits.torque
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    s_dot = experiment.timing.profile.timing.sample(result.t)[1]
    axes[0].plot(result.t, s_dot, label="time-optimal s_d'")
    axes[0].plot(constant.t, np.full(len(constant.t), speed), label="fastest constant speed")
    axes[0].set_ylabel("s_d' [m/s]")
    axes[0].legend(fontsize=8, loc="upper right")
    for ax, run, title in (
        (axes[1], result, "time-optimal"),
        (axes[2], constant, "constant speed"),
    ):
        for j, joint in enumerate(experiment.model.velocity_names):
            ax.plot(run.t, np.abs(run.u[:, j]) / lim[j], lw=1.0, label=joint)
        ax.axhline(1.0, color="tab:red", lw=0.8, ls="--", label="limit")
        ax.axhline(experiment.timing.margins[2], color="0.5", lw=0.8, ls=":",
                   label="planned (torque_margin)")  # fmt: skip
        ax.set_ylabel(f"|u| / limit, {title}")
        ax.set_ylim(0, 1.1)
        ax.legend(fontsize=7, loc="upper right")
    axes[2].set_xlabel("t [s]")
    fig.suptitle(f"{name}: closed-loop torques against the URDF's effort limits")
    fig.tight_layout()
    path = out / f"planning_{name}.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--no-figures", action="store_true")
    args = parser.parse_args()
    print("| robot | time-optimal [s] | toppra directly [s] | ratio | closed loop max |u|/limit "
          "| max |v|/limit | at margins 1 [s] | its max |u|, |v| / limit | fastest constant "
          "speed [m/s] | its traversal [s] |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|---|---|")
    for name, config in EXAMPLES.items():
        runs = {}
        for engine in ("compiled", "pinocchio"):
            experiment = build_configured(str(config), [f"simulation.engine={engine}"])
            runs[engine] = experiment.run()
        result = runs["compiled"]
        gap = float(np.abs(runs["compiled"].q - runs["pinocchio"].q).max())
        law = experiment.timing
        t_opt = law.profile.traversal_time
        direct = toppra_direct(experiment)
        ratios = {e: limit_ratios(law.limits, r.v, r.u) for e, r in runs.items()}
        s0, distance = float(law.profile.timing.s[0]), law.distance
        speed = fastest_constant_speed(config, law.limits, s0, distance)
        _, constant = constant_speed_run(config, speed, s0, distance)
        worst_u = max(r["torque"].max() for r in ratios.values())
        worst_v = max(r["velocity"].max() for r in ratios.values())
        full = build_configured(str(config), ["timing.torque_margin=1", "timing.velocity_margin=1"])
        full_ratios = limit_ratios(full.timing.limits, *_speeds_torques(full.run()))
        smooth = build_configured(
            str(config),
            ["timing.torque_margin=1", "timing.velocity_margin=1", "simulation.control=continuous"],
        )
        smooth_ratios = limit_ratios(smooth.timing.limits, *_speeds_torques(smooth.run()))
        print(f"<!-- {name} at margins 1: max |u|/limit {full_ratios['torque'].max():.4f} "
              f"sampled, {smooth_ratios['torque'].max():.4f} under continuous control (the "
              "zero-order hold's share) -->", file=sys.stderr)  # fmt: skip
        print(f"| {name} | {t_opt:.4g} | {direct:.4g} | {t_opt / direct:.4f} | {worst_u:.3f} | "
              f"{worst_v:.3f} | {full.timing.profile.traversal_time:.4g} | "
              f"{full_ratios['torque'].max():.3f}, {full_ratios['velocity'].max():.3f} | "
              f"{speed:.4g} | {distance / speed:.4g} |")  # fmt: skip
        print(f"<!-- {name}: engines agree to {gap:.2g} rad in q; limit scale "
              f"{law.profile.limit_scale:.4g}; solve {law.profile.solve_time:.3g} s -->",
              file=sys.stderr)  # fmt: skip
        if not args.no_figures:
            path = figure(name, experiment, result, constant, speed, ROOT / "docs" / "figures")
            print(f"figure: {path}", file=sys.stderr)


if __name__ == "__main__":
    main()
