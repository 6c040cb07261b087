"""The names of pfollow.export, loaded on first use (``lazy_loader.attach_stub``)."""

from .check import ReplayCheck as ReplayCheck
from .check import closed_loop as closed_loop
from .check import replay as replay
from .check import run_replay as run_replay
from .function import STATUS_BITS as STATUS_BITS
from .function import ControllerExport as ControllerExport
from .function import controller_export as controller_export
from .writer import Export as Export
from .writer import write_export as write_export

__all__: list[str]
