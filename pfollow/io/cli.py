"""The ``pfollow`` command line: run, plot and check experiments."""

from __future__ import annotations

import argparse
import os
import signal
import sys
import warnings
from pathlib import Path

from ..exceptions import PfollowError
from ..interrupts import defer_interrupt, forget_deferred, interrupts_now, loop_ended, reset

EXIT_USAGE = 2
"""Exit status for bad input: a config, file or value that is invalid."""
EXIT_FAILED = 1
"""Exit status of a run whose simulation failed (its recording is still written)."""
EXIT_INTERRUPTED = 130


def _parser() -> argparse.ArgumentParser:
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

    from ..export.command import add_export_parser
    from ..study.command import add_sweep_parser
    from .identify import add_identify_parser

    add_sweep_parser(sub)
    add_export_parser(sub, _config_options)
    add_identify_parser(sub)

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


def main(argv: list[str] | None = None) -> int:
    """The command line. Heavy modules load inside, so Ctrl-C at any point, start-up
    included, ends with one line and exit status 130."""
    debug = "--debug" in (sys.argv[1:] if argv is None else argv)
    warnings.showwarning = _show_warning
    previous = signal.signal(signal.SIGINT, defer_interrupt)
    try:
        args = _parser().parse_args(argv)
        status = args.func(args)
        interrupts_now()  # a Ctrl-C during a short command ends it as one during a long one
        return status
    except PfollowError as exc:
        if debug:
            raise
        print(f"pfollow: error: {exc}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        if debug:
            raise
        print("pfollow: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except BrokenPipeError:  # e.g. piped into head: the reader left, end quietly
        _silence_stdout()
        return 0
    except OSError as exc:  # a file or folder that cannot be read or written where a command
        if debug:  # needs it (a folder in a file's place, no space, no permission)
            raise
        print(f"pfollow: error: {_os_error(exc)}", file=sys.stderr)
        return EXIT_USAGE
    finally:
        forget_deferred()
        signal.signal(signal.SIGINT, previous)


def _os_error(exc: OSError) -> str:
    """One line for an operating system's refusal: the file (or both of a rename) and why."""
    reason = exc.strerror or type(exc).__name__
    if exc.filename is None:
        return f"{reason} ({exc})"
    names = f"{exc.filename}" + (f" -> {exc.filename2}" if exc.filename2 is not None else "")
    return f"{names}: cannot be read or written ({reason})"


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    """pfollow's warnings as one line each (others as Python prints them)."""
    from ..exceptions import PfollowWarning

    if issubclass(category, PfollowWarning):
        print(f"pfollow: warning: {message}", file=sys.stderr)
    else:
        sys.stderr.write(warnings.formatwarning(message, category, filename, lineno, line))


def _silence_stdout() -> None:
    """Point stdout at /dev/null, so that flushing it at exit does not raise again."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())


def cmd_check(args) -> int:
    from .config import dump_config
    from .experiment import build_configured

    experiment = build_configured(args.config, args.set)
    experiment.preflight()
    bound = _stability_warning(experiment, strict=args.strict)
    plan = _plan_warnings(experiment, args.config, strict=args.strict)
    print(dump_config(experiment.config), end="")
    print(f"# stability of the e_dot loop: {bound.describe()}")
    events = len(plan.events)
    print(
        "# plan: "
        + ("within reach, margins and limits along the whole run" if not events
           else f"{events} warning{'s' if events > 1 else ''} (pfollow plan)")
    )  # fmt: skip
    m = experiment.model
    print(
        f"# robot {m.name!r}: {m.nv} joints, frame {m.frame!r}; "
        f"unknown parameters: {list(experiment.estimate_names) or 'none'}"
    )
    return 0


def _plan_warnings(experiment, config_path: str, strict: bool = False):
    """Warn on stderr (raise, if ``strict``) for each place where the run as configured leaves
    the reach, passes a singularity or asks for more than a limit; raise where the path is out
    of reach from the start. Returns the plan."""
    from .config import ConfigError

    plan = experiment.plan()
    for event in plan.events:
        message = f"{config_path}: path: {event.describe()}"
        if event.at_start:
            raise ConfigError(
                f"{message}; move the path (path.origin, its size) or start elsewhere "
                "(simulation.q0); 'pfollow plan' shows where"
            )
        if strict:
            raise ConfigError(f"{message} (pfollow plan shows the whole walk)")
        print(f"pfollow: warning: {message}", file=sys.stderr)
    return plan


def _stability_warning(experiment, strict: bool = False):
    """Warn on stderr (raise, if ``strict``) when Kd is beyond the e_dot loop's stability
    bound for this arm and step; return the bound."""
    from .config import ConfigError

    bound = experiment.simulator.damping_bound()
    if not bound.stable:
        message = f"controller.dynamic.Kd: {bound.describe()}"
        if strict:
            raise ConfigError(message)
        print(f"pfollow: warning: {message}", file=sys.stderr)
    return bound


def cmd_run(args) -> int:
    import contextlib

    from ..progress import progress_setting

    # --quiet: no bar from the build either, and none left switched off after the command
    with progress_setting(False) if args.quiet else contextlib.nullcontext():
        return _run_command(args)


def _run_command(args) -> int:
    from .experiment import build_configured
    from .recording import check_output_path, recording_from_result

    experiment = build_configured(args.config, args.set)
    config = experiment.config
    out = check_output_path(args.output or config.output.path or f"runs/{experiment.name}.h5")
    _stability_warning(experiment)
    if not args.quiet:
        print(
            f"pfollow: running {experiment.name} ({config.simulation.duration:g} s simulated, "
            f"dt = {config.simulation.dt:g} s) -> {out}",
            file=sys.stderr,
            flush=True,
        )
    deferred: list[int] = []
    reset()

    def on_signal(signum, frame):
        """Inside the loop, or before it: interrupt (the loop keeps what it simulated).
        Once the loop has ended: defer until the recording is saved."""
        if loop_ended():
            deferred.append(signum)
            return
        raise KeyboardInterrupt

    previous = {sig: signal.signal(sig, on_signal) for sig in (signal.SIGINT, signal.SIGTERM)}
    try:
        interrupts_now()
        signal.signal(signal.SIGINT, on_signal)
        result = experiment.run()  # a bar where stderr is a terminal (pfollow.progress)
        recording = recording_from_result(result, experiment)
        saved, write_error = _save(recording, out)
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    if not args.quiet:
        try:
            _summary(recording, saved)
            _timing_summary(experiment, recording)
            sys.stdout.flush()
        except BrokenPipeError:
            _silence_stdout()
    elif not result.ok:  # failures always reach stderr
        print(f"pfollow: {experiment.name}: {recording.message}", file=sys.stderr)
    if write_error is not None:
        print(f"pfollow: error: {write_error}", file=sys.stderr)
        return EXIT_USAGE
    if result.status == "interrupted" or deferred:
        if deferred:
            print("pfollow: interrupted after the run; its recording was saved", file=sys.stderr)
        return EXIT_INTERRUPTED
    if args.view:
        from .viewer import serve

        interrupts_now()
        serve(recording, announce=lambda msg: print(msg, flush=True))
    return 0 if result.ok else EXIT_FAILED


def _save(recording, out: Path):
    """Save to ``out``, else to the temp folder: (where it went or None, the error to report
    or None)."""
    from .recording import OutputError, fallback_path, save_recording

    try:
        return save_recording(recording, out), None
    except OutputError as exc:
        fallback = fallback_path(recording.name)
        try:
            save_recording(recording, fallback)
        except OutputError as again:
            return None, f"{exc}; nothing could be saved (the temp folder failed too: {again})"
        return fallback, f"{exc}; the recording was saved to {fallback} instead"


def _summary(rec, out: Path | None) -> None:
    from .display import summary_lines

    for line in summary_lines(rec):
        print(line)
    print(f"  recording: {out if out is not None else 'not saved'}")


def cmd_plan(args) -> int:
    import json
    import math

    from .config import ConfigError
    from .experiment import build_configured
    from .plan_figures import plot_plan
    from .recording import OutputError, check_output_folder

    for name, value, ok, allowed in (
        ("--step", args.step, lambda x: x > 0, "a number > 0 [m]"),
        ("--threshold", args.threshold, lambda x: 0 <= x < 1, "a number in [0, 1)"),
    ):
        if value is not None and not (math.isfinite(value) and ok(value)):
            raise ConfigError(f"{name}: {value!r} is not {allowed}")
    if args.range and not (all(map(math.isfinite, args.range)) and args.range[0] < args.range[1]):
        raise ConfigError(f"--range: {args.range} is not two finite numbers S0 < S1 [m]")
    experiment = build_configured(args.config, args.set)
    options = {"step": args.step, "s_range": tuple(args.range) if args.range else None}
    if args.threshold is not None:
        options["singularity_threshold"] = args.threshold
    try:
        plan = experiment.plan(**options)
    except PfollowError as exc:
        raise ConfigError(f"{args.config}: {exc}") from exc
    out = check_output_folder(Path(args.output) if args.output else Path("plans") / experiment.name)
    try:
        tmp = out / ".plan.json.part"
        tmp.write_text(json.dumps(plan.to_dict(), allow_nan=False))
        tmp.replace(out / "plan.json")
        figures = plot_plan(plan, out, experiment.name)
    except OSError as exc:
        raise OutputError(f"{out}: cannot write the plan ({exc.strerror or exc})") from exc
    if args.json:
        print(json.dumps(plan.to_dict(), allow_nan=False))
    else:
        print(f"{experiment.name}: {plan.summary()}".replace("\n", "\n  "))
        print(f"  written: {out / 'plan.json'}, " + ", ".join(p.name for p in figures))
    start = plan.first("reach")
    if start is not None and start.at_start:
        raise ConfigError(f"{args.config}: path: {start.describe()} (plan written to {out})")
    return 0 if plan.feasible else 1


def _timing_summary(experiment, rec) -> None:
    """For a time-optimal or governed run: its traversal time and the run's largest ratios to
    the limits the profile was solved for."""
    import numpy as np

    from ..planning.time_optimal import limit_ratios

    profile = getattr(experiment.timing, "profile", None)
    if profile is None:
        return
    how = "loaded from the cache" if profile.cached else f"solved in {profile.solve_time:.2g} s"
    scaled = "" if profile.limit_scale == 1 else f", limits scaled by {profile.limit_scale:.4g}"
    if experiment.timing.state_names:  # governed: the run's own traversal, then the ceiling's
        s_d = rec.xi_d[:, 0]
        reached = np.nonzero(s_d >= profile.timing.s[-1] - 1e-6)[0]
        when = f"{rec.t[reached[0]]:.6g} s" if len(reached) else "not within the run"
        print(
            f"  governed timing: s_d reached the end of the distance at {when} "
            f"(the offline ceiling: {profile.traversal_time:.6g} s, {how}{scaled})"
        )
    else:
        print(f"  time-optimal timing: traversal {profile.traversal_time:.6g} s ({how}{scaled})")
    names = experiment.model.velocity_names
    for key, ratio in limit_ratios(experiment.timing.limits, rec.v, rec.u).items():
        j = int(ratio.argmax())
        print(f"  largest {key} / limit in the run: {ratio[j]:.4g} ({names[j]}; recorded samples)")


def cmd_view(args) -> int:
    from .recording import load_recording
    from .viewer import serve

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


def cmd_export_html(args) -> int:
    from .recording import load_recording
    from .viewer import export_html

    out = export_html(load_recording(args.recording), args.output, fps=args.fps, speed=args.speed)
    print(f"{out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


def cmd_excitation(args) -> int:
    from .experiment import excitation
    from .plotting import plot_excitation
    from .recording import check_output_folder, load_recording

    rec = load_recording(args.recording)
    out = Path(args.output) if args.output else Path(args.recording).with_suffix("")
    out = check_output_folder(out if args.output else out.parent / f"{out.name}_excitation")
    ex = excitation(rec, args.window)
    print(ex.summary())
    for path in plot_excitation(ex, out, f"{rec.name}: excitation"):
        print(f"  figure: {path}")
    return 0


def cmd_inspect(args) -> int:
    from .inspection import inspect_robot

    report = inspect_robot(args.robot, args.package_dir)
    print(report.format())
    if args.identifiable:
        from .inspection import identifiability_report

        print(identifiability_report(args.robot, args.package_dir))
    return 1 if report.problems else 0


def cmd_plot(args) -> int:
    from .config import ConfigError
    from .plotting import plot_recordings
    from .recording import load_recording

    first = Path(args.recording[0])
    if len(args.recording) == 1 and first.is_dir():  # a sweep's folder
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


def cmd_export_mcap(args) -> int:
    from .mcap_export import write_mcap
    from .recording import load_recording

    out = write_mcap(load_recording(args.recording), args.output)
    print(f"{out} ({out.stat().st_size / 1e6:.1f} MB)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
