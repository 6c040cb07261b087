"""Running a sweep on a Dask cluster: local (processes on 127.0.0.1) or an existing one.

Each point is an ordinary pfollow run (same config machinery, engine and recording). Rows are
appended to ``results.jsonl`` in the sweep's folder as runs finish, so an interrupted sweep
keeps every finished run and ``resume`` runs only the missing points; the table is also
written as ``results.csv`` and ``results.parquet`` (:func:`load_sweep`). A run that fails
is a row with its status and message, never the end of the sweep; a worker that dies
mid-run has its point re-run elsewhere by Dask.
"""

from __future__ import annotations

import hashlib
import json
import logging
import math
import os
import signal
import sys
import time
from collections import Counter
from collections.abc import Callable
from contextlib import contextmanager
from pathlib import Path
from typing import Any, NamedTuple

import yaml

from .. import __version__
from ..exceptions import InvalidParameter, PfollowError
from ..files import write_atomically
from ..io.config import ConfigError, parse_config
from ..io.display import sweep_html
from ..io.experiment import build_experiment
from ..progress import progress_bar
from .extra import CONNECT_TIMEOUT, require_study
from .metrics import metric_values
from .points import sweep_points
from .spec import Sweep, with_values

LOG = "results.jsonl"
TABLE = ("results.csv", "results.parquet")
TABLE_INTERVAL = 2.0
"""The longest time [s] the results tables lag behind the log during a sweep."""


LOCAL_WORKER_CONFIG = {
    # the workers' statistical profiler samples every thread's stack every 10 ms, which cost
    # a run of the paper's 100 s 10 % here; a local study has no use for it
    "distributed.worker.profile.enabled": False,
    # Dask starts its workers with MALLOC_TRIM_THRESHOLD_=65536 (memory back to the system
    # early), which made the same run 12 % slower in a worker than in a plain process (the
    # tracing of the stages allocates and frees many small CasADi nodes); glibc's default
    # (a threshold that adapts) is what `pfollow run` has. The BLAS threads stay at one.
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": None,
}
"""Dask settings of the workers of a local cluster (docs/sweeps.md: for an external
cluster, start its workers with the same)."""


class SweepSummary(NamedTuple):
    """What :func:`run_sweep` did."""

    folder: Path
    points: int
    ran: int
    """Runs made by this call (not counting those a resumed sweep found done)."""
    failed: int
    """Rows whose status is not ``complete`` (over the whole sweep)."""
    status: str
    """``complete`` or ``interrupted``."""
    wall_time: float
    cluster: str
    """The scheduler's address and its workers."""
    statuses: dict[str, int]
    """How many rows have each status (over the whole sweep): ``complete``, the run's own
    failures (``failed``, ``interrupted``), points the configuration refused (``invalid``)
    and points the cluster lost (``error``, run again by a resume)."""

    def _repr_html_(self) -> str:
        return sweep_html(self)

    def not_complete(self) -> str:
        """'N not complete' with the count of each kind of failure, the cluster's apart."""
        kinds = {
            "invalid": "refused by the configuration",
            "error": "lost by the cluster (--resume runs them again)",
        }
        parts = [
            f"{n} {kinds.get(status, status)}"
            for status, n in sorted(self.statuses.items())
            if status != "complete" and n
        ]
        return f"{self.failed} not complete" + (f" ({', '.join(parts)})" if parts else "")


def run_point(index: int, values: dict, sweep: Sweep, folder: str) -> dict[str, Any]:
    """Run one point of ``sweep`` and return its row (the varied values, metrics, status,
    message)."""
    return run_values(
        index, values, sweep.base, sweep.base_dir, sweep.spec.metrics, sweep.spec.keep, folder
    )


def run_values(
    index: int, values: dict, base: dict, base_dir: Path, metrics: list[str], keep: str,
    folder: str,
) -> dict[str, Any]:  # fmt: skip
    """Run the configuration ``base`` with the dotted keys ``values`` set; its row."""
    # deferred, start-up: h5py only when used
    from ..io.recording import recording_from_result, save_recording

    row: dict[str, Any] = {"point": index, **{k: _cell(v) for k, v in values.items()}}
    started = time.perf_counter()
    try:
        config = parse_config(with_values(base, values), f"point {index}")
        config.name = f"point-{index:05d}"
        experiment = build_experiment(config, base_dir)
        result = experiment.run()
        row.update(metric_values(metrics, result, experiment))
        row.update(status=result.status, message=result.message, engine=result.engine.name)
        if keep == "recordings":
            path = Path(folder) / "runs" / f"point-{index:05d}.h5"
            path.parent.mkdir(parents=True, exist_ok=True)
            save_recording(recording_from_result(result, experiment), path)
            row["recording"] = str(path)
    except PfollowError as exc:
        row.update(status="invalid", message=f"{type(exc).__name__}: {exc}")
    row["seconds"] = time.perf_counter() - started
    return row


def _cell(value: Any) -> Any:
    """A table cell: numbers and text as they are, anything else as YAML flow text."""
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    return yaml.safe_dump(value, default_flow_style=True).strip()


def finished_points(
    folder: Path, points: list[dict] | None = None, rerun_errors: bool = False
) -> dict[int, dict]:
    """The rows already in ``folder``'s log, by point (the last row of a point wins). A line
    that is not a row (cut by a crash, damaged: not a JSON object with an integer ``point``
    and a text ``status``, not UTF-8) is passed over, so that point runs again; so is a row
    of another point's values than ``points`` gives its index, and (``rerun_errors``) a row
    the cluster failed (status ``error``: a lost worker), which a resumed sweep runs again."""
    log = folder / LOG
    rows: dict[int, dict] = {}
    if log.is_dir():
        raise ConfigError(f"{log}: is a folder, not a sweep's log")
    if not log.exists():
        return rows
    try:
        text = log.read_bytes().decode("utf-8", errors="replace")
    except OSError as exc:
        raise ConfigError(f"{log}: cannot be read ({exc.strerror or exc})") from None
    for line in text.splitlines():
        try:
            row = json.loads(line) if line.strip() else None
        except json.JSONDecodeError:
            continue  # a line cut by a crash: that point runs again
        if not isinstance(row, dict):
            continue
        index = row.get("point")
        if isinstance(index, bool) or not isinstance(index, int) or index < 0:
            continue
        if not isinstance(row.get("status"), str):  # every row says how its run ended
            continue
        if points is not None and (index >= len(points) or not _same_values(row, points[index])):
            continue
        if rerun_errors and row.get("status") == "error":
            rows.pop(index, None)
            continue
        rows[index] = row
    return rows


def _same_values(row: dict, values: dict) -> bool:
    return all(row.get(k) == _cell(v) for k, v in values.items())


def study_identity(sweep: Sweep) -> str:
    """A hash of the resolved study (its axes, metrics and base configuration): a folder's
    rows belong to the study whose identity its about.json records."""
    data = {"spec": sweep.spec.model_dump(mode="json"), "base": sweep.base}
    text = json.dumps(data, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _check_folder(sweep: Sweep, folder: Path, resume: bool) -> None:
    """Refuse a folder that holds another study, or other files than a sweep's."""
    about = folder / "about.json"
    if (
        folder.is_dir()
        and any(folder.iterdir())
        and not about.exists()
        and not (folder / LOG).exists()
    ):
        raise ConfigError(
            f"-o {folder}: holds files but no sweep (no about.json, no {LOG}); give an empty "
            "or a new folder"
        )
    if resume and about.exists():
        try:
            recorded = json.loads(about.read_text()).get("study")
        except (OSError, ValueError, AttributeError):
            recorded = None
        if recorded is not None and recorded != study_identity(sweep):
            raise ConfigError(
                f"-o {folder}: holds another study (its axes, metrics or base configuration "
                f"differ from {sweep.source}); resume it with its own sweep file, or run this "
                "one into another folder"
            )


def run_sweep(
    sweep: Sweep,
    folder: str | Path,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    progress: Callable[[int, int], None] | None = None,
    announce: Callable[[str], None] | None = None,
    connect_timeout: float = CONNECT_TIMEOUT,
) -> SweepSummary:
    """Run every point of ``sweep`` not yet in ``folder`` (``resume``; without it the folder
    must hold no results). ``workers``: local worker processes (default one per core);
    ``scheduler``: the address of a running Dask scheduler instead. ``progress(done, total)``
    is called as runs finish (None: a bar where someone sees it, :mod:`pfollow.progress`);
    ``announce`` receives the cluster's description; ``connect_timeout`` [s] is how long a
    ``scheduler`` may take to answer, and how long the sweep waits with no worker before it
    says so."""
    cluster = (workers, scheduler, connect_timeout)
    if progress is not None:
        return _run_sweep(sweep, folder, cluster, resume, progress, announce)

    with progress_bar(None, "sweep", "run") as bar:
        update = (lambda done, total: None) if bar is None else _updater(bar)
        return _run_sweep(sweep, folder, cluster, resume, update, announce)


def _run_sweep(sweep, folder, cluster, resume, progress, announce) -> SweepSummary:
    require_study("a sweep")
    folder = Path(folder)
    points = sweep_points(sweep.spec)
    _check_folder(sweep, folder, resume)
    done = finished_points(folder, points, rerun_errors=True)
    if (done or (folder / LOG).exists()) and not resume:
        raise ConfigError(
            f"-o {folder}: holds the results of a sweep already; pass --resume to complete "
            "it, or choose another folder"
        )
    folder.mkdir(parents=True, exist_ok=True)
    _describe_sweep(sweep, folder)
    todo = [i for i in range(len(points)) if i not in done]
    started = time.perf_counter()
    status, ran, info = "complete", 0, ""
    try:
        with session(*cluster) as (client, info):
            address = client.scheduler.address
            _write_json(folder / "cluster.json", {"scheduler": address, "info": info})
            if announce is not None:
                announce(info)
            token = f"{time.time_ns()}"
            futures = [
                client.submit(
                    run_point, i, points[i], sweep, str(folder), key=f"pfollow-{token}-{i}"
                )
                for i in todo
            ]
            _end_with_newline(folder / LOG)  # a line cut by a crash takes no row with it
            last_table = time.perf_counter()
            with (folder / LOG).open("a") as log:
                for future in _as_completed(client, futures, address, cluster[2]):
                    try:
                        row = future.result()
                    except Exception as exc:  # a bug or a lost worker: a row, not the end
                        index = int(future.key.rsplit("-", 1)[1])
                        row = {"point": index, **{k: _cell(v) for k, v in points[index].items()}}
                        row.update(status="error", message=f"{type(exc).__name__}: {exc}")
                    log.write(json.dumps(row, default=float) + "\n")
                    log.flush()
                    done[row["point"]] = row
                    ran += 1
                    if time.perf_counter() - last_table > TABLE_INTERVAL:  # never far behind
                        write_table(folder, done)
                        last_table = time.perf_counter()
                    if progress is not None:
                        progress(len(done), len(points))
    except KeyboardInterrupt:
        status = "interrupted"
    finally:
        write_table(folder, done)
    statuses = Counter(str(row.get("status")) for row in done.values())
    failed = sum(n for status, n in statuses.items() if status != "complete")
    return SweepSummary(
        folder, len(points), ran, failed, status, time.perf_counter() - started, info,
        dict(statuses),
    )  # fmt: skip


def _updater(bar) -> Callable[[int, int], None]:
    def update(done: int, total: int) -> None:
        bar.total = total
        bar.n = done
        bar.refresh()

    return update


def connect(workers: int | None, scheduler: str | None, timeout: float = CONNECT_TIMEOUT) -> tuple:
    """(client, local cluster or None, description): a client of the scheduler at
    ``scheduler`` (which must answer within ``timeout`` [s]), else of a new local cluster of
    ``workers`` processes (one per core by default) on 127.0.0.1."""
    require_study("a study on Dask")
    import dask  # deferred, the study extra may be missing; start-up

    # deferred, the study extra may be missing; start-up
    from distributed import Client, LocalCluster

    cluster = None
    if scheduler:
        print(f"pfollow: connecting to the scheduler at {scheduler} ...", file=sys.stderr)
        try:
            client = Client(scheduler, timeout=f"{timeout}s")
        except (OSError, TimeoutError) as exc:
            raise InvalidParameter(
                f"--scheduler: no scheduler answered at {scheduler} within {timeout:g} s "
                f"({type(exc).__name__}); start one (dask scheduler) or check the address"
            ) from None
    else:
        # the workers ignore SIGINT (inherited through their start): a terminal's Ctrl-C goes
        # to the whole process group, and the client alone acts on it; the workers end when
        # the cluster closes, without a KeyboardInterrupt traceback each. Their logs show only
        # CRITICAL: as the cluster closes, a worker whose heartbeat meets the closed
        # scheduler logs an ERROR with a traceback (a race of the shutdown, nothing lost); a
        # run's own failure is its row's error, and a lost worker the nanny's warning
        ignored = signal.signal(signal.SIGINT, signal.SIG_IGN)
        try:
            with dask.config.set(LOCAL_WORKER_CONFIG):
                cluster = LocalCluster(
                    n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                    processes=True, host="127.0.0.1", dashboard_address="127.0.0.1:0",
                    silence_logs=logging.CRITICAL,
                )  # fmt: skip
        finally:
            signal.signal(signal.SIGINT, ignored)
        client = Client(cluster)
    settings = client.run(_preload)
    scheduler_info = client.scheduler_info()
    address = (
        scheduler_info.get("address", "") if client.scheduler is None else client.scheduler.address
    )
    info = f"{address}, {len(scheduler_info['workers'])} workers"
    if "dashboard" in scheduler_info.get("services", {}) and client.dashboard_link:
        info += f", dashboard {client.dashboard_link}"  # only where the scheduler serves one
    slow = list(dict.fromkeys(name for worker in settings.values() for name in worker))
    if slow:
        info += (
            f" (their {' and '.join(slow)} slow a run by about 10 % each: docs/sweeps.md says "
            "how to start workers without)"
        )
    return client, cluster, info


def _preload() -> list[str]:
    """Import what a run needs on a worker (a second and more), as the cluster starts
    rather than inside the first run; the worker's settings that slow a run
    (:data:`LOCAL_WORKER_CONFIG`), by name."""
    import dask  # deferred, the study extra may be missing; start-up

    # deferred, start-up: h5py only when used
    from ..io import experiment, recording  # noqa: F401

    slow = []
    if dask.config.get("distributed.worker.profile.enabled", False):
        slow.append("profiler")
    if os.environ.get("MALLOC_TRIM_THRESHOLD_"):
        slow.append("MALLOC_TRIM_THRESHOLD_")
    return slow


@contextmanager
def session(workers: int | None, scheduler: str | None, timeout: float = CONNECT_TIMEOUT):
    """(client, description) for the time of a study (:func:`connect`): SIGTERM meanwhile
    raises KeyboardInterrupt as Ctrl-C does, and the client (and a local cluster) are closed
    at the end."""
    client, cluster, info = connect(workers, scheduler, timeout)
    previous = signal.signal(signal.SIGTERM, _interrupt)
    # kept for the rest of the process: the loop's thread logs the race after the
    # KeyboardInterrupt has left this block
    logging.getLogger("tornado.application").addFilter(_cancel_race)
    try:
        yield client, info
    finally:
        signal.signal(signal.SIGTERM, previous)
        client.close()
        if cluster is not None:
            cluster.close()


def _cancel_race(record: logging.LogRecord) -> bool:
    """False for the one error a Ctrl-C can make distributed log as it stops waiting: its
    ``sync`` (distributed/utils.py) schedules a ``cancel`` that reads the waited-on future
    before the coroutine has made it, a NameError that tornado logs with its traceback;
    nothing is lost (the wait ends with the KeyboardInterrupt either way)."""
    exc = record.exc_info[1] if record.exc_info else None
    return not (isinstance(exc, NameError) and "'future'" in str(exc))


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def _as_completed(client, futures: list, address: str, notice: float):
    """The futures as they finish; while none finishes for ``notice`` seconds
    and the scheduler has no worker, say so once on stderr (the sweep waits for a worker to
    join: Ctrl-C stops it, and --resume goes on later)."""
    from distributed import wait  # deferred, the study extra may be missing; start-up

    pending, told = set(futures), False
    while pending:
        try:
            finished, pending = wait(pending, timeout=notice,
                                     return_when="FIRST_COMPLETED")  # fmt: skip
        except TimeoutError:
            if not told and not client.scheduler_info().get("workers"):
                print(
                    f"pfollow: no worker is connected to the scheduler at {address}; waiting "
                    "for one to join (Ctrl-C stops the sweep; --resume goes on later)",
                    file=sys.stderr, flush=True,
                )  # fmt: skip
                told = True
            continue
        told = False
        yield from finished


def _end_with_newline(log: Path) -> None:
    if log.exists() and log.stat().st_size:
        with log.open("rb+") as f:
            f.seek(-1, 2)
            if f.read(1) != b"\n":
                f.write(b"\n")


def write_table(folder: Path, rows: dict[int, dict]) -> None:
    """The results table as CSV and Parquet, a row per finished point, in point order; each
    file written whole to a temporary name and renamed (a crash never leaves half a table).
    During a sweep it is rewritten every :data:`TABLE_INTERVAL` seconds, so that after a
    kill -9 it is at most that far behind the log."""
    import pandas as pd  # deferred, the study extra may be missing; start-up

    frame = pd.DataFrame([rows[i] for i in sorted(rows)])
    write_atomically(folder / TABLE[0], lambda f: frame.to_csv(f, index=False))
    for column in frame.columns:  # Parquet wants one type a column: mixed ones as JSON
        values = [v for v in frame[column] if v is not None and not _is_nan(v)]
        if len({type(v) for v in values}) > 1 or any(isinstance(v, list | dict) for v in values):
            frame[column] = [v if v is None or isinstance(v, str) else json.dumps(v)
                             for v in frame[column]]  # fmt: skip
    write_atomically(folder / TABLE[1], lambda f: frame.to_parquet(f, index=False))


def _is_nan(value) -> bool:
    return isinstance(value, float) and math.isnan(value)


def load_sweep(folder: str | Path):
    """The results of the sweep in ``folder`` as a pandas DataFrame, a row per finished run
    (from its log, so that a sweep still running or interrupted reads as far as it got)."""
    require_study("reading a sweep", ("pandas", "pyarrow"))
    import pandas as pd  # deferred, the study extra may be missing; start-up

    folder = Path(folder)
    rows = finished_points(folder)
    if not rows and not (folder / LOG).exists():
        raise ConfigError(f"{folder}: no sweep results here (no {LOG})")
    return pd.DataFrame([rows[i] for i in sorted(rows)])


def _describe_sweep(sweep: Sweep, folder: Path) -> None:
    (folder / "sweep.yaml").write_text(
        yaml.safe_dump(sweep.spec.model_dump(mode="json"), sort_keys=False)
    )
    (folder / "base.yaml").write_text(yaml.safe_dump(sweep.base, sort_keys=False))
    _write_json(folder / "about.json", {
        "source": sweep.source, "base_dir": str(sweep.base_dir), "pfollow_version": __version__,
        "study": study_identity(sweep),
    })  # fmt: skip


def _write_json(path: Path, data: dict) -> None:
    path.write_text(json.dumps(data, indent=2, default=str) + "\n")
