"""Functions of arc length given by a table, as B-splines that CasADi evaluates, differentiates
and generates as C (a spline's r(s), a parallel-transport frame's normal)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np
from scipy.interpolate import make_interp_spline

DEGREE = 5
"""Quintic: C4, so that a frame's torsion and its rate exist."""


def tabulated(name: str, grid: np.ndarray, values: np.ndarray) -> Callable[[Any], Any]:
    """f(s): the quintic interpolating B-spline through ``values`` (N x m) at the increasing
    ``grid`` (N values of s), as a function of a CasADi SX expression s. It is one call node
    in the expression graph (its tables are not copied into every use), differentiable to any
    order by CasADi and generated as C with the rest."""
    grid = np.asarray(grid, dtype=float)
    values = np.asarray(values, dtype=float)
    bspline = make_interp_spline(grid, values, k=DEGREE)
    x = ca.MX.sym("s")
    out = ca.bspline(x, ca.DM(bspline.c.T), [bspline.t.tolist()], [DEGREE], values.shape[1], {})
    function = ca.Function(name, [x], [out], {"never_inline": True})
    return lambda s: function.call([s], False, True)[0]
