"""Functions given by a table, as B-splines that CasADi evaluates, differentiates
and generates as C (a spline's r(s), a parallel-transport frame's normal)."""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import casadi as ca
import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import BSpline

DEGREE = 5
"""Quintic: C4, so that a frame's torsion and its rate exist."""


def tabulated(name: str, grid: np.ndarray, values: np.ndarray) -> Callable[[Any], Any]:
    """f(s): the quintic interpolating B-spline through ``values`` (N x m) at the increasing
    ``grid`` (N values of s), as a function of a CasADi SX expression s (:func:`bspline`)."""
    grid = np.asarray(grid, dtype=float)
    values = np.asarray(values, dtype=float)
    from scipy.interpolate import make_interp_spline  # deferred, start-up: scipy.interpolate

    return bspline(name, make_interp_spline(grid, values, k=DEGREE))


def bspline(name: str, spline: BSpline) -> Callable[[Any], Any]:
    """A scipy B-spline (values of one or more dimensions) as a function of a CasADi SX
    expression. It is one call node in the expression graph (its tables are not copied into
    every use), differentiable to any order by CasADi and generated as C with the rest."""
    c = np.asarray(spline.c, dtype=float)
    c = c.reshape(len(c), -1)
    x = ca.MX.sym("x")
    out = ca.bspline(x, ca.DM(c.T), [np.asarray(spline.t, float).tolist()], [int(spline.k)],
                     c.shape[1], {})  # fmt: skip
    function = ca.Function(name, [x], [out], {"never_inline": True})
    return lambda s: function.call([s], False, True)[0]
