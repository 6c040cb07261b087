"""A recording as MCAP with ROS 2 messages, for the tools robotics already uses: Foxglove
opens it as it is, ``ros2 bag`` reads it (``ros2 bag info run.mcap``) with the rosbag2 MCAP
storage plug-in.

Topics (every recorded sample, stamped with its time t from 0; frame ``world``, the arm's
base frame):

- ``/joint_states`` (``sensor_msgs/msg/JointState``): ``position`` q [rad, m],
  ``velocity`` v [rad/s, m/s], ``effort`` the commanded u [N m, N], by joint name.
- ``/tool/position`` (``geometry_msgs/msg/PointStamped``): the tool position p [m].
- ``/path/foot_point`` (``geometry_msgs/msg/PointStamped``): the foot point r(s) [m].
- ``/path`` (``nav_msgs/msg/Path``, once at the first sample): the path as the foot point
  traced it, each pose the path's frame [T, U1, U2] at r(s).
- ``/path/error`` (``std_msgs/msg/Float64MultiArray``): e_xi = (e_s, e_2, e_3) [m], then for
  a 6-D task the orientation error log3(R_d^T R) [rad]; ``layout.dim`` names them.
- ``/estimates`` and ``/estimates/error`` (``std_msgs/msg/Float64MultiArray``): a_hat and
  a_hat - a, labelled by parameter (adaptive runs only).

The file is written under a temporary name beside the target and renamed when complete
(:func:`~pfollow.io.recording.write_output`, as a recording is), so a failure leaves no
half-written file.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pinocchio as pin

from .recording import OutputError, Recording, check_output_path, write_output

__all__ = ["MESSAGE_DEFINITIONS", "TOPICS", "write_mcap"]

_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id"
_POINT = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z"
_SEP = "\n" + "=" * 80 + "\n"


def _definition(main: str, *dependencies: str) -> str:
    return _SEP.join((main, *dependencies))


MESSAGE_DEFINITIONS = {
    "sensor_msgs/msg/JointState": _definition(
        "std_msgs/Header header\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort",
        _HEADER, _TIME,
    ),
    "geometry_msgs/msg/PointStamped": _definition(
        "std_msgs/Header header\ngeometry_msgs/Point point", _HEADER, _TIME, _POINT
    ),
    "nav_msgs/msg/Path": _definition(
        "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses",
        _HEADER, _TIME,
        "MSG: geometry_msgs/PoseStamped\nstd_msgs/Header header\ngeometry_msgs/Pose pose",
        "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\n"
        "geometry_msgs/Quaternion orientation",
        _POINT,
        "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w",
    ),
    "std_msgs/msg/Float64MultiArray": _definition(
        "std_msgs/MultiArrayLayout layout\nfloat64[] data",
        "MSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\n"
        "uint32 data_offset",
        "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride",
    ),
}  # fmt: skip
"""The ROS 2 message definitions written as the schemas (``ros2msg`` encoding, the
dependencies concatenated as rosbag2 writes them)."""

TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tool/position": "geometry_msgs/msg/PointStamped",
    "/path/foot_point": "geometry_msgs/msg/PointStamped",
    "/path": "nav_msgs/msg/Path",
    "/path/error": "std_msgs/msg/Float64MultiArray",
    "/estimates": "std_msgs/msg/Float64MultiArray",
    "/estimates/error": "std_msgs/msg/Float64MultiArray",
}
"""Each topic and its message type."""

FRAME = "world"


def _stamp(t: float) -> dict:
    ns = round(t * 1e9)
    return {"stamp": {"sec": ns // 1_000_000_000, "nanosec": ns % 1_000_000_000},
            "frame_id": FRAME}  # fmt: skip


def _array(labels: list[str], values: np.ndarray) -> dict:
    dims = [{"label": ",".join(labels), "size": len(values), "stride": len(values)}]
    return {"layout": {"dim": dims, "data_offset": 0}, "data": [float(x) for x in values]}


def _quaternion(R: np.ndarray) -> dict:
    """(x, y, z, w) of a rotation matrix (Pinocchio's, unit and with w >= 0)."""
    x, y, z, w = pin.Quaternion(np.asarray(R, float)).normalized().coeffs()
    if w < 0:
        x, y, z, w = -x, -y, -z, -w
    return {"x": float(x), "y": float(y), "z": float(z), "w": float(w)}


def _joint_positions(rec: Recording) -> np.ndarray:
    """q per joint: as recorded when nq = nv; a continuous joint's (cos, sin) as its angle."""
    nv = len(rec.joint_names)
    if rec.q.shape[1] == nv:
        return rec.q
    raise OutputError(
        f"{rec.path or rec.name}: the recording has {rec.q.shape[1]} configuration values for "
        f"{nv} joints (continuous joints as cos, sin), and JointState takes one position per "
        "joint: such arms are not supported yet"
    )


def write_mcap(rec: Recording, target: str | Path) -> Path:
    """Write ``rec`` (a :class:`~pfollow.io.recording.Recording`) as MCAP with ROS 2 messages
    at ``target`` (the module's topics). Raises :class:`OutputError` when it cannot be
    written; nothing is left behind then."""
    from mcap_ros2.writer import Writer  # deferred, start-up: mcap_ros2.writer only when used

    target = check_output_path(target)  # a file name, in a folder that takes a write
    q = _joint_positions(rec)
    return write_output(target, lambda f: _write(rec, q, Writer(f)), "the MCAP file")


def _write(rec: Recording, q: np.ndarray, writer) -> None:
    schemas = {kind: writer.register_msgdef(kind, text)
               for kind, text in MESSAGE_DEFINITIONS.items()}  # fmt: skip

    def put(topic: str, message: dict, t: float) -> None:
        ns = round(t * 1e9)
        writer.write_message(topic, schemas[TOPICS[topic]], message, log_time=ns, publish_time=ns)

    names = list(rec.joint_names)
    error_labels = ["e_s", "e_2", "e_3"]
    six_d = rec.six_d
    if six_d:
        error_labels += ["e_R_x", "e_R_y", "e_R_z"]
    estimates = list(rec.estimate_names)
    if len(rec.t):
        put("/path", _path_message(rec), float(rec.t[0]))
    for i, t in enumerate(rec.t.tolist()):
        header = _stamp(t)
        state = {"header": header, "name": names, "position": q[i].tolist(),
                 "velocity": rec.v[i].tolist(), "effort": rec.u[i].tolist()}  # fmt: skip
        put("/joint_states", state, t)
        for topic, point in (("/tool/position", rec.p[i]), ("/path/foot_point", rec.r[i])):
            put(
                topic,
                {"header": header, "point": dict(zip("xyz", map(float, point), strict=True))},
                t,
            )
        error = rec.e_xi[i]
        if six_d:
            error = np.concatenate([error, rec.orientation_error[i]])
        put("/path/error", _array(error_labels, error), t)
        if estimates:
            put("/estimates", _array(estimates, rec.a_hat[i]), t)
            put("/estimates/error", _array(estimates, rec.a_tilde[i]), t)
    writer.finish()


def _path_message(rec: Recording) -> dict:
    """The foot points in the order of s (each s once), with the path's frame as pose."""
    s = rec.xi[:, 0]
    _, first = np.unique(np.round(s, 9), return_index=True)
    order = first[np.argsort(s[first])]
    poses = []
    for i in order:
        position = dict(zip("xyz", map(float, rec.r[i]), strict=True))
        pose = {"position": position, "orientation": _quaternion(rec.rotation[i])}
        poses.append({"header": _stamp(float(rec.t[0])), "pose": pose})
    return {"header": _stamp(float(rec.t[0])), "poses": poses}
