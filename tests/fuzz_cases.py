"""Fuzzing the entry points a user reaches: config files through ``pfollow check`` and damaged
recordings through every reader, in process, through :func:`pfollow.cli.main` (what the
``pfollow`` command runs). Used by tests/test_fuzz.py (a few hundred cases) and
benchmarks/fuzz.py (thousands, with counts, times and memory).

A case passes when ``main`` returns (0, or 2 with one line on stderr) within the time limit;
anything that escapes ``main`` is an uncaught exception, the defect the fuzzer looks for.
"""

from __future__ import annotations

import contextlib
import copy
import io
import math
import time
from dataclasses import dataclass
from pathlib import Path

import yaml
from hypothesis import strategies as st

ROOT = Path(__file__).resolve().parents[1]
CONFIGS = sorted(p for p in (ROOT / "configs").glob("*/*.yaml") if p.parent.name != "sweeps")
TIME_LIMIT = 2.0
"""The slowest a case may be [s]."""


@dataclass
class Outcome:
    status: int | None
    """What ``main`` returned; None if an exception escaped it."""
    stderr: str
    seconds: float
    error: BaseException | None = None


def run_cli(argv: list[str]) -> Outcome:
    """``pfollow <argv>`` in process, its output captured."""
    from pfollow.cli import main

    out, err = io.StringIO(), io.StringIO()
    start = time.perf_counter()
    try:
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            status = main(argv)
    except SystemExit as exc:  # argparse's refusal of an option: usage and one line, as in a shell
        if not isinstance(exc.code, int):
            return Outcome(None, err.getvalue(), time.perf_counter() - start, exc)
        status = exc.code
    except BaseException as exc:
        return Outcome(None, err.getvalue(), time.perf_counter() - start, exc)
    return Outcome(status, err.getvalue(), time.perf_counter() - start)


def problems(outcome: Outcome) -> list[str]:
    """What is wrong with a case's outcome (empty when it passed)."""
    found = []
    if outcome.status is None:
        found.append(f"uncaught {type(outcome.error).__name__}: {outcome.error}")
    elif outcome.status not in (0, 1, 2):
        found.append(f"exit status {outcome.status}")
    elif outcome.status == 2:
        errors = [line for line in outcome.stderr.splitlines() if "error:" in line]
        if len(errors) != 1 or len(errors[0]) > 1000:
            found.append(f"not one short error line: {outcome.stderr[:300]!r}")
    if outcome.seconds > TIME_LIMIT:
        found.append(f"took {outcome.seconds:.2f} s")
    return found


# ------------------------------------------------------------------ configuration mutations
def _base(path: Path) -> dict:
    data = yaml.safe_load(path.read_text())
    robot = data["robot"]
    if "urdf" in robot:  # absolute, so that the mutated copy loads from anywhere
        robot["urdf"] = str((path.parent / robot["urdf"]).resolve())
    if isinstance(data["path"].get("points"), str):
        data["path"]["points"] = str((path.parent / data["path"]["points"]).resolve())
    return data


BASES = {path.stem: _base(path) for path in CONFIGS}


def _key_paths(node, prefix=()) -> list[tuple]:
    paths = []
    if isinstance(node, dict):
        for key, value in node.items():
            paths.append((*prefix, key))
            paths.extend(_key_paths(value, (*prefix, key)))
    elif isinstance(node, list):
        for i, value in enumerate(node[:4]):
            paths.append((*prefix, i))
            paths.extend(_key_paths(value, (*prefix, i)))
    return paths


numbers = st.sampled_from(
    [0.0, -1.0, 1e308, -1e308, 1e300, 1e-300, -1e-300, math.nan, math.inf, -math.inf, 1e9, 3]
) | st.floats(allow_nan=True, allow_infinity=True)
values = st.recursive(
    numbers
    | st.text(max_size=20)
    | st.sampled_from(["", "urdf", "none", "nominal", "helix", "\x00", "é", "a/b", "../x"])
    | st.booleans()
    | st.none()
    | st.integers(min_value=-(10**30), max_value=10**30),
    lambda children: (
        st.lists(children, max_size=5) | st.dictionaries(st.text(max_size=8), children, max_size=3)
    ),
    max_leaves=12,
)
shapes = st.sampled_from(
    [[], [1.0], [1.0, 2.0], [[1.0, 2.0], [3.0]], [[1.0] * 3] * 2, [[1.0] * 3] * 4,
     [[[1.0]]], [1.0] * 50, "1, 2, 3", {"a": 1}]
)  # fmt: skip


@st.composite
def config_texts(draw) -> bytes:
    """The text of a shipped config after one to three mutations: a key deleted, a value
    replaced (wrong type, huge, tiny, negative, NaN, infinite, ragged or wrong-shaped), an
    unknown key added; or the text itself damaged (alias bomb, non-UTF-8 bytes, cut)."""
    name = draw(st.sampled_from(sorted(BASES)))
    data = copy.deepcopy(BASES[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = _key_paths(data)
        if not paths:
            break
        path = draw(st.sampled_from(paths))
        parent = data
        for part in path[:-1]:
            parent = parent[part]
        key = path[-1]
        action = draw(st.sampled_from(["delete", "value", "shape", "unknown", "scale"]))
        if action == "delete":
            del parent[key]
        elif action == "value":  # copies: later mutations must not reach the strategies
            parent[key] = copy.deepcopy(draw(values))
        elif action == "shape":
            parent[key] = copy.deepcopy(draw(shapes))
        elif action == "unknown" and isinstance(parent, dict):
            parent[draw(st.text(min_size=1, max_size=10))] = copy.deepcopy(draw(values))
        elif isinstance(parent[key], int | float) and not isinstance(parent[key], bool):
            parent[key] = parent[key] * draw(st.sampled_from([-1, 0, 1e-12, 1e12, 1e300]))
    text = yaml.safe_dump(data, sort_keys=False, allow_unicode=True).encode()
    damage = draw(st.sampled_from(["none"] * 6 + ["bomb", "latin1", "cut", "bytes", "self"]))
    if damage == "bomb":
        levels = draw(st.integers(3, 12))
        bomb = ["b0: &b0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
        bomb += [f"b{i}: &b{i} [" + ", ".join([f"*b{i - 1}"] * 10) + "]" for i in range(1, levels)]
        text += ("\n".join(bomb) + "\n").encode()
    elif damage == "latin1":
        text = b"# r\xe9glage\n" + text
    elif damage == "cut":
        text = text[: draw(st.integers(0, len(text)))]
    elif damage == "bytes":
        at = draw(st.integers(0, len(text)))
        text = text[:at] + draw(st.binary(min_size=1, max_size=8)) + text[at:]
    elif damage == "self":
        text += b"loop: &loop [*loop]\n"
    return text


def check_config_case(text: bytes, folder: Path) -> Outcome:
    path = folder / "fuzzed.yaml"
    path.write_bytes(text)
    return run_cli(["check", str(path)])


# ------------------------------------------------------------------ damaged recordings
@st.composite
def recording_damages(draw):
    """A function that damages an open h5py file of a good recording: a dataset deleted,
    replaced by another shape or type, an attribute replaced, or the file's bytes cut."""
    import numpy as np

    target = draw(
        st.sampled_from(["t", "q", "v", "u", "s", "s_d", "xi", "xi_d", "theta_dot_ref",
                         "a_hat", "p", "r", "rotation", "a_true", "param_names", "joint_names",
                         "joint_units", "orientation_error", "beyond_limits", "limit_time"])
    )  # fmt: skip
    attribute = draw(
        st.sampled_from(["config", "status", "message", "wall_time", "path_range", "format",
                         "engine", "build_cached", "build_time", "created"])
    )  # fmt: skip
    action = draw(st.sampled_from(["delete", "shape", "text", "attr", "attr-yaml", "nan"]))
    rows = draw(st.integers(0, 12))
    cols = draw(st.integers(0, 7))
    attr_value = draw(
        st.sampled_from(["", "- 1\n- 2", "a: [1", "{robot: 3}", "nan", "complete"])
        | st.floats(allow_nan=True)
        | st.integers(-5, 5)
    )

    def damage(f):
        if action == "delete" and target in f:
            del f[target]
        elif action == "shape":
            if target in f:
                del f[target]
            f[target] = np.zeros((rows, cols)) if cols else np.zeros(rows)
        elif action == "text":
            if target in f:
                del f[target]
            f[target] = np.array([b"x"] * max(rows, 1))
        elif action == "nan" and target in f and f[target].dtype.kind == "f":
            data = f[target][()]
            del f[target]
            f[target] = np.full_like(data, np.nan)
        elif action == "attr":
            f.attrs[attribute] = attr_value
        elif action == "attr-yaml":
            f.attrs["config"] = yaml.safe_dump({"robot": attr_value, "path": [1, 2]})

    return damage


def read_recording_case(path: Path, out: Path, readers: tuple[str, ...]) -> list[Outcome]:
    """Every reader in ``readers`` (``plot``, ``export-html``) on the recording ``path``."""
    argv = {
        "plot": ["plot", str(path), "-o", str(out / "figures")],
        "export-html": ["export-html", str(path), "-o", str(out / "page.html")],
    }
    return [run_cli(argv[reader]) for reader in readers]
