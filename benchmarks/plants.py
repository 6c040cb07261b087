"""What the controllers do on a plant that is not their model (docs/plants.md, issue 34 item 5).

Part 1, the table: the paper's three experiments and the UR5 payload example, under sampled
control (RK4 at the 1-ms period) on
  (a) Pinocchio's plant, (b) MuJoCo's plant, and
  (c) MuJoCo's plant with rotor inertia (0.05 kg m^2 per joint), joint friction the model
      does not know (viscous 0.2 N m s/rad, Coulomb 0.5 N m), encoders of 2^17 counts per
      turn, the velocity differentiated and filtered at 100 Hz, one period of delay and a
      100 Hz actuator;
the path error is the true tool's distance to the path (not the controller's measured view).

Part 2, the drift: a 2,000-s run of the UR5 payload example on (c) with position and
velocity noise, on a circle of 0.1 m traversed again and again (every joint within its
limits: it excites the estimates poorly), with the plain law and each guard of
controller.dynamic.guard; a figure of the estimates and the path error.

Run: python benchmarks/plants.py [--part table|drift|both] [-o FOLDER] [--duration 2000]
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
PAPER = ROOT / "configs" / "paper"
EXAMPLES = ROOT / "configs" / "examples"

CASES = {
    "paper, a5 (Figs. 4-5)": PAPER / "linear_one_param.yaml",
    "paper, a4 and a5 (Figs. 6-7)": PAPER / "linear_two_params.yaml",
    "paper, s_d quadratic (Figs. 8-10)": PAPER / "square_two_params.yaml",
    "UR5, 2 kg payload": EXAMPLES / "ur5_payload.yaml",
}
SAMPLED = ["simulation.control=sampled", "simulation.integrator=rk4"]
REAL_ARM = [
    "plant.physics=mujoco",
    "plant.armature=0.05",
    "plant.friction={viscous: 0.2, coulomb: 0.5, smoothing: 0.01}",
    "plant.sensors={position_resolution: 131072, velocity: differentiated, velocity_cutoff: 100}",
    "plant.delay_samples=1",
    "plant.actuator={bandwidth: 100}",
]
PLANTS = {
    "(a) Pinocchio": ["simulation.engine=pinocchio"],
    "(b) MuJoCo": ["plant.physics=mujoco"],
    "(c) MuJoCo, real drive": REAL_ARM,
}
NOISE = "plant.sensors={position_resolution: 131072, position_noise: 1.0e-5, velocity_noise: 1.0e-3, velocity: differentiated, velocity_cutoff: 100, seed: 1}"  # noqa: E501
BOX = (
    "controller.dynamic.guard={projection: {bounds: {forearm_link.m: [4.9, 7.9], "
    "forearm_link.mc_x: [-0.3, 0.3], forearm_link.I_xy: [-0.2, 0.2], "
    "forearm_link.I_xz: [-0.2, 0.2]}, fraction: 2.0}}"
)
GUARDS = {
    "plain (eq. 37)": [],
    "projection (box)": [BOX],
    "dead zone 0.01 rad/s": ["controller.dynamic.guard={dead_zone: 0.01}"],
    "leakage 0.005 /s": ["controller.dynamic.guard={leakage: 0.005}"],
}
TRACKED = ("forearm_link.m", "forearm_link.mc_x", "forearm_link.mc_z")
LAP = 2 * np.pi * 0.1 / 0.05
"""One lap of the circle at the example's 0.05 m/s [s]: the figure's moving mean."""
CIRCLE = ["path.radius=0.1", "path.pitch=0.0", "path.origin=[0.35, 0.0, 0.0]", "simulation.q0=null"]
"""A circle of 0.1 m beside the base (not about its axis, whose joint would turn past its
limit after one lap), from the q0 that pfollow finds."""


def run(path: Path, overrides: list[str]) -> dict:
    """One run: its true path error (the tool's distance to the path from the true q),
    estimates, saturated samples."""
    from pfollow.io.config import load_config
    from pfollow.io.experiment import build_experiment

    exp = build_experiment(load_config(path, overrides), path.parent)
    res = exp.run(progress=None)
    robot = exp.model
    # the true foot point to first order from the controller's (recorded on its measured
    # state): s + T . (p_true - p_recorded), then the true tool's distance to r there
    p_true = np.array([robot.tool_position(q) for q in res.q])
    dr = exp.curve.derivatives_at(res.s, 1)[1]
    tangent = dr / np.linalg.norm(dr, axis=1, keepdims=True)
    s_true = res.s + np.einsum("ij,ij->i", tangent, p_true - res.p)
    r_true = exp.curve.derivatives_at(s_true, 0)[0]
    distance_arr = np.linalg.norm(p_true - r_true, axis=1)
    lag = s_true - res.s_d
    a_true = np.asarray(exp.a_true, float)
    scale = np.maximum(np.abs(a_true), 1e-9)
    saturated = 0 if res.saturated is None else int(res.saturated.any(axis=1).sum())
    return {
        "status": res.status,
        "t": res.t,
        "distance": distance_arr,
        "final": float(distance_arr[-1]),
        "lag": float(lag[-1]),
        "rms": float(np.sqrt(np.mean(distance_arr**2))),
        "estimate_error": float(np.max(np.abs(res.a_hat[-1] - a_true) / scale)),
        "names": list(exp.estimate_names),
        "a_hat": res.a_hat,
        "a_true": a_true,
        "saturated": saturated,
        "wall": res.wall_time,
    }


def table(workers: int) -> None:
    jobs = [(c, p, path, [*SAMPLED, *o]) for c, path in CASES.items() for p, o in PLANTS.items()]
    with ProcessPoolExecutor(workers) as pool:
        results = list(pool.map(run, [j[2] for j in jobs], [j[3] for j in jobs]))
    print("| case | plant | status | final distance [mm] | final s - s_d [mm] | "
          "RMS distance [mm] | largest relative estimate error at the end | "
          "saturated samples |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for (case, plant, _, _), r in zip(jobs, results, strict=True):
        print(f"| {case} | {plant} | {r['status']} | {1e3 * r['final']:.3g} | "
              f"{1e3 * r['lag']:+.3g} | {1e3 * r['rms']:.3g} | {r['estimate_error']:.3g} | "
              f"{r['saturated']} |")  # fmt: skip


def drift(workers: int, duration: float, folder: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    base = [*SAMPLED, *REAL_ARM[:-3], NOISE, *REAL_ARM[-2:], *CIRCLE,
            f"simulation.duration={duration}"]  # fmt: skip
    path = EXAMPLES / "ur5_payload.yaml"
    with ProcessPoolExecutor(workers) as pool:
        results = list(pool.map(run, [path] * len(GUARDS), [[*base, *g] for g in GUARDS.values()]))
    fig, axes = plt.subplots(len(TRACKED) + 1, 1, figsize=(8, 9), sharex=True)
    print(
        "| law | status | RMS distance, last 500 s [mm] | final distance [mm] | "
        + " | ".join(f"{n} at the end (true)" for n in TRACKED)
        + " |"
    )
    print("|---|---|---|---|" + "---|" * len(TRACKED))
    notes: list[str] = []
    for (label, _), r in zip(GUARDS.items(), results, strict=True):
        late = r["t"] >= r["t"][-1] - 500.0
        ends = []
        lap = LAP / (r["t"][1] - r["t"][0])  # samples per lap of the circle
        for ax, name in zip(axes, TRACKED, strict=False):
            i = r["names"].index(name)
            line = ax.plot(r["t"], r["a_hat"][:, i], lw=0.3, alpha=0.35)[0]
            mean = np.convolve(r["a_hat"][:, i], np.ones(int(lap)) / int(lap), mode="valid")
            ax.plot(r["t"][: len(mean)] + LAP / 2, mean, lw=1.2, color=line.get_color(),
                    label=label)  # fmt: skip
            ax.axhline(r["a_true"][i], color="k", lw=0.6, ls=":")
            ax.set_ylabel(name.split(".")[1])
            ends.append(f"{r['a_hat'][-1, i]:.3f} ({r['a_true'][i]:.3f})")
        axes[-1].semilogy(r["t"], np.maximum(r["distance"], 1e-7), lw=0.6, label=label)
        drifts = []
        for name in TRACKED:  # the lap mean's change from t = 100 s to the end: the drift
            i = r["names"].index(name)
            mean = np.convolve(r["a_hat"][:, i], np.ones(int(lap)) / int(lap), mode="valid")
            start = int(np.searchsorted(r["t"], 100.0))
            drifts.append(f"{name.split('.')[1]} {mean[-1] - mean[min(start, len(mean) - 1)]:+.4f}")
        notes.append(f"{label}: lap mean from t = 100 s to the end: {', '.join(drifts)}")
        rms = np.sqrt(np.mean(r["distance"][late] ** 2))
        print(
            f"| {label} | {r['status']} | {1e3 * rms:.3g} | {1e3 * r['final']:.3g} | "
            + " | ".join(ends)
            + " |"
        )
    print("\n".join(notes))
    axes[0].legend(fontsize=7, ncol=2)
    axes[-1].set_ylabel("distance to path [m]")
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"UR5, 2 kg payload, a 0.1-m circle for {duration:g} s on MuJoCo with a real "
                 "drive and sensor noise\nthe estimates (faint: every sample; bold: the mean "
                 "over a lap; dotted: the true value)", fontsize=9)  # fmt: skip
    fig.tight_layout()
    out = folder / "plants_drift.png"
    fig.savefig(out, dpi=100)
    print(f"figure: {out}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--part", choices=["table", "drift", "both"], default="both")
    parser.add_argument("-o", "--output", default=str(ROOT / "docs" / "figures"))
    parser.add_argument("--duration", type=float, default=2000.0)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.part in ("table", "both"):
        table(args.workers)
    if args.part in ("drift", "both"):
        drift(args.workers, args.duration, Path(args.output))


if __name__ == "__main__":
    main()
