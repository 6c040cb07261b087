"""``pfollow plot``, ``view``, ``export-html`` and ``export-mcap``: what shows a recording.
Each command's parser beside its handler."""

from __future__ import annotations

from pathlib import Path

from ..interrupts import interrupts_now
from .common import playback_options

__all__ = ["add_export_html", "add_export_mcap", "add_plot", "add_view"]


def add_view(sub) -> None:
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
    playback_options(view, fps=30.0)
    view.set_defaults(func=cmd_view)


def cmd_view(args) -> int:
    from ..io.recording import load_recording  # deferred, start-up: a command loads its own modules
    from ..io.viewer import serve  # deferred, start-up: a command loads its own modules

    rec = load_recording(args.recording)
    interrupts_now()
    serve(
        rec,
        port=args.port,
        open_browser=args.open,
        fps=args.fps,
        speed=args.speed,
        announce=lambda msg: print(msg, flush=True),
    )
    return 0


def add_export_html(sub) -> None:
    export = sub.add_parser(
        "export-html",
        help="write the Meshcat scene and animation as one HTML file",
        description="Write the viewer's scene and animation as one self-contained HTML file "
        "that plays offline, without a server.",
        epilog="example: pfollow export-html runs/linear_one_param.h5 -o linear_one_param.html",
    )
    export.add_argument("recording", help="HDF5 recording written by 'pfollow run'")
    export.add_argument("-o", "--output", required=True, help="HTML file to write")
    playback_options(export, fps=25.0)
    export.set_defaults(func=cmd_export_html)


def cmd_export_html(args) -> int:
    from ..io.recording import load_recording  # deferred, start-up: a command loads its own modules
    from ..io.viewer import export_html  # deferred, start-up: a command loads its own modules

    out = export_html(load_recording(args.recording), args.output, fps=args.fps, speed=args.speed)
    print(f"{out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def add_export_mcap(sub) -> None:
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


def cmd_export_mcap(args) -> int:
    from ..io.mcap_export import write_mcap  # deferred, start-up: a command loads its own modules
    from ..io.recording import load_recording  # deferred, start-up: a command loads its own modules

    out = write_mcap(load_recording(args.recording), args.output)
    print(f"{out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def add_plot(sub) -> None:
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


def cmd_plot(args) -> int:
    from ..io.config import ConfigError  # deferred, start-up: a command loads its own modules
    from ..io.plotting import plot_recordings  # deferred, start-up: a command loads its own modules
    from ..io.recording import load_recording  # deferred, start-up: a command loads its own modules

    first = Path(args.recording[0])
    if len(args.recording) == 1 and first.is_dir():  # a sweep's folder
        # deferred, start-up: a command loads its own modules
        from ..study.plotting import plot_sweep

        out = Path(args.output) if args.output else first / "figures"
        for path in plot_sweep(first, out):
            print(path)
        return 0
    if len(args.recording) > 1 and not args.output:
        raise ConfigError("plot: -o/--output: give the folder for the figures of several runs")
    recs = [load_recording(path) for path in args.recording]
    out = Path(args.output) if args.output else first.with_name(first.stem + "_figures")
    for path in plot_recordings(recs, out):
        print(path)
    return 0
