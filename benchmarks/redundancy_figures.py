"""The figures of docs/redundancy.md, from runs of the shipped Panda examples:

- redundancy_margins.png: each run's smallest joint-limit margin (the distance of the joint
  nearest a limit, as a fraction of its range) over time, for the Panda with four joints
  locked (panda_payload.yaml), with all seven and no objective (null_space: []), and with the
  joint-limit objective (panda_redundant.yaml);
- redundancy_joints.png: the seven joints of the last two runs, the null-space motion being
  their difference (the tool on the same path);
- redundancy_clearance.png: the smallest distance of the arm to the ball of
  panda_clearance.yaml over time, with and without the clearance term.

Run: python benchmarks/redundancy_figures.py [--out docs/figures]; prints the figures'
numbers.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "configs" / "examples"


def run(name: str, overrides=()):
    path = EXAMPLES / f"{name}.yaml"
    experiment = build_experiment(load_config(path, list(overrides)), path.parent)
    result = experiment.run(progress=None)
    if not result.ok:
        raise SystemExit(f"{name}: {result.message}")
    return experiment, result


def margins(experiment, result) -> np.ndarray:
    model = experiment.model.model
    lo, hi = model.lowerPositionLimit, model.upperPositionLimit
    return (np.minimum(result.q - lo, hi - result.q) / (hi - lo)).min(axis=1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=str(ROOT / "docs" / "figures"))
    out = Path(parser.parse_args().out)
    out.mkdir(parents=True, exist_ok=True)

    cases = {
        "4 joints locked (panda_payload)": run("panda_payload"),
        "7 joints, no objective": run("panda_redundant", ["controller.kinematic.null_space=[]"]),
        "7 joints, joint-limit objective": run("panda_redundant"),
    }
    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    for label, (experiment, result) in cases.items():
        m = margins(experiment, result)
        ax.plot(result.t, 100 * m, lw=1.3, label=label)
        print(f"{label}: smallest joint-limit margin {100 * m.min():.1f} % of a range")
    ax.axhline(0, color="tab:red", lw=0.8, ls="--", label="a limit")
    ax.set(xlabel="t [s]", ylabel="smallest margin [% of range]")
    ax.set_title("Panda on the helix: the joint nearest its limit")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "redundancy_margins.png", dpi=110)

    fig = Figure(figsize=(8, 4.5))
    ax = fig.subplots()
    (_, free), (_, objective) = (
        cases["7 joints, no objective"],
        cases["7 joints, joint-limit objective"],
    )
    for j in range(7):
        line = ax.plot(objective.t, objective.q[:, j], lw=1.3, label=f"joint {j + 1}")[0]
        ax.plot(free.t, free.q[:, j], lw=0.9, ls="--", color=line.get_color())
    ax.set(xlabel="t [s]", ylabel="q [rad]")
    ax.set_title("the seven joints with the objective (solid) and without (dashed)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    fig.savefig(out / "redundancy_joints.png", dpi=110)
    moved = np.abs(objective.q - free.q).max()
    print(f"null-space motion: largest joint difference {moved:.3f} rad")

    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    for label, overrides in (
        ("joint-limit objective only", ["controller.kinematic.null_space=[{kind: joint_limits}]"]),
        ("with the clearance term", []),
    ):
        experiment, result = run("panda_clearance", overrides)
        clearance = result.recording().clearance
        ax.plot(result.t, 1e3 * clearance, lw=1.3, label=label)
        print(f"panda_clearance, {label}: smallest distance {1e3 * clearance.min():.1f} mm")
    ax.axhline(0, color="tab:red", lw=0.8, ls="--", label="contact")
    ax.set(xlabel="t [s]", ylabel="distance to the ball [mm]")
    ax.set_title("Panda under a ball: the arm's smallest distance to it (coal)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out / "redundancy_clearance.png", dpi=110)


if __name__ == "__main__":
    main()
