"""The optional extras of pyproject.toml (``pip install "pfollow[EXTRA]"``) and the check that a
feature's packages are installed, found without importing them (start-up stays light)."""

from __future__ import annotations

import importlib.util

from .exceptions import MissingExtra

__all__ = ["EXTRAS", "require_extra"]

EXTRAS = {
    "study": ("dask", "distributed", "optuna", "pandas", "pyarrow"),
    "identify": ("cvxpy", "clarabel"),
}
"""Each extra's modules (pyproject.toml's ``[project.optional-dependencies]``): ``study`` for
sweeps and tuning, ``identify`` for physically consistent identification."""


def require_extra(feature: str, extra: str, packages: tuple[str, ...] | None = None) -> None:
    """Raise :class:`~pfollow.exceptions.MissingExtra` naming ``feature`` (for example
    ``"a sweep"``) when one of ``packages`` (default: the ``extra``'s) is not installed."""
    missing = []
    for name in EXTRAS[extra] if packages is None else packages:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):
            found = False
        if not found:
            missing.append(name)
    if missing:
        raise MissingExtra(feature, extra, missing)
