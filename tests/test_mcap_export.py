"""The MCAP export: read back with the mcap reader and the ROS 2 decoder, q, v and u bit-exact,
every topic and schema a ROS 2 tool expects; bad input one line, nothing half-written."""

import numpy as np
import pytest
from conftest import ROOT, paper_config_dict, pfollow

from pfollow.io.config import load_config, parse_config
from pfollow.io.experiment import build_experiment
from pfollow.io.mcap_export import MESSAGE_DEFINITIONS, TOPICS, write_mcap
from pfollow.io.recording import OutputError, recording_from_result, save_recording


def _read(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    schemas = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
            schemas[channel.topic] = (schema.name, schema.encoding, channel.message_encoding)
    return out, schemas


@pytest.fixture(scope="module")
def adaptive_recording(tmp_path_factory):
    data = paper_config_dict("linear_two_params")
    data["simulation"]["duration"] = 0.3
    exp = build_experiment(parse_config(data))
    path = tmp_path_factory.mktemp("mcap") / "run.h5"
    return save_recording(recording_from_result(exp.run(), exp), path)


def test_round_trip_bit_exact(adaptive_recording, tmp_path):
    from pfollow.io.recording import load_recording

    rec = load_recording(adaptive_recording)
    out = write_mcap(rec, tmp_path / "run.mcap")
    topics, schemas = _read(out)
    assert set(topics) == set(TOPICS)
    for topic, kind in TOPICS.items():
        assert schemas[topic] == (kind, "ros2msg", "cdr"), topic
    states = [m for _, m in topics["/joint_states"]]
    assert len(states) == len(rec.t)
    for key, series in (("position", rec.q), ("velocity", rec.v), ("effort", rec.u)):
        np.testing.assert_array_equal(np.array([getattr(m, key) for m in states]), series)
    assert list(states[0].name) == rec.joint_names
    times = np.array([t for t, _ in topics["/joint_states"]])
    np.testing.assert_array_equal(times, np.round(rec.t * 1e9).astype(np.int64))
    stamp = states[-1].header.stamp
    assert stamp.sec + 1e-9 * stamp.nanosec == pytest.approx(rec.t[-1], abs=1e-9)
    tool = np.array([[m.point.x, m.point.y, m.point.z] for _, m in topics["/tool/position"]])
    np.testing.assert_array_equal(tool, rec.p)
    errors = np.array([m.data for _, m in topics["/path/error"]])
    np.testing.assert_array_equal(errors, rec.e_xi)
    estimates = [m for _, m in topics["/estimates"]]
    assert estimates[0].layout.dim[0].label.split(",") == list(rec.estimate_names)
    np.testing.assert_array_equal(np.array([m.data for m in estimates]), rec.a_hat)
    (path,) = [m for _, m in topics["/path"]]
    assert len(path.poses) > 2
    q = path.poses[0].pose.orientation
    assert q.x**2 + q.y**2 + q.z**2 + q.w**2 == pytest.approx(1.0, abs=1e-12)
    for text in MESSAGE_DEFINITIONS.values():
        assert "MSG: builtin_interfaces/Time" in text or "Float64MultiArray" not in text


def test_six_d_errors_and_no_estimates(tmp_path):
    """A pose task: the orientation error follows e_xi on /path/error; a run without
    estimates writes no estimate topic."""
    path = ROOT / "configs" / "examples" / "ur5_pose_payload.yaml"
    overrides = ["simulation.duration=0.05", "controller.dynamic={kind: non_adaptive, Kd: 50.0}"]
    exp = build_experiment(load_config(path, overrides), path.parent)
    rec = recording_from_result(exp.run(), exp)
    topics, _ = _read(write_mcap(rec, tmp_path / "pose.mcap"))
    assert "/estimates" not in topics
    errors = np.array([m.data for _, m in topics["/path/error"]])
    np.testing.assert_array_equal(errors, np.c_[rec.e_xi, rec.orientation_error])
    assert topics["/path/error"][0][1].layout.dim[0].label.endswith("e_R_z")


def test_command_line(adaptive_recording, tmp_path):
    proc = pfollow("export-mcap", str(adaptive_recording), "-o", str(tmp_path / "a" / "r.mcap"))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "a" / "r.mcap").stat().st_size > 1000
    damaged = tmp_path / "cut.h5"
    damaged.write_bytes(adaptive_recording.read_bytes()[:2000])
    proc = pfollow("export-mcap", str(damaged), "-o", str(tmp_path / "b.mcap"))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "cut.h5" in proc.stderr and not (tmp_path / "b.mcap").exists()
    proc = pfollow("export-mcap", str(adaptive_recording), "-o", str(tmp_path))
    assert proc.returncode == 2 and "directory" in proc.stderr, proc.stderr
    (tmp_path / "file").write_text("x")
    proc = pfollow("export-mcap", str(adaptive_recording), "-o", str(tmp_path / "file" / "r.mcap"))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_an_interrupted_write_leaves_nothing(adaptive_recording, tmp_path):
    """A failure in the middle of writing (here: estimate errors that cannot be computed, found
    after the first messages are out) leaves neither the target nor the temporary file."""
    from pfollow.io.recording import load_recording

    rec = load_recording(adaptive_recording)
    rec.a_true = np.zeros(7)  # a_hat - a_true cannot broadcast
    with pytest.raises(ValueError):
        write_mcap(rec, tmp_path / "r.mcap")
    assert list(tmp_path.iterdir()) == []
    with pytest.raises(OutputError, match="directory"):
        write_mcap(rec, tmp_path)
