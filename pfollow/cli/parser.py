"""The ``pfollow`` command line's argument parser: every command once, in the order ``--help``
lists them; each command's options and handler live together in its family's module
(:mod:`.run`, :mod:`.recordings`, :mod:`.study`, :mod:`.export`, :mod:`.identification`,
:mod:`.robot`). Building it imports nothing heavy, so that ``pfollow --help`` starts at once."""

from __future__ import annotations

import argparse

from .export import add_export_c
from .identification import add_excitation, add_excite, add_identify
from .recordings import add_export_html, add_export_mcap, add_plot, add_view
from .robot import add_inspect
from .run import add_check, add_plan, add_run
from .study import add_study

__all__ = ["COMMANDS", "build_parser"]

COMMANDS = (
    add_run, add_view, add_export_html, add_export_mcap, add_study, add_export_c, add_identify,
    add_excite, add_plot, add_inspect, add_excitation, add_check, add_plan,
)  # fmt: skip
"""Each command family's registration, in the order of ``pfollow --help``."""


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pfollow",
        description="Adaptive and robust 3-D path following for URDF manipulators.",
        epilog="example: pfollow run configs/paper/linear_one_param.yaml",
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks instead of one line")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for add in COMMANDS:
        add(sub)
    return p
