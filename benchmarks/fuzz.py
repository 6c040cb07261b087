"""Fuzz pfollow's user-facing entry points at length and report counts, times and memory.

    python benchmarks/fuzz.py [--configs 2000] [--recordings 500] [--runs 1000]
                              [--sweeps 1000] [--tunings 1000] [--folders 1000]
                              [--exports 1000] [--seed 0] [--only NAME ...]

Config cases: a shipped config mutated (tests/fuzz_cases.py) through ``pfollow check``; each
one that check accepts is then run for 0.05 s (``pfollow run``, Pinocchio engine, so that no
case waits for a C build): what check accepts, run must neither reject nor crash on.
Recording cases: a good recording damaged, through ``pfollow plot`` and ``export-html``.
The newer surfaces (tests/fuzz_surfaces.py): ``pfollow run`` of shipped configs under fuzzed
overrides (0.05 s each); sweep and tuning files of every kind of value and size, on a local
cluster of one worker started once; finished sweep and tuning folders damaged, then resumed
and plotted; ``pfollow export-c`` with fuzzed prefixes, outputs, options and configs.
A case fails on an escaped exception, an exit status other than 0/1/2, an error that is not
one line, or more than 2 s. Prints every failure, then the totals and the peak memory. The
stages run on CasADi's virtual machine (PFOLLOW_CC=none): no case waits for gcc.
"""

from __future__ import annotations

import argparse
import collections
import os
import resource
import shutil
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))

import h5py
from fuzz_cases import (
    TIME_LIMIT,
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
        self.slowest_refusal = (0.0, "")
        self.slow_by_status: collections.Counter = collections.Counter()

    def add(self, outcome, label: str, case: bytes | None = None) -> None:
        self.cases += 1
        self.statuses[outcome.status] += 1
        if outcome.seconds > self.slowest[0]:
            self.slowest = (outcome.seconds, label)
        if outcome.status == 2 and outcome.seconds > self.slowest_refusal[0]:
            self.slowest_refusal = (outcome.seconds, label)
        if outcome.seconds > TIME_LIMIT:
            self.slow_by_status[outcome.status] += 1
        for problem in problems(outcome):
            self.failures.append(f"{label}: {problem}")
            shown = f" [case {case[:400]!r}]" if case is not None and self.name != "check" else ""
            print(f"FAIL {self.name} {label}: {problem}{shown}", flush=True)
            if case is not None and SAVE is not None:  # to reproduce: pfollow check FILE
                SAVE.mkdir(parents=True, exist_ok=True)
                (SAVE / f"{self.name}-{self.cases}.yaml").write_bytes(case)

    def report(self) -> str:
        uncaught = sum(1 for f in self.failures if "uncaught" in f)
        slow = sum(1 for f in self.failures if "took" in f)
        return (
            f"{self.name}: {self.cases} cases, exit statuses {dict(self.statuses)}, "
            f"{uncaught} uncaught, {slow} over 2 s (by exit status {dict(self.slow_by_status)}), "
            f"{len(self.failures)} failures in all, slowest {self.slowest[0]:.3f} s "
            f"({self.slowest[1]}), slowest refusal {self.slowest_refusal[0]:.3f} s"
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


def fuzz_surfaces(args, tallies: dict[str, Tally]) -> None:
    """The newer surfaces, each with its own count (``args``), into ``tallies``."""
    from fuzz_surfaces import (
        damaged_folder_case,
        export_case,
        export_cases,
        folder_damages,
        make_good_studies,
        plant_cases,
        run_case,
        run_cases,
        study_case,
        study_cluster,
        study_texts,
        write_study_base,
    )

    folder = Path(tempfile.mkdtemp(prefix="pfollow-fuzz-surfaces-"))

    def each(name, count, strategy, body):
        if count <= 0 or (args.only and name not in args.only):
            return
        tally = tallies.setdefault(name, Tally(name))

        @_settings(count, args.seed)
        @given(case=strategy)
        def case(case):
            for outcome in body(case):
                tally.add(outcome, f"{name} #{tally.cases}", repr(case).encode())

        case()

    each("run", args.runs, run_cases(), lambda c: [run_case(c, folder)])
    each("plant", args.plants, plant_cases(), lambda c: [run_case(c, folder)])
    each("export", args.exports, export_cases(), lambda c: [export_case(*c, folder)])
    with study_cluster() as address:
        write_study_base(folder)
        each("sweep", args.sweeps, study_texts(), lambda t: [study_case(t, folder, address)])
        each("tune", args.tunings, study_texts(tuning=True),
             lambda t: [study_case(t, folder, address, tuning=True)])  # fmt: skip
        if args.folders > 0 and (not args.only or "folders" in args.only):
            (folder / "good").mkdir()
            good = make_good_studies(folder / "good", address)
            each("folders", args.folders, folder_damages(),
                 lambda c: damaged_folder_case(c[0], c[1], good, folder, address))  # fmt: skip
    shutil.rmtree(folder, ignore_errors=True)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configs", type=int, default=2000)
    parser.add_argument("--recordings", type=int, default=500)
    parser.add_argument("--runs", type=int, default=1000)
    parser.add_argument("--plants", type=int, default=1000)
    parser.add_argument("--sweeps", type=int, default=1000)
    parser.add_argument("--tunings", type=int, default=1000)
    parser.add_argument("--folders", type=int, default=1000)
    parser.add_argument("--exports", type=int, default=1000)
    parser.add_argument(
        "--only", nargs="*", default=[],
        help="fuzz only these: check recordings run plant sweep tune folders export",
    )  # fmt: skip
    parser.add_argument("--seed", type=int, default=0, help="0: hypothesis's fixed sequence")
    parser.add_argument("--save", type=Path, help="folder for the failing config cases")
    args = parser.parse_args()
    global SAVE
    SAVE = args.save
    # every stage on CasADi's virtual machine, here and in the study's workers (started after
    # this): a first C build of a new expression is 1-3 s of gcc, which is not what a case's
    # time limit looks for (a hang, a search without end)
    os.environ["PFOLLOW_CC"] = "none"
    start = time.perf_counter()
    configs, runs, recordings = (
        Tally("check"),
        Tally("run of what check accepted"),
        Tally("recordings"),
    )
    if not args.only or "check" in args.only:
        fuzz_configs(args.configs, args.seed, configs, runs)
    if not args.only or "recordings" in args.only:
        fuzz_recordings(args.recordings, args.seed, recordings)
    surfaces: dict[str, Tally] = {}
    fuzz_surfaces(args, surfaces)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print()
    tallies = [t for t in (configs, runs, recordings, *surfaces.values()) if t.cases]
    for tally in tallies:
        print(tally.report())
    print(f"peak memory (max RSS): {peak:.0f} MiB; {time.perf_counter() - start:.0f} s in all")
    return 1 if any(t.failures for t in tallies) else 0


if __name__ == "__main__":  # the local cluster's workers start by spawn: this guard is needed
    sys.exit(main())
