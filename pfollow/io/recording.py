"""Recordings: a run's time series and metadata in one HDF5 file (format in docs/recording.md)."""

from __future__ import annotations

import datetime as _dt
import io
import math
import os
import tempfile
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import IO, Any

import h5py
import numpy as np
import pinocchio as pin
import yaml

from .. import __version__
from ..engines.events import JOINT_EVENTS
from ..engines.series import RECORDED, RECORDED_OUTPUTS
from ..exceptions import InvalidParameter, PfollowError
from ..files import write_atomically
from ..model.consistency import Consistency
from ..simulation.engine_report import EngineReport
from .config import ConfigError, safe_yaml
from .display import recording_html, show, summary_lines
from .record import RecordingData
from .recorded_files import urdf_files

FORMAT_VERSION = 2
"""2: the file is sealed (:data:`SEAL_SIZE`); 1: no seal (read without the check)."""

SEAL_SIZE = 512
"""The HDF5 user block that opens a sealed recording (format 2): ``pfollow-recording`` and the
CRC-32 of every byte after the block, in hex, on two lines, zeros to the end. HDF5 ignores a
user block; :func:`load_recording` recomputes the CRC over the whole file and refuses a file
whose bytes changed anywhere (its series, attributes, metadata or the seal itself)."""

SEAL_MAGIC = b"pfollow-recording\ncrc32 "
HDF5_SIGNATURE = b"\x89HDF\r\n\x1a\n"
_CHUNK = 1 << 24

SERIES = (*(sr.name for sr in RECORDED), "s", "s_d")
"""Datasets with one row per recorded sample: the simulation's (:data:`pfollow.engines.series.
RECORDED`) and the arc lengths s = xi_1, s_d = xi_d,1 written for convenience."""

MEASURED_SERIES = {"q_measured": ("N", "nq"), "v_measured": ("N", "nv")}
"""What the controller measured, written where the run had sensors (``plant.sensors``):
absent, the measured state is the true one."""

SCENE_SERIES = {"clearance": ("N",)}
"""Of the run's scene (``scene.obstacles``), written where it has obstacles: the smallest
distance of the arm to any obstacle at each recorded sample [m], from the recorded q."""

FIRST_SERIES = (
    "t", "q", "v", "u", "xi", "xi_d", "theta_dot_ref", "p", "r", "rotation", "a_hat", "s", "s_d",
)  # fmt: skip
"""The series every recording has held since format 1 (a file without one is truncated);
written once, never edited: a series recorded since (a new line of the tables) reads as NaN
from a file written before it."""

PATH_SERIES = ("s", "s_d", "xi", "xi_d", "r", "rotation")
"""The series of the path, NaN throughout for a joint-trajectory run (the config's
``trajectory``: :class:`~pfollow.control.trajectory.JointTrajectoryController`)."""

ENGINE_ATTRIBUTES = {
    "name": ("engine", str),
    "backend": ("engine_backend", str),
    "compiler": ("compiler", str),
    "flags": ("compiler_flags", str),
    "build_time": ("build_time", float),
    "cached": ("build_cached", bool),
    "symbolic_time": ("symbolic_time", float),
    "traced": ("engine_traced", bool),
    "model_mismatch": ("model_mismatch", float),
    "handovers": ("engine_handovers", int),
    "fallback": ("engine_fallback", str),
}
"""Each field of :class:`~pfollow.simulation.engine_report.EngineReport`: the HDF5 attribute
that stores it, and its type (a test checks that every field has one)."""


class RecordingError(PfollowError):
    """A recording file is missing, truncated or not a pfollow recording."""


class OutputError(RecordingError):
    """A recording cannot be written where asked: a directory, a read-only or full file
    system, a parent that is a file, or a name that cannot be a file name."""


def check_output_path(path: str | Path) -> Path:
    """Check, before simulating, that a recording can be written at ``path``: a file name
    (not a directory, no NUL byte), in a folder that exists or can be created (it is created)
    and that takes a small write. Raises :class:`OutputError` saying why not."""
    text = str(path)
    if "\0" in text:
        raise OutputError(f"{_cut(text)}: a file name cannot contain a NUL byte")
    path = Path(text)
    if path.name in ("", ".", "..") or text.endswith(os.sep):
        raise OutputError(f"{text}: expected a file name, e.g. {path / 'run.h5'}")
    if len(os.fsencode(path.name)) > 255:
        raise OutputError(f"{_cut(text)}: the file name is longer than 255 bytes")
    if path.is_dir():
        raise OutputError(f"{text}: is a directory; give a file name, e.g. {path / 'run.h5'}")
    parent = path.parent
    _writable_folder(parent, f"{text}: its folder {parent} is a file",
                     f"{text}: cannot create the folder {parent}",
                     f"{text}: cannot write in {parent}")  # fmt: skip
    return path


def check_output_folder(path: str | Path, option: str = "-o") -> Path:
    """Check, before any work, that the folder ``path`` can hold a command's output: not a
    file, not under a file, creatable (it is created) and taking a small write. Raises
    :class:`OutputError` naming ``option`` and saying why not."""
    text = str(path)
    if "\0" in text:
        raise OutputError(f"{option} {_cut(text)}: a folder name cannot contain a NUL byte")
    path = Path(text)
    if path.exists() and not path.is_dir():
        raise OutputError(f"{option} {text}: is a file, not a folder; give a folder")
    _writable_folder(path, f"{option} {text}: a part of the path is a file",
                     f"{option} {text}: cannot create the folder",
                     f"{option} {text}: cannot write in the folder")  # fmt: skip
    return path


def _writable_folder(folder: Path, under_a_file: str, cannot_create: str, cannot_write: str):
    """Create ``folder`` (with its parents) and write 4 KiB in it, raising
    :class:`OutputError` with the message for what failed (and the system's reason)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except FileExistsError:
        raise OutputError(under_a_file) from None
    except OSError as exc:
        raise OutputError(f"{cannot_create} ({_why(exc)})") from None
    try:  # root ignores file modes: only a real write tells
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".pfollow-probe-")
        try:
            os.write(fd, b"\0" * 4096)
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise OutputError(f"{cannot_write} ({_why(exc)})") from None


def fallback_path(name: str) -> Path:
    """Where a recording goes when its own path fails after simulating: the temp folder."""
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    safe = "".join(c if c.isalnum() or c in "-_." else "_" for c in name)[:100] or "run"
    return Path(tempfile.gettempdir()) / f"pfollow-{safe}-{stamp}-{os.getpid()}.h5"


def _why(exc: OSError) -> str:
    return exc.strerror or str(exc)


def _cut(text: str, limit: int = 200) -> str:
    """``text`` (repr'd) cut to about ``limit`` characters for a one-line message."""
    shown = repr(text)
    return shown if len(shown) <= limit else shown[:limit] + f"... ({len(shown)} characters)"


class Recording(RecordingData):
    """A run read back from (or about to be written to) an HDF5 file: its record
    (:class:`~pfollow.io.record.RecordingData`: the series, one row per sample, and what the
    run says of itself) with its presentation: figures, the viewer, the summary ``pfollow
    run`` prints and the HTML a notebook shows."""

    def plot(self, out_dir: str | Path) -> list[Path]:
        """Write the standard figures to ``out_dir`` (see :mod:`pfollow.io.plotting`)."""
        from .plotting import plot_recording  # deferred, start-up: matplotlib only when used

        return plot_recording(self, out_dir)

    def show(self, fps: float = 25.0, speed: float = 1.0):
        """The viewer page inline in a notebook (:func:`pfollow.io.display.show`)."""
        return show(self, fps=fps, speed=speed)

    def __repr__(self) -> str:
        return "\n".join(["<Recording>", *summary_lines(self)])

    def _repr_html_(self) -> str:
        return recording_html(self)


def recording_from_result(result, experiment) -> Recording:
    """Pack a :class:`SimulationResult` of an :class:`Experiment` as a :class:`Recording`."""
    model = experiment.model.model
    joints = [model.names[j] for j in range(1, model.njoints)]
    units = experiment.model.velocity_units
    curve = experiment.curve  # (none for a joint trajectory: the default, unbounded)
    path_range = (-np.inf, np.inf) if curve is None else (float(curve.s_min), float(curve.s_max))
    config = experiment.config.model_dump(mode="json")  # (what dump_config writes)
    return Recording(
        **{key: getattr(result, key) for key in (*SERIES, *MEASURED_SERIES)},
        clearance=_clearance(experiment, result.q),
        a_true=experiment.a_true,
        estimate_names=list(experiment.estimate_names),
        joint_names=joints,
        joint_units=units,
        config=config,
        files=urdf_files(config),
        path_range=path_range,
        **{
            key: getattr(result, key)
            for event in JOINT_EVENTS
            for key in (event.flags, event.time, event.start)
        },
        consistency=(
            experiment.parametrization.consistency(result.t, result.a_hat)
            if experiment.parametrization is not None
            else {}
        ),
        status=result.status,
        message=result.message,
        wall_time=result.wall_time,
        engine=result.engine,
        pfollow_version=__version__,
        pinocchio_version=pin.__version__,
        created=_dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds"),
    )


def _clearance(experiment, q: np.ndarray) -> np.ndarray | None:
    """The smallest distance to an obstacle at each sample (None without obstacles)."""
    collisions = experiment.collisions
    if collisions is None or not collisions.obstacles:
        return None
    return collisions.obstacle_clearance(q)


SAFE_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
"""libyaml's safe dumper where PyYAML has it (ten times faster than the pure-Python one: the
configuration attribute was half the fixed cost of a save)."""

COMPRESSIONS = ("none", "gzip")
"""How the series are stored: ``none`` (the default: writing costs a fraction of simulating,
files about 3 times larger) or ``gzip`` (level 4 with shuffle: about a third of the size,
writing costs a third of the compiled simulation; every HDF5 reader has the filter)."""


def save_recording(recording: Recording, path: str | Path, compression: str | None = None) -> Path:
    """Write ``recording`` to ``path`` (HDF5), atomically: the file is built in memory,
    written to a temporary file of this writer's own beside it (``.<name>.<random>.part``)
    and renamed, so a file that exists is never half-written and two writers of one path
    never share a temporary file (the last to finish wins). A failed write (read-only or full
    file system, ...) removes the ``.part`` and raises :class:`OutputError`.
    ``compression``: one of :data:`COMPRESSIONS`; by default the recording's configuration's
    ``output.compression``, else ``none``."""
    if compression is None:
        compression = (recording.config.get("output") or {}).get("compression") or "none"
    if compression not in COMPRESSIONS:
        raise InvalidParameter(f"{compression!r} is not one of {COMPRESSIONS}", name="compression")
    path = check_output_path(path)
    data = _hdf5_bytes(recording, compression)
    write_output(path, lambda f: f.write(data), "the recording")
    recording.path = path
    return path


def write_output(path: Path, write: Callable[[IO[bytes]], object], what: str) -> Path:
    """A command's output file, written whole or not at all
    (:func:`pfollow.files.write_atomically`); an OSError (a read-only or full file system)
    becomes :class:`OutputError` naming ``path`` and ``what`` is written."""
    try:
        return write_atomically(path, write)
    except OSError as exc:
        raise OutputError(f"{path}: cannot write {what} ({_why(exc)})") from None


def _hdf5_bytes(recording: Recording, compression: str = "none") -> memoryview:
    """The recording as the bytes of an HDF5 file (written in memory, so that a disk fault
    reaches Python as an OSError and never the HDF5 library mid-write), its series stored as
    ``compression`` says (:data:`COMPRESSIONS`); a view of the memory file's own buffer (no
    copy of a file that may be hundreds of MB)."""
    packed = {"compression": "gzip", "compression_opts": 4, "shuffle": True}
    filters = packed if compression == "gzip" else {}
    buffer = io.BytesIO()
    with h5py.File(buffer, "w", userblock_size=SEAL_SIZE) as f:
        for key in (*SERIES, *MEASURED_SERIES, *SCENE_SERIES):
            data = getattr(recording, key)
            if data is None:
                continue
            data = np.asarray(data, dtype=float)
            f.create_dataset(key, data=data, **filters)
        f.create_dataset("a_true", data=np.asarray(recording.a_true, dtype=float))
        strings = h5py.string_dtype()
        for key, dataset in NAMES.items():
            f.create_dataset(
                dataset, data=np.array(getattr(recording, key), dtype=object), dtype=strings
            )
        files = f.create_group("files")
        for i, (name, text) in enumerate(sorted(recording.files.items())):
            files.create_dataset(str(i), data=text, dtype=strings)
            files[str(i)].attrs["path"] = name
        attrs = f.attrs
        attrs["format"] = "pfollow-recording"
        attrs["format_version"] = FORMAT_VERSION
        attrs["config"] = yaml.dump(recording.config, Dumper=SAFE_DUMPER, sort_keys=False)
        attrs["path_range"] = np.asarray(recording.path_range, dtype=float)
        for event in JOINT_EVENTS:
            flags = getattr(recording, event.flags)
            if flags is not None:
                f.create_dataset(event.flags, data=flags.astype(np.uint8), **filters)
                f.create_dataset(event.time, data=getattr(recording, event.time))
                f.create_dataset(event.start, data=getattr(recording, event.start))
        if recording.consistency:
            attrs["estimate_consistency"] = yaml.safe_dump(
                {b: [float(x) for x in v] for b, v in recording.consistency.items()}
            )
        attrs["status"] = recording.status
        attrs["message"] = recording.message
        attrs["wall_time"] = float(recording.wall_time)
        for key, (attr, kind) in ENGINE_ATTRIBUTES.items():
            attrs[attr] = kind(getattr(recording.engine, key))
        attrs["pfollow_version"] = recording.pfollow_version
        attrs["pinocchio_version"] = recording.pinocchio_version
        attrs["created"] = recording.created
    with buffer.getbuffer() as view:
        seal = _seal(zlib.crc32(view[SEAL_SIZE:]))
    buffer.seek(0)
    buffer.write(seal)
    return buffer.getbuffer()


def _seal(crc: int) -> bytes:
    """The user block of a recording whose bytes after it have the CRC-32 ``crc``."""
    return (SEAL_MAGIC + b"%08x\n" % crc).ljust(SEAL_SIZE, b"\0")


def _file_crc(f: IO[bytes]) -> int:
    """The CRC-32 of what is left of ``f``, read a chunk at a time."""
    crc = 0
    while chunk := f.read(_CHUNK):
        crc = zlib.crc32(chunk, crc)
    return crc


def check_seal(path: Path) -> bool:
    """Check the seal of the recording at ``path``: True for a sealed file whose bytes are
    those it was written with, False for an unsealed one (format 1, or not a recording: the
    reader's own checks decide); raises :class:`RecordingError` if bytes changed anywhere
    (the series, the attributes, the file's metadata, the seal) or the file was cut short."""
    try:
        with open(path, "rb") as f:
            head = f.read(SEAL_SIZE + len(HDF5_SIGNATURE))
            behind = head[SEAL_SIZE:] == HDF5_SIGNATURE  # HDF5 after a user block
            if head.startswith(HDF5_SIGNATURE) or not (behind or head.startswith(SEAL_MAGIC)):
                return False  # no user block (format 1), or a foreign file
            f.seek(SEAL_SIZE)
            sealed = head[:SEAL_SIZE] == _seal(_file_crc(f))
    except OSError as exc:
        raise RecordingError(f"{path}: cannot read the recording ({_why(exc)})") from None
    if not sealed:
        raise RecordingError(
            f"{path}: damaged recording: its bytes do not match the checksum written with it "
            "(changed or cut short since it was written); it is not read"
        )
    return True


def seal_recording(path: str | Path) -> Path:
    """Seal again a recording edited on purpose in place (with h5py): its checksum is
    recomputed over the file as it is now, so that readers take it. A file without a seal
    (format 1) gains none: its layout has no room for one."""
    path = Path(path)
    with open(path, "r+b") as f:
        if not f.read(SEAL_SIZE).startswith(SEAL_MAGIC):
            raise RecordingError(f"{path}: not a sealed recording (format {FORMAT_VERSION})")
        seal = _seal(_file_crc(f))
        f.seek(0)
        f.write(seal)
    return path


SHAPES = {
    **{sr.name: ("N", *sr.shape) for sr in RECORDED},
    "s": ("N",),
    "s_d": ("N",),
    **MEASURED_SERIES,
    **SCENE_SERIES,
    "a_true": ("k",),
    **{event.flags: ("N", "nv") for event in JOINT_EVENTS},
    **{event.time: ("nv",) for event in JOINT_EVENTS},
    **{event.start: ("nv",) for event in JOINT_EVENTS},
}
"""The shape of every numeric dataset: N samples, nq configuration values, nv joints (the
length of ``joint_units``), k unknown parameters (the length of ``param_names``)."""

NAMES = {
    "estimate_names": "param_names",
    "joint_names": "joint_names",
    "joint_units": "joint_units",
}
"""The recording's name lists: field -> dataset (the dataset keeps the format's first name)."""
ATTRIBUTES = {"status": str, "message": str, "wall_time": float, "pfollow_version": str,
              "pinocchio_version": str, "created": str}  # fmt: skip
"""Scalar attributes and their types (besides ``config``, ``path_range`` and the engine's)."""


def load_recording(path: str | Path) -> Recording:
    """Read a recording written by :func:`save_recording` (or ``pfollow run``). Everything
    read is validated: first the seal (:func:`check_seal`: a file whose bytes changed anywhere
    since it was written is refused), then :data:`SHAPES`, attribute types, the config a YAML
    mapping; a damaged file raises :class:`RecordingError` naming the file and, where the
    seal holds (an edit made on purpose and sealed again, :func:`seal_recording`, or a
    format-1 file), the dataset or attribute that is wrong."""
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: recording not found")
    sealed = check_seal(path)
    try:
        with h5py.File(path, "r") as f:
            if f.attrs.get("format") != "pfollow-recording":
                raise RecordingError(f"{path}: not a pfollow recording (no 'format' attribute)")
            version = f.attrs.get("format_version")
            if not sealed and not (isinstance(version, int | np.integer) and version < 2):
                raise RecordingError(
                    f"{path}: damaged recording: format {version} without its seal"
                )
            needed = (*FIRST_SERIES, "a_true", NAMES["estimate_names"])
            missing = [k for k in needed if k not in f]
            if missing:
                raise RecordingError(f"{path}: truncated recording, missing datasets {missing}")
            names: dict[str, Any] = {k: _names(f, dataset, path) for k, dataset in NAMES.items()}
            files = _files(f, path)
            arrays: dict[str, Any] = {k: _numbers(f, k, path) for k in SHAPES if k in f}
            attrs = {k: f.attrs[k] for k in f.attrs}
    except RecordingError:
        raise
    except (OSError, KeyError, ValueError, TypeError) as exc:
        raise RecordingError(f"{path}: cannot read the recording ({exc})") from exc
    sizes = {
        "N": len(arrays["t"]) if arrays["t"].ndim == 1 else -1,
        "nv": len(names["joint_units"]),
        "k": len(names["estimate_names"]),
        "nq": arrays["q"].shape[1] if arrays["q"].ndim == 2 else -1,
    }
    if sizes["nq"] < sizes["nv"]:
        sizes["nq"] = -1  # q has at least one value per joint
    for key, array in arrays.items():
        expected = tuple(sizes[d] if isinstance(d, str) else d for d in SHAPES[key])
        if array.shape != expected:
            if array.ndim >= 1 and SHAPES[key][0] == "N" and len(array) != sizes["N"]:
                detail = "truncated recording, datasets have different lengths"
            else:
                detail = "wrong shape"
            raise RecordingError(
                f"{path}: {detail}: dataset {key!r} holds {_held(array.shape)}; expected "
                f"{_expected(SHAPES[key], sizes)}"
            )
    may_be_nan = {event.start for event in JOINT_EVENTS}  # NaN: never flagged
    # an output a stage may leave at its default, when that default is NaN
    may_be_nan.update(o.name for o in RECORDED_OUTPUTS if _not_finite(o.default))
    config = _config_attribute(attrs, path)
    if config.get("trajectory"):  # a joint trajectory has no path: its path series are NaN
        may_be_nan.update(PATH_SERIES)
    for key, array in arrays.items():
        if key not in may_be_nan and not np.all(np.isfinite(array)):
            raise RecordingError(f"{path}: dataset {key!r} holds NaN or infinite values")
    if np.any(np.diff(arrays["t"]) <= 0):
        raise RecordingError(f"{path}: dataset 't' is not increasing")
    if len(names["joint_names"]) != sizes["nv"]:
        raise RecordingError(
            f"{path}: dataset 'joint_names' holds {len(names['joint_names'])} names for "
            f"{sizes['nv']} joints (the length of 'joint_units')"
        )
    bad_units = sorted(set(names["joint_units"]) - {"rad", "m"})
    if bad_units:
        raise RecordingError(f"{path}: dataset 'joint_units' holds {bad_units}; expected rad or m")
    for event in JOINT_EVENTS:
        if event.flags in arrays:
            arrays[event.flags] = arrays[event.flags] > 0.5
            if event.time not in arrays or event.start not in arrays:
                raise RecordingError(
                    f"{path}: dataset {event.flags!r} without {event.time!r} and {event.start!r}"
                )
    scalars = {key: _attribute(attrs, key, kind, path) for key, kind in ATTRIBUTES.items()}
    engine = EngineReport(
        **{  # a file of an older version lacks some: their defaults
            key: _attribute(attrs, attr, kind, path)
            for key, (attr, kind) in ENGINE_ATTRIBUTES.items()
            if attr in attrs
        }
    )
    for series in RECORDED:  # a file written before a series existed: NaN, not recorded
        if series.name not in arrays:
            shape = tuple(sizes[d] if isinstance(d, str) else d for d in series.shape)
            arrays[series.name] = np.full((sizes["N"], *shape), np.nan)
    return Recording(
        **arrays,
        **names,
        config=config,
        files=files,
        path_range=_path_range(attrs, path),
        consistency=_consistency_attribute(attrs, path),
        engine=engine,
        **{key: value for key, value in scalars.items() if value is not None},
        path=path,
    )


_DIMENSIONS = {"N": "one per sample", "nv": "one per joint", "nq": "the configuration's values",
               "k": "one per unknown parameter"}  # fmt: skip


def _count_of_numbers(count: str) -> str:
    return f"{count} number" if count == "1" else f"{count} numbers"


def _held(shape: tuple[int, ...]) -> str:
    """A dataset's shape in words: 'one number', '6 numbers', '6 rows of 2 numbers', ..."""
    if not shape:
        return "one number"
    if len(shape) == 1:
        return _count_of_numbers(str(shape[0]))
    return f"{shape[0]} rows of {_count_of_numbers(' x '.join(str(d) for d in shape[1:]))}"


def _expected(spec: tuple, sizes: dict[str, int]) -> str:
    """What :data:`SHAPES` asks, in words with the recording's own sizes: '301 rows (one per
    sample) of 3 numbers (one per joint)'; nq, where q itself is malformed, as 'at least one
    per joint'."""
    counts, why = [], []
    for d in spec:
        if not isinstance(d, str):
            counts.append(str(d))
        elif d == "nq" and sizes["nq"] < 0:
            counts.append(f"at least {sizes['nv']}")
            why.append(_DIMENSIONS["nv"])
        else:
            counts.append(str(sizes[d]))
            why.append(_DIMENSIONS[d])
    if len(spec) == 1:
        return f"{_count_of_numbers(counts[0])}{f' ({why[0]})' if why else ''}"
    row = f" ({why[0]})" if spec[0] == "N" else ""
    inner = [w for d, w in zip([d for d in spec if isinstance(d, str)], why, strict=True)
             if d != "N"]  # fmt: skip
    return f"{counts[0]} rows{row} of {_count_of_numbers(' x '.join(counts[1:]))}" + (
        f" ({', '.join(inner)})" if inner else ""
    )


def _not_finite(value: float | None) -> bool:
    return value is not None and not math.isfinite(value)


def _files(f, path: Path) -> dict[str, str]:
    """The group ``files``: {its datasets' ``path`` attribute: their text}; empty in a file
    written before recordings carried them."""
    if "files" not in f:
        return {}
    group, out = f["files"], {}
    for key in group if isinstance(group, h5py.Group) else [None]:
        node = None if key is None else group[key]
        name = None if node is None else node.attrs.get("path")
        if not (isinstance(node, h5py.Dataset) and node.shape == () and node.dtype.kind == "O"
                and isinstance(name, str)):  # fmt: skip
            raise RecordingError(f"{path}: group 'files' is not a set of texts with their paths")
        text = node[()]
        out[name] = text.decode("utf-8", errors="replace") if isinstance(text, bytes) else text
    return out


def _consistency_attribute(attrs: dict, path: Path) -> dict:
    text = attrs.get("estimate_consistency")
    if text is None:
        return {}
    try:
        data = yaml.safe_load(str(text))
        out = {}
        for b, v in data.items():  # files before the lowest margin hold two numbers
            if len(v) not in (2, 4):
                raise ValueError(v)
            lowest = (float(v[2]), float(v[3])) if len(v) == 4 else (math.nan, math.nan)
            out[str(b)] = Consistency(float(v[0]), float(v[1]), *lowest)
    except (yaml.YAMLError, AttributeError, TypeError, ValueError, IndexError, KeyError):
        raise RecordingError(
            f"{path}: attribute 'estimate_consistency' is not a mapping of body to "
            "[first time, total time, lowest margin, its time]"
        ) from None
    return out


def _numbers(f, key: str, path: Path) -> np.ndarray:
    node = f[key]
    if not isinstance(node, h5py.Dataset) or node.dtype.kind not in "fiub":
        raise RecordingError(f"{path}: dataset {key!r} does not hold numbers")
    return np.asarray(node[()], dtype=float)


def _names(f, key: str, path: Path) -> list[str]:
    if key not in f:
        raise RecordingError(f"{path}: truncated recording, missing datasets [{key!r}]")
    node = f[key]
    if not isinstance(node, h5py.Dataset) or node.ndim != 1 or node.dtype.kind not in "OSU":
        raise RecordingError(f"{path}: dataset {key!r} is not a list of names")
    return [x.decode(errors="replace") if isinstance(x, bytes) else str(x) for x in node[()]]


def _attribute(attrs: dict, key: str, kind: type, path: Path):
    """Attribute ``key`` as ``kind``; None when absent."""
    if key not in attrs:
        return None
    value = attrs[key]
    if isinstance(value, bytes):
        value = value.decode(errors="replace")
    if isinstance(value, np.ndarray) and value.shape == ():
        value = value.item()
    ok = (
        isinstance(value, str)
        if kind is str
        else isinstance(value, int | float | np.number | np.bool_)
    )
    if not ok or isinstance(value, np.ndarray):
        raise RecordingError(
            f"{path}: attribute {key!r} is {_cut(str(value), 60)}; expected a {kind.__name__}"
        )
    return kind(value)


def _config_attribute(attrs: dict, path: Path) -> dict:
    text = _attribute(attrs, "config", str, path)
    if text is None:
        return {}
    try:
        config = safe_yaml(text, f"{path}: attribute 'config'")
    except ConfigError as exc:
        raise RecordingError(str(exc)) from None
    if config is None:
        return {}
    if not isinstance(config, dict):
        raise RecordingError(
            f"{path}: attribute 'config' is a YAML {type(config).__name__}, expected a mapping"
        )
    return config


def _path_range(attrs: dict, path: Path) -> tuple[float, float]:
    if "path_range" not in attrs:
        return (-np.inf, np.inf)
    try:
        lo, hi = (float(x) for x in np.asarray(attrs["path_range"], dtype=float).ravel())
    except (TypeError, ValueError):
        raise RecordingError(f"{path}: attribute 'path_range' is not two numbers") from None
    return (lo, hi)
