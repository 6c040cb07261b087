"""Runs per second of a sweep on 1 and 2 local workers, and its overhead per run against the
same runs made one after the other in this process (``pfollow run``'s work), over repeats.

The sweep is the shipped Monte Carlo study, configs/sweeps/monte_carlo.yaml: the paper's
one-parameter run (100 s, compiled engine) under random initial estimates and payloads. Both
are inputs of the generated code (an initial state, and a constant lifted by
pfollow.constants), so one build serves every point and the measurement is of the runs and
the sweep machinery, not of gcc; the first build is made before timing. The cluster's start
is timed apart.

The machine is shared and noisy, so each repeat brackets the measurements (plain, sweep on
1 worker, sweep on 2 workers, in turn) and the figures are the median and the range over
the repeats. Two figures per sweep: the overhead per run against the plain runs of the same
repeat, and the machinery alone (a run's wall time in the sweep minus the time the run took
inside its worker, which every row records in ``seconds``).

Run: python benchmarks/bench_sweep.py [--points N] [--repeats R]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

import yaml

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment
from pfollow.study.points import sweep_points
from pfollow.study.spec import load_sweep_file, with_values
from pfollow.study.sweep import connect, load_sweep, run_sweep

ROOT = Path(__file__).resolve().parents[1]


def _spread(values: list[float], scale: float = 1.0, unit: str = "") -> str:
    """'median [min, max]' of ``values`` times ``scale``."""
    low, mid, high = (scale * v for v in (min(values), statistics.median(values), max(values)))
    return (
        f"{mid:+6.1f}{unit} [{low:+.1f}, {high:+.1f}]"
        if unit == " %"
        else (f"{mid:6.1f}{unit} [{low:.1f}, {high:.1f}]")
    )


def _plain_runs(base: dict, base_dir: Path, points: list[dict], warm: bool = False) -> float:
    """Seconds for ``points`` run one after the other in this process (``warm``: after one
    untimed run, for a new process)."""
    if warm:
        build_experiment(parse_config(with_values(base, points[0])), base_dir).run()
    t0 = time.perf_counter()
    for values in points:
        build_experiment(parse_config(with_values(base, values)), base_dir).run()
    return time.perf_counter() - t0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    study = ROOT / "configs" / "sweeps" / "monte_carlo.yaml"
    figures: dict[str, list[float]] = {}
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
        for repeat in range(args.repeats):
            plain = _plain_runs(sweep.base, sweep.base_dir, points) / len(points)
            figures.setdefault("plain", []).append(plain)
            # the same runs in two plain processes at once: what sharing the two cores costs
            with ProcessPoolExecutor(2, mp_context=get_context("spawn")) as pool:
                halves = [points[0::2], points[1::2]]
                loops = pool.map(
                    _plain_runs, [sweep.base] * 2, [sweep.base_dir] * 2, halves, [True] * 2
                )
                figures.setdefault("plain2", []).append(
                    sum(loops) / len(points)  # each process's own loop, its start apart
                )
            for workers in (1, 2):
                t0 = time.perf_counter()
                client, cluster, _ = connect(workers, None)
                client.close()
                cluster.close()
                start = time.perf_counter() - t0
                folder = Path(tmp) / f"r{repeat}w{workers}"
                summary = run_sweep(sweep, folder, workers=workers)
                per_run = (summary.wall_time - start) / summary.ran
                inside = float(load_sweep(folder)["seconds"].mean())
                figures.setdefault(f"w{workers}", []).append(per_run)
                figures.setdefault(f"w{workers} overhead", []).append(per_run * workers / plain - 1)
                figures.setdefault(f"w{workers} machinery", []).append(per_run * workers - inside)
                figures.setdefault(f"w{workers} inside", []).append(inside / plain - 1)
                figures.setdefault(f"w{workers} start", []).append(start)
    print(f"{args.points} points, {args.repeats} repeats: median [min, max] over the repeats")
    print(f"plain runs in one process : {_spread(figures['plain'], 1e3, ' ms')} a run")
    shared = [two / one - 1 for one, two in zip(figures["plain"], figures["plain2"], strict=True)]
    print(f"two plain processes at once: {_spread(shared, 100, ' %')} a run against one "
          "(the cost of sharing the machine)")  # fmt: skip
    for workers in (1, 2):
        w = f"w{workers}"
        label = f"sweep on {workers} worker{'s' if workers > 1 else ' '}"
        print(f"{label}        : {_spread(figures[w], 1e3, ' ms')} a run, cluster start "
              f"{_spread(figures[f'{w} start'], 1, ' s')}")  # fmt: skip
        print(f"  overhead per run        : {_spread(figures[f'{w} overhead'], 100, ' %')}")
        print(f"  of which the run itself : {_spread(figures[f'{w} inside'], 100, ' %')} "
              "(inside the worker, against plain)")  # fmt: skip
        print(f"  machinery per run       : {_spread(figures[f'{w} machinery'], 1e3, ' ms')}")


if __name__ == "__main__":
    main()
