"""The signal table (pfollow.engines.signals): every signal a step passes between functions is
declared once, the engines name none by a string, and what the engines build matches the
table: every buffer of the pinocchio engine is a declared signal of the declared shape, and
the compiled engine's state is laid out as the table says."""

import ast
import math
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from pfollow.engines.evaluators import step_sizes
from pfollow.engines.events import JOINT_EVENTS
from pfollow.engines.rows import ROW_FIELDS
from pfollow.engines.series import RECORDED
from pfollow.engines.signals import (
    BY_NAME,
    COMPILED_STATE,
    QUANTITY_SIGNALS,
    SIGNALS,
    Quantity,
    Sig,
    signal_buffers,
    signal_shape,
)
from pfollow.interface import KINEMATIC_OUTPUTS
from pfollow.io.config import load_config
from pfollow.io.experiment import build_experiment

ENGINES = ROOT / "pfollow" / "engines"
DECLARING = {"signals.py", "events.py"}
"""The modules that declare names: the table itself and the joint events'."""
UNITS = {"s"}
"""Signal names that are also units ("s": the arc length, and seconds), allowed as text."""


def _literals(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every string constant of ``path`` but its docstrings."""
    tree = ast.parse(path.read_text())
    docs = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Expr) and isinstance(node.value, ast.Constant):
            docs.add(id(node.value))  # a docstring, or the text under a name
        if isinstance(node, ast.FormattedValue) and node.format_spec is not None:
            docs.update(id(n) for n in ast.walk(node.format_spec))  # f"{x:g}"
    return [
        (node.lineno, node.value)
        for node in ast.walk(tree)
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs
    ]


def test_the_engines_name_no_signal_by_a_string():
    names = {s.name for s in SIGNALS} | set(Quantity)
    found = [
        f"{path.name}:{line}: {text!r}"
        for path in sorted(ENGINES.glob("*.py"))
        if path.name not in DECLARING
        for line, text in _literals(path)
        if text in names - UNITS
    ]
    assert not found, found


def test_the_check_reads_what_it_should():
    """The reader finds a literal (so the test above can fail), and not a docstring."""
    literals = [text for _, text in _literals(ENGINES / "signals.py")]
    assert "theta_dot_ref" in literals and not any(t.startswith("Every signal") for t in literals)


def test_every_name_is_declared_once_with_its_shape_and_unit():
    names = [s.name for s in SIGNALS]
    assert len(names) == len(set(names))
    assert {str(m) for m in Sig} <= set(names) | {"constants"}
    assert set(COMPILED_STATE) <= set(names)
    assert all(o.name in BY_NAME for o in KINEMATIC_OUTPUTS)
    assert all(e.flags in BY_NAME for e in JOINT_EVENTS)
    assert set(QUANTITY_SIGNALS) == set(Quantity)
    for signal in SIGNALS:
        assert signal.unit and signal.doc, signal
        symbols = {"nq", "nv", "k", "task", "estimates", "parameters"}
        assert all(isinstance(d, int) or d in symbols for d in signal.shape), signal
    for series in RECORDED:  # a recorded series is a signal, of the same per-sample shape
        shape = BY_NAME[series.name].shape
        assert shape == series.shape or (series.name == Sig.A_HAT and shape == ("estimates",))
    assert ROW_FIELDS[0][0] == Sig.VALID


def test_a_name_reads_as_its_string_in_a_message():
    assert f"{Sig.Q!r} {Sig.Q}" == "'q' q" and repr(Quantity.J_DOT) == "'J_dot'"


def test_buffers_take_the_defaults_and_casadis_layout():
    sizes = {"nq": 7, "nv": 6, "k": 4, "task": 6, "estimates": 3, "parameters": 60}
    buffers = signal_buffers(sizes)
    assert set(buffers) == {s.name for s in SIGNALS}
    assert buffers[Sig.TOOL_JACOBIAN].shape == (6, 6)  # (nv, 6): the matrix is its .T
    assert buffers[Sig.REGRESSOR_PLUS].shape == (60, 6)
    assert buffers[Sig.T].shape == (1,) and buffers[Sig.Q].shape == (7,)
    assert np.all(buffers["orientation_error"] == 0.0)
    assert "task_error" not in signal_buffers({k: v for k, v in sizes.items() if k != "task"})
    with pytest.raises(KeyError, match="not a signal"):
        signal_shape("nothing", sizes)


CONFIGS = [
    "configs/paper/linear_two_params.yaml",  # a path, the paper's adaptive law
    "configs/examples/ur5_pose_payload.yaml",  # a pose task
    "configs/examples/rtr_spline_governed.yaml",  # a governed timing law
    "configs/examples/ur5_payload_real_drive.yaml",  # MuJoCo and a drive
]


@pytest.mark.parametrize("name", CONFIGS)
def test_what_the_engines_build_is_the_table(name):
    """Every buffer the pinocchio engine's functions bind is a declared signal (or a
    function's lifted constants) of the declared shape; the compiled state is laid out in the
    table's order and sizes."""
    path = ROOT / name
    experiment = build_experiment(load_config(path, ["simulation.duration=0.01"]), path.parent)
    engine = experiment.simulator.pinocchio_engine()
    sizes = step_sizes(experiment.controller)
    for buffers in (engine.buffers, engine._drive_buffers):
        for key, array in buffers.items():
            if key.endswith("constants"):
                continue
            shape = signal_shape(key, sizes)
            assert array.shape == (tuple(reversed(shape)) or (1,)), key
    assert experiment.run(progress=None).ok
    compiled = experiment.simulator.compiled_engine()
    if compiled is None:  # MuJoCo and a drive: the pinocchio engine only
        return
    slices = compiled.layout.slices()
    assert list(slices) == list(COMPILED_STATE)
    widths = [math.prod(signal_shape(n, {"nq": sizes["nq"], "nv": sizes["nv"],
                                         "k": sizes["k"]})) for n in COMPILED_STATE]  # fmt: skip
    assert [sl.stop - sl.start for sl in slices.values()] == widths
    assert compiled.layout.size == sum(widths)
