"""An interpolating spline through points, reparametrised by arc length."""

from __future__ import annotations

import csv
import itertools
import math
from bisect import bisect_left, bisect_right
from pathlib import Path
from typing import Literal

import numpy as np
from scipy.interpolate import make_interp_spline

from .._linalg3 import dot
from ..exceptions import InvalidParameter
from ..schema import PathSection, Vector3, register
from .base import Curve, check_lengths

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
MAX_DEPTH = 16
"""Halvings of one knot interval for the arc length (a piece of 1/65536 of it)."""
MAX_PIECES = 20_000
"""The most quadrature pieces a spline may need (a bound on the time to build it)."""


class _Taylor:
    """g and its derivatives at one u on Python floats: each polynomial piece of a B-spline as
    Taylor coefficients at its left knot, evaluated by Horner's scheme (a scipy BSpline call
    costs about 4 us; the controller asks for several orders a step)."""

    def __init__(self, bspline):
        t, k = bspline.t, bspline.k
        self.k = k
        self.breaks: list[float] = []
        self.pieces: list[list[list[tuple[float, ...]]]] = []  # [piece][order][coordinate]
        for j in range(len(t) - 1):
            if not t[j] < t[j + 1]:
                continue
            a = [bspline(t[j], m) / math.factorial(m) for m in range(k + 1)]  # Taylor at t_j
            orders = []
            for m in range(k + 1):
                # d^m/dx^m of sum_i a_i x^i = sum_{i >= m} a_i i!/(i - m)! x^(i - m)
                scaled = [a[i] * math.perm(i, m) for i in range(m, k + 1)]  # i!/(i - m)!
                orders.append([tuple(float(c[d]) for c in reversed(scaled)) for d in range(3)])
            self.breaks.append(float(t[j]))
            self.pieces.append(orders)

    def __call__(self, u: float, order: int) -> list[list[float]]:
        """[g(u), g'(u), ..., g^(order)(u)] as 3-lists (zeros beyond the degree)."""
        i = min(max(bisect_right(self.breaks, u) - 1, 0), len(self.breaks) - 1)
        x = u - self.breaks[i]
        out = []
        for orders in self.pieces[i][: order + 1]:
            vec = []
            for coefs in orders:
                acc = 0.0
                for c in coefs:
                    acc = acc * x + c
                vec.append(acc)
            out.append(vec)
        out.extend([[0.0, 0.0, 0.0]] * (order + 1 - len(out)))
        return out


class Spline(Curve):
    """A spline g(u) through ``points`` (chord-length parameter u), by arc length s.

    Degree 5 (C4: the torsion and its rate exist) with at least 6 points, else degree 3.
    s(u) = int |g'| du is computed per knot interval by 16-point Gauss-Legendre quadrature
    (exact to round-off for these smooth pieces) and inverted by Newton's method, so r(s) is
    accurate to ~1e-12 relative (intervals are subdivided until the rule agrees with itself on
    halves to 1e-14). Derivatives by s follow from the chain rule with
    u' = h(u) = 1 / |g'(u)| (see the method :meth:`_derivatives`).

    Args:
        points: N x 3 points [m], N >= 4, consecutive points distinct.
    """

    def __init__(self, points):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4 or not np.all(np.isfinite(pts)):
            raise InvalidParameter(
                f"points: expected at least 4 points of 3 finite coordinates, got shape {pts.shape}"
            )
        check_lengths("points", pts)
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(chords <= 1e-12):
            raise InvalidParameter("points: consecutive points must differ")
        self.points = pts
        u = np.concatenate(([0.0], np.cumsum(chords)))
        self.degree = 5 if len(pts) >= 6 else 3
        self._g = make_interp_spline(u, pts, k=self.degree)
        self._taylor = _Taylor(self._g)
        # sub-intervals on which one Gauss-Legendre rule is exact to round-off: where the speed
        # |g'| nearly vanishes (the spline overshoots) its square root bends sharply
        knots, lengths = [u[0]], []
        for a, b in itertools.pairwise(u):
            self._subdivide(a, b, knots, lengths)
        self._knots = np.array(knots)
        self._s_knots = np.concatenate(([0.0], np.cumsum(lengths)))
        self._knot_list, self._s_knot_list = self._knots.tolist(), self._s_knots.tolist()
        self.s_min, self.s_max = 0.0, float(self._s_knots[-1])
        self._cache: dict[float, float] = {}
        self._last: tuple | None = None  # (interval, s, u, |g'(u)|) of the last u(s)
        self.projection_window = max(self.s_max / 4, 1.0)

    @classmethod
    def from_csv(cls, path: str | Path) -> Spline:
        """Points from a CSV file of x, y, z rows [m] (a header row is skipped)."""
        path = Path(path)
        if not path.is_file():
            raise InvalidParameter(f"points: CSV file {str(path)!r} not found")
        rows = []
        with path.open(newline="") as f:
            for i, row in enumerate(csv.reader(f)):
                if not row or row[0].strip().startswith("#"):
                    continue
                try:
                    rows.append([float(x) for x in row[:3]])
                except ValueError:
                    if i == 0:
                        continue  # header
                    raise InvalidParameter(
                        f"{path}: row {i + 1} is not three numbers: {row}"
                    ) from None
        return cls(rows)

    def _speed(self, u):
        return np.linalg.norm(self._g(u, 1), axis=-1)

    def _quad(self, a: float, b: float) -> float:
        x = 0.5 * (b - a) * _GL_X + 0.5 * (a + b)
        return float(0.5 * (b - a) * np.dot(_GL_W, self._speed(x)))

    def _subdivide(self, a: float, b: float, knots: list, lengths: list, depth: int = 0) -> None:
        whole = self._quad(a, b)
        m = 0.5 * (a + b)
        left, right = self._quad(a, m), self._quad(m, b)
        if abs(left + right - whole) <= 1e-14 * max(whole, 1e-300) or depth >= MAX_DEPTH:
            knots.append(b)
            lengths.append(whole)
            if len(knots) > MAX_PIECES:
                raise InvalidParameter(
                    f"points: the arc length needs more than {MAX_PIECES} pieces of quadrature "
                    "(points very uneven in spacing, where the spline overshoots); space the "
                    "points more evenly"
                )
            return
        self._subdivide(a, m, knots, lengths, depth + 1)
        self._subdivide(m, b, knots, lengths, depth + 1)

    def parameter(self, s: float) -> float:
        """u(s), by Newton's method on s(u) - s with s'(u) = |g'(u)|; the last few values are
        kept (the controller evaluates the path several times at the same s per step)."""
        cache = self._cache
        u = cache.get(s)
        if u is None:
            if len(cache) > 64:
                cache.clear()
            u = cache[s] = self._parameter(s)
        return u

    def _parameter(self, s: float) -> float:
        knots, s_knots = self._knot_list, self._s_knot_list
        i = min(max(bisect_left(s_knots, s) - 1, 0), len(knots) - 2)
        u0, u1 = knots[i], knots[i + 1]
        s0, s1 = s_knots[i], s_knots[i + 1]
        taylor = self._taylor
        last = self._last
        if last is not None and last[0] == i:  # first-order step from the last value found
            u = last[2] + (s - last[1]) / last[3]
        else:
            u = u0 + (u1 - u0) * (s - s0) / (s1 - s0)
        for _ in range(30):
            g1 = taylor(u, 1)[1]
            speed = math.sqrt(dot(g1, g1))  # |g'(u)|
            step = (s0 + self._quad(u0, u) - s) / speed
            u -= step
            if abs(step) < 1e-14 * max(1.0, abs(u)):
                break
        self._last = (i, s, u, speed)
        return u

    def _derivatives(self, s: float, order: int) -> list[np.ndarray]:
        return [np.array(d) for d in self._derivative_lists(s, order)]

    def _derivative_lists(self, s: float, order: int) -> list[list[float]]:
        """[r, r', ..., r^(order)] by arc length as 3-lists of floats, by Faa di Bruno with
        u_1 = h, u_2 = h_u h, u_3 = (h_uu h + h_u^2) h, u_4 = h (h_uuu h^2 + 4 h h_u h_uu +
        h_u^3), h = P^(-1/2), P = g_u . g_u; only the orders asked for are evaluated."""
        g0, g1, g2, g3, g4 = self._taylor(self.parameter(s), max(order, 1)) + [None] * (
            4 - max(order, 1)
        )
        out = [g0]
        if order == 0:
            return out
        P = dot(g1, g1)
        h = P**-0.5
        out.append([h * x for x in g1])
        if order == 1:
            return out
        Pu = 2 * dot(g1, g2)
        hu = -0.5 * P**-1.5 * Pu
        u1, u2 = h, hu * h
        out.append([b * u1**2 + a * u2 for a, b in zip(g1, g2, strict=True)])
        if order == 2:
            return out
        Puu = 2 * (dot(g2, g2) + dot(g1, g3))
        huu = 0.75 * P**-2.5 * Pu**2 - 0.5 * P**-1.5 * Puu
        u3 = (huu * h + hu**2) * h
        out.append(
            [c * u1**3 + 3 * b * u1 * u2 + a * u3 for a, b, c in zip(g1, g2, g3, strict=True)]
        )
        if order == 3:
            return out
        Puuu = 2 * (3 * dot(g2, g3) + dot(g1, g4))
        huuu = -15 / 8 * P**-3.5 * Pu**3 + 9 / 4 * P**-2.5 * Pu * Puu - 0.5 * P**-1.5 * Puuu
        u4 = h * (huuu * h**2 + 4 * h * hu * huu + hu**3)
        out.append(
            [
                e * u1**4 + 6 * c * u1**2 * u2 + b * (3 * u2**2 + 4 * u1 * u3) + a * u4
                for a, b, c, e in zip(g1, g2, g3, g4, strict=True)
            ]
        )
        return out

    def __repr__(self) -> str:
        return f"Spline({len(self.points)} points, degree {self.degree}, length {self.s_max:.4g} m)"


class SplinePath(PathSection):
    """``path.kind: spline``: an interpolating spline through points (a list, or a CSV file of
    x, y, z rows, relative to the config's folder)."""

    kind: Literal["spline"]
    points: list[Vector3] | str


def _build_spline(c: SplinePath, ctx) -> Spline:
    if not isinstance(c.points, str):
        return Spline(c.points)
    path = Path(c.points)
    path = (path if path.is_absolute() else ctx.base_dir / path).resolve()
    c.points = str(path)  # the resolved config names the file read
    return Spline.from_csv(path)


register("path", SplinePath, _build_spline)
