"""The ``pfollow`` command line's argument parser: every command, its options and the function
that runs it (:mod:`.commands`; the study, export and identification commands add their own).
Building it imports nothing heavy, so that ``pfollow --help`` starts at once."""

from __future__ import annotations

import argparse

from ..export.command import add_export_parser
from ..io.excite import add_excite_parser
from ..io.identify import add_identify_parser
from ..study.command import add_sweep_parser
from .commands import (
    cmd_check,
    cmd_excitation,
    cmd_export_html,
    cmd_export_mcap,
    cmd_inspect,
    cmd_plan,
    cmd_plot,
    cmd_run,
    cmd_view,
)

__all__ = ["build_parser"]


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="pfollow",
        description="Adaptive and robust 3-D path following for URDF manipulators.",
        epilog="example: pfollow run configs/paper/linear_one_param.yaml",
    )
    p.add_argument("--debug", action="store_true", help="show tracebacks instead of one line")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    run = sub.add_parser(
        "run",
        help="run one experiment and write its recording",
        description="Run the experiment CONFIG (YAML) and write an HDF5 recording.",
        epilog="example: pfollow run configs/paper/linear_one_param.yaml "
        "--set simulation.duration=20 -o runs/short.h5",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    _config_options(run)
    run.add_argument(
        "-o",
        "--output",
        help="recording to write (default: output.path, else runs/<config name>.h5)",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    run.add_argument(
        "--view",
        action="store_true",
        help="open the Meshcat viewer on the finished run (until Ctrl-C)",
    )
    run.set_defaults(func=cmd_run)

    view = sub.add_parser(
        "view",
        help="show a recording in the browser (Meshcat, localhost)",
        description="Start a Meshcat server on 127.0.0.1, print its URL and play the recording "
        "as an animation (pause and scrub with Meshcat's controls) until Ctrl-C.",
        epilog="example: pfollow view runs/linear_one_param.h5 --open --speed 5",
    )
    view.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    view.add_argument(
        "--port",
        type=int,
        default=None,
        help="web port on 127.0.0.1 (default: the first free from 7000)",
    )
    view.add_argument("--open", action="store_true", help="open the page in the default browser")
    _playback_options(view, fps=30.0)
    view.set_defaults(func=cmd_view)

    export = sub.add_parser(
        "export-html",
        help="write the Meshcat scene and animation as one HTML file",
        description="Write the viewer's scene and animation as one self-contained HTML file "
        "that plays offline, without a server.",
        epilog="example: pfollow export-html runs/linear_one_param.h5 -o linear_one_param.html",
    )
    export.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    export.add_argument("-o", "--output", required=True, help="HTML file to write")
    _playback_options(export, fps=25.0)
    export.set_defaults(func=cmd_export_html)

    mcap = sub.add_parser(
        "export-mcap",
        help="write a recording as MCAP with ROS 2 messages (Foxglove, ros2 bag)",
        description="Write a recording as MCAP: sensor_msgs/JointState (q, v, u), the tool and "
        "the foot point as geometry_msgs/PointStamped, the path as nav_msgs/Path, the path "
        "errors and the estimates as std_msgs/Float64MultiArray (docs/recording.md).",
        epilog="example: pfollow export-mcap runs/linear_one_param.h5 -o linear_one_param.mcap",
    )
    mcap.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    mcap.add_argument("-o", "--output", required=True, help="MCAP file to write")
    mcap.set_defaults(func=cmd_export_mcap)

    add_sweep_parser(sub)
    add_export_parser(sub, _config_options)
    add_identify_parser(sub)
    add_excite_parser(sub)

    plot = sub.add_parser(
        "plot",
        help="write PNG figures of recordings (overlaid), or of a sweep's results",
        description="Write path.png, errors.png, estimates.png, torques.png and summary.png of "
        "a recording; of several, the same figures with the runs overlaid and labelled by "
        "name (joint plots only for runs of one robot); of a sweep's folder, each metric "
        "against each varied key, histograms for random axes and worst.csv.",
        epilog="example: pfollow plot runs/linear_one_param.h5 runs/square_two_params.h5 "
        "-o figures/compare",
    )
    plot.add_argument(
        "recording",
        nargs="+",
        help="HDF5 recordings written by 'pfollow run', or one sweep's folder",
    )
    plot.add_argument(
        "-o",
        "--output",
        help="folder for the figures (default: next to the recording, <name>_figures; in a "
        "sweep's folder, figures/)",
    )
    plot.set_defaults(func=cmd_plot)

    inspect = sub.add_parser(
        "inspect",
        help="show a robot's joints, limits, frames and inertias, and check it",
        description="Show ROBOT's joints (kinds, limits), bodies (masses, inertias) and frames, "
        "and check that its meshes resolve, its inertias are physically valid and its joints "
        "have effort limits. Exit status 1 if a check fails.",
        epilog="example: pfollow inspect ur5   |   pfollow inspect urdf/rtr.urdf",
    )
    inspect.add_argument("robot", help="a URDF file or an example-robot-data name")
    inspect.add_argument(
        "--package-dir",
        action="append",
        default=[],
        help="where package:// mesh URIs resolve (repeatable)",
    )
    inspect.add_argument(
        "--identifiable",
        action="store_true",
        help="also print the base parameters: the combinations of the standard parameters "
        "that a motion can identify",
    )
    inspect.set_defaults(func=cmd_inspect)

    excite = sub.add_parser(
        "excitation",
        help="how well a run excites its unknown parameters (persistent excitation)",
        description="Along the recording REC, evaluate the adaptive law's regressor Y1 and the "
        "information matrix W = integral of Y1^T Y1 over a sliding window and over the run; "
        "print whether the run is persistently exciting and its least excited directions, and "
        "write excitation.png and direction.png.",
        epilog="example: pfollow excitation runs/linear_two_params.h5 --window 30",
    )
    excite.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    excite.add_argument("-o", "--output", help="folder for the figures (default: "
                        "next to the recording, <name>_excitation)")  # fmt: skip
    excite.add_argument("--window", type=float, help="the window T [s] (default: three "
                        "time constants 1/lambda_min(Kp) of the kinematic loop)")  # fmt: skip
    excite.set_defaults(func=cmd_excitation)

    check = sub.add_parser(
        "check",
        help="validate a configuration and print it resolved",
        description="Validate CONFIG, build everything 'run' builds (robot, path, timing, "
        "controller, plant, engine), size the recording, evaluate the controller at t = 0, and "
        "print the resolved configuration without running. What 'check' accepts, 'run' "
        "neither rejects nor stops on at its first step.",
        epilog="example: pfollow check configs/paper/linear_one_param.yaml",
    )
    _config_options(check)
    check.add_argument(
        "--strict",
        action="store_true",
        help="treat warnings (a damping gain beyond its stability bound) as errors",
    )
    check.set_defaults(func=cmd_check)

    plan = sub.add_parser(
        "plan",
        help="what the path asks of the arm: reach, singularities, joint, speed, torque limits",
        description="Walk the joint path of CONFIG's run by inverse kinematics from q0, without "
        "simulating the dynamics, and report where the path leaves the arm's reach, passes a "
        "singularity or crosses a joint's position, speed or torque limit (at the timing law's "
        "speed, the controller's model's torque). Writes plan.json, margins.png, positions.png "
        "and limits.png. Exit status 0 if the run is feasible, 1 if not, 2 if the path is out "
        "of reach from the start.",
        epilog="example: pfollow plan configs/examples/ur5_payload.yaml "
        "--set simulation.duration=300",
    )
    _config_options(plan)
    plan.add_argument(
        "-o", "--output", help="folder for plan.json and the figures (default: plans/<name>)"
    )
    plan.add_argument(
        "--json", action="store_true", help="print the plan as JSON instead of the summary"
    )
    plan.add_argument("--step", type=float, help="largest step of the walk in s [m]")
    plan.add_argument(
        "--threshold",
        type=float,
        help="smallest singularity margin accepted without an event (default 0.05)",
    )
    plan.add_argument(
        "--range", nargs=2, type=float, metavar=("S0", "S1"), help="walk this arc length [m]"
    )
    plan.set_defaults(func=cmd_plan)
    return p


def _config_options(parser) -> None:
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


def _playback_options(parser, fps: float) -> None:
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
