"""The configured controller as portable C for a robot's control loop (``pfollow export-c``).

:func:`write_export` writes the library; :func:`replay` and :func:`closed_loop` build it with
the system compiler and check it against a recording and against the simulated arm.
"""

from .check import ReplayCheck, closed_loop, replay, run_replay
from .function import STATUS_BITS, ControllerExport, controller_export
from .writer import Export, write_export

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
