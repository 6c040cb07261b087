"""Both engines on every shipped config: the largest differences in q, v and a_hat.

    python benchmarks/engine_agreement.py [--duration SECONDS] [CONFIG ...]

Without --duration each config runs for its own duration (the issue's full-length check);
configs whose stages have no symbolic form are listed with the reason. Prints wall times of
both engines, the compiled build time and whether each difference is below 1e-8.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from pfollow.exceptions import NoSymbolicForm
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.simulation.simulator import Simulator

ROOT = Path(__file__).resolve().parents[1]
TOLERANCE = 1e-8


def compare(path: Path, duration: float | None) -> str:
    config = load_config(path)
    if duration is not None:
        config.simulation.duration = min(duration, config.simulation.duration)
    config.simulation.engine = "pinocchio"
    exp = build_experiment(config, base_dir=path.parent)
    t0 = time.perf_counter()
    ref = exp.run()
    t_ref = time.perf_counter() - t0
    sim = exp.simulator
    fast = Simulator(
        sim.plant, sim.controller, sim.dt, sim.integrator, sim.control, engine="compiled"
    )
    try:
        fast.compiled_engine()
    except NoSymbolicForm as exc:
        return f"{path.stem:32s} no symbolic form: {exc}"
    s = config.simulation
    res = fast.run(exp.q0, s.duration, v0=s.v0, s0=s.s0, record_every=config.output.record_every)
    if len(res.t) != len(ref.t) or res.status != ref.status:
        return f"{path.stem:32s} MISMATCH: {res.status}/{len(res.t)} vs {ref.status}/{len(ref.t)}"
    diffs = {
        k: float(np.max(np.abs(getattr(res, k) - getattr(ref, k)), initial=0.0))
        for k in ("q", "v", "a_hat")
    }
    ok = all(d <= TOLERANCE for d in diffs.values())
    info = res.engine
    return (
        f"{path.stem:32s} {s.duration:6.1f} s  "
        + "  ".join(f"{k} {d:.1e}" for k, d in diffs.items())
        + f"  {'ok' if ok else 'FAIL'}  pinocchio {t_ref:6.2f} s, compiled {res.wall_time:6.3f} s"
        f" ({info['backend']}, build {info['build_time']:.2f} s)"
    )


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("configs", nargs="*", type=Path)
    parser.add_argument("--duration", type=float, default=None)
    args = parser.parse_args()
    configs = args.configs or sorted(
        p for p in (ROOT / "configs").glob("*/*.yaml") if p.parent.name != "sweeps"
    )
    for path in configs:
        print(compare(path, args.duration), flush=True)


if __name__ == "__main__":
    main()
