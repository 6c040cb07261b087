"""The payload examples' comparisons at the shipped gains and at gains tuned for each side.

docs/identification.md compares the plain standard law with its log-Cholesky twin and with its
composite twin. A comparison at one shared gain says as much about the gain as about the law, so
each side is tuned on its own: a grid over Gamma (and, for the composite law, kappa), keeping
the run with the smallest final path error |e_xi|. Printed per law: the shipped gains' figures,
then the tuned ones (path error, mass error [kg], first-moment and inertia errors in their own
units, and the estimate's physical consistency: time outside, lowest lambda_min(J)).

Run: python benchmarks/tuned_comparisons.py
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result

ROOT = Path(__file__).resolve().parents[1]
GAMMAS = (1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0, 512.0, 1024.0)
KAPPAS = {
    "ur5": (10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0),
    "panda": (1e2, 3e2, 1e3, 3e3, 1e4, 3e4),
}


def _run(name: str, overrides: list[str]):
    path = ROOT / "configs" / "examples" / f"{name}.yaml"
    exp = build_experiment(load_config(path, overrides), path.parent)
    res = exp.run()
    if not res.ok:
        return None
    rec = recording_from_result(res, exp)
    std = exp.parametrization.standard_estimate(res.a_hat[-1])
    true = exp.plant.robot.standard_parameters
    (unknown,) = rec.consistency  # the one unknown body of these examples
    i = exp.model.parameter_names.index(f"{unknown}.m")
    error = std[i : i + 10] - true[i : i + 10]
    (c,) = rec.consistency.values()
    return {
        "path": float(np.linalg.norm(res.e_xi[-1])),
        "mass": float(error[0]),
        "moments": float(np.linalg.norm(error[1:4])),
        "inertias": float(np.linalg.norm(error[4:])),
        "outside": c.total,
        "lowest": c.lowest,
    }


def _row(label: str, gains: str, r: dict) -> str:
    return (
        f"| {label} | {gains} | {r['path']:.2e} | {r['mass'] * 1e3:+.1f} | {r['moments']:.3f} | "
        f"{r['inertias']:.3f} | {r['outside']:.3g} | {r['lowest']:.3g} |"
    )


def main() -> None:
    print("| law | gains | final path error [m] | mass error [g] | first moments [kg m] | "
          "inertias [kg m^2] | time inconsistent [s] | lowest lambda_min(J) |")  # fmt: skip
    print("|---|---|---|---|---|---|---|---|")
    for arm in ("ur5", "panda"):
        for twin in ("", "_consistent", "_composite"):
            name = f"{arm}_payload{twin}"
            print(_row(name, "shipped", _run(name, [])))
            grid = [[f"controller.dynamic.Gamma={g}"] for g in GAMMAS]
            if twin == "_composite":
                grid = [[f"controller.dynamic.Gamma={g}", f"controller.dynamic.prediction_gain={k}"]
                        for g, k in itertools.product(GAMMAS, KAPPAS[arm])]  # fmt: skip
            runs = [(o, _run(name, o)) for o in grid]
            best, result = min(((o, r) for o, r in runs if r), key=lambda x: x[1]["path"])
            gains = ", ".join(o.split("dynamic.")[-1] for o in best)
            print(_row(name, f"tuned: {gains}", result))


if __name__ == "__main__":
    main()
