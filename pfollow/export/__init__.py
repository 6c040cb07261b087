"""The configured controller as portable C for a robot's control loop (``pfollow export-c``).

:func:`write_export` writes the library; :func:`replay` and :func:`closed_loop` build it with
the system compiler and check it against a recording and against the simulated arm.

The names load on first use (:func:`__getattr__`): the command line imports
:mod:`.command` for its parser, which must not pay for CasADi and scipy at start-up.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from .check import ReplayCheck, closed_loop, replay, run_replay
    from .function import STATUS_BITS, ControllerExport, controller_export
    from .writer import Export, write_export

_EXPORTS = {
    "ReplayCheck": ".check",
    "closed_loop": ".check",
    "replay": ".check",
    "run_replay": ".check",
    "STATUS_BITS": ".function",
    "ControllerExport": ".function",
    "controller_export": ".function",
    "Export": ".writer",
    "write_export": ".writer",
}

__all__ = [
    "STATUS_BITS",
    "ControllerExport",
    "Export",
    "ReplayCheck",
    "closed_loop",
    "controller_export",
    "replay",
    "run_replay",
    "write_export",
]


def __getattr__(name: str):
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'pfollow.export' has no attribute {name!r}")
    value = getattr(importlib.import_module(module, __name__), name)
    globals()[name] = value
    return value
