"""``pfollow run``, ``check`` and ``plan``: a configuration run, checked, or its joint path
walked. Each command's parser beside its handler; the handler takes the parsed arguments and
returns the exit status, and loads the heavy modules inside."""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import signal
import sys
from pathlib import Path

from ..exceptions import PfollowError
from ..files import write_atomically
from ..interrupts import hold_until_loop, interrupts_now, loop_ended, reset, running
from ..io.exit_status import EXIT_FAILED, EXIT_INTERRUPTED, EXIT_USAGE
from ..io.keys import PARAMETER_KEYS
from ..progress import progress_setting
from .common import config_options, silence_stdout

__all__ = ["add_check", "add_plan", "add_run"]


def add_run(sub) -> None:
    run = sub.add_parser(
        "run",
        help="run one experiment and write its recording",
        description="Run the experiment CONFIG (YAML) and write an HDF5 recording.",
        epilog="example: pfollow run configs/paper/linear_one_param.yaml "
        "--set simulation.duration=20 -o runs/short.h5",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    config_options(run)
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


def cmd_run(args) -> int:
    # --quiet: no bar from the build either, and none left switched off after the command
    with progress_setting(False) if args.quiet else contextlib.nullcontext():
        return _run_command(args)


def _run_command(args) -> int:
    # deferred, start-up: a command loads its own modules
    from ..io.experiment import build_configured

    # deferred, start-up: a command loads its own modules
    from ..io.recording import check_output_path, recording_from_result

    experiment = build_configured(args.config, args.set)
    config = experiment.config
    out = check_output_path(args.output or config.output.path or f"runs/{experiment.name}.h5")
    _stability_warning(experiment)
    if not args.quiet:
        if experiment.found_q0:
            print(f"pfollow: {found_q0_line(experiment)}", file=sys.stderr)
        print(
            f"pfollow: running {experiment.name} ({config.simulation.duration:g} s simulated, "
            f"dt = {config.simulation.dt:g} s) -> {out}",
            file=sys.stderr,
            flush=True,
        )
    deferred: list[int] = []
    reset()

    def on_signal(signum, frame):
        """Inside the loop: interrupt (the loop keeps what it simulated). Before it, while
        the run traces and builds: hold until the loop is about to start, which ends the
        command then (nothing simulated). Once the loop has ended: defer until the recording
        is saved."""
        if loop_ended():
            deferred.append(signum)
            return
        if not running():
            hold_until_loop(signum)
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
            silence_stdout()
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
        from ..io.viewer import serve  # deferred, start-up: a command loads its own modules

        interrupts_now()
        serve(recording, announce=lambda msg: print(msg, flush=True))
    return 0 if result.ok else EXIT_FAILED


def found_q0_line(experiment) -> str:
    """What a command says of the q0 pfollow found (no ``simulation.q0`` given)."""
    values = ", ".join(f"{x:.6g}" for x in experiment.q0)
    return (
        f"simulation.q0 not given: found [{values}] (the tool on the path's start, within the "
        "joint limits; the recording's config names it)"
    )


def _save(recording, out: Path):
    """Save to ``out``, else to the temp folder: (where it went or None, the error to report
    or None)."""
    # deferred, start-up: a command loads its own modules
    from ..io.recording import OutputError, fallback_path, save_recording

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
    from ..io.display import summary_lines  # deferred, start-up: a command loads its own modules

    for line in summary_lines(rec):
        print(line)
    print(f"  recording: {out if out is not None else 'not saved'}")


def _timing_summary(experiment, rec) -> None:
    """For a time-optimal or governed run: its traversal time and the run's largest ratios to
    the limits the profile was solved for."""
    import numpy as np  # deferred, start-up: a command loads its own modules

    # deferred, start-up: a command loads its own modules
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


def add_check(sub) -> None:
    check = sub.add_parser(
        "check",
        help="validate a configuration and print it resolved",
        description="Validate CONFIG, build everything 'run' builds (robot, path, timing, "
        "controller, plant, engine), size the recording, evaluate the controller at t = 0, and "
        "print the resolved configuration without running. What 'check' accepts, 'run' "
        "neither rejects nor stops on at its first step.",
        epilog="example: pfollow check configs/paper/linear_one_param.yaml",
    )
    config_options(check)
    check.add_argument(
        "--strict",
        action="store_true",
        help="treat warnings (a damping gain beyond its stability bound) as errors",
    )
    check.set_defaults(func=cmd_check)


def cmd_check(args) -> int:
    from ..io.config import dump_config  # deferred, start-up: a command loads its own modules

    # deferred, start-up: a command loads its own modules
    from ..io.experiment import build_configured

    experiment = build_configured(args.config, args.set)
    experiment.preflight()
    bound = _stability_warning(experiment, strict=args.strict)
    plan = _plan_warnings(experiment, args.config, strict=args.strict)
    print(dump_config(experiment.config), end="")
    if experiment.found_q0:
        print(f"# {found_q0_line(experiment)}")
    print(f"# stability of the e_dot loop: {bound.describe()}")
    events = None if plan is None else len(plan.events)
    print(
        "# plan: "
        + ("no path (a joint trajectory)" if events is None
           else "within reach, margins and limits along the whole run" if not events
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
    from ..io.config import ConfigError  # deferred, start-up: a command loads its own modules

    if experiment.curve is None:  # a joint trajectory: no path to walk
        return None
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
    from ..io.config import ConfigError  # deferred, start-up: a command loads its own modules

    bound = experiment.simulator.damping_bound()
    if not bound.stable:
        message = f"controller.dynamic.Kd: {bound.describe()}"
        if strict:
            raise ConfigError(message)
        print(f"pfollow: warning: {message}", file=sys.stderr)
    return bound


def add_plan(sub) -> None:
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
    config_options(plan)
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


def cmd_plan(args) -> int:
    from ..io.config import ConfigError  # deferred, start-up: a command loads its own modules

    # deferred, start-up: a command loads its own modules
    from ..io.experiment import build_configured
    from ..io.plan_figures import plot_plan  # deferred, start-up: a command loads its own modules

    # deferred, start-up: a command loads its own modules
    from ..io.recording import OutputError, check_output_folder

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
        raise ConfigError(f"{args.config}: {exc.render(PARAMETER_KEYS)}") from exc
    out = check_output_folder(Path(args.output) if args.output else Path("plans") / experiment.name)
    try:
        text = json.dumps(plan.to_dict(), allow_nan=False).encode()
        write_atomically(out / "plan.json", lambda f: f.write(text))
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
