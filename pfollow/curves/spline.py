"""An interpolating spline through points, reparametrised by arc length."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path

import numpy as np
from scipy.interpolate import make_interp_spline

from ..exceptions import InvalidParameter
from .base import Curve

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)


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
                "path.points: expected at least 4 points of 3 finite coordinates, "
                f"got shape {pts.shape}"
            )
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(chords <= 1e-12):
            raise InvalidParameter("path.points: consecutive points must differ")
        self.points = pts
        u = np.concatenate(([0.0], np.cumsum(chords)))
        self.degree = 5 if len(pts) >= 6 else 3
        self._g = make_interp_spline(u, pts, k=self.degree)
        # sub-intervals on which one Gauss-Legendre rule is exact to round-off: where the speed
        # |g'| nearly vanishes (the spline overshoots) its square root bends sharply
        knots, lengths = [u[0]], []
        for a, b in itertools.pairwise(u):
            self._subdivide(a, b, knots, lengths)
        self._knots = np.array(knots)
        self._s_knots = np.concatenate(([0.0], np.cumsum(lengths)))
        self.s_min, self.s_max = 0.0, float(self._s_knots[-1])
        self._cache: dict[float, float] = {}
        self._last: tuple | None = None  # (interval, s, u, |g'(u)|) of the last u(s)
        self.projection_window = max(self.s_max / 4, 1.0)

    @classmethod
    def from_csv(cls, path: str | Path) -> Spline:
        """Points from a CSV file of x, y, z rows [m] (a header row is skipped)."""
        path = Path(path)
        if not path.is_file():
            raise InvalidParameter(f"path.points: CSV file {str(path)!r} not found")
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
        if abs(left + right - whole) <= 1e-14 * max(whole, 1e-300) or depth > 30:
            knots.append(b)
            lengths.append(whole)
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
        i = int(np.clip(np.searchsorted(self._s_knots, s) - 1, 0, len(self._knots) - 2))
        u0, u1 = self._knots[i], self._knots[i + 1]
        s0, s1 = self._s_knots[i], self._s_knots[i + 1]
        last = self._last
        if last is not None and last[0] == i:  # first-order step from the last value found
            u = last[2] + (s - last[1]) / last[3]
        else:
            u = u0 + (u1 - u0) * (s - s0) / (s1 - s0)
        for _ in range(30):
            speed = float(self._speed(u))
            step = (s0 + self._quad(u0, u) - s) / speed
            u -= step
            if abs(step) < 1e-14 * max(1.0, abs(u)):
                break
        self._last = (i, s, u, speed)
        return u

    def _derivatives(self, s: float, order: int) -> list[np.ndarray]:
        """Faa di Bruno with u_1 = h, u_2 = h_u h, u_3 = (h_uu h + h_u^2) h,
        u_4 = h (h_uuu h^2 + 4 h h_u h_uu + h_u^3), h = P^(-1/2), P = g_u . g_u; only the
        orders asked for are evaluated."""
        u = self.parameter(s)
        g = [self._g(u, k) if k <= self.degree else np.zeros(3) for k in range(max(order, 1) + 1)]
        out = [g[0]]
        if order == 0:
            return out
        P = g[1] @ g[1]
        h = P**-0.5
        out.append(g[1] * h)
        if order == 1:
            return out
        Pu = 2 * g[1] @ g[2]
        hu = -0.5 * P**-1.5 * Pu
        u1, u2 = h, hu * h
        out.append(g[2] * u1**2 + g[1] * u2)
        if order == 2:
            return out
        Puu = 2 * (g[2] @ g[2] + g[1] @ g[3])
        huu = 0.75 * P**-2.5 * Pu**2 - 0.5 * P**-1.5 * Puu
        u3 = (huu * h + hu**2) * h
        out.append(g[3] * u1**3 + 3 * g[2] * u1 * u2 + g[1] * u3)
        if order == 3:
            return out
        Puuu = 2 * (3 * g[2] @ g[3] + g[1] @ g[4])
        huuu = -15 / 8 * P**-3.5 * Pu**3 + 9 / 4 * P**-2.5 * Pu * Puu - 0.5 * P**-1.5 * Puuu
        u4 = h * (huuu * h**2 + 4 * h * hu * huu + hu**3)
        out.append(
            g[4] * u1**4 + 6 * g[3] * u1**2 * u2 + g[2] * (3 * u2**2 + 4 * u1 * u3) + g[1] * u4
        )
        return out

    def __repr__(self) -> str:
        return f"Spline({len(self.points)} points, degree {self.degree}, length {self.s_max:.4g} m)"
