"""The adaptive and composite laws under plant friction, with and without the friction estimated.

configs/examples/ur5_payload.yaml (eq. 37) and ur5_payload_composite.yaml (eq. 37 plus the
filtered power's prediction error), their plant given 1 N m of Coulomb friction per joint or
2 N m s/rad of viscous friction per joint; each law as shipped (inertial unknowns only) and with
``controller.dynamic.friction`` set to the plant's kind, adapted with the shipped Gamma (2, as
the inertial unknowns) or with 20 for the three friction coefficients. Prints, per run: how it
ended, the final path error, the errors of the inertial estimates by unit (mass [kg], first moments
[kg m], inertias [kg m^2]: no norm that mixes them), and the friction estimates. The table of
docs/identification.md.

Run: python benchmarks/friction_laws.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

ROOT = Path(__file__).resolve().parents[1]
PLANTS = {
    "Coulomb 1 N m": ("plant.friction={coulomb: 1.0}", "coulomb"),
    "viscous 2 N m s/rad": ("plant.friction={viscous: 2.0}", "viscous"),
}


def main() -> None:
    print(
        "| plant friction | law | friction estimated | end | final path error [m] | mass error "
        "[kg] | first moments [kg m] | inertias [kg m^2] | friction estimates |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    faster = "controller.dynamic.Gamma=[" + ", ".join(["2.0"] * 10 + ["20.0"] * 3) + "]"
    for plant, (override, kind) in PLANTS.items():
        for law in ("ur5_payload", "ur5_payload_composite"):
            for estimated in ("no", "yes, Gamma 2", "yes, Gamma 20"):
                path = ROOT / "configs" / "examples" / f"{law}.yaml"
                overrides = [override]
                if estimated != "no":
                    overrides.append(f"controller.dynamic.friction=[{kind}]")
                if estimated.endswith("20"):
                    overrides.append(faster)
                exp = build_experiment(load_config(path, overrides), path.parent)
                res = exp.run()
                end = res.status if res.ok else f"{res.status} at t = {res.t[-1]:.2f} s"
                error = res.a_hat[-1] - exp.a_true
                names = exp.estimate_names
                inertial = [
                    i for i, n in enumerate(names) if not n.endswith(("viscous", "coulomb"))
                ]
                moments = [i for i in inertial if ".mc_" in names[i]]
                inertias = [i for i in inertial if ".I_" in names[i]]
                friction = [i for i in range(len(names)) if i not in inertial]
                shown = ", ".join(f"{res.a_hat[-1, i]:.3f}" for i in friction) or "-"
                e_xi = np.linalg.norm(res.e_xi[-1])
                print(
                    f"| {plant} | {'composite' if 'composite' in law else 'plain (37)'} | "
                    f"{estimated} | {end} | {e_xi:.2e} | {error[0]:+.3f} | "
                    f"{np.linalg.norm(error[moments]):.3f} | {np.linalg.norm(error[inertias]):.3f} "
                    f"| {shown} |"
                )


if __name__ == "__main__":
    main()
