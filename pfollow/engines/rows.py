"""One recorded sample as a flat row, the same for both engines, and numpy buffers that
CasADi functions read and write in place."""

from __future__ import annotations

import math
from collections.abc import Callable

import casadi as ca
import numpy as np

from .events import JOINT_EVENTS
from .series import RECORDED
from .signals import Sig, resolve

ROW_FIELDS = (
    (Sig.VALID, ()),
    *((sr.name, sr.shape) for sr in RECORDED),
    *((event.flags, ("nv",)) for event in JOINT_EVENTS),
)
"""One recorded sample, (name, per-sample shape) in row order (``valid``: 1 for a sample
the run recorded, 0 for an idle or failed step of the compiled engine)."""


def row(parts: dict, join: Callable):
    """One recorded sample from its ``parts`` by name, in the order of :data:`ROW_FIELDS`:
    ``join`` takes the list of parts (``np.concatenate`` in Python, a ``ca.vertcat`` of
    them in the traced step)."""
    return join([parts[name] for name, _ in ROW_FIELDS])


def row_shapes(nq: int, nv: int, k: int) -> dict[str, tuple[int, ...]]:
    """Each field's per-sample shape, in row order."""
    sizes = {"nq": nq, "nv": nv, "k": k}
    return {name: resolve(shape, sizes) for name, shape in ROW_FIELDS}


def split_rows(table: np.ndarray, shapes: dict[str, tuple[int, ...]]) -> dict[str, np.ndarray]:
    """The recorded series by name from a table of rows (``valid`` left out, the event
    flags as booleans)."""
    samples, pos = {}, 0
    for name, shape in shapes.items():
        w = math.prod(shape)
        samples[name] = table[:, pos : pos + w].reshape(len(table), *shape)
        pos += w
    del samples[Sig.VALID]
    for event in JOINT_EVENTS:
        samples[event.flags] = samples[event.flags] > 0.5
    return samples


class BufferedFunction:
    """A CasADi function whose inputs and outputs are numpy arrays, read and written in
    place by the native code (no conversion through DM or lists).

    Arrays are shared by name through ``buffers``: an output and a later function's input
    of the same name are one array, so one stage's result feeds the next without a copy.
    CasADi stores matrices column by column, so an (r, c) quantity is an array of shape
    (c, r) (its ``.T`` is the matrix), a column an array of shape (r,).

    Args:
        function: every input and output dense (``ca.densify``).
        buffers: name -> array; missing arrays are created.
        build: how ``function`` came to run (:class:`pfollow.engines.codegen.Build`).
    """

    def __init__(self, function: ca.Function, buffers: dict[str, np.ndarray], build=None):
        self.function = function
        self.build = build
        self._buffer, self._trigger = function.buffer()
        # (casadi's stubs ask for a size in bytes that its wrapper reads from the memoryview)
        for k in range(function.n_in()):
            arr = _array(buffers, function.name_in(k), function.size_in(k))
            self._buffer.set_arg(k, memoryview(arr))  # type: ignore[call-arg, arg-type]
        for k in range(function.n_out()):
            arr = _array(buffers, function.name_out(k), function.size_out(k))
            self._buffer.set_res(k, memoryview(arr))  # type: ignore[call-arg, arg-type]

    def bind_output(self, k: int, array: np.ndarray) -> None:
        """Let output ``k`` be written into ``array`` from now on (C-contiguous, of the
        output's size: a slice of rows of a larger table, which the native code then fills
        in place)."""
        rows, cols = self.function.size_out(k)
        if array.size != rows * cols or not array.flags.c_contiguous or array.dtype != float:
            raise ValueError(
                f"output {self.function.name_out(k)!r} needs {rows * cols} contiguous floats, "
                f"got an array of shape {array.shape}"
            )
        self._buffer.set_res(k, memoryview(array))  # type: ignore[call-arg, arg-type]

    def __call__(self) -> None:
        self._trigger()


def _array(buffers: dict, name: str, size: tuple[int, int]) -> np.ndarray:
    rows, cols = size
    shape = (rows,) if cols == 1 else (cols, rows)
    arr = buffers.get(name)
    if arr is None:
        arr = buffers[name] = np.zeros(shape)
    elif arr.shape != shape:
        raise ValueError(f"buffer {name!r} has shape {arr.shape}, the function needs {shape}")
    return arr


def evaluate_samples(function: ca.Function, samples: np.ndarray, chunk: int = 1024):
    """``function`` (one scalar input, scalar outputs) at each of ``samples``: one array per
    output, as long as ``samples``, equal to the bit to one ``function.map(len(samples))``.

    A map of ``chunk`` copies runs in place on numpy buffers (:class:`BufferedFunction`), a
    chunk at a time: a map over all 10^5 samples of a run took longer to build (13 ms) than
    to run, and its call converted every value through a DM."""
    if function.n_in() != 1 or any(
        function.size_in(0) != (1, 1) or function.size_out(k) != (1, 1)
        for k in range(function.n_out())
    ):
        raise ValueError(f"{function.name()}: evaluate_samples needs scalars in and out")
    samples = np.asarray(samples, dtype=float).ravel()
    n = len(samples)
    outputs = [np.empty(n) for _ in range(function.n_out())]
    if n == 0:
        return outputs
    width = min(chunk, n)
    mapped = function.map(width)
    buffers: dict[str, np.ndarray] = {}
    evaluate = BufferedFunction(mapped, buffers)
    x = buffers[mapped.name_in(0)].reshape(-1)  # views: (width, 1), or (1,) for one copy
    results = [buffers[mapped.name_out(k)].reshape(-1) for k in range(mapped.n_out())]
    for start in range(0, n, width):
        part = samples[start : start + width]
        x[: len(part)] = part
        x[len(part) :] = part[-1]  # the last chunk's spare copies repeat its last sample
        evaluate()
        for out, res in zip(outputs, results, strict=True):
            out[start : start + len(part)] = res[: len(part)]
    return outputs
