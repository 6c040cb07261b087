"""The files a recording carries: the text of each URDF its configuration names by file
(``robot.urdf``, ``plant.robot.urdf``), so that a reader rebuilds the run's robots from the
recording alone after a URDF moved or changed (:func:`recorded_config`). Robots named by
``example`` come from example-robot-data, which every install of pfollow has."""

from __future__ import annotations

import atexit
import hashlib
import shutil
import tempfile
import warnings
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from ..exceptions import PfollowWarning
from .config import ExperimentConfig, parse_config

__all__ = ["RecordedFileUsed", "recorded_config", "urdf_files"]

URDF_KEYS = (("robot",), ("plant", "robot"))
"""Where a configuration names a URDF file: the sections with an ``urdf`` key."""


class RecordedFileUsed(PfollowWarning):
    """A reader rebuilt a robot from the URDF text the recording carries: the file its
    configuration names is missing or has changed since the run."""


def _sections(config: dict) -> Iterator[tuple[str, dict]]:
    """(dotted key, section) of each section of ``config`` (a mapping) that names a URDF."""
    for keys in URDF_KEYS:
        node: Any = config
        for key in keys:
            node = node.get(key) if isinstance(node, dict) else None
        if isinstance(node, dict) and isinstance(node.get("urdf"), str):
            yield ".".join(keys), node


def urdf_files(config: dict) -> dict[str, str]:
    """{path: text} of every URDF file the resolved configuration ``config`` (a mapping, its
    paths absolute) names, as it is now: what a recording of the run carries."""
    out = {}
    for _, section in _sections(config):
        path = Path(section["urdf"])
        try:
            out[str(path)] = path.read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError):
            continue  # (the run could not have loaded it either)
    return out


def recorded_config(config: dict, files: dict[str, str], source: str) -> ExperimentConfig:
    """The configuration of a recording (``config``, a mapping) with each URDF it names that
    is missing or changed replaced by the text the recording carries (``files``), written
    once per content to a folder of this process's own, its relative mesh paths made
    absolute against the original's folder (meshes are looked up where they were; a missing
    one is drawn without, and said once by the robot's loader). Each replacement is said in
    one :class:`RecordedFileUsed` warning naming ``source``."""
    data = _copy(config)
    for key, section in _sections(data):
        name = section["urdf"]
        text = files.get(name)
        if text is None or _read(Path(name)) == text:
            continue
        section["urdf"] = str(_materialized(Path(name), text))
        state = "has changed" if Path(name).is_file() else "is missing"
        warnings.warn(
            f"{source}: {key}.urdf {name!r} {state} since the run; the robot is rebuilt from "
            "the URDF the recording carries",
            RecordedFileUsed,
            stacklevel=2,
        )
    return parse_config(data, source)


def _copy(node: Any) -> Any:
    if isinstance(node, dict):
        return {k: _copy(v) for k, v in node.items()}
    if isinstance(node, list):
        return [_copy(v) for v in node]
    return node


def _read(path: Path) -> str | None:
    try:
        return path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None


_FOLDER: list[Path] = []


def _folder() -> Path:
    """This process's folder of rebuilt URDFs, removed when it exits."""
    if not _FOLDER:
        _FOLDER.append(Path(tempfile.mkdtemp(prefix="pfollow-recorded-")))
        atexit.register(shutil.rmtree, _FOLDER[0], True)
    return _FOLDER[0]


def _materialized(original: Path, text: str) -> Path:
    """``text`` written as ``<folder>/<digest>/<original's name>``, its relative mesh file
    names made absolute against ``original``'s folder."""
    digest = hashlib.sha256(f"{original}\0{text}".encode()).hexdigest()[:16]
    path = _folder() / digest / original.name
    if not path.is_file():
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(_meshes_absolute(text, original.parent), encoding="utf-8")
    return path


def _meshes_absolute(text: str, folder: Path) -> str:
    """The URDF ``text`` with each relative ``<mesh filename>`` resolved against ``folder``
    (``package://`` and absolute names, and text that is not XML, unchanged)."""
    try:
        root = ET.fromstring(text)
    except ET.ParseError:
        return text  # (the loader says what is wrong with it)
    changed = False
    for mesh in root.iter("mesh"):
        name = mesh.get("filename")
        if name and "://" not in name and not Path(name).is_absolute():
            mesh.set("filename", str(folder / name))
            changed = True
    return ET.tostring(root, encoding="unicode") if changed else text
