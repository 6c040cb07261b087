"""Guards that keep an adaptive law's estimates bounded: projection, dead zone, leakage.

Eq. (37), d a_hat/dt = -Gamma Y1^T e_dot, cancels the cross term of V3_dot exactly and nothing
more: a bounded disturbance, sensor noise or an unmodelled effect (friction, a drive's
dynamics) that keeps e_dot from vanishing lets the estimates drift without bound when the
reference does not excite them (Ioannou and Kokotovic 1983; Slotine and Li 1991, sec. 8.7).
The three classical modifications (Ioannou and Sun, *Robust Adaptive Control*, 1996, ch. 8;
docs/theory.md, "Guarded adaptation", says what each keeps of the paper's argument) act on the
estimates' rate y = d a_hat/dt that the law computed, in this order:

- **dead zone** (Ioannou and Sun sec. 8.5.4; Slotine and Li sec. 8.7): y = 0 while
  |e_dot| <= Delta (the Euclidean norm of v - theta_dot_ref [rad/s, m/s]); with
  Delta >= |d|_max / lambda_min(Kd) the estimates stop before the disturbance can move them;
- **leakage** (the fixed sigma-modification, Ioannou and Sun sec. 8.5.2):
  y <- y - sigma (a_hat - a_0) [sigma: 1/s], a pull toward the nominal values a_0 of the
  controller's model; the estimates stay bounded, at the price of a residual error of order
  sigma |a - a_0| even without disturbance;
- **projection** onto a box lo <= a_hat <= hi, smooth (Pomet and Praly 1992; the boundary
  layer of Lavretsky and Wise, *Robust and Adaptive Control*, 2013, sec. 11.4): within a layer
  of width delta inside a finite bound, the outward part of y_i is scaled by
  1 - f_i, f_i = (distance into the layer) / delta, so it vanishes at the bound and the box is
  invariant under the continuous law; y is Lipschitz in a_hat, so RK4 keeps its order. With
  a diagonal Gamma and the true value at least delta inside each bound, the projection adds
  a_tilde^T Gamma^-1 (Proj(y) - y) <= 0 to V3_dot: the paper's argument survives whole.

All three are CasADi expressions in the law's rate, so both engines and the C export run them
from the same trace. :class:`AdaptationGuard` holds the configuration (names, fractions);
:meth:`AdaptationGuard.resolve` checks it against a law's estimates and gives the arrays that
:meth:`ResolvedGuard.symbolic_rate` uses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import casadi as ca
import numpy as np
from pydantic import Field

from ..constants import constant
from ..exceptions import InvalidParameter
from ..schema import Section

__all__ = [
    "DEFAULT_BOUNDARY_LAYER",
    "AdaptationGuard",
    "GuardConfig",
    "Projection",
    "ProjectionConfig",
    "ResolvedGuard",
]

DEFAULT_BOUNDARY_LAYER = 0.1
"""The projection's layer: this share of a box's half width (of the distance from the
initial estimate to a one-sided bound)."""

Bound = tuple[float | None, float | None]


@dataclass(frozen=True)
class Projection:
    """The box the estimates are kept in.

    Args:
        bounds: per estimate name, (lower, upper) in the estimate's unit (None: unbounded on
            that side).
        fraction: for every estimate not in ``bounds``: a_0 -/+ fraction |a_0| around its
            nominal value a_0 (None: those are unbounded).
        boundary_layer: the layer's width as a share of the half width, in (0, 1].
    """

    bounds: Mapping[str, Bound] = field(default_factory=dict)
    fraction: float | None = None
    boundary_layer: float = DEFAULT_BOUNDARY_LAYER

    def __post_init__(self) -> None:
        if self.fraction is not None and not (np.isfinite(self.fraction) and self.fraction > 0):
            raise InvalidParameter(
                f"{self.fraction!r} must be a finite number > 0", name="guard.projection.fraction"
            )
        eps = self.boundary_layer
        if not (np.isfinite(eps) and 0 < eps <= 1):
            raise InvalidParameter(
                f"{eps!r} must be in (0, 1]", name="guard.projection.boundary_layer"
            )
        for name, pair in self.bounds.items():
            lo, hi = _bound(pair[0], -np.inf), _bound(pair[1], np.inf)
            if np.isnan(lo) or np.isnan(hi) or not lo < hi:
                raise InvalidParameter(
                    f"{name}: [{pair[0]}, {pair[1]}] is not an interval (lower < upper)",
                    name="guard.projection.bounds",
                )


def _bound(value: float | None, default: float) -> float:
    return default if value is None else float(value)


@dataclass(frozen=True)
class AdaptationGuard:
    """What keeps the estimates bounded (see the module's text).

    Args:
        projection: the box (None: no projection).
        dead_zone: Delta [rad/s, m/s] >= 0: no adaptation while |e_dot| <= Delta.
        leakage: sigma [1/s] >= 0: the pull toward the nominal values.
    """

    projection: Projection | None = None
    dead_zone: float = 0.0
    leakage: float = 0.0

    def __post_init__(self) -> None:
        for key in ("dead_zone", "leakage"):
            value = getattr(self, key)
            if not (np.isfinite(value) and value >= 0):
                raise InvalidParameter(
                    f"{value!r} must be a finite number >= 0", name=f"guard.{key}"
                )

    @property
    def active(self) -> bool:
        """True if any modification is on."""
        return self.projection is not None or self.dead_zone > 0 or self.leakage > 0

    def resolve(
        self,
        names: Sequence[str],
        nominal: np.ndarray,
        initial: np.ndarray,
        Gamma: np.ndarray,
    ) -> ResolvedGuard:
        """The guard on the estimates ``names`` with nominal values a_0 and initial values
        a_hat(0), for the adaptation gain ``Gamma``. Raises :class:`InvalidParameter` for a
        bound on an unknown name, an empty box, a start outside it, or a projection with a
        Gamma that is not diagonal (the box's projection keeps V3 only in Gamma's metric)."""
        k = len(names)
        lo, hi = np.full(k, -np.inf), np.full(k, np.inf)
        p = self.projection
        if p is not None:
            unknown = sorted(set(p.bounds) - set(names))
            if unknown:
                raise InvalidParameter(
                    f"{unknown} are not estimates of this law; they are {list(names)}",
                    name="guard.projection.bounds",
                )
            for i, name in enumerate(names):
                if name in p.bounds:
                    lo[i] = _bound(p.bounds[name][0], -np.inf)
                    hi[i] = _bound(p.bounds[name][1], np.inf)
                elif p.fraction is not None:
                    lo[i] = nominal[i] - p.fraction * abs(nominal[i])
                    hi[i] = nominal[i] + p.fraction * abs(nominal[i])
                    if not lo[i] < hi[i]:
                        raise InvalidParameter(
                            f"{p.fraction} around the nominal value 0 of {name} leaves no room; "
                            "give its bounds",
                            name="guard.projection.fraction",
                        )
            outside = [
                f"{names[i]} = {initial[i]:.6g} not in [{lo[i]:.6g}, {hi[i]:.6g}]"
                for i in range(k)
                if not lo[i] <= initial[i] <= hi[i]
            ]
            if outside:
                raise InvalidParameter(
                    f"the initial estimates must lie in the box: {'; '.join(outside)}",
                    name="guard.projection",
                )
            G = np.asarray(Gamma, float)
            if np.any(np.isfinite(lo) | np.isfinite(hi)) and np.any(G - np.diag(np.diag(G))):
                raise InvalidParameter(
                    "a projection needs a diagonal Gamma (the box is projected in Gamma's "
                    "metric only when Gamma is diagonal); give Gamma as a scalar or a vector",
                    name="guard.projection",
                )
        eps = p.boundary_layer if p is not None else DEFAULT_BOUNDARY_LAYER
        half = np.where(np.isfinite(lo) & np.isfinite(hi), 0.5 * (hi - lo), np.inf)
        layer_lo = eps * np.where(np.isfinite(half), half, initial - lo)
        layer_hi = eps * np.where(np.isfinite(half), half, hi - initial)
        for i in range(k):  # a one-sided bound at the start: the layer from its nominal value
            if np.isfinite(lo[i]) and not layer_lo[i] > 0:
                layer_lo[i] = eps * max(abs(nominal[i] - lo[i]), abs(lo[i]), 1e-12)
            if np.isfinite(hi[i]) and not layer_hi[i] > 0:
                layer_hi[i] = eps * max(abs(hi[i] - nominal[i]), abs(hi[i]), 1e-12)
        return ResolvedGuard(
            lower=lo,
            upper=hi,
            layer_lower=layer_lo,
            layer_upper=layer_hi,
            dead_zone=self.dead_zone,
            leakage=self.leakage,
            nominal=np.asarray(nominal, float).copy(),
        )


@dataclass(frozen=True)
class ResolvedGuard:
    """An :class:`AdaptationGuard` on a law's k estimates."""

    lower: np.ndarray
    """lo per estimate (-inf: unbounded)."""
    upper: np.ndarray
    """hi per estimate (inf: unbounded)."""
    layer_lower: np.ndarray
    """delta inside each lower bound."""
    layer_upper: np.ndarray
    """delta inside each upper bound."""
    dead_zone: float
    """Delta [rad/s, m/s]."""
    leakage: float
    """sigma [1/s]."""
    nominal: np.ndarray
    """a_0, the leakage's target."""

    def symbolic_rate(self, rate, a_hat, e_dot):
        """The guarded d a_hat/dt from the law's ``rate`` at the estimates ``a_hat`` and the
        error ``e_dot`` (CasADi expressions): the dead zone, the leakage, then the projection
        (the module's text)."""
        y = ca.SX(rate) if isinstance(rate, ca.SX) else rate
        if self.dead_zone > 0:
            outside = ca.dot(e_dot, e_dot) > constant(self.dead_zone, "dead_zone") ** 2
            y = ca.if_else(outside, y, ca.DM.zeros(y.shape), True)
        if self.leakage > 0:
            y = y - constant(self.leakage, "leakage") * (a_hat - constant(self.nominal, "a_0"))
        parts = ca.vertsplit(y, 1) if y.shape[0] else []
        for i in range(len(parts)):  # the outward part times 1 - f = depth into the layer
            if np.isfinite(self.lower[i]):
                depth = (a_hat[i] - self.lower[i]) / self.layer_lower[i]
                active = ca.logic_and(depth < 1, parts[i] < 0)
                parts[i] = ca.if_else(active, parts[i] * depth, parts[i])
            if np.isfinite(self.upper[i]):
                depth = (self.upper[i] - a_hat[i]) / self.layer_upper[i]
                active = ca.logic_and(depth < 1, parts[i] > 0)
                parts[i] = ca.if_else(active, parts[i] * depth, parts[i])
        return ca.vertcat(*parts) if parts else y


class ProjectionConfig(Section):
    """``controller.dynamic.guard.projection``: the box of the estimates."""

    bounds: dict[str, tuple[float | None, float | None]] = Field(default_factory=dict)
    """Per estimate name (as ``pfollow check`` lists them), [lower, upper]; null: unbounded."""
    fraction: float | None = Field(None, gt=0)
    """a_0 -/+ fraction |a_0| for the estimates not in ``bounds``."""
    boundary_layer: float = Field(DEFAULT_BOUNDARY_LAYER, gt=0, le=1)


class GuardConfig(Section):
    """``controller.dynamic.guard``: projection, dead zone, leakage (this module)."""

    projection: ProjectionConfig | None = None
    dead_zone: float = Field(0.0, ge=0)
    """Delta [rad/s, m/s]: no adaptation while |v - theta_dot_ref| <= Delta."""
    leakage: float = Field(0.0, ge=0)
    """sigma [1/s]: d a_hat/dt gains -sigma (a_hat - a_0)."""

    def build(self) -> AdaptationGuard:
        p = self.projection
        projection = None if p is None else Projection(dict(p.bounds), p.fraction, p.boundary_layer)
        return AdaptationGuard(projection, self.dead_zone, self.leakage)
