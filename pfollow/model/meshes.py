"""A URDF's mesh files: where a mesh URI resolves (``package://``, ``file://`` or relative to
the file), which do not, and the warning a load gives for them (the simulation needs no mesh;
the viewer draws the links without them)."""

from __future__ import annotations

import warnings
import xml.etree.ElementTree as ET
from collections.abc import Sequence
from pathlib import Path

from ..exceptions import MeshNotFound

__all__ = ["missing_meshes", "resolve_mesh", "warn_missing_meshes"]


def resolve_mesh(uri: str, urdf: Path, package_dirs: list[str]) -> str | None:
    """The file a mesh URI names (``package://``, ``file://`` or relative), or None."""
    if uri.startswith("package://"):
        rest = uri[len("package://") :]
        candidates = [Path(d) / rest for d in package_dirs]
        candidates += [Path(d) / rest.split("/", 1)[-1] for d in package_dirs]
    elif uri.startswith("file://"):
        candidates = [Path(uri[len("file://") :])]
    else:
        candidates = [urdf.parent / uri]
    for c in candidates:
        if c.is_file():
            return str(c)
    return None


def missing_meshes(urdf: Path, package_dirs: Sequence[str]) -> list[str]:
    """The mesh URIs of ``urdf`` (visual and collision) that resolve to no file."""
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError:
        return []
    uris = {m.get("filename", "") for m in root.iter("mesh")}
    return sorted(u for u in uris if resolve_mesh(u, urdf, list(package_dirs)) is None)


def warn_missing_meshes(urdf: Path, package_dirs: list[str]) -> None:
    missing = missing_meshes(urdf, package_dirs)
    if missing:
        warnings.warn(
            f"{urdf}: {len(missing)} mesh file(s) not found, e.g. {missing[0]!r} (package "
            f"directories: {package_dirs or 'none'}); the simulation does not need them, the "
            "viewer draws those links without them (the robot's package_dirs)",
            MeshNotFound,
            stacklevel=3,
        )
