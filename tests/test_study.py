"""Sweeps: the sweep file, its points, the metrics, and runs on real local Dask clusters (and
one started separately with ``dask scheduler`` / ``dask worker`` on loopback)."""

import contextlib
import json
import math
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import ROOT, paper_config_dict, pfollow

from pfollow.io.config import ConfigError, parse_config
from pfollow.io.experiment import build_experiment
from pfollow.study.metrics import METRICS, metric_values
from pfollow.study.points import sweep_points
from pfollow.study.spec import load_sweep_file
from pfollow.study.sweep import SweepSummary, _preload, connect, load_sweep, run_sweep


def _sweep_file(tmp_path, axes, duration=0.5, **extra):
    base = paper_config_dict()
    base["simulation"]["duration"] = duration
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    spec = {"base": "base.yaml", "axes": axes, **extra}
    path = tmp_path / "sweep.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_axes_expand_by_product_and_zip(tmp_path):
    gamma = {"uniform": [100.0, 900.0], "samples": 3, "seed": 4}
    axes = {"controller.kinematic.Kp": {"grid": [0.1, 0.2, 0.3]}, "controller.dynamic.Gamma": gamma}
    product = load_sweep_file(_sweep_file(tmp_path, axes)).spec
    points = sweep_points(product)
    assert len(points) == 9 and points[0]["controller.kinematic.Kp"] == 0.1
    gammas = {p["controller.dynamic.Gamma"] for p in points}
    assert len(gammas) == 3 and all(100.0 <= g <= 900.0 for g in gammas)
    assert sweep_points(product) == points  # seeded: the same points every time
    zipped = load_sweep_file(_sweep_file(tmp_path, axes, combine="zip")).spec
    assert len(sweep_points(zipped)) == 3
    axes["controller.kinematic.Kp"]["grid"].append(0.4)
    with pytest.raises(ConfigError, match="zip needs axes of one length"):
        sweep_points(load_sweep_file(_sweep_file(tmp_path, axes, combine="zip")).spec)


@pytest.mark.parametrize(
    ("axes", "extra", "message"),
    [
        ({"controller.kinematic.Kq": {"grid": [1.0]}}, {}, r"controller\.kinematic\.Kq"),
        ({"simulation.dt": {"grid": ["fast"]}}, {}, r"simulation\.dt"),
        ({"controller.kinematic.Kp": {"grid": [1.0], "uniform": [0, 1]}}, {}, "exactly one"),
        ({"controller.kinematic.Kp": {"uniform": [0.1, 1.0]}}, {}, "samples: required"),
        ({"controller.kinematic.Kp": {"grid": [1.0]}}, {"metrics": ["speed"]}, "rms_path_error"),
        ({"controller.kinematic.Kp": {"grid": [0.5, "abc"]}}, {}, r"controller\.kinematic\.Kp"),
        ({"controller.kinematic.Kp": {"choice": [0.5, "abc"], "samples": 3}}, {}, "Kp"),
        ({"controller.kinematic.Kp": {"uniform": [1.0, math.nan], "samples": 2}}, {}, "finite"),
        ({"controller.kinematic.Kp": {"log_uniform": [1.0, math.inf], "samples": 2}}, {}, "finite"),
        ({"controller.kinematic.Kp": {"normal": [1.0, math.nan], "samples": 2}}, {}, "finite"),
        ({"controller.kinematic.Kp": {"uniform": [1.0, 0.5], "samples": 2}}, {}, "low < high"),
        (
            {
                "controller.kinematic.Kp": {"uniform": [0.1, 1.0], "samples": 1_000_000},
                "controller.dynamic.Gamma": {"uniform": [100.0, 900.0], "samples": 1_000_000},
            },
            {},
            "1e.12 points",
        ),
    ],
)
def test_a_bad_sweep_file_is_one_error_naming_the_key(tmp_path, axes, extra, message):
    with pytest.raises(ConfigError, match=message):
        load_sweep_file(_sweep_file(tmp_path, axes, **extra))


def test_metrics_are_computed_from_the_result():
    exp = build_experiment(parse_config({**paper_config_dict(), "simulation": {
        **paper_config_dict()["simulation"], "duration": 1.0}}))  # fmt: skip
    result = exp.run()
    row = metric_values(list(METRICS), result, exp)
    errors = np.linalg.norm(result.e_xi, axis=1)
    assert row["rms_path_error"] == pytest.approx(math.sqrt(np.mean(errors**2)), rel=1e-12)
    assert row["final_path_error"] == pytest.approx(errors[-1], rel=1e-12)
    assert row["max_torque_1"] == pytest.approx(np.abs(result.u[:, 1]).max())
    assert row["final_estimate_error_0"] == pytest.approx(result.a_hat[-1, 0] - exp.a_true[0])
    last = result.t >= result.t[-1] - 2.0
    assert row["torque_variation"] == pytest.approx(np.abs(np.diff(result.u[last], axis=0)).sum())
    assert row["final_speed_error"] == pytest.approx(np.abs(result.e_dot[last]).max())
    assert row["final_e2"] == result.e_xi[-1, 1] and row["final_e3"] == result.e_xi[-1, 2]
    assert row["status"] == "complete" and row["wall_time"] > 0


def test_a_sweep_on_a_local_cluster_keeps_every_run_and_resumes(tmp_path):
    """Three points, one of them invalid (a negative Kd): three rows, the invalid one with
    its status and message; a resumed sweep runs nothing again; a sweep into a folder that
    holds results refuses without --resume."""
    path = _sweep_file(
        tmp_path, {"controller.dynamic.Kd": {"grid": [50.0, -1.0, 100.0]}},
        metrics=["rms_path_error", "status"],
    )  # fmt: skip
    sweep = load_sweep_file(path)
    out = tmp_path / "out"
    summary = run_sweep(sweep, out, workers=2)
    assert (summary.points, summary.ran, summary.failed, summary.status) == (3, 3, 1, "complete")
    assert summary.statuses == {"complete": 2, "invalid": 1}
    assert summary.not_complete() == "1 not complete (1 refused by the configuration)"
    table = load_sweep(out)
    assert list(table["point"]) == [0, 1, 2]
    assert list(table["status"]) == ["complete", "invalid", "complete"]
    assert "Kd" in table["message"][1]
    assert table["rms_path_error"][0] > 0 and math.isnan(table["rms_path_error"][1])
    for name in ("results.csv", "results.parquet", "sweep.yaml", "base.yaml", "about.json"):
        assert (out / name).exists()
    figures = pfollow("plot", out, "-o", tmp_path / "figs")
    assert figures.returncode == 0, figures.stderr
    assert (tmp_path / "figs" / "rms_path_error_vs_controller.dynamic.Kd.png").exists()
    worst = (tmp_path / "figs" / "worst.csv").read_text().splitlines()
    assert len(worst) == 4 and worst[0].startswith("point")
    again = run_sweep(sweep, out, workers=1, resume=True)
    assert again.ran == 0 and len(load_sweep(out)) == 3
    with pytest.raises(ConfigError, match="--resume"):
        run_sweep(sweep, out, workers=1)


def _interrupted_sweep(tmp_path, interrupt):
    """A 12-point sweep started as a subprocess (its own process group) and, once two rows
    are in its log, ``interrupt(proc)``: (path, out, proc, stderr)."""
    path = _sweep_file(
        tmp_path, {"controller.kinematic.Kp": {"grid": [0.1 * (i + 1) for i in range(12)]}},
        duration=3.0, metrics=["final_path_error"],
    )  # fmt: skip
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "pfollow.cli", "sweep", str(path), "-o", str(out),
           "--workers", "2"]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)  # fmt: skip
    log = out / "results.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and not (log.exists() and log.read_text().count("\n") >= 2):
        time.sleep(0.2)
    interrupt(proc)
    _, err = proc.communicate(timeout=120)
    return path, out, proc, err


def test_ctrl_c_keeps_finished_rows_and_resume_completes(tmp_path):
    """The command line under SIGINT mid-sweep: exit status 130, the finished rows kept;
    --resume then runs only the missing points."""
    path, out, proc, err = _interrupted_sweep(tmp_path, lambda p: p.send_signal(signal.SIGINT))
    assert proc.returncode == 130, err
    kept = len(load_sweep(out))
    assert 2 <= kept < 12
    done = pfollow("sweep", path, "-o", out, "--workers", "2", "--resume", timeout=300)
    assert done.returncode == 0, done.stderr
    assert f"{12 - kept} runs" in done.stdout
    table = load_sweep(out)
    assert sorted(table["point"]) == list(range(12)) and set(table["status"]) == {"complete"}


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _start_scheduler(port: int) -> subprocess.Popen:
    """``dask scheduler`` on 127.0.0.1:``port``, started as a user would."""
    return subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", str(port), "--dashboard-address", "127.0.0.1:0"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip


def test_a_sweep_submitted_to_a_separately_started_cluster(tmp_path):
    """``dask scheduler`` and ``dask worker`` started on loopback as a user would; the sweep
    submits to the scheduler's address."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = _start_scheduler(port)
    worker = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nworkers", "1",
         "--nthreads", "1", "--host", "127.0.0.1"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
    )  # fmt: skip
    try:
        from distributed import Client

        with Client(address, timeout="60s") as client:  # the worker up, as a user's would be
            client.wait_for_workers(1, timeout=60)
        path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.2, 0.4]}},
                           metrics=["final_path_error", "status"])  # fmt: skip
        out = tmp_path / "out"
        result = pfollow("sweep", path, "-o", out, "--scheduler", address, timeout=180)
        assert result.returncode == 0, result.stderr
        assert address in result.stdout
        # Dask's own defaults on a worker started by hand, which the client names
        assert "profiler and MALLOC_TRIM_THRESHOLD_ slow a run" in result.stdout
        assert list(load_sweep(out)["status"]) == ["complete", "complete"]
        assert json.loads((out / "cluster.json").read_text())["scheduler"] == address
    finally:
        for proc in (worker, scheduler):
            proc.terminate()
            proc.wait(timeout=30)


def test_a_local_clusters_workers_run_without_the_settings_that_slow_a_run():
    """No statistical profiler and glibc's own trim threshold in the workers that a study
    starts (each cost a run about 10 %, docs/sweeps.md)."""
    client, cluster, info = connect(1, None)
    try:
        assert list(client.run(_preload).values()) == [[]]
        assert "slow a run" not in info
        environ = client.run(lambda: dict(os.environ))
        (worker,) = environ.values()
        assert "MALLOC_TRIM_THRESHOLD_" not in worker and worker["OPENBLAS_NUM_THREADS"] == "1"
    finally:
        client.close()
        cluster.close()


def test_a_worker_killed_mid_run_has_its_point_rerun(tmp_path):
    """Two workers; one is killed with SIGKILL once runs are under way: Dask re-runs its point
    on the other, and the sweep completes with every row."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = _start_scheduler(port)
    worker = [sys.executable, "-m", "distributed.cli.dask_worker", address, "--no-nanny",
              "--nthreads", "1", "--host", "127.0.0.1"]  # fmt: skip
    quiet = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL}
    workers = [subprocess.Popen(worker, **quiet) for _ in range(2)]
    try:
        path = _sweep_file(
            tmp_path, {"controller.kinematic.Kp": {"grid": [0.1 * (i + 1) for i in range(6)]}},
            duration=4.0, metrics=["final_path_error", "status"],
        )  # fmt: skip
        out = tmp_path / "out"
        cmd = [sys.executable, "-m", "pfollow.cli", "sweep", str(path), "-o", str(out),
               "--scheduler", address]  # fmt: skip
        sweep = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        log = out / "results.jsonl"
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not (log.exists() and log.read_text().strip()):
            time.sleep(0.1)
        workers[0].kill()  # SIGKILL, mid-run: its current point is lost with it
        _, err = sweep.communicate(timeout=300)
        assert sweep.returncode == 0, err
        table = load_sweep(out)
        assert sorted(table["point"]) == list(range(6)) and set(table["status"]) == {"complete"}
    finally:
        for proc in (*workers, scheduler):
            proc.kill()
            proc.wait(timeout=30)


def test_the_command_line_refuses_bad_input_in_one_line(tmp_path):
    path = _sweep_file(tmp_path, {"controller.kinematic.Kq": {"grid": [1.0]}})
    result = pfollow("sweep", path, "-o", tmp_path / "out")
    assert result.returncode == 2
    assert result.stderr.count("\n") == 1 and "controller.kinematic.Kq" in result.stderr


def test_the_shipped_sweeps_are_valid(tmp_path):

    from pfollow.study.tune import load_tune_file

    files = sorted((ROOT / "configs" / "sweeps").glob("*.yaml"))
    tunes = [p for p in files if "search" in yaml.safe_load(p.read_text())]
    assert len(files) - len(tunes) >= 4 and len(tunes) >= 1
    for path in files:
        if path in tunes:
            assert load_tune_file(path).spec.trials >= 10, path
        else:
            assert len(sweep_points(load_sweep_file(path).spec)) >= 2, path


def test_an_axis_may_set_one_entry_of_a_list(tmp_path):
    path = _sweep_file(tmp_path, {"controller.dynamic.initial_estimates[0]": {"grid": [7.0]}})
    from pfollow.study.spec import with_values

    sweep = load_sweep_file(path)
    data = with_values(sweep.base, sweep_points(sweep.spec)[0])
    assert data["controller"]["dynamic"]["initial_estimates"] == [7.0]
    bad = _sweep_file(tmp_path, {"controller.dynamic.initial_estimates[3]": {"grid": [7.0]}})
    with pytest.raises(ConfigError, match=r"initial_estimates\[3\]"):
        load_sweep_file(bad)


def _tune_file(tmp_path, trials=3, constraint=None):
    base = paper_config_dict()
    base["simulation"]["duration"] = 0.5
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    spec = {
        "base": "base.yaml",
        "search": {"controller.kinematic.Kp": {"log_uniform": [0.05, 5.0]}},
        "objective": {"metric": "rms_path_error"},
        "constraints": [{"metric": "status", "equals": "complete"}]
        + ([constraint] if constraint else []),
        "trials": trials,
        "seed": 3,
    }
    path = tmp_path / "tune.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


def test_tune_finds_a_runnable_best_configuration_and_resumes(tmp_path):
    """Three trials on a local cluster: the study in study.journal, best.yaml runnable as it is,
    the figures written; resuming a finished study runs nothing more."""
    path, out = _tune_file(tmp_path), tmp_path / "out"
    result = pfollow("tune", path, "-o", out, "--workers", "1", timeout=300)
    assert result.returncode == 0, result.stderr
    assert "3 trials" in result.stdout and "best rms_path_error" in result.stdout
    for name in ("study.journal", "best.yaml", "history.png", "trials.jsonl"):
        assert (out / name).exists(), name
    best = yaml.safe_load((out / "best.yaml").read_text())
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    assert min(r["rms_path_error"] for r in rows) == pytest.approx(
        min(r["rms_path_error"] for r in rows if r["controller.kinematic.Kp"]
            == best["controller"]["kinematic"]["Kp"])
    )  # fmt: skip
    run = pfollow("run", out / "best.yaml", "--set", "simulation.duration=0.2", "-o",
                  tmp_path / "best.h5")  # fmt: skip
    assert run.returncode == 0, run.stderr
    again = pfollow("tune", path, "-o", out, "--workers", "1", "--resume", timeout=300)
    assert again.returncode == 0 and "0 trials" in again.stdout and "3 in the study" in again.stdout
    refused = pfollow("tune", path, "-o", out)
    assert refused.returncode == 2 and "--resume" in refused.stderr


def test_tune_reports_when_no_trial_meets_the_constraints(tmp_path, scheduler):
    impossible = {"metric": "max_torque_0", "at_most": 0.0}
    path = _tune_file(tmp_path, trials=2, constraint=impossible)
    result = pfollow("tune", path, "-o", tmp_path / "out", "--scheduler", scheduler, timeout=300)
    assert result.returncode == 0, result.stderr
    assert "no trial met every constraint" in result.stdout
    assert not (tmp_path / "out" / "best.yaml").exists()
    bad = _tune_file(tmp_path, constraint={"metric": "speed", "at_most": 1.0})
    refused = pfollow("tune", bad, "-o", tmp_path / "out2")
    assert refused.returncode == 2 and "'speed'" in refused.stderr


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_bad_output_and_scheduler_are_one_line_before_any_cluster(tmp_path, command):
    """-o naming a file or a path under a file, and a malformed --scheduler: one line, exit
    status 2, before a cluster starts (no cluster.json, no study.journal written anywhere)."""
    study = (
        ROOT / "configs" / "sweeps" / ("kp_grid.yaml" if command == "sweep" else "ur5_tune.yaml")
    )
    a_file = tmp_path / "file"
    a_file.write_text("")
    for args, expected in (
        (["-o", a_file], "is a file, not a folder"),
        (["-o", a_file / "sub"], "cannot create the folder"),
        (["-o", tmp_path / "out", "--scheduler", "tcp://::::::"], "--scheduler"),
        (["-o", tmp_path / "out", "--scheduler", "garbage"], "--scheduler"),
    ):
        done = pfollow(command, study, *args)
        lines = done.stderr.strip().splitlines()
        assert done.returncode == 2 and len(lines) == 1 and expected in lines[0], done.stderr
    assert not (tmp_path / "out" / "cluster.json").exists()


def test_an_axis_of_mixed_kinds_keeps_its_table(tmp_path, scheduler):
    """Kp as a number and as a diagonal, both valid: every run completes and the Parquet
    table is written (the mixed column as JSON text), with the CSV and the log."""
    import pandas as pd

    path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.5, [0.5, 0.6, 0.7]]}},
                       duration=0.2)  # fmt: skip
    out = tmp_path / "out"
    summary = run_sweep(load_sweep_file(path), out, scheduler=scheduler)
    assert (summary.ran, summary.failed) == (2, 0)
    table = pd.read_parquet(out / "results.parquet")
    assert len(table) == 2 and list(table["status"]) == ["complete", "complete"]
    assert json.loads(table["controller.kinematic.Kp"][1]) == [0.5, 0.6, 0.7]


def test_the_summary_ranks_only_finished_runs(tmp_path, scheduler):
    """A failed point's metric is NaN: best and worst are of the runs that have one."""
    path = _sweep_file(tmp_path, {"controller.dynamic.Kd": {"grid": [50.0, -1.0, 100.0]}},
                       duration=0.3)  # fmt: skip
    done = pfollow("sweep", path, "-o", tmp_path / "out", "--scheduler", scheduler)
    assert done.returncode == 0, done.stderr
    worst = [line for line in done.stdout.splitlines() if "worst by" in line]
    assert len(worst) == 1 and "nan" not in worst[0] and "Kd=100.0" in worst[0]
    assert "dashboard" not in done.stdout or "127.0.0.1" in done.stdout


def test_resume_refuses_another_study_and_a_foreign_folder(tmp_path, scheduler):
    """The folder's rows belong to one study (a hash of its axes, metrics and base): resuming
    with an edited grid is refused and sweep.yaml is left as it was; a folder of other files
    is not adopted."""
    path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.3, 3.0]}}, duration=0.2)
    out = tmp_path / "out"
    assert run_sweep(load_sweep_file(path), out, scheduler=scheduler).ran == 2
    before = (out / "sweep.yaml").read_text()
    edited = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [1.0, 10.0]}},
                         duration=0.2)  # fmt: skip
    with pytest.raises(ConfigError, match="another study"):
        run_sweep(load_sweep_file(edited), out, scheduler=scheduler, resume=True)
    assert (out / "sweep.yaml").read_text() == before
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "notes.txt").write_text("my files")
    with pytest.raises(ConfigError, match="holds files but no sweep"):
        run_sweep(load_sweep_file(path), mine, scheduler=scheduler, resume=True)
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_the_summary_tells_the_clusters_failures_from_the_runs():
    """Rows the cluster lost (``error``, rerun by --resume) are counted apart from the runs
    that failed and the points the configuration refused."""
    summary = SweepSummary(Path("."), 9, 9, 6, "complete", 1.0, "",
                           {"complete": 3, "failed": 1, "invalid": 2, "error": 3})  # fmt: skip
    assert summary.not_complete() == (
        "6 not complete (3 lost by the cluster (--resume runs them again), 1 failed, "
        "2 refused by the configuration)"
    )
    clean = SweepSummary(Path("."), 1, 1, 0, "complete", 1.0, "", {"complete": 1})
    assert clean.not_complete() == "0 not complete"


def test_resume_over_a_damaged_log_and_a_lost_worker_row(tmp_path, scheduler):
    """Lines a crash or an editor damaged (a number, an object without point, a non-integer
    point, bytes that are not UTF-8, a status that is not text, a cut last line) and a row the
    cluster failed (status error): --resume runs exactly the points that lack a good row, every
    row lands on its own line, and the folder plots."""
    path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.3, 1.0, 3.0]}},
                       duration=0.2)  # fmt: skip
    out = tmp_path / "out"
    sweep = load_sweep_file(path)
    assert run_sweep(sweep, out, scheduler=scheduler).ran == 3
    log = out / "results.jsonl"
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    by_point = {r["point"]: r for r in rows}
    lost = dict(by_point[1], status="error", message="KilledWorker: ...")
    damaged = b"\n".join([
        json.dumps(by_point[0]).encode(), b"42", b'{"status": "complete"}', b'{"point": "x"}',
        b"\xff\xfe not utf-8", json.dumps(lost).encode(),
        json.dumps(dict(by_point[2], status={"not": "text"})).encode(),  # a status of no kind
        json.dumps(by_point[2]).encode()[:25],
    ])  # fmt: skip
    log.write_bytes(damaged)  # no newline at the end: the last row was cut mid-write
    again = run_sweep(sweep, out, scheduler=scheduler, resume=True)
    assert again.ran == 2  # point 1 (the lost worker's) and point 2 (cut)
    table = load_sweep(out)
    assert sorted(table["point"]) == [0, 1, 2] and set(table["status"]) == {"complete"}
    assert pfollow("plot", out, "-o", tmp_path / "figs").returncode == 0


def test_a_resumed_tuning_goes_on_and_best_yaml_runs_from_anywhere(tmp_path, scheduler):
    """Two trials, then resumed to four: four distinct points (the sampler does not start
    over); best.yaml names its URDF absolutely, so it checks from another folder; a damaged
    study journal is one line."""
    import shutil

    from conftest import RTR_URDF

    (tmp_path / "models").mkdir()
    shutil.copy(RTR_URDF, tmp_path / "models" / "rtr.urdf")
    path = _tune_file(tmp_path, trials=2)
    base = yaml.safe_load((tmp_path / "base.yaml").read_text())
    base["robot"]["urdf"] = "models/rtr.urdf"  # relative to base.yaml
    (tmp_path / "base.yaml").write_text(yaml.safe_dump(base))
    out = tmp_path / "out"
    assert pfollow("tune", path, "-o", out, "--scheduler", scheduler, timeout=300).returncode == 0
    spec = yaml.safe_load(path.read_text())
    spec["trials"] = 4
    path.write_text(yaml.safe_dump(spec))
    again = pfollow("tune", path, "-o", out, "--scheduler", scheduler, "--resume", timeout=300)
    assert again.returncode == 0 and "4 in the study" in again.stdout, again.stdout
    rows = [json.loads(line) for line in (out / "trials.jsonl").read_text().splitlines()]
    kps = [r["controller.kinematic.Kp"] for r in rows]
    assert len(kps) == 4 and len(set(kps)) == 4
    best = yaml.safe_load((out / "best.yaml").read_text())
    assert best["robot"]["urdf"] == str(tmp_path / "models" / "rtr.urdf")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(out / "best.yaml", elsewhere / "best.yaml")
    assert pfollow("check", elsewhere / "best.yaml").returncode == 0
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "study.journal").write_bytes(b"not a journal" * 100)
    done = pfollow("tune", path, "-o", broken, "--resume", "--scheduler", scheduler)
    assert done.returncode == 2 and "not a study" in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1
    assert (broken / "study.journal").read_bytes() == b"not a journal" * 100  # left as it was


def test_a_journal_cut_mid_write_resumes_and_a_damaged_one_is_one_line(tmp_path, scheduler):
    """A client killed while it appended to study.journal leaves a last line without its
    end: the resume drops that line (the entry never completed) instead of appending onto it
    (the fuzzer's cut journals became unreadable on the next entry); a line damaged in the
    middle is one line naming the file."""
    path = _tune_file(tmp_path, trials=1)
    out = tmp_path / "out"
    assert pfollow("tune", path, "-o", out, "--scheduler", scheduler, timeout=300).returncode == 0
    journal = out / "study.journal"
    whole = journal.read_bytes()
    lines = whole.splitlines(keepends=True)
    journal.write_bytes(b"".join(lines[:-1]) + lines[-1][: len(lines[-1]) // 2])
    spec = yaml.safe_load(path.read_text())
    spec["trials"] = 2
    path.write_text(yaml.safe_dump(spec))
    again = pfollow("tune", path, "-o", out, "--scheduler", scheduler, "--resume", timeout=300)
    assert again.returncode == 0 and "2 in the study" in again.stdout, again.stderr
    assert journal.read_bytes().endswith(b"\n")
    damaged = whole.splitlines(keepends=True)
    damaged[1] = damaged[1][:20] + b"\n"
    journal.write_bytes(b"".join(damaged))
    done = pfollow("tune", path, "-o", out, "--scheduler", scheduler, "--resume", timeout=300)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and "study.journal" in lines[0], done.stderr


def test_a_tuning_folder_of_an_earlier_version_resumes_from_its_sqlite_database(
    tmp_path, scheduler
):
    """Earlier versions kept the study in optuna's SQLite storage, study.db: a folder that
    holds only that resumes from it (its trials count) and goes on writing to it."""
    import optuna
    from optuna.storages import JournalStorage
    from optuna.storages.journal import JournalFileBackend

    path = _tune_file(tmp_path, trials=1)
    out = tmp_path / "out"
    assert pfollow("tune", path, "-o", out, "--scheduler", scheduler, timeout=300).returncode == 0
    journal = JournalStorage(JournalFileBackend(str(out / "study.journal")))
    optuna.copy_study(from_study_name="pfollow", from_storage=journal,
                      to_storage=f"sqlite:///{out / 'study.db'}")  # fmt: skip
    (out / "study.journal").unlink()
    spec = yaml.safe_load(path.read_text())
    spec["trials"] = 2
    path.write_text(yaml.safe_dump(spec))
    again = pfollow("tune", path, "-o", out, "--scheduler", scheduler, "--resume", timeout=300)
    assert again.returncode == 0 and "1 trials in" in again.stdout, again.stdout
    assert "2 in the study" in again.stdout and not (out / "study.journal").exists()
    assert len(optuna.load_study(study_name="pfollow", storage=f"sqlite:///{out / 'study.db'}")
               .trials) == 2  # fmt: skip


@pytest.mark.parametrize(
    ("search", "message"),
    [
        ({"uniform": [0.1, math.inf]}, "finite"),
        ({"uniform": [0.1, 0.9], "integer": True}, "whole-number"),
        ({"choice": [[0.5, 1.0, 2.0], 0.5]}, "choice"),
        ({"choice": [0.5, "abc"]}, "Kp"),
    ],
)
def test_a_bad_search_is_refused_before_any_cluster(tmp_path, search, message):
    path = _tune_file(tmp_path)
    spec = yaml.safe_load(path.read_text())
    spec["search"] = {"controller.kinematic.Kp": search}
    path.write_text(yaml.safe_dump(spec))
    done = pfollow("tune", path, "-o", tmp_path / "out")
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1 and message in lines[0], done.stderr
    assert not (tmp_path / "out" / "study.journal").exists()


def test_ctrl_c_to_the_process_group_is_quiet(tmp_path):
    """A terminal's Ctrl-C reaches the client and every worker: exit status 130, the rows
    kept, and no worker's KeyboardInterrupt traceback (about 50 lines before)."""
    import os

    _, out, proc, err = _interrupted_sweep(tmp_path, lambda p: os.killpg(p.pid, signal.SIGINT))
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-2000:]
    assert len(err.strip().splitlines()) <= 2
    assert len(load_sweep(out)) >= 2


@pytest.mark.parametrize("command", ["sweep", "tune"])
def test_a_scheduler_that_does_not_answer_is_one_line(tmp_path, command):
    """Nothing listens at the address: after a notice and the timeout (--connect-timeout 1,
    not the default 10 s), one error line naming --scheduler and the timeout, exit status 2,
    and a new tuning leaves no study.journal behind."""
    study = (
        ROOT / "configs" / "sweeps" / ("kp_grid.yaml" if command == "sweep" else "ur5_tune.yaml")
    )
    out = tmp_path / "out"
    address = f"tcp://127.0.0.1:{_free_port()}"
    done = pfollow(command, study, "-o", out, "--scheduler", address, "--connect-timeout", "1")
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert done.returncode == 2 and len(errors) == 1 and "--scheduler" in errors[0], done.stderr
    assert "within 1 s" in errors[0]
    assert "Traceback" not in done.stderr
    assert not (out / "study.journal").exists()


def test_a_sweep_whose_every_point_is_invalid_is_an_error(tmp_path, scheduler):
    """Every Kd negative: the rows are written (with their status and message), and the command
    says in one line that no point could run, exit status 2."""
    path = _sweep_file(tmp_path, {"controller.dynamic.Kd": {"grid": [-1.0, -2.0]}}, duration=0.2)
    out = tmp_path / "out"
    done = pfollow("sweep", path, "-o", out, "--scheduler", scheduler)
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert done.returncode == 2 and len(errors) == 1 and "every point was invalid" in errors[0]
    assert set(load_sweep(out)["status"]) == {"invalid"}


def test_only_distributeds_cancel_race_is_kept_from_the_log():
    """The filter the study's session puts on tornado's log drops the NameError that
    distributed's sync logs when Ctrl-C lands before its future exists, and nothing else."""
    import logging

    from pfollow.study.sweep import _cancel_race

    def record(exc: BaseException) -> logging.LogRecord:
        return logging.LogRecord("tornado.application", logging.ERROR, __file__, 1,
                                 "Exception in callback", None, (type(exc), exc, None))  # fmt: skip

    race = NameError("cannot access free variable 'future' where it is not associated with a "
                     "value in enclosing scope")  # fmt: skip
    assert not _cancel_race(record(race))
    assert _cancel_race(record(NameError("name 'other' is not defined")))
    assert _cancel_race(record(RuntimeError("'future'")))
    plain = logging.LogRecord("tornado.application", logging.ERROR, __file__, 1, "x", None, None)
    assert _cancel_race(plain)


def test_a_sweep_without_workers_says_so_and_stops_on_ctrl_c(tmp_path):
    """A scheduler with no worker: the sweep says so after --connect-timeout seconds (1 here)
    and waits; Ctrl-C then ends it with exit status 130 and no traceback."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    scheduler = _start_scheduler(port)
    try:
        path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.2, 0.4]}})
        cmd = [sys.executable, "-m", "pfollow.cli", "sweep", str(path), "-o",
               str(tmp_path / "out"), "--scheduler", address, "--connect-timeout", "1"]  # fmt: skip
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        lines: queue.Queue = queue.Queue()
        reader = threading.Thread(target=lambda: [lines.put(x) for x in proc.stderr], daemon=True)
        reader.start()
        seen, deadline = [], time.monotonic() + 1 + 30
        while not any("no worker is connected" in x for x in seen):  # the notice, then Ctrl-C
            assert time.monotonic() < deadline and proc.poll() is None, seen
            with contextlib.suppress(queue.Empty):
                seen.append(lines.get(timeout=0.2))
        proc.send_signal(signal.SIGINT)
        proc.wait(timeout=60)
        reader.join(timeout=30)  # the last lines
        while not lines.empty():
            seen.append(lines.get())
        err = "".join(seen)
        assert proc.returncode == 130 and "Traceback" not in err, err
    finally:
        scheduler.terminate()
        scheduler.wait(timeout=30)


def test_a_tuning_whose_every_trial_is_invalid_is_an_error(tmp_path, scheduler):
    """Kd searched over negative values only: every trial is refused by the configuration, and
    the command says so in one line, exit status 2."""
    path = _tune_file(tmp_path, trials=2)
    spec = yaml.safe_load(path.read_text())
    spec["search"] = {"controller.dynamic.Kd": {"uniform": [-20.0, -10.0]}}
    path.write_text(yaml.safe_dump(spec))
    done = pfollow("tune", path, "-o", tmp_path / "out", "--scheduler", scheduler, timeout=300)
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert done.returncode == 2 and len(errors) == 1 and "every trial was invalid" in errors[0]


def test_a_folder_in_the_place_of_a_studys_file_is_one_line(tmp_path, scheduler):
    """A damaged study folder (results.csv made a folder): --resume and plot end in one line
    that names the file (exit 2), and the log keeps every row."""
    path = _sweep_file(tmp_path, {"controller.kinematic.Kp": {"grid": [0.3, 1.0]}}, duration=0.2)
    out = tmp_path / "out"
    assert run_sweep(load_sweep_file(path), out, scheduler=scheduler).ran == 2
    (out / "results.csv").unlink()
    (out / "results.csv").mkdir()
    done = pfollow("sweep", path, "-o", out, "--resume", "--scheduler", scheduler)
    errors = [line for line in done.stderr.splitlines() if "error:" in line]
    assert done.returncode == 2 and len(errors) == 1 and "results.csv" in errors[0], done.stderr
    assert "Is a directory" in errors[0]
    assert sorted(load_sweep(out)["point"]) == [0, 1]
