"""The numbers of a configuration in the stages' expressions: baked in, or lifted to inputs.

A stage writes a gain, a torque limit or an inertial parameter into its expression as
``constant(self.Kd, "Kd")``. Outside :func:`lift_constants` that is ``ca.DM(self.Kd)``: the
number is baked into the traced function. Inside it, the same call returns a symbol with the
value's shape and zero pattern (its zeros stay literal zeros, so the expression has the same
structure and nearly the same cost) and records the value: the engine makes the symbols one
more input of the traced function and passes the values at run time. Generated code then
depends on the configuration's structure, not on its numbers, so a sweep over gains, payloads
or limits compiles once (docs/sweeps.md).

The same value object read twice in one trace (``arm.parameters`` in each of RK4's four
slopes) is one symbol, so nothing is duplicated. Curves, timing laws and tolerances stay
baked in: they shape the expression (a spline's table, a Newton step) more than they scale it.
"""

from __future__ import annotations

import contextvars
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

import casadi as ca
import numpy as np


class LiftedConstants:
    """The constants one trace lifted: their symbols, names and values, in lifting order."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self._symbols: list[ca.SX] = []
        self._values: list[np.ndarray] = []
        self._seen: dict[tuple[str, int], tuple[ca.SX, object]] = {}
        """(name, id of the value) -> (what :meth:`lift` returned, the value object, kept so
        that its id stays unique)."""

    def lift(self, value, name: str) -> ca.SX:
        key = (name, id(value))
        if key in self._seen:
            return self._seen[key][0]
        sparse = ca.sparsify(ca.DM(np.asarray(value, dtype=float)))
        symbol = ca.SX.sym(name, sparse.sparsity())
        self.names.append(name)
        self._symbols.append(symbol)
        self._values.append(np.asarray(sparse.nonzeros(), dtype=float))
        out = ca.densify(symbol)
        self._seen[key] = (out, value)
        return out

    def value_of(self, expr) -> np.ndarray | None:
        """The value of ``expr`` if it is one of the lifted constants (as :func:`constant`
        returned it), else None."""
        for out, value in self._seen.values():
            if ca.is_equal(ca.SX(expr), out, 1):
                return np.asarray(value, dtype=float)
        return None

    @property
    def symbols(self) -> ca.SX:
        """Every lifted entry as one column (the traced function's extra input)."""
        entries: list[Any] = [x for s in self._symbols for x in s.nonzeros()]
        return ca.vertcat(*entries) if entries else ca.SX(0, 1)

    @property
    def entry_names(self) -> list[str]:
        """A name for each entry of :attr:`symbols`: the constant's name, with the entry's
        index for a vector (``Ks[2]``) and its row and column for a matrix (``Kd[1,1]``)."""
        names = []
        for name, symbol in zip(self.names, self._symbols, strict=True):
            rows, cols = symbol.sparsity().get_triplet()
            for r, c in zip(rows, cols, strict=True):
                if symbol.numel() == 1:
                    names.append(name)
                elif symbol.size2() == 1:
                    names.append(f"{name}[{r}]")
                else:
                    names.append(f"{name}[{r},{c}]")
        return names

    @property
    def values(self) -> np.ndarray:
        """The numbers of :attr:`symbols`, in the same order."""
        parts = [v for v in self._values if v.size]
        return np.concatenate(parts) if parts else np.zeros(0)


_ACTIVE: contextvars.ContextVar[LiftedConstants | None] = contextvars.ContextVar(
    "pfollow_lifted_constants", default=None
)


def constant(value, name: str):
    """``value`` (a number, vector or matrix) in a traced expression: ``ca.DM(value)``, or
    inside :func:`lift_constants` a symbol of the same shape and zero pattern whose value the
    engine passes at run time. ``name`` says what it is (for example ``Kd``)."""
    lifted = _ACTIVE.get()
    if lifted is None:
        return ca.DM(np.asarray(value, dtype=float))
    return lifted.lift(value, name)


def lifted_value(expr) -> np.ndarray | None:
    """Inside :func:`lift_constants`, the value of ``expr`` if it is a lifted constant; else
    (or outside) None. An arm that measures quantities for known parameters (the pinocchio
    engine's) uses it to recognise the model's own parameters once they are lifted."""
    lifted = _ACTIVE.get()
    return None if lifted is None else lifted.value_of(expr)


@contextmanager
def lift_constants() -> Iterator[LiftedConstants]:
    """Within this block :func:`constant` lifts values to symbols; yields the record of
    them. Blocks do not nest: an inner block records into its own record."""
    lifted = LiftedConstants()
    token = _ACTIVE.set(lifted)
    try:
        yield lifted
    finally:
        _ACTIVE.reset(token)
