"""The composite adaptive law against the plain one on the payload examples.

Runs configs/examples/{ur5,panda}_payload.yaml (eq. 37) and their ``_composite`` twins (eq. 37
plus the prediction error of the filtered power), prints the path and estimate errors, and
writes one figure per example (estimate error and path error against time) for
docs/identification.md.

Run: python benchmarks/composite.py [-o FOLDER]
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

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("-o", "--output", default=str(ROOT / "docs" / "figures"))
    args = parser.parse_args()
    for name in ("ur5_payload", "panda_payload"):
        fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True)
        for variant, style, label in (
            ("", "-", "plain (eq. 37)"),
            ("_composite", "--", "composite"),
        ):
            path = ROOT / "configs" / "examples" / f"{name}{variant}.yaml"
            exp = build_experiment(load_config(path), path.parent)
            res = exp.run()
            error = np.linalg.norm(res.a_hat - exp.a_true, axis=1)
            mass = res.a_hat[:, 0] - exp.a_true[0]
            path_error = np.linalg.norm(res.e_xi, axis=1)
            print(
                f"{name:14s} {label:15s}: {res.status}; rms |e_xi| "
                f"{np.sqrt(np.mean(path_error**2)):.3e} m, final {path_error[-1]:.2e} m; final "
                f"|a_hat - a| {error[-1]:.3f}, mass error {mass[-1]:+.4f} kg"
            )
            top.plot(res.t, error, style, label=f"{label}: |a_hat - a|")
            top.plot(res.t, np.abs(mass), style, lw=0.8, label=f"{label}: |mass error| [kg]")
            bottom.semilogy(res.t, path_error, style, label=label)
        top.set_ylabel("estimate error (10 standard parameters)")
        top.legend(fontsize=7)
        bottom.set_ylabel("|e_xi| [m]")
        bottom.set_xlabel("t [s]")
        bottom.legend(fontsize=8)
        fig.suptitle(f"{name}: plain against composite adaptation", fontsize=10)
        fig.tight_layout()
        out = Path(args.output) / f"composite_{name}.png"
        fig.savefig(out, dpi=100)
        plt.close(fig)
        print(f"figure: {out}")


if __name__ == "__main__":
    main()
