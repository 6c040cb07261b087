"""What physically consistent estimates change on the payload examples.

Runs configs/examples/{ur5,panda}_payload.yaml (standard parameters) and their
``_consistent`` twins (log-Cholesky parameters), prints the path errors, the final error of
the body's ten standard parameters, of its mass, and how long the estimate was not a
physically consistent body; writes the comparison figure docs/identification.md shows.

Run: python benchmarks/consistency.py [-o FIGURE.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.model.pseudo_inertia import consistency_margin

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ("ur5_payload", "panda_payload")


def body_series(experiment, result) -> tuple[np.ndarray, np.ndarray]:
    """(estimated standard parameters of the unknown body, N x 10; its true ones)."""
    par = experiment.parametrization
    i = par.model.parameter_names.index(par.estimate_names[0].split(".")[0] + ".m")
    est = par.standard_estimate(result.a_hat)[:, i : i + 10]
    return est, experiment.plant.robot.standard_parameters[i : i + 10]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "-o", "--output", default=str(ROOT / "docs" / "figures" / "consistency.png")
    )
    args = parser.parse_args()
    fig, axes = plt.subplots(3, 2, figsize=(11, 8), sharex="col")
    for col, name in enumerate(EXAMPLES):
        for variant, style in (("", "-"), ("_consistent", "--")):
            path = ROOT / "configs" / "examples" / f"{name}{variant}.yaml"
            exp = build_experiment(load_config(path), path.parent)
            res = exp.run()
            est, true = body_series(exp, res)
            path_error = np.linalg.norm(res.e_xi, axis=1)
            error = np.linalg.norm(est - true, axis=1)
            margin = consistency_margin(est)
            outside = exp.parametrization.consistency(res.t, res.a_hat)
            total = next(iter(outside.values()))[1]
            label = "log-Cholesky" if variant else "standard"
            print(
                f"{name:14s} {label:12s}: rms |e_xi| {np.sqrt(np.mean(path_error**2)):.3e} m, "
                f"final {path_error[-1]:.2e} m; final |pi_hat - pi| {error[-1]:.3f}, mass error "
                f"{est[-1, 0] - true[0]:+.4f} kg; not consistent for {total:.3g} s"
            )
            axes[0, col].semilogy(res.t, path_error, style, label=label)
            axes[1, col].plot(res.t, error, style, label=label)
            axes[2, col].plot(res.t, margin, style, label=label)
        axes[0, col].set_title(name)
        axes[2, col].axhline(0.0, color="0.5", lw=0.6)
        axes[2, col].set_xlabel("t [s]")
    axes[0, 0].set_ylabel("|e_xi| [m]")
    axes[1, 0].set_ylabel("|pi_hat - pi|")
    axes[2, 0].set_ylabel("lambda_min(J(pi_hat))")
    axes[0, 0].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.output, dpi=100)
    print(f"figure: {args.output}")


if __name__ == "__main__":
    main()
