"""Fuzz pfollow's user-facing entry points at length and report counts, times and memory.

    python benchmarks/fuzz.py [--configs 2000] [--recordings 500] [--seed 0]

Config cases: a shipped config mutated (tests/fuzz_cases.py) through ``pfollow check``; each
one that check accepts is then run for 0.05 s (``pfollow run``, Pinocchio engine, so that no
case waits for a C build): what check accepts, run must neither reject nor crash on.
Recording cases: a good recording damaged, through ``pfollow plot`` and ``export-html``.
A case fails on an escaped exception, an exit status other than 0/1/2, an error that is not
one line, or more than 2 s. Prints every failure, then the totals.
"""

from __future__ import annotations

import argparse
import collections
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import h5py
from fuzz_cases import (
    check_config_case,
    config_texts,
    problems,
    read_recording_case,
    recording_damages,
    run_cli,
)
from hypothesis import HealthCheck, given, settings

SAVE: Path | None = None
"""Where failing config cases are written (--save)."""


class Tally:
    def __init__(self, name: str):
        self.name = name
        self.cases = 0
        self.failures: list[str] = []
        self.statuses: collections.Counter = collections.Counter()
        self.slowest = (0.0, "")

    def add(self, outcome, label: str, case: bytes | None = None) -> None:
        self.cases += 1
        self.statuses[outcome.status] += 1
        if outcome.seconds > self.slowest[0]:
            self.slowest = (outcome.seconds, label)
        for problem in problems(outcome):
            self.failures.append(f"{label}: {problem}")
            print(f"FAIL {self.name} {label}: {problem}", flush=True)
            if case is not None and SAVE is not None:  # to reproduce: pfollow check FILE
                SAVE.mkdir(parents=True, exist_ok=True)
                (SAVE / f"{self.name}-{self.cases}.yaml").write_bytes(case)

    def report(self) -> str:
        uncaught = sum(1 for f in self.failures if "uncaught" in f)
        slow = sum(1 for f in self.failures if "took" in f)
        return (
            f"{self.name}: {self.cases} cases, exit statuses {dict(self.statuses)}, "
            f"{uncaught} uncaught, {slow} over 2 s, {len(self.failures)} failures in all, "
            f"slowest {self.slowest[0]:.3f} s ({self.slowest[1]})"
        )


def _settings(cases: int, seed: int) -> settings:
    return settings(
        max_examples=cases,
        deadline=None,
        database=None,
        derandomize=seed == 0,
        suppress_health_check=list(HealthCheck),
    )


def fuzz_configs(cases: int, seed: int, tally: Tally, ran: Tally) -> None:
    folder = Path(tempfile.mkdtemp(prefix="pfollow-fuzz-"))

    @_settings(cases, seed)
    @given(text=config_texts())
    def case(text):
        outcome = check_config_case(text, folder)
        tally.add(outcome, f"check #{tally.cases}", text)
        if outcome.status == 0:  # accepted: run must not reject it or crash
            run = run_cli(
                ["run", str(folder / "fuzzed.yaml"), "--quiet", "-o", str(folder / "r.h5"),
                 "--set", "simulation.duration=0.05", "--set", "simulation.engine=pinocchio"]
            )  # fmt: skip
            ran.add(run, f"run #{ran.cases}")
            if run.status == 2:
                ran.failures.append(f"run #{ran.cases}: check accepted, run refused: {run.stderr}")
                print(f"FAIL run refused what check accepted: {run.stderr}", flush=True)

    case()
    shutil.rmtree(folder, ignore_errors=True)


def fuzz_recordings(cases: int, seed: int, tally: Tally) -> None:
    folder = Path(tempfile.mkdtemp(prefix="pfollow-fuzz-rec-"))
    good = folder / "good.h5"
    config = Path(__file__).resolve().parents[1] / "configs/paper/non_adaptive.yaml"
    made = run_cli(["run", str(config), "--quiet", "--set", "simulation.duration=0.2",
                    "-o", str(good)])  # fmt: skip
    if made.status != 0:
        raise SystemExit(f"cannot make the recording to damage: {made.stderr}")

    @_settings(cases, seed)
    @given(damage=recording_damages())
    def case(damage):
        path = folder / "damaged.h5"
        shutil.copy(good, path)
        with h5py.File(path, "a") as f:
            damage(f)
        readers = ("plot", "export-html")
        outcomes = read_recording_case(path, folder, readers)
        for reader, outcome in zip(readers, outcomes, strict=True):
            tally.add(outcome, f"{reader} #{tally.cases}")

    case()
    shutil.rmtree(folder, ignore_errors=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=2000)
    parser.add_argument("--recordings", type=int, default=500)
    parser.add_argument("--seed", type=int, default=0, help="0: hypothesis's fixed sequence")
    parser.add_argument("--save", type=Path, help="folder for the failing config cases")
    args = parser.parse_args()
    global SAVE
    SAVE = args.save
    start = time.perf_counter()
    configs, runs, recordings = Tally("check"), Tally("run"), Tally("recordings")
    fuzz_configs(args.configs, args.seed, configs, runs)
    fuzz_recordings(args.recordings, args.seed, recordings)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print()
    for tally in (configs, runs, recordings):
        print(tally.report())
    print(f"peak memory (max RSS): {peak:.0f} MiB; {time.perf_counter() - start:.0f} s in all")
    return 1 if configs.failures or runs.failures or recordings.failures else 0


if __name__ == "__main__":
    sys.exit(main())
