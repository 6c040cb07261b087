"""What a recording costs against the compiled simulation it records, as a user pays it: the
paper's first run (configs/paper/linear_one_param.yaml, compiled engine, RK4, every 10th of
1 ms steps recorded) for DURATION seconds, then packing the result as a recording, writing
the HDF5 file (built in memory, written atomically) and the summary ``pfollow run`` prints.
Ratios to the simulation measured in the same run, medians of REPEATS (the goal: writing and
summarising at most 0.2 of the simulation, at any duration).

Run: python benchmarks/bench_recording.py [--durations 100 500 2000] [--repeats 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

from pfollow.io.display import summary_lines
from pfollow.io.experiment import build_configured
from pfollow.io.recording import save_recording

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / "configs" / "paper" / "linear_one_param.yaml"


def measure(duration: float, folder: Path) -> dict[str, float]:
    experiment = build_configured(CONFIG, [f"simulation.duration={duration}"])
    experiment.run(progress=None)  # built and warm
    t0 = time.perf_counter()
    result = experiment.run(progress=None)
    simulate = time.perf_counter() - t0
    t0 = time.perf_counter()
    recording = result.recording()
    pack = time.perf_counter() - t0
    t0 = time.perf_counter()
    save_recording(recording, folder / "run.h5")
    write = time.perf_counter() - t0
    t0 = time.perf_counter()
    summary_lines(recording)
    summary = time.perf_counter() - t0
    return {"simulate": simulate, "pack": pack, "write": write, "summary": summary,
            "samples": len(result.t), "bytes": (folder / "run.h5").stat().st_size}  # fmt: skip


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--durations", type=float, nargs="+", default=[100.0, 500.0, 2000.0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    print(
        "| duration [s] | samples | simulate [s] | pack | write | summary | "
        "(pack + write + summary) / simulate | file [MB] |\n|---|---|---|---|---|---|---|---|"
    )
    with tempfile.TemporaryDirectory() as tmp:
        for duration in args.durations:
            runs = [measure(duration, Path(tmp)) for _ in range(args.repeats)]
            m = {k: statistics.median(r[k] for r in runs) for k in runs[0]}
            ratio = statistics.median(
                (r["pack"] + r["write"] + r["summary"]) / r["simulate"] for r in runs
            )
            print(f"| {duration:g} | {int(m['samples'])} | {m['simulate']:.3f} | "
                  f"{m['pack']:.3f} | {m['write']:.3f} | {m['summary']:.3f} | {ratio:.2f} | "
                  f"{m['bytes'] / 1e6:.1f} |")  # fmt: skip
    return 0


if __name__ == "__main__":
    sys.exit(main())
