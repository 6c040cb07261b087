"""Progress of long work: a bar from ``tqdm.auto`` (a widget in Jupyter, text in a terminal),
nothing when the output is not a terminal or a notebook, or when switched off
(:func:`set_progress`, ``pfollow run --quiet``, ``PFOLLOW_PROGRESS=0``).

The library's long phases take a bar from :func:`progress_bar`: a run on either engine
(:meth:`pfollow.Experiment.run`), the compilation of generated code, a sweep and a tuning
study. A bar is shown on stderr, so that a command's output stays clean."""

from __future__ import annotations

import os
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

__all__ = ["interactive", "progress_bar", "progress_setting", "set_progress"]

_SETTING: list[bool | None] = [None]


def set_progress(enabled: bool | None) -> None:
    """True: always show bars; False: never; None (default): where someone can see them (a
    terminal or a notebook)."""
    _SETTING[0] = enabled


@contextmanager
def progress_setting(enabled: bool | None) -> Iterator[None]:
    """:func:`set_progress` inside the block only (``pfollow run --quiet`` over the whole
    command, its build included); the previous setting comes back after."""
    previous = _SETTING[0]
    _SETTING[0] = enabled
    try:
        yield
    finally:
        _SETTING[0] = previous


def _in_notebook() -> bool:
    ipython = sys.modules.get("IPython")
    shell = ipython.get_ipython() if ipython is not None else None
    return shell is not None and type(shell).__name__ == "ZMQInteractiveShell"


def interactive() -> bool:
    """Whether bars are shown now (:func:`set_progress`, then ``PFOLLOW_PROGRESS``, then a
    notebook's kernel or stderr being a terminal)."""
    if _SETTING[0] is not None:
        return _SETTING[0]
    if os.environ.get("PFOLLOW_PROGRESS", "").lower() in ("0", "off", "no", "false"):
        return False
    try:
        terminal = sys.stderr.isatty()
    except (AttributeError, ValueError):  # a closed or replaced stream
        terminal = False
    return _in_notebook() or terminal


@contextmanager
def progress_bar(total: float | None, desc: str, unit: str, **options: Any) -> Iterator[Any]:
    """A ``tqdm.auto`` bar of ``total`` ``unit`` (None: a counter) while the block runs, or
    None where no one sees it (:func:`interactive`); closed at the end, Ctrl-C included."""
    if not interactive():
        yield None
        return
    from tqdm.auto import tqdm  # deferred, start-up: tqdm.auto only when used

    bar = tqdm(total=total, desc=desc, unit=unit, file=sys.stderr, **options)
    try:
        yield bar
    finally:
        bar.close()
