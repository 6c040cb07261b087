"""An interpolating spline through points, reparametrised by arc length."""

from __future__ import annotations

import csv
import itertools
from pathlib import Path
from typing import Literal

import numpy as np

from ...exceptions import InvalidParameter
from ...schema import PathSection, Vector3, register
from .base import Curve, check_lengths
from .table import tabulated

_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
MAX_DEPTH = 16
"""Halvings of one knot interval for the arc length (a piece of 1/65536 of it)."""
MAX_PIECES = 20_000
"""The most quadrature pieces a spline may need (a bound on the time to build it)."""
SAMPLES_PER_POINT = {5: 32, 3: 128}
MAX_REFINEMENTS = 12
"""Halvings of the table's spacing where it is not accurate enough."""
TABLE_TOLERANCE = 1e-11
"""Largest distance of the table from g(u(s)) at a midpoint of its samples [m, relative to the
points' largest coordinate above 1 m]."""
"""Samples of r(s) per interval between consecutive points, for the arc-length table, by the
degree of g (a cubic g is only C2: its quintic table needs denser samples)."""


class Spline(Curve):
    """A spline through ``points``, parametrised by arc length s.

    The spline g(u) interpolates the points at their chord lengths u: degree 5 with at least
    6 points, else degree 3. Its arc length s(u) = int |g'| du is computed per knot interval by
    16-point Gauss-Legendre quadrature (intervals subdivided until the rule agrees with
    itself on halves to 1e-14) and inverted by Newton's method. r(s) is the quintic
    interpolant in s of samples of g(u(s)) (:func:`~pfollow.path.curves.table.tabulated`), placed
    so that it stays within :data:`TABLE_TOLERANCE` of g(u(s)) between them: one expression
    for both engines, C4, with |r'(s)| = 1 to about 1e-8 (tests/test_curves.py).

    Args:
        points: N x 3 points [m], N >= 4, consecutive points distinct.
    """

    unit_speed = False  # tabulated: |r'| = 1 +- 1e-8

    def __init__(self, points):
        pts = np.asarray(points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or len(pts) < 4 or not np.all(np.isfinite(pts)):
            raise InvalidParameter(
                f"expected at least 4 points of 3 finite coordinates, got shape {pts.shape}",
                name="points",
            )
        check_lengths("points", pts)
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(chords <= 1e-12):
            raise InvalidParameter("consecutive points must differ", name="points")
        self.points = pts
        u = np.concatenate(([0.0], np.cumsum(chords)))
        self.degree = 5 if len(pts) >= 6 else 3
        from scipy.interpolate import make_interp_spline  # deferred, start-up: scipy.interpolate

        self._g = make_interp_spline(u, pts, k=self.degree)
        # sub-intervals on which one Gauss-Legendre rule is exact to round-off: where the speed
        # |g'| nearly vanishes (the spline overshoots) its square root bends sharply
        knots: list[float] = [u[0]]
        lengths: list[float] = []
        for a, b in itertools.pairwise(u):
            self._subdivide(a, b, knots, lengths)
        self._knots = np.array(knots)
        self._s_knots = np.concatenate((np.zeros(1), np.cumsum(lengths)))
        self.s_min, self.s_max = 0.0, float(self._s_knots[-1])
        self.projection_window = max(self.s_max / 4, 1.0)
        self._r = tabulated("pfollow_spline", *self._table(u))

    def _table(self, u: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Samples (s, g(u(s))) for the arc-length table: :data:`SAMPLES_PER_POINT` between
        consecutive points, then halved where the quintic through them misses g(u(s)) at a
        midpoint by more than :data:`TABLE_TOLERANCE` (where the spline nearly stops and turns,
        r(s) bends sharply)."""
        s_points = np.interp(u, self._knots, self._s_knots)
        n = SAMPLES_PER_POINT[self.degree] + 1
        grid = np.unique(
            np.concatenate([np.linspace(a, b, n) for a, b in itertools.pairwise(s_points)])
        )
        # deferred, start-up: scipy.interpolate
        from scipy.interpolate import make_interp_spline

        for _ in range(MAX_REFINEMENTS):
            values = self._g(self.parameter(grid))
            mid = 0.5 * (grid[1:] + grid[:-1])
            error = np.abs(
                make_interp_spline(grid, values, k=5)(mid) - self._g(self.parameter(mid))
            )
            bad = error.max(axis=1) > TABLE_TOLERANCE * max(1.0, float(np.abs(self.points).max()))
            if not bad.any():
                return grid, values
            grid = np.sort(np.r_[grid, mid[bad]])
        raise InvalidParameter(
            "the spline bends too sharply to tabulate by arc length (it nearly stops "
            "and turns between points); space the points more evenly",
            name="points",
        )

    @classmethod
    def from_csv(cls, path: str | Path) -> Spline:
        """Points from a CSV file of x, y, z rows [m] (a header row is skipped)."""
        path = Path(path)
        if not path.is_file():
            raise InvalidParameter(f"CSV file {str(path)!r} not found", name="points")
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
                        f"CSV file {str(path)!r}: row {i + 1} is not three numbers: {row}",
                        name="points",
                    ) from None
        return cls(rows)

    def _speed(self, u):
        return np.linalg.norm(self._g(u, 1), axis=-1)

    def _quad(self, a, b):
        """int_a^b |g'(u)| du by the Gauss-Legendre rule (a, b arrays or floats)."""
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        x = 0.5 * (b - a)[..., None] * _GL_X + 0.5 * (a + b)[..., None]
        return 0.5 * (b - a) * (self._speed(x) @ _GL_W)

    def _subdivide(self, a: float, b: float, knots: list, lengths: list, depth: int = 0) -> None:
        whole = float(self._quad(a, b))
        m = 0.5 * (a + b)
        left, right = float(self._quad(a, m)), float(self._quad(m, b))
        if abs(left + right - whole) <= 1e-14 * max(whole, 1e-300) or depth >= MAX_DEPTH:
            knots.append(b)
            lengths.append(whole)
            if len(knots) > MAX_PIECES:
                raise InvalidParameter(
                    f"the arc length needs more than {MAX_PIECES} pieces of quadrature "
                    "(points very uneven in spacing, where the spline overshoots); space the "
                    "points more evenly",
                    name="points",
                )
            return
        self._subdivide(a, m, knots, lengths, depth + 1)
        self._subdivide(m, b, knots, lengths, depth + 1)

    def parameter(self, s):
        """u(s): the chord parameter at arc length s [m] (arrays too), by Newton's method on
        s(u) - s with s'(u) = |g'(u)|, within the quadrature piece that holds s."""
        s = np.asarray(s, dtype=float)
        i = np.clip(np.searchsorted(self._s_knots, s) - 1, 0, len(self._knots) - 2)
        u0, u1 = self._knots[i], self._knots[i + 1]
        s0, s1 = self._s_knots[i], self._s_knots[i + 1]
        u = u0 + (u1 - u0) * (s - s0) / (s1 - s0)
        for _ in range(30):
            step = (s0 + self._quad(u0, u) - s) / self._speed(u)
            u = u - step
            if np.all(np.abs(step) < 1e-14 * np.maximum(1.0, np.abs(u))):
                break
        return u

    def expression(self, s):
        return self._r(s)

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
