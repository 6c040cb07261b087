"""The identification workflow of docs/identification.md, end to end, as a user runs it:

1. ``pfollow excite configs/examples/<arm>_payload.yaml -o excite.yaml`` (timed on one core:
   goal 60 s), with ``--compare``: the condition number against the example's helix run of
   the same 30 s;
2. ``pfollow run excite.yaml`` (the trajectory tracked by the non-adaptive law on the nominal
   model, the plant carrying the unknown 2 kg payload);
3. least squares on it with encoder, velocity and current noise (1e-5 rad, 1e-3 rad/s,
   0.05 N m), against the truth, and the same on the helix run of the same duration;
4. ``pfollow identify excite.h5 --urdf-out identified.urdf`` (consistent);
5. the example's helix with the non-adaptive law (eq. 32) on the nominal model and on the
   identified URDF, both against the true arm (``plant.robot``: the arm with its payload):
   the path error.

For the UR5 it draws docs/figures/identification_workflow.png (the designed motion, the
parameter errors of both identifications, the path errors of both runs).

Run: python benchmarks/identification_workflow.py [--no-figure] [--arm ur5|panda|both]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pfollow.io.config import apply_overrides, parse_config, read_yaml
from pfollow.io.experiment import build_experiment
from pfollow.io.identify import recorded_acceleration
from pfollow.io.recording import load_recording
from pfollow.model.identifiability import base_parameters
from pfollow.model.identification import filtered_motion, identify_base

ROOT = Path(__file__).resolve().parents[1]
FIGURE = ROOT / "docs" / "figures" / "identification_workflow.png"
ONE_CORE = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@dataclass
class Outcome:
    arm: str
    excite_time: float
    design_cond: float
    helix_cond: float
    names: list
    truth: np.ndarray
    excite_estimate: np.ndarray
    excite_std: np.ndarray
    helix_estimate: np.ndarray
    identify_time: float
    runs: dict  # "nominal" / "identified" -> (t, |(e2, e3)|)
    excite_t: np.ndarray
    excite_q: np.ndarray
    seeds: dict  # "designed" / "helix" -> (largest error / largest per seed, z per seed)
    noise_free: dict  # "designed" / "helix" -> largest error / largest, no noise


def pfollow(*args: str, env: dict | None = None) -> tuple[float, str]:
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-m", "pfollow", *args], capture_output=True,
                          text=True, env={**os.environ, **(env or {})})  # fmt: skip
    if done.returncode != 0:
        raise SystemExit(f"pfollow {' '.join(args)} failed:\n{done.stderr}")
    return time.perf_counter() - t0, done.stdout


SEEDS = range(10)
"""The noise draws over which the figures are given as median and range."""


def noisy_least_squares(rec, model, seed: int | None = 3):
    """Least squares on the recording with noise of 1e-5 rad on q, 1e-3 rad/s on v and
    0.05 N m on u (none with ``seed`` None), by the recording's own acceleration scheme."""
    q, v, u = rec.q, rec.v, rec.u
    if seed is not None:
        noise = np.random.default_rng(seed)
        q = q + noise.normal(0, 1e-5, q.shape)
        v = v + noise.normal(0, 1e-3, v.shape)
        u = u + noise.normal(0, 0.05, u.shape)
    motion = filtered_motion(rec.t, q, v, u, acceleration=recorded_acceleration(rec.config),
                             robot=model)  # fmt: skip
    return identify_base(model, [motion], base_parameters(model))


def over_seeds(rec, model, truth) -> tuple[np.ndarray, np.ndarray]:
    """Per seed of :data:`SEEDS`: the largest error / the largest parameter, and every
    parameter's error / its standard deviation."""
    errors, z = [], []
    for seed in SEEDS:
        found = noisy_least_squares(rec, model, seed)
        errors.append(np.abs(found.estimate - truth).max() / np.abs(truth).max())
        z.append((found.estimate - truth) / found.std)
    return np.array(errors), np.array(z)


def path_run(source: Path, overrides: list[str]):
    data = apply_overrides(read_yaml(source), overrides)
    data["controller"]["dynamic"] = {"kind": "non_adaptive",
                                     "Kd": data["controller"]["dynamic"]["Kd"]}  # fmt: skip
    result = build_experiment(parse_config(data, str(source)), source.parent).run(progress=None)
    return result.t, np.linalg.norm(result.e_xi[:, 1:], axis=1)


def workflow(arm: str, tmp: Path) -> Outcome:
    source = ROOT / "configs" / "examples" / f"{arm}_payload.yaml"
    config, rec_path = tmp / f"{arm}_excite.yaml", tmp / f"{arm}_excite.h5"
    t0 = time.perf_counter()
    pfollow("excite", str(source), "-o", str(config), env=ONE_CORE)
    excite_time = time.perf_counter() - t0
    _, text = pfollow("excite", str(source), "-o", str(tmp / "compare.yaml"), "--compare")
    design_cond = float(text.split("condition number ")[1].split()[0])
    helix_cond = float(text.split("same duration: ")[1].split()[0])
    pfollow("run", str(config), "-o", str(rec_path))
    helix_path = tmp / f"{arm}_helix.h5"
    pfollow("run", str(source), "-o", str(helix_path), "--set", "simulation.duration=30",
            "--set", "output.record_every=1")  # fmt: skip
    rec, helix = load_recording(rec_path), load_recording(helix_path)
    experiment = build_experiment(parse_config(rec.config, "excite"), "/")
    model, plant = experiment.model, experiment.plant.robot
    base = base_parameters(model)
    truth = base.values(plant.standard_parameters)
    found, on_helix = noisy_least_squares(rec, model), noisy_least_squares(helix, model)
    seeds = {"designed": over_seeds(rec, model, truth), "helix": over_seeds(helix, model, truth)}
    noise_free = {
        name: np.abs(noisy_least_squares(r, model, None).estimate - truth).max()
        / np.abs(truth).max()
        for name, r in (("designed", rec), ("helix", helix))
    }
    urdf = tmp / f"{arm}_identified.urdf"
    identify_time, _ = pfollow("identify", str(rec_path), "-o", str(tmp / "id"), "--urdf-out",
                               str(urdf))  # fmt: skip
    example = read_yaml(source)["robot"]["example"]
    runs = {
        name: path_run(source, [*model_keys, f"plant.robot.example={example}"])
        for name, model_keys in (
            ("nominal", []),
            ("identified", ["robot.example=null", f"robot.urdf={urdf}"]),
        )
    }
    return Outcome(arm, excite_time, design_cond, helix_cond, list(found.names), truth,
                   found.estimate, found.std, on_helix.estimate, identify_time, runs, rec.t,
                   rec.q, seeds, noise_free)  # fmt: skip


def report(o: Outcome) -> None:
    print(f"\n## {o.arm}")
    print(f"pfollow excite on one core: {o.excite_time:.1f} s (goal 60 s); condition number "
          f"{o.design_cond:.4g} against the helix run's {o.helix_cond:.4g} "
          f"({o.helix_cond / o.design_cond:.0f} x)")  # fmt: skip
    print(f"pfollow identify --urdf-out (consistent) on the 30-s run: {o.identify_time:.1f} s")
    print(
        "\n| base parameter | true | designed run (noise) | rel. error | helix run (noise) "
        "| rel. error |\n|---|---|---|---|---|---|"
    )
    for k, name in enumerate(o.names):
        t = o.truth[k]

        def rel(x, t=t):
            return "-" if t == 0 else f"{abs(x - t) / abs(t):.2%}"

        print(f"| {name[:70]} | {t:.6g} | {o.excite_estimate[k]:.6g} | "
              f"{rel(o.excite_estimate[k])} | {o.helix_estimate[k]:.6g} | "
              f"{rel(o.helix_estimate[k])} |")  # fmt: skip
    biggest = np.abs(o.truth).max()
    for label, est in (("designed", o.excite_estimate), ("helix", o.helix_estimate)):
        print(
            f"{label}: largest error {np.abs(est - o.truth).max() / biggest:.2e} of the "
            "largest parameter"
        )
    for label, (errors, z) in o.seeds.items():
        print(
            f"{label}, {len(errors)} noise seeds: largest error / largest parameter median "
            f"{np.median(errors):.2e} (range {errors.min():.2e} to {errors.max():.2e}); "
            f"error / std: RMS {np.sqrt(np.mean(z**2)):.2f}, {np.mean(np.abs(z) < 2):.0%} "
            f"within 2, worst per seed {np.abs(z).max(axis=1).min():.2f} to "
            f"{np.abs(z).max(axis=1).max():.2f}; without noise {o.noise_free[label]:.2e}"
        )
    for name, (t, e) in o.runs.items():
        print(
            f"helix, non-adaptive on the {name} model: final path error {e[-1]:.3e} m, "
            f"largest after 5 s {e[t >= 5].max():.3e} m"
        )


def figure(o: Outcome) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(13, 3.8))
    ax = fig.add_subplot(1, 3, 1)
    for j in range(o.excite_q.shape[1]):
        ax.plot(o.excite_t, o.excite_q[:, j], lw=1.0, label=f"q{j + 1}")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q [rad]")
    ax.set_title(f"(a) designed excitation, cond {o.design_cond:.3g} (helix {o.helix_cond:.4g})",
                 fontsize=9)  # fmt: skip
    ax.legend(fontsize=7)
    ax = fig.add_subplot(1, 3, 2)
    k = np.arange(len(o.names))
    scale = np.abs(o.truth).max()
    for shift, est, label in ((-0.2, o.helix_estimate, "helix run"),
                              (0.2, o.excite_estimate, "designed run")):  # fmt: skip
        ax.bar(k + shift, np.abs(est - o.truth) / scale, width=0.4, label=label)
    ax.set_yscale("log")
    ax.set_xlabel("base parameter")
    ax.set_ylabel("|error| / largest parameter")
    ax.set_title("(b) least squares with noise", fontsize=9)
    ax.legend(fontsize=7)
    ax = fig.add_subplot(1, 3, 3)
    for name, (t, e) in o.runs.items():
        ax.semilogy(t, np.maximum(e, 1e-9), label=f"{name} model")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("|(e2, e3)| [m]")
    ax.set_title("(c) helix, eq. (32) against the true arm", fontsize=9)
    ax.legend(fontsize=7)
    fig.suptitle(f"{o.arm}: excite, run, identify, URDF out, run again", fontsize=10)
    fig.tight_layout()
    fig.savefig(FIGURE, dpi=110)
    print(f"\nwritten: {FIGURE}")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--arm", choices=("ur5", "panda", "both"), default="both")
    parser.add_argument("--no-figure", action="store_true")
    args = parser.parse_args()
    arms = ("ur5", "panda") if args.arm == "both" else (args.arm,)
    with tempfile.TemporaryDirectory() as tmp:
        for arm in arms:
            outcome = workflow(arm, Path(tmp))
            report(outcome)
            if arm == "ur5" and not args.no_figure:
                figure(outcome)
    return 0


if __name__ == "__main__":
    sys.exit(main())
