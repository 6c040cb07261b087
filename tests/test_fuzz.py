"""Property-based fuzzing of what users feed pfollow (strategies in fuzz_cases.py and
fuzz_surfaces.py): mutated configs through ``pfollow check``, damaged recordings through the
readers, fuzzed overrides through ``pfollow run``, sweep and tuning files, damaged study
folders and the C export's inputs. Every case must
end in ``main`` with exit status 0 or 2 (one error line), never an escaped exception.
benchmarks/fuzz.py runs thousands of the same cases and reports times and memory."""

import shutil
import tempfile
from pathlib import Path

import pytest
from conftest import edited_recording
from fuzz_cases import (
    check_config_case,
    config_texts,
    problems,
    read_recording_case,
    recording_damages,
    run_cli,
)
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
from hypothesis import HealthCheck, given, settings


def fuzz(cases: int) -> settings:
    return settings(
        max_examples=cases,
        deadline=None,  # times are the benchmark's business, not the tests'
        derandomize=True,  # the same cases on every run: a failure reproduces
        suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
        database=None,
    )


@fuzz(100)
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
        with edited_recording(path) as f:
            damage(f)
        for outcome in read_recording_case(path, Path(folder), ("export-html",)):
            assert not [p for p in problems(outcome) if not p.startswith("took")], outcome.stderr


# ------------------------------------------------------------------ the newer surfaces
def _passed(outcome) -> bool:
    return not [p for p in problems(outcome) if not p.startswith("took")]


@fuzz(30)
@given(case=run_cases())
def test_runs_under_fuzzed_overrides_end_in_a_status_or_one_line(case):
    with tempfile.TemporaryDirectory() as folder:
        outcome = run_case(case, Path(folder))
    assert _passed(outcome), (case, outcome.stderr, outcome.error)


@fuzz(20)
@given(case=plant_cases())
def test_runs_on_fuzzed_plants_end_in_a_status_or_one_line(case):
    """MuJoCo, a drive, the armature and the guards under good and bad values."""
    with tempfile.TemporaryDirectory() as folder:
        outcome = run_case(case, Path(folder))
    assert _passed(outcome), (case, outcome.stderr, outcome.error)


@pytest.fixture(scope="module")
def cluster():
    with study_cluster() as address:
        yield address


@pytest.fixture(scope="module")
def study_folder(tmp_path_factory, cluster):
    folder = tmp_path_factory.mktemp("fuzz-study")
    write_study_base(folder)
    return folder


@pytest.mark.xdist_group("study-cluster")  # one cluster (a module fixture)
@fuzz(20)
@given(text=study_texts())
def test_fuzzed_sweep_files_run_or_are_refused_in_one_line(text, study_folder, cluster):
    outcome = study_case(text, study_folder, cluster)
    assert _passed(outcome), (text, outcome.stderr, outcome.error)


@pytest.mark.xdist_group("study-cluster")  # one cluster (a module fixture)
@fuzz(12)
@given(text=study_texts(tuning=True))
def test_fuzzed_tuning_files_run_or_are_refused_in_one_line(text, study_folder, cluster):
    outcome = study_case(text, study_folder, cluster, tuning=True)
    assert _passed(outcome), (text, outcome.stderr, outcome.error)


@pytest.fixture(scope="module")
def good_studies(tmp_path_factory, cluster):
    return make_good_studies(tmp_path_factory.mktemp("fuzz-good"), cluster)


@pytest.mark.xdist_group("study-cluster")  # one cluster (a module fixture)
@fuzz(15)
@given(case=folder_damages())
def test_damaged_study_folders_resume_and_plot_or_are_refused_in_one_line(
    case, good_studies, cluster
):
    kind, damage = case
    with tempfile.TemporaryDirectory() as folder:
        for outcome in damaged_folder_case(kind, damage, good_studies, Path(folder), cluster):
            assert _passed(outcome), (kind, outcome.stderr, outcome.error)


@fuzz(25)
@given(case=export_cases())
def test_fuzzed_export_inputs_are_written_or_refused_in_one_line(case):
    with tempfile.TemporaryDirectory() as folder:
        outcome = export_case(*case, Path(folder))
    assert _passed(outcome), (case[1:], outcome.stderr, outcome.error)
