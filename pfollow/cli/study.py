"""``pfollow sweep`` and ``tune``: studies on a Dask cluster (:mod:`pfollow.study`, the
``study`` extra). Each command's parser beside its handler."""

from __future__ import annotations

import math
from pathlib import Path

from ..exceptions import InvalidParameter
from ..interrupts import interrupts_now
from ..io.exit_status import EXIT_INTERRUPTED
from ..study.extra import CONNECT_TIMEOUT, require_study


def add_study(sub) -> None:
    """``pfollow sweep`` and ``pfollow tune``."""
    sweep = sub.add_parser(
        "sweep",
        help="run every point of a sweep file, on a local or a remote Dask cluster",
        description="Run the points of SWEEP (YAML: a base config and axes over its keys) as "
        "ordinary runs on a Dask cluster, writing a row per finished run to DIR/results.jsonl "
        "(and results.csv, results.parquet). Ctrl-C keeps every finished row; --resume runs "
        "only the missing points.",
        epilog="example: pfollow sweep configs/sweeps/kp_grid.yaml -o sweeps/kp --workers 2",
    )
    sweep.add_argument("sweep", help="the sweep file (YAML)")
    _cluster_options(sweep, "the sweep's folder", "complete the sweep already in the folder")
    sweep.set_defaults(func=cmd_sweep)

    tune = sub.add_parser(
        "tune",
        help="tune gains with optuna, trials on a local or a remote Dask cluster",
        description="Search the keys of TUNE (YAML: a base config, ranges, an objective, "
        "constraints, trials) with optuna. The study is kept in DIR/study.journal (--resume "
        "continues it); DIR/best.yaml is the best feasible configuration, runnable by "
        "'pfollow run'; DIR/history.png and DIR/importances.png are optuna's figures.",
        epilog="example: pfollow tune configs/sweeps/ur5_tune.yaml -o sweeps/ur5_tune",
    )
    tune.add_argument("tune", help="the tuning file (YAML)")
    _cluster_options(tune, "the study's folder", "continue the study in the folder")
    tune.set_defaults(func=cmd_tune)


def _cluster_options(parser, folder: str, resume: str) -> None:
    """-o, --workers, --scheduler and --resume, shared by sweep and tune."""
    parser.add_argument("-o", "--output", help=f"{folder} (default: sweeps/<name>)")
    parser.add_argument(
        "--workers", type=int, help="local worker processes (default: one per core)"
    )
    parser.add_argument(
        "--scheduler", help="address of a running Dask scheduler (tcp://HOST:PORT) to submit to"
    )
    parser.add_argument(
        "--connect-timeout", type=float, default=CONNECT_TIMEOUT, metavar="SECONDS",
        help=f"how long --scheduler may take to answer, and a sweep waits with no worker "
        f"before it says so (default {CONNECT_TIMEOUT:g} s)",
    )  # fmt: skip
    parser.add_argument("--resume", action="store_true", help=resume)


def cmd_sweep(args) -> int:
    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..study.spec import load_sweep_file

    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..study.sweep import load_sweep, run_sweep

    require_study("pfollow sweep")
    if args.workers is not None and args.workers < 1:
        raise InvalidParameter(f"--workers: {args.workers} must be at least 1")
    sweep = load_sweep_file(args.sweep)
    folder = _study_options(args, Path(args.output or Path("sweeps") / Path(args.sweep).stem))

    def announce(info: str) -> None:
        print(f"pfollow: cluster {info}")

    interrupts_now()
    # a bar where stderr is a terminal (pfollow.progress)
    summary = run_sweep(
        sweep, folder, args.workers, args.scheduler, args.resume, None, announce,
        args.connect_timeout,
    )  # fmt: skip
    rate = summary.ran / summary.wall_time if summary.wall_time > 0 else math.nan
    print(
        f"{Path(args.sweep).stem}: {summary.status}; {summary.ran} runs in "
        f"{summary.wall_time:.3g} s ({rate:.3g} runs/s), {summary.points} points, "
        f"{summary.not_complete()}"
    )
    table = load_sweep(folder)
    first = sweep.spec.metrics[0]
    ranked = table.iloc[0:0]
    if first in table and len(table) and table[first].dtype.kind == "f":
        ranked = table[table[first].map(math.isfinite)].sort_values(first)  # failed rows: NaN
    if len(ranked):
        for label, row in (("best", ranked.iloc[0]), ("worst", ranked.iloc[-1])):
            varied = ", ".join(f"{k}={row[k]}" for k in sweep.spec.axes)
            print(f"  {label} by {first}: {row[first]:.4g} at point {row['point']} ({varied})")
    print(f"  results: {folder / 'results.csv'}")
    if len(table) and "status" in table and set(table["status"]) == {"invalid"}:
        raise InvalidParameter(
            f"{args.sweep}: every point was invalid (the configuration refused it); the first: "
            f"{table['message'].iloc[0]}"
        )
    return 0 if summary.status == "complete" else EXIT_INTERRUPTED


def cmd_tune(args) -> int:
    # deferred, start-up: casadi, numpy, pinocchio ... only when used
    from ..study.tune import load_tune_file, run_tuning

    require_study("pfollow tune")
    if args.workers is not None and args.workers < 1:
        raise InvalidParameter(f"--workers: {args.workers} must be at least 1")
    tuning = load_tune_file(args.tune)
    folder = _study_options(args, Path(args.output or Path("sweeps") / Path(args.tune).stem))
    interrupts_now()
    summary = run_tuning(
        tuning, folder, args.workers, args.scheduler, args.resume,
        lambda info: print(f"pfollow: cluster {info}"), args.connect_timeout,
    )  # fmt: skip
    print(
        f"{Path(args.tune).stem}: {summary.status}; {summary.ran} trials in "
        f"{summary.wall_time:.3g} s, {summary.trials} in the study"
    )
    if summary.statuses and set(summary.statuses) == {"invalid"}:
        raise InvalidParameter(
            f"{args.tune}: every trial was invalid (the configuration refused its values); "
            f"see {folder / 'trials.jsonl'} for the messages"
        )
    if summary.best_value is None:
        print("  no trial met every constraint")
    else:
        shown = ", ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                          for k, v in summary.best_params.items())  # fmt: skip
        print(f"  best {tuning.spec.objective.metric}: {summary.best_value:.4g} ({shown})")
        print(f"  best configuration: {folder / 'best.yaml'}")
    return 0 if summary.status == "complete" else EXIT_INTERRUPTED


def _study_options(args, folder: Path) -> Path:
    """The output folder (checked writable, created) after the scheduler's address is checked
    to be one (tcp://HOST:PORT), both before a cluster starts."""
    # deferred, start-up: casadi, h5py, numpy ... only when used
    from ..io.recording import check_output_folder

    timeout = args.connect_timeout
    if not (math.isfinite(timeout) and timeout > 0):
        raise InvalidParameter(f"--connect-timeout: {timeout!r} must be a number of seconds > 0")
    if args.scheduler is not None:
        # deferred, the study extra may be missing; start-up
        from distributed.comm import parse_address, parse_host_port

        try:
            _, where = parse_address(args.scheduler)
            parse_host_port(where)
        except (ValueError, TypeError) as exc:
            raise InvalidParameter(
                f"--scheduler: {args.scheduler!r} is not a scheduler address ({exc}); give "
                "tcp://HOST:PORT, e.g. tcp://127.0.0.1:8786"
            ) from None
    return check_output_folder(folder)
