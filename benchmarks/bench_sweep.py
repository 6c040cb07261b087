"""Runs per second of a sweep on 1 and 2 local workers, and its overhead per run against the
same runs made one after the other in this process (``pfollow run``'s work).

The sweep is the shipped Monte Carlo study, configs/sweeps/monte_carlo.yaml: the paper's
one-parameter run (100 s, compiled engine) under random initial estimates and payloads. Both
are inputs of the generated code (an initial state, and a constant lifted by
pfollow.constants), so one build serves every point and the measurement is of the runs and
the sweep machinery, not of gcc; the first build is made before timing. The cluster's start
is timed apart.

Run: python benchmarks/bench_sweep.py [--points N]   (N = 200, the study's own size)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import yaml

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment
from pfollow.study.points import sweep_points
from pfollow.study.spec import load_sweep_file, with_values
from pfollow.study.sweep import connect, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=200)
    args = parser.parse_args()
    study = ROOT / "configs" / "sweeps" / "monte_carlo.yaml"
    with tempfile.TemporaryDirectory() as tmp:
        spec = yaml.safe_load(study.read_text())
        spec["base"] = str((study.parent / spec["base"]).resolve())
        for axis in spec["axes"].values():
            axis["samples"] = args.points
        path = Path(tmp) / "sweep.yaml"
        path.write_text(yaml.safe_dump(spec))
        sweep = load_sweep_file(path)
        points = sweep_points(sweep.spec)
        build_experiment(parse_config(with_values(sweep.base, points[0])), sweep.base_dir).run()
        t0 = time.perf_counter()
        for values in points:  # the same runs, one after the other, in this process
            config = parse_config(with_values(sweep.base, values))
            build_experiment(config, sweep.base_dir).run()
        plain = (time.perf_counter() - t0) / len(points)
        print(f"plain runs in one process : {plain * 1e3:7.1f} ms a run ({1 / plain:.2f} runs/s)")
        for workers in (1, 2):
            t0 = time.perf_counter()
            client, cluster, _ = connect(workers, None)
            client.close()
            cluster.close()
            start = time.perf_counter() - t0
            summary = run_sweep(sweep, Path(tmp) / f"w{workers}", workers=workers)
            per_run = (summary.wall_time - start) / summary.ran
            print(
                f"sweep on {workers} worker{'s' if workers > 1 else ' '}        : "
                f"{per_run * 1e3:7.1f} ms a run ({1 / per_run:.2f} runs/s), "
                f"overhead {100 * (per_run * workers / plain - 1):+.0f} % per run, "
                f"cluster start {start:.1f} s"
            )


if __name__ == "__main__":
    main()
