"""The packages of the ``study`` extra (``pip install "pfollow[study]"``), which sweeps and
tuning need and a plain run does not."""

from __future__ import annotations

from ..extras import EXTRAS, require_extra

__all__ = ["CONNECT_TIMEOUT", "STUDY_PACKAGES", "require_study"]

CONNECT_TIMEOUT = 10.0
"""How long [s] a study waits by default for a scheduler given by --scheduler to answer
(``--connect-timeout``); here, where the command line's start-up may import it."""

STUDY_PACKAGES = EXTRAS["study"]
"""The modules of the ``study`` extra (pyproject.toml's ``[project.optional-dependencies]``)."""


def require_study(feature: str, packages: tuple[str, ...] = STUDY_PACKAGES) -> None:
    """Raise :class:`~pfollow.exceptions.MissingExtra` naming ``feature`` (for example
    ``"a sweep"``) when one of ``packages`` is not installed (found without importing it)."""
    require_extra(feature, "study", packages)
