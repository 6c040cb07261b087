"""Recordings: HDF5 round trip, and nothing lost when a run fails or is interrupted."""

import h5py
import numpy as np
import pytest
from conftest import edited_recording, paper_config_dict

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import (
    RecordingError,
    load_recording,
    recording_from_result,
    save_recording,
)


def _experiment(**sim):
    data = paper_config_dict()
    data["simulation"].update(sim)
    config = parse_config(data)
    config.name = "test"
    return build_experiment(config)


def test_round_trip(tmp_path):
    exp = _experiment(duration=0.2)
    result = exp.run()
    path = save_recording(recording_from_result(result, exp), tmp_path / "r.h5")
    rec = load_recording(path)
    np.testing.assert_array_equal(rec.t, result.t)
    np.testing.assert_array_equal(rec.q, result.q)
    np.testing.assert_array_equal(rec.xi_d, result.xi_d)
    assert rec.s.shape == rec.s_d.shape == (len(result),)
    assert rec.a_hat.shape == (len(result), 1)
    assert rec.estimate_names == ["a5"] and rec.a_true == pytest.approx([98.1])
    assert rec.joint_units == ["rad", "m", "rad"]
    assert rec.status == "complete" and rec.config["controller"]["kinematic"]["Kp"] == 0.05
    assert rec.pinocchio_version.startswith(("3", "4"))
    with h5py.File(path) as f:  # the documented names are the file's names
        for key in ("t", "q", "v", "u", "s", "s_d", "xi", "xi_d", "a_hat", "a_true", "param_names"):
            assert key in f
        assert f["q"].shape == (len(result), 3)
        assert "config" in f.attrs and "status" in f.attrs and "wall_time" in f.attrs


def test_every_series_of_a_pose_task_round_trips_bit_for_bit(tmp_path):
    """The UR5's 6-D task with torque and position limits watched: every recorded series
    (the table's, s and s_d), the events' flags and times and the engine's report come back
    equal to the bit, columns in their order; the orientation error is not zero (a 6-D run),
    so a series dropped or read as its default would show."""
    from conftest import ROOT

    from pfollow.engines.events import JOINT_EVENTS
    from pfollow.engines.series import RECORDED
    from pfollow.io.config import load_config

    path = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"
    exp = build_experiment(load_config(path, ["simulation.duration=0.3"]))
    result = exp.run()
    assert result.ok and np.abs(result.orientation_error).max() > 1e-4
    rec = load_recording(save_recording(recording_from_result(result, exp), tmp_path / "r.h5"))
    for key in (*(sr.name for sr in RECORDED), "s", "s_d"):
        np.testing.assert_array_equal(getattr(rec, key), getattr(result, key), err_msg=key)
    assert not np.array_equal(rec.u[:, 0], rec.u[:, 1])  # (so that swapped columns show)
    for event in JOINT_EVENTS:
        flags = getattr(result, event.flags)
        if flags is not None:
            np.testing.assert_array_equal(getattr(rec, event.flags), flags)
            for key in (event.time, event.start):
                np.testing.assert_array_equal(getattr(rec, key), getattr(result, key))
    assert rec.engine == result.engine and rec.estimate_names == list(exp.estimate_names)


def test_compression_is_the_configs_and_reads_the_same(tmp_path):
    """output.compression: none (the default) stores the series plain, gzip with shuffle;
    both read back bit for bit; another name is refused naming the parameter."""
    from pfollow.exceptions import InvalidParameter

    exp = _experiment(duration=0.5)
    result = exp.run(progress=None)
    plain = save_recording(result.recording(), tmp_path / "plain.h5")
    exp.config.output.compression = "gzip"
    packed = save_recording(result.recording(), tmp_path / "packed.h5")
    with h5py.File(plain) as f, h5py.File(packed) as g:
        assert f["q"].compression is None and g["q"].compression == "gzip" and g["q"].shuffle
    a, b = load_recording(plain), load_recording(packed)
    for key in ("t", "q", "v", "u", "xi", "rotation", "a_hat"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    with pytest.raises(InvalidParameter, match="'zstd' is not one of") as info:
        save_recording(a, tmp_path / "x.h5", compression="zstd")
    assert info.value.names == ("compression",)


def test_failed_run_is_recorded(tmp_path):
    exp = _experiment(duration=5.0, dt=0.05, integrator="euler")
    dynamic = exp.simulator.controller.dynamic
    dynamic.Kd = 50 * dynamic.Kd  # unstable at this step
    result = exp.run()
    assert result.status == "failed"
    rec = load_recording(save_recording(recording_from_result(result, exp), tmp_path / "f.h5"))
    assert rec.status == "failed" and "t = " in rec.message
    assert 1 <= len(rec.t) < 100 and np.all(np.isfinite(rec.q))


def test_truncated_and_foreign_files(tmp_path):
    exp = _experiment(duration=0.05)
    path = save_recording(recording_from_result(exp.run(), exp), tmp_path / "r.h5")
    data = path.read_bytes()
    (tmp_path / "cut.h5").write_bytes(data[: len(data) // 3])
    with pytest.raises(RecordingError, match="cut.h5"):
        load_recording(tmp_path / "cut.h5")
    with h5py.File(tmp_path / "other.h5", "w") as f:
        f["x"] = [1, 2]
    with pytest.raises(RecordingError, match="not a pfollow recording"):
        load_recording(tmp_path / "other.h5")
    with edited_recording(path) as f:
        del f["xi"]
    with pytest.raises(RecordingError, match="missing datasets.*xi"):
        load_recording(path)
    with pytest.raises(RecordingError, match="not found"):
        load_recording(tmp_path / "none.h5")


def _flipped(data: bytes, offset: int, size: int = 64) -> bytes:
    """``data`` with ``size`` bytes from ``offset`` changed (each XOR 0x5A)."""
    changed = bytearray(data)
    end = min(offset + size, len(data))
    changed[offset:end] = bytes(b ^ 0x5A for b in changed[offset:end])
    return bytes(changed)


@pytest.mark.parametrize("compression, cases", [("none", 400), ("gzip", 100)])
def test_bytes_changed_anywhere_are_refused(tmp_path, compression, cases):
    """The seal covers every byte of the file: 64 bytes changed at offsets spread over the
    whole recording (the seal, the superblock, the attributes, the series) are each refused
    in one line naming the file, whatever the compression; the untouched file reads."""
    exp = _experiment(duration=0.5)
    exp.config.output.compression = compression
    path = save_recording(exp.run().recording(), tmp_path / "good.h5")
    data = path.read_bytes()
    assert len(load_recording(path).t) == 51
    bad = tmp_path / "bad.h5"
    offsets = np.unique(np.linspace(0, len(data) - 1, cases).astype(int))
    for offset in offsets:
        bad.write_bytes(_flipped(data, int(offset)))
        with pytest.raises(RecordingError, match="bad.h5: damaged recording") as info:
            load_recording(bad)
        assert "\n" not in str(info.value)
    bad.write_bytes(data[:-1])  # one byte short
    with pytest.raises(RecordingError, match="damaged recording"):
        load_recording(bad)


def test_a_format_1_file_reads_and_a_file_without_its_seal_is_refused(tmp_path):
    """A recording of format 1 (before the seal: no user block) reads as before; a format-2
    file without its seal (cut at the front, or the seal wiped to zeros) is refused; sealing
    anew is only for sealed files."""
    from pfollow.io.recording import SEAL_SIZE, seal_recording

    exp = _experiment(duration=0.2)
    path = save_recording(exp.run().recording(), tmp_path / "good.h5")
    data = path.read_bytes()
    old = tmp_path / "old.h5"
    old.write_bytes(data[SEAL_SIZE:])  # HDF5's addresses count from the superblock
    with pytest.raises(RecordingError, match="damaged recording: format 2 without its seal"):
        load_recording(old)  # a format-2 file cut at the front
    with h5py.File(old, "a") as f:
        f.attrs["format_version"] = 1
    a, b = load_recording(path), load_recording(old)
    for key in ("t", "q", "u", "xi", "rotation", "a_hat"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
    with pytest.raises(RecordingError, match="not a sealed recording"):
        seal_recording(old)
    wiped = tmp_path / "wiped.h5"
    wiped.write_bytes(bytes(SEAL_SIZE) + data[SEAL_SIZE:])
    with pytest.raises(RecordingError, match="wiped.h5: damaged recording"):
        load_recording(wiped)


@pytest.fixture(scope="module")
def good_recording(tmp_path_factory):
    exp = _experiment(duration=0.05)
    path = tmp_path_factory.mktemp("rec") / "good.h5"
    return save_recording(recording_from_result(exp.run(), exp), path)


def _set_attr(name, value):
    def damage(f):
        f.attrs[name] = value

    return damage


def _replace(name, value):
    def damage(f):
        del f[name]
        f[name] = value

    return damage


DAMAGES = {
    "config not YAML": (_set_attr("config", "a: [1, 2"), "attribute 'config'.*not valid YAML"),
    "config a list": (_set_attr("config", "- 1\n- 2\n"), "'config' is a YAML list, expected"),
    "config a number": (_set_attr("config", 3.5), "attribute 'config' is '3.5'; expected a str"),
    "wall_time text": (_set_attr("wall_time", "soon"), "attribute 'wall_time' is 'soon'; expected"),
    "path_range short": (_set_attr("path_range", [1.0]), "'path_range' is not two numbers"),
    "q too wide": (
        _replace("q", np.zeros((6, 1))),
        "dataset 'q' holds 6 rows of 1 number; "
        "expected 6 rows .one per sample. of at least 3 numbers .one per joint.$",
    ),
    "q 1-D": (_replace("q", np.zeros(6)), "dataset 'q' holds 6 numbers; expected 6 rows"),
    "u wrong width": (
        _replace("u", np.zeros((6, 2))),
        "'u' holds 6 rows of 2 numbers; "
        "expected 6 rows .one per sample. of 3 numbers .one per joint.",
    ),
    "t shorter": (_replace("t", np.zeros(4)), "datasets have different lengths"),
    "rotation flat": (_replace("rotation", np.zeros((6, 9))), "dataset 'rotation'"),
    "a_true long": (
        _replace("a_true", np.zeros(4)),
        "'a_true' holds 4 numbers; expected 1 number .one per unknown parameter.",
    ),
    "q text": (_replace("q", np.array([b"x"] * 6)), "dataset 'q' does not hold numbers"),
    "units unknown": (_replace("joint_units", np.array([b"deg"] * 3)), "holds .'deg'."),
    "names numbers": (_replace("joint_names", np.zeros(3)), "'joint_names' is not a list"),
    "engine flag text": (_set_attr("build_cached", "yes"), "'build_cached' is 'yes'; expected"),
}


@pytest.mark.parametrize("damage, message", DAMAGES.values(), ids=DAMAGES.keys())
def test_damaged_recordings_name_what_is_wrong(good_recording, tmp_path, damage, message):
    assert len(load_recording(good_recording).t) == 6
    path = tmp_path / "bad.h5"
    path.write_bytes(good_recording.read_bytes())
    with edited_recording(path) as f:
        damage(f)
    with pytest.raises(RecordingError, match=message):
        load_recording(path)


def test_one_declaration_of_the_series():
    """Every declared series is a field of SimulationResult and of Recording, with a row in
    docs/recording.md, and nothing else is recorded per sample."""
    import dataclasses

    from conftest import ROOT

    from pfollow import Recording, SimulationResult
    from pfollow.engines.events import JOINT_EVENTS
    from pfollow.engines.series import RECORDED
    from pfollow.io.recording import MEASURED_SERIES

    names = {sr.name for sr in RECORDED}
    result_fields = {f.name for f in dataclasses.fields(SimulationResult)}
    recording_fields = {f.name for f in dataclasses.fields(Recording)}
    assert names <= result_fields and names <= recording_fields
    per_sample = {
        f.name for f in dataclasses.fields(SimulationResult) if f.type.startswith("np.ndarray")
    }
    events = {key for e in JOINT_EVENTS for key in (e.flags, e.time, e.start)}
    assert per_sample - names - events == set(MEASURED_SERIES)  # with sensors only
    assert set(MEASURED_SERIES) <= recording_fields
    doc = (ROOT / "docs" / "recording.md").read_text()
    assert all(f"`{name}`" in doc for name in (*names, *MEASURED_SERIES))


def test_the_engine_report_is_saved_whole(tmp_path):
    """Every field of EngineReport has its HDF5 attribute, and a report whose every field
    differs from the default comes back equal from the file (a field the writer dropped, as
    ``handovers`` once was, would come back as its default and fail this)."""
    import dataclasses

    from pfollow.io.recording import ENGINE_ATTRIBUTES, load_recording, save_recording
    from pfollow.simulation.engine_report import EngineReport

    fields = [f.name for f in dataclasses.fields(EngineReport)]
    assert sorted(ENGINE_ATTRIBUTES) == sorted(fields)
    exp = build_experiment(parse_config(paper_config_dict(), "t"), ".")
    res = exp.run()
    rec = recording_from_result(res, exp)
    report = EngineReport(
        name="compiled",
        backend="c",
        compiler="cc",
        flags="-O1",
        build_time=0.5,
        cached=True,
        symbolic_time=0.25,
        traced=False,
        model_mismatch=1e-14,
        handovers=3,
        fallback="why",
    )
    assert all(getattr(report, f) != getattr(EngineReport(), f) for f in fields)
    rec.engine = report
    back = load_recording(save_recording(rec, tmp_path / "r.h5"))
    assert back.engine == report
