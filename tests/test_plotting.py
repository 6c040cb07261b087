import numpy as np
from conftest import paper_config_dict
from PIL import Image

from pfollow.io.config import parse_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import recording_from_result


def test_figures_are_drawn(tmp_path):
    data = paper_config_dict("linear_two_params")
    data["simulation"]["duration"] = 0.3
    exp = build_experiment(parse_config(data))
    rec = recording_from_result(exp.run(), exp)
    paths = rec.plot(tmp_path)
    assert len(paths) == 5
    for p in paths:
        img = np.asarray(Image.open(p).convert("L"), dtype=float)
        assert img.std() > 5.0  # not a blank canvas


def _recording(name, duration=0.3, path=None, overrides=()):
    from conftest import ROOT

    from pfollow.io.config import load_config

    path = path or ROOT / "configs" / "paper" / f"{name}.yaml"
    config = load_config(path, [f"simulation.duration={duration}", *overrides])
    exp = build_experiment(config, path.parent)
    return recording_from_result(exp.run(), exp)


def test_runs_overlay_labelled_by_name(tmp_path):
    """Two runs of the paper (the linear and square timing laws) on one sheet: each curve
    labelled by its run's name; the 3-D axes equal-scaled (the helix is 2 m wide, 6.3 m tall
    per turn: a squat spiral otherwise)."""
    from matplotlib.figure import Figure

    from pfollow.io.plotting import labelled, plot_error, plot_path, plot_recordings

    recs = [_recording("linear_two_params"), _recording("square_two_params")]
    runs = labelled(recs)
    ax = Figure().subplots()
    plot_error(runs, ax, 1)
    assert ax.get_legend_handles_labels()[1] == ["linear_two_params", "square_two_params"]
    ax3 = Figure().add_subplot(projection="3d")
    plot_path(runs, ax3)
    spans = [np.ptp(lim) for lim in (ax3.get_xlim(), ax3.get_ylim(), ax3.get_zlim())]
    np.testing.assert_allclose(spans, spans[0], rtol=1e-9)
    paths = plot_recordings(recs, tmp_path)
    assert {p.name for p in paths} == {"path.png", "errors.png", "estimates.png", "torques.png",
                                       "summary.png"}  # fmt: skip
    for p in paths:
        assert np.asarray(Image.open(p).convert("L"), dtype=float).std() > 5.0


def test_estimates_are_grouped_by_unit(tmp_path):
    """A payload's 10 standard parameters mix kg, kg m and kg m^2: one axis each, labelled."""
    from conftest import ROOT
    from matplotlib.figure import Figure

    from pfollow.io.plotting import estimate_units, labelled, plot_estimate_errors

    path = ROOT / "configs" / "examples" / "ur5_payload.yaml"
    runs = labelled([_recording("", 0.05, path)])
    assert estimate_units(runs) == ["kg", "kg m", "kg m^2"]
    ax = Figure().subplots()
    plot_estimate_errors(runs, ax, "kg m")
    assert ax.get_ylabel().endswith("[kg m]")
    assert [n.split(".")[1] for n in ax.get_legend_handles_labels()[1]] == ["mc_x", "mc_y", "mc_z"]
    paper = labelled([_recording("linear_two_params", 0.05)])
    assert estimate_units(paper) == ["kg", "N m"]  # the paper's a4 [kg], a5 [N m]


def test_different_robots_and_a_pose_task(tmp_path):
    """The RTR and the UR5's 6-D task overlaid: errors and path, no joint plot (joints of two
    robots), the orientation error on its own figure and on the summary sheet."""
    from conftest import ROOT

    from pfollow.io.plotting import plot_recordings

    pose = _recording("", 0.05, ROOT / "configs" / "examples" / "ur5_pose_payload.yaml")
    paths = plot_recordings([_recording("linear_one_param", 0.05), pose], tmp_path)
    names = {p.name for p in paths}
    assert "torques.png" not in names and "orientation.png" in names
    summary = np.asarray(Image.open(tmp_path / "summary.png"))
    assert summary.shape[0] > 1.4 * np.asarray(Image.open(tmp_path / "errors.png")).shape[0]


def test_plot_command_overlays_and_refuses_a_damaged_file(tmp_path):
    from conftest import pfollow

    from pfollow.io.recording import save_recording

    a = save_recording(_recording("linear_one_param", 0.05), tmp_path / "a.h5")
    b = save_recording(_recording("linear_two_params", 0.05), tmp_path / "b.h5")
    proc = pfollow("plot", str(a), str(b), "-o", str(tmp_path / "fig"))
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "fig" / "summary.png").exists()
    (tmp_path / "cut.h5").write_bytes(a.read_bytes()[:1000])
    proc = pfollow("plot", str(a), str(tmp_path / "cut.h5"), "-o", str(tmp_path / "fig2"))
    assert proc.returncode == 2 and len(proc.stderr.strip().splitlines()) == 1
    assert "cut.h5" in proc.stderr and not (tmp_path / "fig2").exists()
