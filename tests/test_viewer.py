"""The Meshcat viewer, checked in a real browser (headless Chromium) from screenshots."""

import os
import signal
import socket
import subprocess
import sys
from pathlib import Path

import browser
import numpy as np
import pytest
from conftest import ROOT, edited_recording

from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment
from pfollow.io.recording import load_recording, recording_from_result, save_recording
from pfollow.io.viewer import export_html

needs_chromium = pytest.mark.skipif(
    browser.chromium() is None,
    reason="Chromium is not installed (Debian package 'chromium'; .ci/run installs it)",
)

AMBER, RED = (255, 176, 0), (214, 39, 40)


def _record(tmp_path_factory, config, overrides, name):
    cfg = load_config(ROOT / "configs" / config, overrides)
    exp = build_experiment(cfg, (ROOT / "configs" / config).parent)
    path = tmp_path_factory.mktemp("rec") / f"{name}.h5"
    return save_recording(recording_from_result(exp.run(), exp), path)


@pytest.fixture(scope="session")
def rtr_recording(tmp_path_factory):
    return _record(
        tmp_path_factory,
        "paper/linear_one_param.yaml",
        [
            "simulation.duration=20",
            "simulation.integrator=euler",
            "simulation.control=sampled",
            "simulation.dt=0.002",
            "output.record_every=5",
        ],
        "rtr",
    )


@pytest.fixture(scope="session")
def ur5_recording(tmp_path_factory):
    return _record(
        tmp_path_factory,
        "examples/ur5_position.yaml",
        ["simulation.duration=12", "simulation.integrator=euler", "simulation.control=sampled"],
        "ur5",
    )


def pfollow(*args):
    return [sys.executable, "-m", "pfollow.cli", *map(str, args)]


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def listening_addresses(port: int) -> list[str]:
    """IPv4/IPv6 addresses with a socket listening on ``port`` (from /proc/net/tcp*)."""
    found = []
    for name in ("tcp", "tcp6"):
        try:
            lines = Path(f"/proc/net/{name}").read_text().splitlines()[1:]
        except OSError:
            continue
        for line in lines:
            local, state = line.split()[1], line.split()[3]
            addr, hex_port = local.rsplit(":", 1)
            if state != "0A" or int(hex_port, 16) != port:
                continue
            if name == "tcp":
                found.append(socket.inet_ntoa(bytes.fromhex(addr)[::-1]))
            else:
                found.append(addr)
    return found


def _check_rtr_frames(a, b):
    """Robot (orange link 3), path (amber) and trace (red) drawn; the arm moved."""
    for img in (a, b):
        assert img.std() > 20
        assert browser.orange_pixels(img) > 300
        assert browser.colour_pixels(img, AMBER) > 30
        assert browser.colour_pixels(img, RED) > 30
    changed = browser.changed_pixels(a, b)
    assert changed.sum() > 1000
    r, g, bl = a[..., 0], a[..., 1], a[..., 2]
    arm = (r > 120) & (g > 0.35 * r) & (g < 0.75 * r) & (bl < 0.35 * r)
    assert (changed & arm).sum() > 100  # it changed where the arm was


@needs_chromium
def test_exported_page_draws_and_animates(rtr_recording, tmp_path):
    page = export_html(load_recording(rtr_recording), tmp_path / "rtr.html", speed=4)
    a = browser.screenshot(page.as_uri(), tmp_path / "a.png", 1500)
    b = browser.screenshot(page.as_uri(), tmp_path / "b.png", 4000)
    _check_rtr_frames(a, b)
    assert _purple_pixels(a) < 50 and _purple_pixels(b) < 50  # no obstacles: none drawn


@needs_chromium
def test_mesh_robot_page(ur5_recording, tmp_path):
    """The UR5's meshes ship with example-robot-data and are embedded in the page."""
    # 12 s played at real time; the meshes take a few seconds to load, so compare late frames
    # (the arm turns by about 0.7 rad about its base between them)
    # (a quarter of the usual window: software WebGL draws the meshes at a third less cost;
    # measured 9976 and 2540 changed pixels at the full and the quarter size)
    page = export_html(load_recording(ur5_recording), tmp_path / "ur5.html", speed=1.0)
    assert page.stat().st_size < 20e6
    size = (browser.SIZE[0] // 2, browser.SIZE[1] // 2)
    a = browser.screenshot(page.as_uri(), tmp_path / "a.png", 4000, size)
    b = browser.screenshot(page.as_uri(), tmp_path / "b.png", 10000, size)
    assert a.std() > 20 and browser.colour_pixels(a, AMBER) > 5
    assert browser.changed_pixels(a, b).sum() > 500  # the meshes move


def test_paper_run_page_is_a_few_mb(tmp_path_factory, tmp_path):
    rec = _record(
        tmp_path_factory,
        "paper/linear_one_param.yaml",
        ["simulation.integrator=euler", "simulation.control=sampled", "simulation.dt=0.002"],
        "paper100",
    )
    page = export_html(load_recording(rec), tmp_path / "paper.html")
    assert 0.5e6 < page.stat().st_size < 6e6
    html = page.read_text()
    assert "127.0.0.1" not in html.split("<script")[0]  # nothing fetched from a server


@needs_chromium
def test_live_server(rtr_recording, tmp_path):
    port = free_port()
    proc = subprocess.Popen(
        pfollow("view", rtr_recording, "--port", port, "--speed", 4),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        line = proc.stdout.readline()
        assert f"http://127.0.0.1:{port}/static/" in line, proc.stderr.read()
        url = line.split("viewer at ")[1].split()[0]
        a = browser.screenshot(url, tmp_path / "a.png", 1500)
        b = browser.screenshot(url, tmp_path / "b.png", 4000)
        _check_rtr_frames(a, b)
        with socket.create_connection(("127.0.0.1", port)):
            pass  # served on loopback
    finally:
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=20) == 0  # Ctrl-C stops it cleanly


def test_server_binds_loopback_only(rtr_recording):
    port = free_port()
    proc = subprocess.Popen(
        pfollow("view", rtr_recording, "--port", port),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        assert "viewer at" in proc.stdout.readline()
        out = subprocess.run(["ss", "-ltn"], capture_output=True, text=True).stdout
        listening = [
            ln.split()[3] for ln in out.splitlines()[1:] if ln.split()[3].endswith(f":{port}")
        ]
        assert listening == [f"127.0.0.1:{port}"]
    finally:
        os.kill(proc.pid, signal.SIGINT)
        proc.wait(timeout=20)


def test_port_in_use_is_one_line_exit_2(rtr_recording):
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        s.listen()
        port = s.getsockname()[1]
        out = subprocess.run(
            pfollow("view", rtr_recording, "--port", port),
            capture_output=True,
            text=True,
            timeout=60,
        )
    assert out.returncode == 2
    assert out.stderr.strip().count("\n") == 0 and "in use" in out.stderr


def test_recording_without_its_robot(rtr_recording, tmp_path):
    import shutil

    import yaml

    copy = tmp_path / "moved.h5"
    shutil.copy(rtr_recording, copy)
    with edited_recording(copy) as f:
        config = yaml.safe_load(f.attrs["config"])
        config["robot"]["urdf"] = str(tmp_path / "gone.urdf")
        f.attrs["config"] = yaml.safe_dump(config)
    for cmd in (("view", copy), ("export-html", copy, "-o", tmp_path / "x.html")):
        out = subprocess.run(pfollow(*cmd), capture_output=True, text=True, timeout=60)
        assert out.returncode == 2
        assert "gone.urdf" in out.stderr and "Traceback" not in out.stderr


def test_truncated_or_missing_recording(rtr_recording, tmp_path):
    cut = tmp_path / "cut.h5"
    data = rtr_recording.read_bytes()
    cut.write_bytes(data[: len(data) // 2])
    for path in (cut, tmp_path / "none.h5"):
        out = subprocess.run(
            pfollow("export-html", path, "-o", tmp_path / "x.html"),
            capture_output=True,
            text=True,
            timeout=60,
        )
        assert out.returncode == 2 and out.stderr.startswith("pfollow: error: ")


def test_run_then_view(tmp_path):
    config = ROOT / "configs" / "paper" / "linear_one_param.yaml"
    proc = subprocess.Popen(
        pfollow(
            "run", config, "--set", "simulation.duration=0.3", "-o", tmp_path / "r.h5", "--view"
        ),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        lines = []
        while len(lines) < 12 and not any("viewer at http://127.0.0.1:" in ln for ln in lines):
            lines.append(proc.stdout.readline())  # the summary first, then the viewer's URL
        assert any("viewer at http://127.0.0.1:" in ln for ln in lines), lines
    finally:
        os.kill(proc.pid, signal.SIGINT)
        assert proc.wait(timeout=20) == 0
    assert np.isclose(load_recording(tmp_path / "r.h5").t[-1], 0.3)


def _purple_pixels(img: np.ndarray) -> int:
    """Pixels of the obstacles' lit purple (blue above red above green)."""
    r, g, b = img[..., 0], img[..., 1], img[..., 2]
    return int(((b > r + 15) & (r > g + 20) & (b > 100)).sum())


@needs_chromium
def test_obstacles_are_drawn(tmp_path_factory, tmp_path):
    """A ball and a box of the config's scene are drawn (in purple), where the plain run's
    page has none (test_exported_page_draws_and_animates)."""
    obstacles = (
        "[{kind: sphere, radius: 0.3, position: [0.0, 1.0, 1.0]},"
        " {kind: box, size: [0.4, 0.4, 0.4], position: [1.0, -0.5, 0.5]}]"
    )
    rec = _record(
        tmp_path_factory,
        "paper/linear_one_param.yaml",
        ["simulation.duration=5", "simulation.integrator=euler", "simulation.control=sampled",
         "simulation.dt=0.002", "output.record_every=5", f"scene.obstacles={obstacles}"],
        "rtr_obstacles",
    )  # fmt: skip
    with_page = export_html(load_recording(rec), tmp_path / "with.html")
    drawn = browser.screenshot(with_page.as_uri(), tmp_path / "with.png", 1500)
    assert _purple_pixels(drawn) > 2000  # the RTR's own page has none (the test above)
