"""A recording carries the URDFs it ran with (pfollow.io.recorded_files): every reader rebuilds
the robots from the recording alone after a URDF moved or changed, says so in one line, and
uses the file itself while it is unchanged."""

import shutil
import warnings

import numpy as np
import pytest
from conftest import RTR_URDF, paper_config_dict, pfollow, write_config

from pfollow.io.recorded_files import RecordedFileUsed, _meshes_absolute, recorded_config
from pfollow.io.recording import load_recording

pytestmark = pytest.mark.xdist_group("recorded-files")
"""The tests share one recording (a module fixture): on one worker, not twice."""


@pytest.fixture(scope="module")
def moved_run(tmp_path_factory):
    """The paper's first run (2 s) on a copy of the RTR's URDF, and that copy's path."""
    folder = tmp_path_factory.mktemp("moved")
    urdf = folder / "arm.urdf"
    shutil.copy(RTR_URDF, urdf)
    data = paper_config_dict()
    data["robot"]["urdf"] = str(urdf)
    data["simulation"]["duration"] = 2.0
    rec = folder / "run.h5"
    done = pfollow("run", write_config(folder, data), "-o", rec, "--quiet")
    assert done.returncode == 0, done.stderr
    return rec, urdf


def test_the_recording_carries_the_urdf_it_ran_with(moved_run):
    rec, urdf = moved_run
    files = load_recording(rec).files
    assert files == {str(urdf.resolve()): RTR_URDF.read_text()}


def test_an_unchanged_urdf_is_read_from_its_file(moved_run):
    rec, urdf = moved_run
    recording = load_recording(rec)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no warning: the file is as it was
        config = recorded_config(recording.config, recording.files, str(rec))
    assert config.robot.urdf == str(urdf.resolve())


def test_readers_rebuild_a_moved_or_changed_urdf_from_the_recording(moved_run, tmp_path):
    """The URDF moved away: export-html and identify still read the run, each saying once
    on stderr that the copy in the recording is used; then the file back with another mass:
    the robot rebuilt is the one of the run (its mass 20 kg, not the edited 35 kg)."""
    rec, urdf = moved_run
    away = tmp_path / "away.urdf"
    shutil.move(urdf, away)
    try:
        page = pfollow("export-html", rec, "-o", tmp_path / "page.html")
        assert page.returncode == 0, page.stderr
        lines = page.stderr.strip().splitlines()
        assert len(lines) == 1 and "robot.urdf" in lines[0], lines
        assert "is missing since the run" in lines[0]
        assert (tmp_path / "page.html").stat().st_size > 100_000
        urdf.write_text(away.read_text().replace('<mass value="20"/>', '<mass value="35"/>', 1))
        recording = load_recording(rec)
        with pytest.warns(RecordedFileUsed, match="has changed since the run"):
            config = recorded_config(recording.config, recording.files, str(rec))
        from pfollow.io.builders import load_robot

        robot = load_robot(config, "/")
        masses = [inertia.mass for inertia in robot.model.inertias[1:]]
        np.testing.assert_allclose(masses, [0.0, 20.0, 20.0])
        out = pfollow("identify", rec, "-o", tmp_path / "identified")
        assert out.returncode == 0, out.stderr
        assert "has changed since the run" in out.stderr
    finally:
        shutil.move(away, urdf)


def test_relative_meshes_are_found_where_they_were():
    text = (
        '<robot name="r"><link name="a"><visual><geometry><mesh filename="meshes/a.stl"/>'
        '</geometry></visual><visual><geometry><mesh filename="package://p/b.stl"/></geometry>'
        '</visual><visual><geometry><mesh filename="/abs/c.stl"/></geometry></visual></link>'
        "</robot>"
    )
    out = _meshes_absolute(text, RTR_URDF.parent)
    assert f'filename="{RTR_URDF.parent / "meshes" / "a.stl"}"' in out
    assert 'filename="package://p/b.stl"' in out and 'filename="/abs/c.stl"' in out
    assert _meshes_absolute("not xml <", RTR_URDF.parent) == "not xml <"
