"""What the commands share: the options of the commands that read an experiment
configuration or play a recording, and stdout silenced after a closed pipe."""

from __future__ import annotations

import os
import sys

__all__ = ["config_options", "playback_options", "silence_stdout"]


def config_options(parser) -> None:
    """CONFIG and --set, for the commands that read an experiment configuration."""
    parser.add_argument("config", help="experiment configuration (YAML)")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a dotted key; VALUE is parsed as YAML "
        "(e.g. simulation.q0=[0,-0.9,1.45]); repeatable",
    )


def playback_options(parser, fps: float) -> None:
    parser.add_argument(
        "--speed",
        type=float,
        default=1.0,
        help="simulated seconds per second of playback (default 1: real time)",
    )
    parser.add_argument(
        "--fps",
        type=float,
        default=fps,
        help=f"animation frames per second of playback (default {fps:g})",
    )


def silence_stdout() -> None:
    """Point stdout at /dev/null, so that flushing it at exit does not raise again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
