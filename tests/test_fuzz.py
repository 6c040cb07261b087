"""Property-based fuzzing of what users feed pfollow (strategies in fuzz_cases.py): mutated
configs through ``pfollow check``, damaged recordings through the readers. Every case must
end in ``main`` with exit status 0 or 2 (one error line), never an escaped exception.
benchmarks/fuzz.py runs thousands of the same cases and reports times and memory."""

import shutil
import tempfile
from pathlib import Path

import h5py
import pytest
from fuzz_cases import (
    check_config_case,
    config_texts,
    problems,
    read_recording_case,
    recording_damages,
    run_cli,
)
from hypothesis import HealthCheck, given, settings


def fuzz(cases: int) -> settings:
    return settings(
        max_examples=cases,
        deadline=None,  # times are the benchmark's business, not the tests'
        derandomize=True,  # the same cases on every run: a failure reproduces
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        database=None,
    )


@fuzz(250)
@given(text=config_texts())
def test_mutated_configs_are_checked_or_refused_in_one_line(text):
    with tempfile.TemporaryDirectory() as folder:
        outcome = check_config_case(text, Path(folder))
    assert not [p for p in problems(outcome) if not p.startswith("took")], outcome.stderr


@pytest.fixture(scope="module")
def good_recording(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz")
    path = folder / "good.h5"
    config = Path(__file__).resolve().parents[1] / "configs/paper/non_adaptive.yaml"
    outcome = run_cli(
        ["run", str(config), "--quiet", "--set", "simulation.duration=0.2", "-o", str(path)]
    )
    assert outcome.status == 0, outcome.stderr
    return path


@fuzz(60)
@given(damage=recording_damages())
def test_damaged_recordings_are_read_or_refused_in_one_line(good_recording, damage):
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "damaged.h5"
        shutil.copy(good_recording, path)
        with h5py.File(path, "a") as f:
            damage(f)
        for outcome in read_recording_case(path, Path(folder), ("export-html",)):
            assert not [p for p in problems(outcome) if not p.startswith("took")], outcome.stderr
