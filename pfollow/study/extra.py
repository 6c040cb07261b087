"""The packages of the ``study`` extra (``pip install "pfollow[study]"``), which sweeps and
tuning need and a plain run does not."""

from __future__ import annotations

import importlib.util

from ..exceptions import MissingExtra

__all__ = ["STUDY_PACKAGES", "require_study"]

STUDY_PACKAGES = ("dask", "distributed", "optuna", "pandas", "pyarrow")
"""The modules of the ``study`` extra (pyproject.toml's ``[project.optional-dependencies]``)."""


def require_study(feature: str, packages: tuple[str, ...] = STUDY_PACKAGES) -> None:
    """Raise :class:`~pfollow.exceptions.MissingExtra` naming ``feature`` (for example
    ``"a sweep"``) when one of ``packages`` is not installed (found without importing it)."""
    missing = []
    for name in packages:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    if missing:
        raise MissingExtra(feature, "study", missing)
