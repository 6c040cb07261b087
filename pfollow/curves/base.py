"""The curve interface: a smooth 3-D path r(s) parametrised by arc length s [m].

A path frame at s is an orthonormal basis Q(s) = [T, U1, U2] (columns) with T = dr/ds, moving
as dQ/ds = Q Omega(s) with the skew matrix

    Omega = [[0, -k_a, -k_b],
             [k_a, 0, -k_c],
             [k_b, k_c, 0]].

For the Serret-Frenet frame (paper eqs. 7-11) U1 = N, U2 = B and (k_a, k_b, k_c) = (c, 0, tau),
so T' = c N, N' = -c T + tau B, B' = -tau N. (The paper writes eq. 10 as dQ/ds = Q K with K
acting on the stacked rows T, N, B; with Q's columns the matrix is K^T = Omega.)
"""

from __future__ import annotations

import math
from abc import ABC
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from .._linalg3 import cross, dot
from ..exceptions import InvalidParameter, NoSymbolicForm


class PathPoint(NamedTuple):
    """The path and its moving frame at one arc length."""

    s: float
    """Arc length [m]."""
    position: np.ndarray
    """r(s) in the world frame [m]."""
    rotation: np.ndarray
    """Q(s) = [T, U1, U2] as columns; [T, N, B] for Serret-Frenet."""
    curvatures: tuple[float, float, float]
    """(k_a, k_b, k_c) of Omega [1/m]; (c, 0, tau) for Serret-Frenet."""
    curvature_rates: tuple[float, float, float]
    """d/ds of ``curvatures`` [1/m^2]."""


class Curve(ABC):  # noqa: B024 - a subclass gives expression() or _derivatives()
    """A smooth curve r(s) by arc length s on [s_min, s_max] (either end may be infinite).

    Subclasses give r(s) as a CasADi expression (:meth:`expression`): both engines then
    follow it, its derivatives, frame and frame rates by automatic differentiation; they may
    also override :meth:`_derivatives` with a closed form for speed. Beyond a finite end the curve
    is extended along its end tangent (a straight line, frame held, curvatures zero), so that
    the orthogonal projection of a tool that overshoots the end still exists and the path
    coordinates stay exact there.
    """

    s_min: float = -math.inf
    s_max: float = math.inf
    _ad_derivatives: ca.Function | None = None
    """The derivatives of :meth:`expression`, built on first use by :meth:`_derivatives`."""
    projection_window: float = 10.0
    """Half-width [m] of arc length searched around a hint when Newton's method fails."""

    def _derivatives(self, s: float, order: int) -> list[np.ndarray]:
        """[r, r', ..., r^(order)] at s in [s_min, s_max], by arc length (|r'| = 1).

        By default, from :meth:`expression` by automatic differentiation (one CasADi
        function, evaluated numerically): a curve given only by r(s) runs on both engines.
        Curves with a closed form override it for speed."""
        if self._ad_derivatives is None:
            if type(self).expression is Curve.expression:
                raise TypeError(
                    f"{type(self).__name__} defines neither expression(s) (r(s) as a CasADi "
                    "expression) nor _derivatives(s, order): a curve needs one of them"
                )
            sym = ca.SX.sym("s")
            out = [self.expression(sym)]
            for _ in range(AD_ORDER):
                out.append(ca.jacobian(out[-1], sym))
            self._ad_derivatives = ca.Function("pfollow_curve_derivatives", [sym], out)
        values = self._ad_derivatives(float(s))
        out = [np.asarray(values[k], dtype=float).ravel() for k in range(min(order, AD_ORDER) + 1)]
        return out + [np.zeros(3)] * (order - AD_ORDER)

    def _derivative_lists(self, s: float, order: int) -> list[list[float]]:
        """:meth:`_derivatives` as lists of floats; curves that compute on floats override it
        (and build :meth:`_derivatives` from it)."""
        return [d.tolist() for d in self._derivatives(s, order)]

    @property
    def length(self) -> float:
        """s_max - s_min [m] (inf for an unbounded curve)."""
        return self.s_max - self.s_min

    def _end(self, s: float) -> float | None:
        """The end s is beyond, or None inside the curve."""
        if s > self.s_max:
            return self.s_max
        if s < self.s_min:
            return self.s_min
        return None

    def derivatives(self, s: float, order: int) -> list[np.ndarray]:
        """[r, r', ..., r^(order)] at s, derivatives by arc length (so |r'| = 1)."""
        end = self._end(s)
        if end is None:
            return self._derivatives(s, order)
        r, t = self._derivatives(end, 1)
        return [r + (s - end) * t, t] + [np.zeros(3)] * (order - 1)

    def projection_terms(self, s: float) -> tuple[tuple, tuple, tuple]:
        """(r, r', r'') at s as tuples of floats, for the projection's Newton iterations.

        Curves with a closed form override this to avoid array allocations in the hot loop.
        """
        if self._end(s) is None:
            return tuple(tuple(d) for d in self._derivative_lists(s, 2))
        r, d1, d2 = self.derivatives(s, 2)
        return tuple(r.tolist()), tuple(d1.tolist()), tuple(d2.tolist())

    def frame_rows(self, s: float) -> tuple[tuple, tuple, tuple, tuple]:
        """(r, rows of Q, curvatures, curvature rates) at s, as floats: :meth:`frame` without
        arrays, for the controller's hot loop. Curves with a closed form override it."""
        pt = self.frame(s)
        rows = tuple(tuple(row) for row in pt.rotation.tolist())
        return tuple(pt.position.tolist()), rows, pt.curvatures, pt.curvature_rates

    def position(self, s: float) -> np.ndarray:
        """r(s) [m]."""
        return self.derivatives(s, 0)[0]

    def frame(self, s: float) -> PathPoint:
        """The path frame at s: Serret-Frenet here; frame wrappers override :meth:`_frame`.

        Beyond a finite end: the end frame, moved along the tangent, with zero curvatures.
        """
        end = self._end(s)
        if end is not None:
            pt = self._frame(end)
            zero = (0.0, 0.0, 0.0)
            return PathPoint(float(s), self.position(s), pt.rotation, zero, zero)
        return self._frame(s)

    def _frame(self, s: float) -> PathPoint:
        """The Serret-Frenet frame at s in the domain (eqs. 7-9), from r' ... r''''.

        c = |r''|, N = r''/c, B = T x N, tau = (T x r'', r''')/c^2 (eq. 9),
        dc/ds = (r'', r''')/c, dtau/ds = (T x r'', r'''')/c^2 - 2 tau c'/c.
        """
        r, d1, d2, d3, d4 = self._derivative_lists(s, 4)  # 3-vector algebra on floats
        c = math.sqrt(dot(d2, d2))
        if c <= FRENET_MIN_CURVATURE:
            raise InvalidParameter(
                f"frame: the Serret-Frenet frame is undefined at s = {s:g} m, where the "
                "curvature is zero (a straight piece or an inflection point); use "
                "path.frame: parallel"
            )
        n = (d2[0] / c, d2[1] / c, d2[2] / c)
        b = cross(d1, n)
        txd2 = cross(d1, d2)
        tau = dot(txd2, d3) / c**2
        dc = dot(d2, d3) / c
        dtau = dot(txd2, d4) / c**2 - 2.0 * tau * dc / c
        rotation = np.array(list(zip(d1, n, b, strict=True)))
        return PathPoint(float(s), np.array(r), rotation, (c, 0.0, tau), (dc, 0.0, dtau))

    # ------------------------------------------------------------ symbolic form
    def expression(self, s: Any) -> Any:
        """r(s) on [s_min, s_max] as a CasADi 3-vector of the SX symbol s, by arc length.
        Curves without one raise :class:`NoSymbolicForm` (the compiled engine cannot run
        them); the frame and its rates follow from it by automatic differentiation."""
        raise NoSymbolicForm(self)

    def symbolic_derivatives(self, s: Any, order: int) -> list:
        """[r, dr/ds, ..., d^order r/ds^order] as CasADi expressions, by automatic
        differentiation of :meth:`expression`, extended along the end tangents beyond a
        finite end (as :meth:`derivatives`)."""
        out = [self.expression(s)]
        for _ in range(order):
            out.append(ca.jacobian(out[-1], s))
        for end, past in ((self.s_max, s > self.s_max), (self.s_min, s < self.s_min)):
            if math.isfinite(end):
                r_end, t_end = (ca.substitute(d, s, end) for d in out[:2])
                ext = [r_end + (s - end) * t_end, t_end] + [ca.DM.zeros(3)] * (order - 1)
                out = [ca.if_else(past, e, d) for e, d in zip(ext, out, strict=True)]
        return out

    def symbolic_frame(self, s: Any) -> PathPoint:
        """:meth:`frame` as CasADi expressions of the SX symbol s: the Serret-Frenet frame
        (eqs. 7-9) from the derivatives d1, d2, d3 of r(s): c = |d2|, N = d2/c, B = T x N,
        tau = (T x d2, d3)/c^2. Curvature rates by automatic differentiation in s."""
        # beyond a finite end, as frame(): the end's frame, moved along its tangent, with
        # zero curvatures (the extension's own d2 = 0 has no normal)
        inside = s
        if math.isfinite(self.s_min):
            inside = ca.fmax(inside, self.s_min)
        if math.isfinite(self.s_max):
            inside = ca.fmin(inside, self.s_max)
        r = self.symbolic_derivatives(s, 1)[0]
        d = [self.expression(s)]
        for _ in range(3):
            d.append(ca.jacobian(d[-1], s))
        d1, d2, d3 = (ca.substitute(x, s, inside) for x in d[1:])
        c = ca.norm_2(d2)
        n = d2 / c
        tau = ca.dot(ca.cross(d1, d2), d3) / c**2
        rotation = ca.horzcat(d1, n, ca.cross(d1, n))
        beyond = ca.logic_or(s < self.s_min, s > self.s_max)
        k = (ca.if_else(beyond, 0.0, c), ca.SX(0.0), ca.if_else(beyond, 0.0, tau))
        dk = tuple(ca.jacobian(x, s) for x in k)
        return PathPoint(s, r, rotation, k, dk)

    def check_frame(self, samples: int = 400) -> None:
        """Raise :class:`InvalidParameter` if the frame is undefined somewhere on the curve
        (sampled; an unbounded curve is sampled over one projection window about 0)."""
        lo = self.s_min if math.isfinite(self.s_min) else -self.projection_window
        hi = self.s_max if math.isfinite(self.s_max) else self.projection_window
        for s in np.linspace(lo, hi, samples):
            self._frame(float(s))


MAX_LENGTH = 1e6
"""The largest coordinate or size of a path [m]: a thousand kilometres, far beyond any arm,
and far below where squares of lengths overflow."""


def check_lengths(name: str, values, positive: bool = False) -> np.ndarray:
    """``values`` [m] as an array; refused (:class:`InvalidParameter` naming ``name``) unless
    finite, at most :data:`MAX_LENGTH` in magnitude (and > 0 if ``positive``)."""
    arr = np.asarray(values, dtype=float)
    bad = ~np.isfinite(arr) | (np.abs(arr) > MAX_LENGTH) | ((arr <= 0.0) if positive else False)
    if np.any(bad):
        worst = float(arr[bad].flat[0])
        shown = f"{worst:g}" if arr.ndim == 0 else f"a coordinate of {worst:g}"
        rule = "> 0, " if positive else ""
        raise InvalidParameter(
            f"{name}: {shown} must be {rule}finite and at most {MAX_LENGTH:g} m in magnitude"
        )
    return arr


AD_ORDER = 4
"""The highest derivative of r(s) the frame needs (the rate of the torsion)."""

FRENET_MIN_CURVATURE = 1e-9
"""Below this curvature [1/m] the Serret-Frenet frame is treated as undefined."""
