"""Fuzzing the newer surfaces a user reaches: ``pfollow run`` with overrides, sweep and tuning
files, damaged study folders, and the C export's inputs (prefix, output folder, config). The
cases run in process through :func:`pfollow.cli.main`, like tests/fuzz_cases.py's, and pass
on the same terms (:func:`fuzz_cases.problems`: exit status 0, 1 or 2, one error line, no
escaped exception). Studies run on a Dask cluster that the caller starts once
(:func:`study_cluster`) and hands over by ``--scheduler``, so that a case costs its runs, not
a cluster's start. Used by tests/test_fuzz.py (a few cases of each) and benchmarks/fuzz.py
(a thousand and more of each).
"""

from __future__ import annotations

import copy
import json
import math
import shutil
from contextlib import contextmanager
from pathlib import Path

import yaml
from fuzz_cases import BASES, Outcome, config_texts, numbers, run_cli, values
from hypothesis import strategies as st

from pfollow.study.metrics import METRICS

SHORT = ["--set", "simulation.engine=pinocchio", "--set", "simulation.duration=0.05"]
"""Every fuzzed run: the step-by-step engine (no case waits for gcc) and 0.05 s simulated."""


def _flow(value) -> str:
    """``value`` as the YAML text of ``--set KEY=VALUE``."""
    return yaml.safe_dump(value, default_flow_style=True, width=10**6).strip().removesuffix("\n...")


def _numeric_leaves(node, prefix="") -> list[tuple[str, float]]:
    """(dotted key, value) of every number in a config, lists indexed as ``key[i]``."""
    found = []
    items = node.items() if isinstance(node, dict) else enumerate(node)
    for key, value in items:
        name = f"{prefix}[{key}]" if isinstance(node, list) else f"{prefix}.{key}".lstrip(".")
        if isinstance(value, bool):
            continue
        if isinstance(value, int | float):
            found.append((name, float(value)))
        elif isinstance(value, dict | list):
            found.extend(_numeric_leaves(value, name))
    return found


SPECIAL = {
    "output.record_every": [1, 2, 7, 999, 1000, 1001, 20000, 10**7, 2**63, 0, -1, 1.5, "x"],
    "simulation.duration": [0.0, 1e-9, 0.001, 0.02, 0.05, -1.0, math.nan, math.inf],
    # a dt far below 1e-4 is a legitimate run of 1e6 steps and more: slow, not wrong; 1e-12 is
    # refused (5e10 steps, more than a run may take)
    "simulation.dt": [1e-3, 5e-4, 1e-4, 0.02, 0.05, 1e-12, 0.0, -1e-3, math.nan],
    "simulation.q0": [[0, -0.9, -1e-300], [0, 0, 2.6906], [1e300, 0, 0], [math.nan] * 3,
                      [0.0] * 6, [0.1] * 7, []],
    "controller.kinematic.offsets": [[0, 1e300], [0, 0.05], [0, -0.05], [math.inf, 0]],
    # a plant that is not the model (issue 34): MuJoCo, the drive, the armature, the guards
    "simulation.control": ["sampled", "continuous"],
    "plant.physics": ["mujoco", "pinocchio", "bullet"],
    "plant.mujoco": [{"integrator": "Euler"}, {"integrator": "implicitfast", "timestep": 2.5e-4},
                     {"timestep": 3e-4}, {"timestep": 0}, {"integrator": "x"}],
    "plant.armature": [0.05, 0.0, -1, [1, 2], 1e300, math.nan],
    "plant.delay_samples": [0, 1, 3, 1.5, -1, "x", 10**9],
    "plant.actuator": [{"bandwidth": 100}, {"bandwidth": 1e-300}, {"bandwidth": 0},
                       {"bandwidth": math.nan}, {"bw": 1}],
    "plant.sensors": [{"position_resolution": 131072, "velocity": "differentiated"},
                      {"position_noise": 1e-5, "velocity_noise": 1e-3, "seed": 7},
                      {"position_noise": -1}, {"position_resolution": 0},
                      {"position_resolution": 1e-300}, {"velocity_noise": 1e300},
                      {"velocity": "x"}, {"seed": -5}, {"position_resolution": [1, 2]},
                      {"velocity_cutoff": 0}],
    "controller.dynamic.guard": [{"dead_zone": 0.01}, {"leakage": 0.1}, {"leakage": -1},
                                 {"projection": {"fraction": 0.5}},
                                 {"projection": {"bounds": {"x": [0, 1]}}},
                                 {"projection": {"boundary_layer": 2}}],
}  # fmt: skip


@st.composite
def run_cases(draw) -> list[str]:
    """``pfollow run`` arguments: a shipped config with one to three overrides of its numbers
    (scaled, negated, made huge, tiny, zero, NaN or infinite) or of keys known to be delicate
    (record_every, q0 on a singularity or out of reach, offsets, dt, duration)."""
    name = draw(st.sampled_from(sorted(BASES)))
    base = BASES[name]
    leaves = [(k, v) for k, v in _numeric_leaves(base) if k not in SPECIAL]
    overrides = []
    for _ in range(draw(st.integers(1, 3))):
        if leaves and draw(st.booleans()):
            key, value = draw(st.sampled_from(leaves))
            how = draw(st.sampled_from(["scale", "replace"]))
            if how == "scale":
                new = value * draw(st.sampled_from([-1.0, 0.0, 1e-12, 0.5, 2.0, 10.0, 1e12]))
            else:
                new = draw(numbers)
        else:
            key = draw(st.sampled_from(sorted(SPECIAL)))
            new = draw(st.sampled_from(SPECIAL[key]))
        if key in ("simulation.duration",) and not (isinstance(new, float) and new < 0.1):
            continue  # a fuzzed run stays short
        overrides += ["--set", f"{key}={_flow(new)}"]
    return [name, *overrides]


PLANT_KEYS = ("simulation.control", "plant.physics", "plant.mujoco", "plant.armature",
              "plant.delay_samples", "plant.actuator", "plant.sensors",
              "controller.dynamic.guard")  # fmt: skip
"""The keys of a plant that is not the model (issue 34), fuzzed on their own by
:func:`plant_cases`."""


@st.composite
def plant_cases(draw) -> list[str]:
    """``pfollow run`` arguments: a shipped config with one to four of :data:`PLANT_KEYS`
    set to a good or a bad value (MuJoCo, a drive, the armature, a guard), sampled control
    three times in four."""
    name = draw(st.sampled_from(sorted(BASES)))
    overrides = ["--set", "simulation.control=sampled"] if draw(st.integers(0, 3)) else []
    for key in draw(st.lists(st.sampled_from(PLANT_KEYS), min_size=1, max_size=4)):
        overrides += ["--set", f"{key}={_flow(draw(st.sampled_from(SPECIAL[key])))}"]
    return [name, *overrides]


def run_case(name_and_overrides: list[str], folder: Path) -> Outcome:
    """``pfollow run`` of a shipped config under the overrides, written to ``folder``."""
    name, *overrides = name_and_overrides
    path = folder / f"{name}.yaml"
    if not path.exists():
        path.write_text(yaml.safe_dump(BASES[name], sort_keys=False))
    out = folder / "run.h5"
    return run_cli(["run", str(path), "--quiet", "-o", str(out), *SHORT, *overrides])


# ------------------------------------------------------------------ sweep and tuning files
REAL_KEYS = ["controller.kinematic.Kp", "controller.dynamic.Kd", "controller.dynamic.Gamma",
             "controller.dynamic.initial_estimates[0]", "plant.payload.mass", "simulation.dt",
             "controller.dynamic.initial_estimates"]  # fmt: skip
BAD_KEYS = ["", "unknown.key", "controller..Kp", "controller.kinematic.Kp[5]", "robot",
            "simulation", "controller.kinematic.Kq", "a" * 300]  # fmt: skip
SMALL = st.sampled_from([1, 2])
"""Samples of a valid axis: a fuzzed study that runs stays a few runs long."""
HUGE = st.sampled_from([0, -1, 1.5, "x", None, 10**5 + 1, 10**7, 10**12, 2**63, math.nan])
bounds = st.lists(numbers | st.sampled_from(["x", None, [1.0]]), min_size=0, max_size=3)
grid_values = st.lists(
    numbers | st.sampled_from([0.1, 0.5, 2.0, [0.5, 1.0, 2.0], [50.0], "abc", None, True, []]),
    min_size=0, max_size=2,
)  # fmt: skip


@st.composite
def _axis(draw, tuning: bool) -> dict:
    kind = draw(st.sampled_from(
        ["grid", "choice", "uniform", "log_uniform", "normal", "bogus"]
        if not tuning else ["choice", "uniform", "log_uniform", "int", "grid", "bogus"]
    ))  # fmt: skip
    if kind in ("grid", "choice"):
        axis: dict = {kind: draw(grid_values | st.sampled_from([0.5, "abc", {}]))}
    elif kind == "int":
        axis = {"uniform": draw(bounds), "integer": draw(st.sampled_from([True, False, "x"]))}
    else:
        plausible = st.sampled_from([[0.1, 0.9], [1.0, 10.0], [49.05, 30.0], [0.9, 0.1]])
        axis = {kind: draw(plausible | bounds)}
    if not tuning and kind not in ("grid",) and draw(st.booleans()):
        axis["samples"] = draw(SMALL | HUGE)
    if not tuning and draw(st.booleans()):
        axis["seed"] = draw(st.sampled_from([0, 1, -1, 10**30, "x", 1.5]))
    if draw(st.integers(0, 9)) == 0:
        axis[draw(st.text(max_size=6))] = draw(values)
    return axis


SCALAR_KEYS = ["controller.kinematic.Kp", "controller.dynamic.Kd", "controller.dynamic.Gamma",
               "controller.dynamic.initial_estimates[0]", "plant.payload.mass"]  # fmt: skip


@st.composite
def _plausible_study(draw, tuning: bool) -> dict:
    """A well-formed study of one or two axes over scalar keys, sound but for at most one
    value (NaN, infinite, negative, reversed bounds, huge sizes), so that the cases reach
    the checks of values and the runs themselves."""
    keys = draw(st.lists(st.sampled_from(SCALAR_KEYS), min_size=1, max_size=2, unique=True))
    low, high = draw(st.sampled_from([(0.1, 2.0), (1.0, 50.0), (0.0, 1.0)]))
    axes = {}
    for key in keys:
        kinds = ["choice", "uniform", "log_uniform"] if tuning else ["grid", "uniform", "normal"]
        kind = draw(st.sampled_from(kinds))
        if kind in ("grid", "choice"):
            axes[key] = {kind: draw(st.lists(st.sampled_from([low, high, (low + high) / 2]),
                                             min_size=1, max_size=2))}  # fmt: skip
        else:
            axes[key] = {kind: [low, high] if kind != "normal" else [high, low / 2 + 0.01]}
            if not tuning:
                axes[key]["samples"] = draw(SMALL)
                axes[key]["seed"] = draw(st.integers(0, 5))
    spec: dict = {"base": "base.yaml", ("search" if tuning else "axes"): axes}
    if tuning:
        spec["objective"] = {"metric": "rms_path_error", "direction": "minimize"}
        spec["trials"] = draw(SMALL)
        spec["seed"] = draw(st.integers(0, 3))
    else:
        spec["metrics"] = draw(st.lists(st.sampled_from(sorted(METRICS)), min_size=1,
                                        max_size=3, unique=True))  # fmt: skip
        spec["combine"] = "product"
        spec["keep"] = draw(st.sampled_from(["summary", "recordings"]))
    if draw(st.booleans()):  # one value made wrong
        key = draw(st.sampled_from(keys))
        axis = axes[key]
        (kind,) = [k for k in axis if k not in ("samples", "seed", "integer")]
        bad = draw(st.sampled_from([math.nan, math.inf, -math.inf, -1.0, 0.0, 1e308, "abc"]))
        if kind in ("grid", "choice"):
            axis[kind] = [*axis[kind], bad]
        else:
            axis[kind] = draw(st.sampled_from([[high, low], [low, bad], [bad, high], [low]]))
        if not tuning and draw(st.booleans()):
            axis["samples"] = draw(HUGE)
        if tuning and draw(st.booleans()):
            spec["trials"] = draw(st.sampled_from([0, -1, 100_001, 1.5, "x"]))
    return spec


@st.composite
def study_texts(draw, tuning: bool = False) -> bytes:
    """The text of a sweep file (``tuning``: a tuning file) over a short base run: half the
    cases a plausible study (:func:`_plausible_study`), the others one or two axes over real
    or bogus keys, with values, bounds and sizes of every kind (huge products among them,
    which must be refused before anything runs)."""
    if draw(st.booleans()):
        return yaml.safe_dump(draw(_plausible_study(tuning)), sort_keys=False).encode()
    keys = st.sampled_from(REAL_KEYS) | st.sampled_from(BAD_KEYS)
    axes = draw(st.dictionaries(keys, _axis(tuning), min_size=0, max_size=2))
    if not tuning and draw(st.integers(0, 5)) == 0:  # a product too big to build
        axes = {f"controller.dynamic.Kd{'' if i == 0 else f'[{i}]'}": {"grid": [1.0] * 10}
                for i in range(draw(st.integers(5, 8)))}  # fmt: skip
        axes |= {"controller.kinematic.Kp": {"uniform": [0.1, 1.0], "samples": 10**6}}
    metrics = draw(st.lists(st.sampled_from([*sorted(METRICS), "bogus", ""]), max_size=3))
    spec: dict = {"base": draw(st.sampled_from(["base.yaml"] * 8 + ["missing.yaml", "", 3]))}
    spec["search" if tuning else "axes"] = axes
    if tuning:
        metric = draw(st.sampled_from([*sorted(METRICS), "bogus", "max_torque_0"]))
        direction = draw(st.sampled_from(["minimize", "maximize", "sideways"]))
        spec["objective"] = {"metric": metric, "direction": direction}
        spec["trials"] = draw(SMALL | st.sampled_from([0, -1, 100_001, 10**30, "x", 1.5]))
        spec["seed"] = draw(st.sampled_from([0, 3, -1, "x"]))
        if draw(st.booleans()):
            spec["constraints"] = [{"metric": draw(st.sampled_from(["status", "bogus"])),
                                    draw(st.sampled_from(["equals", "at_most", "bogus"])):
                                    draw(values)}]  # fmt: skip
    else:
        spec["metrics"] = metrics or ["rms_path_error", "status"]
        spec["combine"] = draw(st.sampled_from(["product"] * 4 + ["zip", "bogus"]))
        spec["keep"] = draw(st.sampled_from(["summary"] * 4 + ["recordings", "bogus"]))
    if draw(st.integers(0, 4)) == 0:
        spec["fixed"] = {draw(keys): draw(values)}
    text = yaml.safe_dump(spec, sort_keys=False, allow_unicode=True).encode()
    if draw(st.integers(0, 9)) == 0:
        text = text[: draw(st.integers(0, len(text)))]
    return text


def write_study_base(folder: Path) -> Path:
    """The short base run of every fuzzed study (the paper's one-parameter run, 0.05 s, the
    step-by-step engine), as ``folder/base.yaml``."""
    base = copy.deepcopy(BASES["linear_one_param"])
    base["simulation"].update(duration=0.05, engine="pinocchio")
    path = folder / "base.yaml"
    path.write_text(yaml.safe_dump(base, sort_keys=False))
    return path


def study_case(text: bytes, folder: Path, scheduler: str, tuning: bool = False) -> Outcome:
    """``pfollow sweep`` (``tune``) of the file ``text`` into a new folder under ``folder``
    (which holds the base run), on the cluster at ``scheduler``."""
    path = folder / "study.yaml"
    path.write_bytes(text)
    out = folder / "out"
    shutil.rmtree(out, ignore_errors=True)
    command = "tune" if tuning else "sweep"
    return run_cli([command, str(path), "-o", str(out), "--scheduler", scheduler])


@contextmanager
def study_cluster():
    """The address of a local Dask cluster of one worker for the time of the block (started
    as pfollow's own local clusters are, :func:`pfollow.study.sweep.connect`)."""
    from pfollow.study.sweep import connect

    client, cluster, _ = connect(1, None)
    try:
        yield client.scheduler.address
    finally:
        client.close()
        cluster.close()


# ------------------------------------------------------------------ damaged study folders
GOOD_SWEEP = {"base": "base.yaml", "axes": {"controller.kinematic.Kp": {"grid": [0.3, 1.0, 3.0]}},
              "metrics": ["rms_path_error", "status"]}  # fmt: skip
GOOD_TUNING = {"base": "base.yaml", "search": {"controller.kinematic.Kp": {"uniform": [0.1, 2.0]}},
               "objective": {"metric": "rms_path_error", "direction": "minimize"},
               "trials": 2, "seed": 0}  # fmt: skip


def make_good_studies(folder: Path, scheduler: str) -> dict[str, Path]:
    """A finished sweep and a finished tuning in ``folder`` (their files, base and
    results), to damage: {"sweep": its folder, "tune": its folder}."""
    write_study_base(folder)
    made = {}
    for kind, spec in (("sweep", GOOD_SWEEP), ("tune", GOOD_TUNING)):
        path = folder / f"{kind}.yaml"
        path.write_text(yaml.safe_dump(spec))
        out = folder / f"good-{kind}"
        outcome = run_cli([kind, str(path), "-o", str(out), "--scheduler", scheduler])
        if outcome.status != 0:
            raise RuntimeError(f"cannot make the {kind} to damage: {outcome.stderr}")
        made[kind] = out
    return made


@st.composite
def folder_damages(draw):
    """(kind, damage): a function that damages a copy of a finished sweep's or tuning's
    folder: a file deleted, replaced by a folder, by garbage or by other JSON, cut at some
    byte, or the log's lines edited (another point, other values, another status, bytes)."""
    kind = draw(st.sampled_from(["sweep", "tune"]))
    names = (["results.jsonl"] * 4 + ["about.json", "sweep.yaml", "base.yaml", "results.csv",
             "results.parquet", "cluster.json"]) if kind == "sweep" else (
        ["study.journal"] * 4 + ["about.json", "best.yaml", "trials.jsonl", "base.yaml"]
    )  # fmt: skip
    name = draw(st.sampled_from(names))
    action = draw(st.sampled_from(["delete", "folder", "garbage", "json", "cut", "edit", "empty"]))
    garbage = draw(st.binary(max_size=64) | st.sampled_from([b"\xff\xfe", b"SQLite format 3\x00"]))
    json_value = draw(values)
    cut = draw(st.floats(0.0, 1.0))
    edit = draw(st.sampled_from(["point", "value", "status", "bytes", "duplicate", "number"]))
    line_at = draw(st.integers(0, 5))
    new = draw(values)

    def damage(folder: Path) -> None:
        path = folder / name
        if action == "delete":
            path.unlink(missing_ok=True)
        elif action == "folder":
            path.unlink(missing_ok=True)
            path.mkdir()
        elif action == "garbage":
            path.write_bytes(garbage)
        elif action == "json":
            path.write_text(json.dumps(json_value, default=str))
        elif action == "empty":
            path.write_bytes(b"")
        elif action == "cut" and path.exists():
            data = path.read_bytes()
            path.write_bytes(data[: int(cut * len(data))])
        elif action == "edit" and path.exists() and name == "results.jsonl":
            lines = path.read_bytes().splitlines()
            if not lines:
                return
            at = line_at % len(lines)
            try:
                row = json.loads(lines[at])
            except ValueError:
                return
            if edit == "point":
                row["point"] = new
            elif edit == "value":
                row["controller.kinematic.Kp"] = new
            elif edit == "status":
                row["status"] = new
            if edit == "bytes":
                lines[at] = lines[at][: len(lines[at]) // 2] + garbage
            elif edit == "duplicate":
                lines.append(lines[at])
            elif edit == "number":
                lines[at] = b"42"
            else:
                lines[at] = json.dumps(row, default=str).encode()
            path.write_bytes(b"\n".join(lines) + b"\n")

    damage.__qualname__ = f"{action} {name}" + (f" ({edit})" if action == "edit" else "")
    return kind, damage


def damaged_folder_case(kind: str, damage, good: dict[str, Path], folder: Path,
                        scheduler: str) -> list[Outcome]:  # fmt: skip
    """Copy ``good[kind]`` into ``folder``, damage it, then ``--resume`` it and plot it."""
    out = folder / f"damaged-{kind}"
    shutil.rmtree(out, ignore_errors=True)
    shutil.copytree(good[kind], out)
    damage(out)
    study = good[kind].parent / f"{kind}.yaml"
    resumed = run_cli([kind, str(study), "-o", str(out), "--resume", "--scheduler", scheduler])
    plotted = run_cli(["plot", str(out), "-o", str(folder / "figures")])
    return [resumed, plotted]


# ------------------------------------------------------------------ the C export's inputs
PREFIXES = st.sampled_from(
    [
        "p",
        "pf_1",
        "_x",
        "int",
        "static",
        "main",
        "1abc",
        "",
        "a b",
        "a/b",
        "../x",
        "é",
        "a-b",
        "x" * 63,
        "x" * 64,
        "x" * 65,
        "x" * 300,
        "\x00",
        "pfollow",
    ]
) | st.text(max_size=12)


@st.composite
def export_cases(draw) -> tuple[bytes, list[str], str]:
    """(config text, options, where -o points): the paper's config or a mutated shipped one,
    with a prefix of any text, a plant or not, an unhealthy-torque choice, and an output that
    is new, an existing file, a path under a file, or a folder that holds files."""
    if draw(st.integers(0, 2)) == 0:
        text = draw(config_texts())
    else:
        text = yaml.safe_dump(BASES[draw(st.sampled_from(["linear_one_param", "ur5_position"]))],
                              sort_keys=False).encode()  # fmt: skip
    options = []
    if draw(st.booleans()):
        options += ["--prefix", draw(PREFIXES)]
    if draw(st.integers(0, 3)) == 0:
        options += ["--with-plant"]
    if draw(st.integers(0, 3)) == 0:
        options += ["--unhealthy-torque", draw(st.sampled_from(["auto", "clip", "zero", "raw",
                                                                "bogus", ""]))]  # fmt: skip
    if draw(st.integers(0, 5)) == 0:
        options += ["--check", draw(st.sampled_from(["missing.h5", "config.yaml", "."]))]
    if draw(st.integers(0, 5)) == 0:
        options += ["--set", f"{draw(st.sampled_from(REAL_KEYS + BAD_KEYS))}={_flow(draw(values))}"]
    where = draw(st.sampled_from(["new"] * 5 + ["file", "under-file", "full", "long"]))
    return text, options, where


def export_case(text: bytes, options: list[str], where: str, folder: Path) -> Outcome:
    """``pfollow export-c`` of the config ``text`` with ``options`` into the output ``where``
    names (made in ``folder``)."""
    config = folder / "config.yaml"
    config.write_bytes(text)
    out = folder / "export"
    shutil.rmtree(out, ignore_errors=True)
    if out.is_file():
        out.unlink()
    if where == "file":
        out.write_text("a file")
    elif where == "under-file":
        (folder / "a-file").write_text("a file")
        out = folder / "a-file" / "export"
    elif where == "full":
        out.mkdir()
        (out / "notes.txt").write_text("the user's")
    elif where == "long":
        out = folder / ("d" * 300)
    options = [str(folder / o) if i and options[i - 1] == "--check" else o
               for i, o in enumerate(options)]  # fmt: skip
    return run_cli(["export-c", str(config), "-o", str(out), *options])
