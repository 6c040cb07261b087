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
from abc import ABC, abstractmethod
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from ...exceptions import InvalidParameter


class PathPoint(NamedTuple):
    """The path and its moving frame at one arc length, as numbers (floats, numpy arrays) or
    as CasADi expressions (a curve's ``point``): the fields are typed ``Any`` for that."""

    s: Any
    """Arc length [m]."""
    position: Any
    """r(s) in the world frame [m], 3 values."""
    rotation: Any
    """Q(s) = [T, U1, U2] as columns (3 x 3); [T, N, B] for Serret-Frenet."""
    curvatures: tuple[Any, Any, Any]
    """(k_a, k_b, k_c) of Omega [1/m]; (c, 0, tau) for Serret-Frenet."""
    curvature_rates: tuple[Any, Any, Any]
    """d/ds of ``curvatures`` [1/m^2]."""


class Curve(ABC):
    """A smooth curve r(s) by arc length s on [s_min, s_max] (either end may be infinite).

    A subclass gives r(s) as a CasADi expression (:meth:`expression`), and nothing else:
    its derivatives, its frame and the frame's rates follow by automatic differentiation,
    and the numbers (:meth:`derivatives`, :meth:`frame`) are those expressions evaluated.
    Both engines follow the same expressions. Beyond a finite end the curve is extended
    along its end tangent (a straight line, frame held, curvatures zero), so that the
    orthogonal projection of a tool that overshoots the end still exists and the path
    coordinates stay exact there.
    """

    s_min: float = -math.inf
    s_max: float = math.inf
    projection_window: float = 10.0
    """Half-width [m] of arc length searched around a hint when Newton's method fails."""
    frenet: bool = True
    """Whether :meth:`frame` is the Serret-Frenet frame (undefined where r'' = 0)."""
    unit_speed: bool = True
    """Whether :meth:`expression` has |dr/ds| = 1 to round-off. A tabulated curve
    (:class:`~pfollow.path.curves.Spline`, 1 +- 1e-8) sets it False, and its frame is computed
    in the form that holds for any speed (a few more operations per evaluation)."""
    _numeric: dict | None = None
    """The evaluated expressions (CasADi functions), built on first use."""

    @abstractmethod
    def expression(self, s: Any) -> Any:
        """r(s) [m] on [s_min, s_max] as a CasADi 3-vector of the SX symbol s, by arc length
        (|dr/ds| = 1)."""

    @property
    def length(self) -> float:
        """s_max - s_min [m] (inf for an unbounded curve)."""
        return self.s_max - self.s_min

    def _function(self, name: str) -> ca.Function:
        if self._numeric is None:
            self._numeric = {}
        if name not in self._numeric:
            sym = ca.SX.sym("s")
            if name == "derivatives":
                outs = self.symbolic_derivatives(sym, AD_ORDER)
            else:
                pt = self.symbolic_frame(sym)
                outs = [
                    pt.position, pt.rotation, ca.vertcat(*pt.curvatures),
                    ca.vertcat(*pt.curvature_rates),
                ]  # fmt: skip
            self._numeric[name] = ca.Function(f"pfollow_curve_{name}", [sym], outs)
        return self._numeric[name]

    def derivatives(self, s: float, order: int) -> list[np.ndarray]:
        """[r, r', ..., r^(order)] at s [m, 1, 1/m, ...], derivatives by arc length."""
        values = self._function("derivatives")(float(s))
        out = [np.asarray(values[k], dtype=float).ravel() for k in range(min(order, AD_ORDER) + 1)]
        return out + [np.zeros(3)] * (order - AD_ORDER)

    def derivatives_at(self, s: np.ndarray, order: int) -> list[np.ndarray]:
        """[r, ..., r^(order)] at every arc length of the array s, as (len(s), 3) arrays
        (one vectorised evaluation)."""
        s = np.asarray(s, dtype=float).ravel()
        if not len(s):
            return [np.zeros((0, 3)) for _ in range(order + 1)]
        values = self._function("derivatives").map(len(s))(s[None, :])
        return [np.asarray(values[k], dtype=float).T for k in range(order + 1)]

    def position(self, s: float) -> np.ndarray:
        """r(s) [m]."""
        return self.derivatives(s, 0)[0]

    def frame(self, s: float) -> PathPoint:
        """The path frame at s (:meth:`symbolic_frame`, evaluated). Raises
        :class:`InvalidParameter` where the Serret-Frenet frame is undefined."""
        r, Q, k, dk = (np.asarray(x, dtype=float) for x in self._function("frame")(float(s)))
        inside = self.s_min <= s <= self.s_max
        if self.frenet and inside and not k[0] > FRENET_MIN_CURVATURE:
            raise InvalidParameter(
                f"the Serret-Frenet frame is undefined at s = {s:g} m, where the "
                "curvature is zero (a straight piece or an inflection point); use "
                "path.frame: parallel",
                name="frame",
            )
        return PathPoint(float(s), r.ravel(), Q, tuple(k.ravel()), tuple(dk.ravel()))

    def symbolic_derivatives(self, s: Any, order: int) -> list:
        """[r, dr/ds, ..., d^order r/ds^order] as CasADi expressions, by automatic
        differentiation of :meth:`expression`, extended along the end tangents beyond a
        finite end."""
        out = [self.expression(s)]
        for _ in range(order):
            out.append(ca.jacobian(out[-1], s))
        for end, past in ((self.s_max, s > self.s_max), (self.s_min, s < self.s_min)):
            if math.isfinite(end):
                r_end, t_end = (ca.substitute(d, s, end) for d in out[:2])
                ext = [r_end + (s - end) * t_end, t_end] + [ca.DM.zeros(3)] * (order - 1)
                out = [ca.if_else(past, e, d) for e, d in zip(ext, out, strict=True)]
        return out

    def inside(self, s: Any) -> Any:
        """s clamped to [s_min, s_max] (a CasADi expression)."""
        if math.isfinite(self.s_min):
            s = ca.fmax(s, self.s_min)
        if math.isfinite(self.s_max):
            s = ca.fmin(s, self.s_max)
        return s

    def frame_terms(self, s: Any) -> tuple:
        """(r, d1, d2, d3) for a frame at the SX symbol s: r(s) extended beyond a finite end
        (:meth:`symbolic_derivatives`), and dr/ds, d2r/ds2, d3r/ds3 at s clamped to
        [s_min, s_max] (:meth:`inside`), where the frame beyond an end is taken."""
        r = self.symbolic_derivatives(s, 1)[0]
        d = [self.expression(s)]
        for _ in range(3):
            d.append(ca.jacobian(d[-1], s))
        inside = self.inside(s)
        return (r, *(ca.substitute(x, s, inside) for x in d[1:]))

    def symbolic_frame(self, s: Any) -> PathPoint:
        """The path frame at s as CasADi expressions of the SX symbol s: here the
        Serret-Frenet frame (eqs. 7-9) from the derivatives d1, d2, d3 of r(s): T = d1,
        c = |d2|, N = d2 / c, B = T x N, tau = (d1 x d2, d3) / c^2 by arc length; without
        :attr:`unit_speed`, the form that holds for any speed: T = d1/|d1|,
        B = d1 x d2 / |d1 x d2|, N = B x T, c = |d1 x d2| / |d1|^3,
        tau = (d1 x d2, d3) / |d1 x d2|^2. The curvature rates by
        automatic differentiation in s. Frame wrappers override it. Beyond a finite end: the
        end's frame, moved along its tangent, with zero curvatures (the extension's own
        d2 = 0 has no normal)."""
        r, d1, d2, d3 = self.frame_terms(s)
        cross = ca.cross(d1, d2)
        if self.unit_speed:  # T = d1, c = |d2|, N = d2 / c, B = T x N
            c = ca.norm_2(d2)
            T, N = d1, d2 / c
            B = ca.cross(T, N)
            tau = ca.dot(cross, d3) / c**2
        else:
            speed, area = ca.norm_2(d1), ca.norm_2(cross)
            T, B = d1 / speed, cross / area
            N = ca.cross(B, T)
            c = area / speed**3
            tau = ca.dot(cross, d3) / area**2
        rotation = ca.horzcat(T, N, B)
        beyond = ca.logic_or(s < self.s_min, s > self.s_max)
        k = (ca.if_else(beyond, 0.0, c), ca.SX(0.0), ca.if_else(beyond, 0.0, tau))
        dk0, dk1, dk2 = (ca.jacobian(x, s) for x in k)
        return PathPoint(s, r, rotation, k, (dk0, dk1, dk2))

    def check_frame(self, samples: int = 400) -> None:
        """Raise :class:`InvalidParameter` if the frame is undefined somewhere on the curve
        (sampled; an unbounded curve is sampled over one projection window about 0)."""
        lo = self.s_min if math.isfinite(self.s_min) else -self.projection_window
        hi = self.s_max if math.isfinite(self.s_max) else self.projection_window
        if not self.frenet:
            return
        s = np.linspace(lo, hi, samples)
        curvature = np.asarray(self._function("frame").map(samples)(s[None, :])[2], float)[0]
        inside = (self.s_min <= s) & (s <= self.s_max)
        for at in s[inside & ~(curvature > FRENET_MIN_CURVATURE)][:1]:
            self.frame(float(at))  # raises, as at that point alone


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
            f"{shown} must be {rule}finite and at most {MAX_LENGTH:g} m in magnitude", name=name
        )
    return arr


AD_ORDER = 4
"""The highest derivative of r(s) the frame needs (the rate of the torsion)."""

FRENET_MIN_CURVATURE = 1e-9
"""Below this curvature [1/m] the Serret-Frenet frame is treated as undefined."""
