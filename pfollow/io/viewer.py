"""Meshcat views of a recording: live in the browser, or one self-contained HTML page.

The scene holds the robot (its URDF visual geometry, meshes included, through
``pinocchio.visualize.MeshcatVisualizer``), the desired path as an amber polyline, the tool's
trace in red, and the foot point r(s) as a green sphere with the path frame T, N, B there (a
triad: T red, N green, B blue). The
recording plays as a Meshcat animation, resampled to ``fps`` frames per second of playback;
``speed`` seconds of simulated time pass per second of playback. Meshcat's own controls
pause and scrub it.
"""

from __future__ import annotations

import contextlib
import io
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import IO, TYPE_CHECKING, NamedTuple, cast

import numpy as np
import pinocchio as pin

from ..exceptions import PfollowError
from ..model.collision import Obstacle
from ..model.robot import Robot
from ..path.curves import Curve
from .builders import build_curve, build_obstacles, load_robot
from .config import ConfigError
from .recorded_files import recorded_config

if TYPE_CHECKING:  # a type only: Recording.show() reaches this module through display
    from .record import RecordingData as Recording  # the record (recording.py presents it)

HOST = "127.0.0.1"
PATH_COLOR = 0xFFB000  # amber: stands out on the blue sky
TRACE_COLOR = 0xD62728  # red
FOOT_COLOR = 0x2CA02C  # green
OBSTACLE_COLOR = 0x9467BD  # purple, a little translucent


class ViewerError(PfollowError):
    """The viewer cannot start or cannot show a recording."""


class MeshcatServer:
    """A Meshcat server on 127.0.0.1 (``pfollow.io.meshcat_server``) in a child process.

    Args:
        port: the web port; None picks the first free one from 7000.
    """

    def __init__(self, port: int | None = None):
        self.port = port
        self.process: subprocess.Popen | None = None
        self.zmq_url = ""
        self.web_url = ""

    def start(self, timeout: float = 20.0) -> MeshcatServer:
        if self.port is not None:
            _check_port_free(self.port)
        args = [sys.executable, "-u", "-m", "pfollow.io.meshcat_server"]
        if self.port is not None:
            args += ["--port", str(self.port)]
        self.process = subprocess.Popen(
            args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        out, errors = cast(IO[str], self.process.stdout), cast(IO[str], self.process.stderr)
        deadline = time.monotonic() + timeout
        while not (self.zmq_url and self.web_url):
            line = out.readline()
            if not line:
                err = errors.read().strip().splitlines()
                self.process.wait()
                raise ViewerError(
                    f"the Meshcat server did not start: {err[-1] if err else 'no output'}"
                )
            if line.startswith("zmq_url="):
                self.zmq_url = line.strip().split("=", 1)[1]
            elif line.startswith("web_url="):
                self.web_url = line.strip().split("=", 1)[1]
            if time.monotonic() > deadline:
                self.stop()
                raise ViewerError("the Meshcat server did not start in time")
        return self

    def visualizer(self):
        """A ``meshcat.Visualizer`` connected to this server."""
        import meshcat  # deferred, start-up: meshcat only when used

        with contextlib.redirect_stdout(io.StringIO()):  # it prints the URL itself
            return meshcat.Visualizer(zmq_url=self.zmq_url)

    def stop(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.terminate()
            try:
                self.process.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.process.kill()
                self.process.wait()
        self.process = None

    def __enter__(self) -> MeshcatServer:
        return self.start()

    def __exit__(self, *exc) -> None:
        self.stop()


def _check_port_free(port: int) -> None:
    if not 1 <= port <= 65535:
        raise ViewerError(f"--port {port}: not a TCP port (1-65535)")
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        try:
            s.bind((HOST, port))
        except OSError as exc:
            raise ViewerError(
                f"--port {port}: the port is in use on {HOST} ({exc.strerror}); choose another"
            ) from None


class Scene(NamedTuple):
    """What a recording's view draws besides its series."""

    robot: Robot
    curve: Curve | None
    """The path (None for a joint trajectory)."""
    obstacles: tuple[Obstacle, ...] = ()
    """The configuration's ``scene.obstacles``."""


def scene_inputs(rec: Recording) -> Scene:
    """The robot, the path and the obstacles a recording names (its resolved configuration;
    no path for a joint trajectory)."""
    source = rec.path or "recording"
    if len(rec.t) == 0:
        raise ViewerError(
            f"{source}: the recording holds no samples, nothing to show (the run stopped: "
            f"{rec.message})"
        )
    try:
        config = recorded_config(rec.config, rec.files, str(source))
        robot = load_robot(config, "/")
        curve = None if config.trajectory is not None else build_curve(config, "/")
        obstacles = build_obstacles(config)
    except ConfigError as exc:
        raise ViewerError(f"{source}: cannot rebuild the robot it names: {exc}") from exc
    if rec.q.shape[1] != robot.nq or len(rec.joint_units) != robot.nv:
        raise ViewerError(
            f"{source}: dataset 'q' has {rec.q.shape[1]} columns for {len(rec.joint_units)} "
            f"joints, but the robot it names ({robot.name}) has nq = {robot.nq}, nv = {robot.nv}"
        )
    return Scene(robot, curve, obstacles)


def _desired_trace(rec: Recording, robot: Robot, curve: Curve | None) -> np.ndarray:
    """3 x n points of what the tool should follow: the path over the arc length the run
    covered, or a joint trajectory's tool positions p(q_d(t)) at the recorded times."""
    if curve is None:
        trajectory = rec.joint_trajectory
        t = rec.t[:: max(1, -(-len(rec.t) // 2000))]
        q_d = np.zeros((0, robot.nq)) if trajectory is None else trajectory.sample(t)[0]
        return np.array([robot.tool_position(q) for q in q_d]).reshape(-1, 3).T
    s_lo = min(rec.s.min(), rec.s_d.min())
    s_hi = max(rec.s.max(), rec.s_d.max())
    pad = 0.05 * max(s_hi - s_lo, 1.0)
    s_grid = np.linspace(max(curve.s_min, s_lo - pad), min(curve.s_max, s_hi + pad), 2000)
    return np.array([curve.position(s) for s in s_grid]).T


MAX_FRAMES = 2500
"""The most animation frames a scene holds (the paper's 100-s run at 25 frames per second, a
page of about 3 MB); a longer playback is sped up to fit."""
MAX_TRACE_POINTS = 20_000
"""The most points of the tool's trace drawn (every n-th recorded sample beyond)."""


def build_scene(vis, rec: Recording, scene: Scene, fps: float = 30.0, speed: float = 1.0):
    """Draw the recording into the Meshcat visualizer ``vis`` and return its animation: the
    path (for a joint trajectory, the tool's desired trace p(q_d(t)) instead, and no foot
    point), the tool's trace, the obstacles, the arm."""
    from meshcat import geometry as g  # deferred, start-up: meshcat only when used
    from meshcat.animation import Animation  # deferred, start-up: meshcat.animation only when used

    # deferred, start-up: pinocchio.visualize only when used
    from pinocchio.visualize import MeshcatVisualizer

    # deferred, start-up: pinocchio.visualize.meshcat_visualizer only when used
    from pinocchio.visualize.meshcat_visualizer import applyScalingOnHomegeneousTransform

    if not (fps > 0 and speed > 0):
        raise ViewerError(f"--fps {fps} and --speed {speed} must be > 0")
    robot, curve = scene.robot, scene.curve
    visual = robot.visual_model()
    viz = MeshcatVisualizer(robot.model, pin.GeometryModel(), visual)  # no collision meshes
    viz.initViewer(viewer=vis)
    viz.loadViewerModel(rootNodeName="robot")
    viz.display(rec.q[0])

    path = _desired_trace(rec, robot, curve)
    vis["pfollow/path"].set_object(
        g.Line(g.PointsGeometry(path), g.LineBasicMaterial(color=PATH_COLOR, linewidth=3))
    )
    trace = rec.p[:: max(1, -(-len(rec.p) // MAX_TRACE_POINTS))]  # at most MAX_TRACE_POINTS
    vis["pfollow/tool_trace"].set_object(
        g.Line(
            g.PointsGeometry(trace.T.copy()), g.LineBasicMaterial(color=TRACE_COLOR, linewidth=2)
        )
    )
    scale = 0.08 * float(np.ptp(path, axis=1).max() + 0.5)
    if curve is not None:
        vis["pfollow/foot_point"].set_object(
            g.Sphere(0.15 * scale), g.MeshLambertMaterial(color=FOOT_COLOR)
        )
        vis["pfollow/frame"].set_object(g.triad(scale=2.0 * scale))
    for k, obstacle in enumerate(scene.obstacles):
        _draw_obstacle(vis[f"pfollow/obstacles/{k}"], obstacle, g)
    _camera(vis, path, rec.p)

    model, data = robot.model, robot.model.createData()
    gdata = visual.createData()
    moving = [
        (o, viz.getViewerNodeName(o, pin.GeometryType.VISUAL), i)
        for i, o in enumerate(visual.geometryObjects)
        if o.parentJoint > 0
    ]
    anim = Animation(default_framerate=fps)
    t0, t1 = float(rec.t[0]), float(rec.t[-1])
    n_frames = int(np.floor((t1 - t0) / speed * fps)) + 1
    if n_frames > MAX_FRAMES:  # a long run plays faster rather than make a page too large
        speed = (t1 - t0) * fps / (MAX_FRAMES - 1)
        n_frames = int(np.floor((t1 - t0) / speed * fps)) + 1
    for k in range(n_frames):
        i = min(int(np.searchsorted(rec.t, t0 + k * speed / fps)), len(rec.t) - 1)
        pin.forwardKinematics(model, data, rec.q[i])
        pin.updateGeometryPlacements(model, data, visual, gdata)
        foot = np.eye(4)
        foot[:3, 3] = rec.r[i]
        frame_T = foot.copy()
        frame_T[:3, :3] = rec.rotation[i]
        with anim.at_frame(vis, k) as frame:
            for obj, node, gid in moving:
                T = applyScalingOnHomegeneousTransform(gdata.oMg[gid].homogeneous, obj.meshScale)
                frame[node].set_transform(T)
            if curve is not None:
                frame["pfollow/foot_point"].set_transform(foot)
                frame["pfollow/frame"].set_transform(frame_T)
    vis.set_animation(anim, play=True, repetitions=1)
    return anim


Y_TO_Z = np.array([[1.0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 1]])
"""A rotation about x by +90 degrees: three.js's cylinders stand along their y axis, an
obstacle's along its z."""


def _draw_obstacle(node, obstacle: Obstacle, g) -> None:
    """One obstacle under ``node`` (a capsule as a cylinder and two spheres), placed."""
    material = g.MeshLambertMaterial(color=OBSTACLE_COLOR, opacity=0.8, transparent=True)
    pose = obstacle.placement.homogeneous
    if obstacle.kind == "sphere":
        node.set_object(g.Sphere(obstacle.radius), material)
    elif obstacle.kind == "box":
        node.set_object(g.Box(list(obstacle.size or ())), material)
    else:
        radius, length = float(obstacle.radius or 0), float(obstacle.length or 0)
        node["body"].set_object(g.Cylinder(length, radius), material)
        node["body"].set_transform(Y_TO_Z)
        if obstacle.kind == "capsule":
            for end, sign in (("top", 1.0), ("bottom", -1.0)):
                node[end].set_object(g.Sphere(radius), material)
                T = np.eye(4)
                T[2, 3] = sign * length / 2
                node[end].set_transform(T)
    node.set_transform(pose)


def _camera(vis, path: np.ndarray, trace: np.ndarray) -> None:
    """Place Meshcat's orbit camera to see the robot's base and the start of the path.

    In meshcat 0.3 the orbit target is the world origin (where a fixed-base arm stands); the
    camera sits at ``/Cameras/default/rotated/<object>``, in three.js's frame (y up), where
    world (x, y, z) is (x, z, -y).
    """
    points = np.hstack((path, trace.T))
    reach = float(np.max(np.hypot(points[0], points[1])))
    height = float(np.ptp(points[2]))
    d = 1.5 * reach + 0.8 + 0.3 * height
    dx, dy, dz = d * np.array([0.8, 0.9, 0.55])
    vis["/Cameras/default/rotated/<object>"].set_property("position", [dx, dz, -dy])


def static_page(rec: Recording, fps: float = 25.0, speed: float = 1.0) -> str:
    """The scene and animation of ``rec`` as one self-contained HTML page (a Meshcat server on
    127.0.0.1 builds it, then stops)."""
    scene = scene_inputs(rec)
    with MeshcatServer() as server:
        vis = server.visualizer()
        build_scene(vis, rec, scene, fps=fps, speed=speed)
        return vis.static_html()


def export_html(rec: Recording, out: str | Path, fps: float = 25.0, speed: float = 1.0) -> Path:
    """Write the scene and animation of ``rec`` as one self-contained HTML file."""
    html = static_page(rec, fps=fps, speed=speed)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(html)
    return out


def serve(
    rec: Recording,
    port: int | None = None,
    open_browser: bool = False,
    fps: float = 30.0,
    speed: float = 1.0,
    announce=print,
) -> None:
    """Show ``rec`` on a Meshcat server on 127.0.0.1 until Ctrl-C (then stop it cleanly)."""
    scene = scene_inputs(rec)
    server = MeshcatServer(port).start()
    try:
        vis = server.visualizer()
        build_scene(vis, rec, scene, fps=fps, speed=speed)
        announce(f"pfollow: viewer at {server.web_url} (Ctrl-C to stop)")
        if open_browser:
            import webbrowser  # deferred, start-up: webbrowser only when used

            webbrowser.open(server.web_url, new=2)
        while server.process is not None and server.process.poll() is None:
            time.sleep(0.2)
        raise ViewerError("the Meshcat server stopped unexpectedly")
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
