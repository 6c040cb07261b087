"""The governed timing law: s_d as a state of the controller, its acceleration chosen online
so that the law's torque stays within the limits, on the controller's current estimates.

The paper's controller follows a path, not a trajectory, so the speed along the path is free.
The time-optimal law (:mod:`.time_optimal`) times the joint path offline on the nominal model;
this law closes the loop. (s_d, s_d') are two more states of the controller, integrated with
its estimates (s_d' = s_d' , d s_d' / dt = s_d''), and at every evaluation s_d'' is chosen:

1. The law's torque is affine in s_d'': s_d'' enters only through theta_ddot_ref
   (xi_d depends on s_d, the feedforward xi_dot_d on s_d'), and every dynamic law is affine
   in theta_ddot_ref (eqs. 32, 36, 49: M0 theta_ddot_ref, the regressor Y1(.., theta_ddot_ref)
   a_hat). So u = u0 + b s_d'', with u0 and b computed on the current estimates a_hat (by
   automatic differentiation on the compiled engine and in the C export, by evaluating the
   law at two values of s_d'' on the pinocchio engine; both exact for an affine law).
2. Each joint's limit |u0_j + b_j s_d''| <= m tau_j (m: ``online_margin``) bounds s_d'' to
   an interval; their intersection is [lo, hi] (all of the real line where b_j = 0).
3. The speed ceiling: s_d' <= min(v_nom, v_topp(s_d), v_end(s_d)). v_topp is the offline
   time-optimal profile (TOPP-RA on the nominal model), which plays the role of TOPP-RA's
   controllable set: below it the nominal arm can still brake to the end speed in time.
   v_end(s) = sqrt(2 D (s_end - s)) is the terminal ceiling: the speed from which braking at
   the constant deceleration D stops at the path's end s_end = s0 + distance, D [m/s^2] the
   largest with which the nominal arm, braking from rest or from its ceiling speed at any point
   of the grid where v_end binds, keeps its torque within ``torque_margin`` times the limits
   (:meth:`Governed.terminal_deceleration`; the online margin leaves the rest to the
   estimates); online, D is at most half (:data:`BRAKING_SHARE`) of the deceleration the
   current estimates allow at the sample (-lo of step 2), so that the ceiling follows the arm
   the law believes in, not only the nominal one. TOPP-RA's own profile may brake within its
   last grid interval (1.35 to 0 m/s in 10 mm on the shipped example), which a sampled law
   cannot ride; v_end brakes over centimetres.
   The wanted acceleration rides whichever binds, (v_c, a_c) = (v_topp, a_topp), (v_end, -D)
   or (v_nom, 0), a_c = d(v_c^2 / 2) / ds: a_w = a_c min(1, s_d' / v_c) + k (v_c - s_d')
   (``speed_gain`` k [1/s]; a_c s_d' / v_c is the ceiling's own rate along the motion: a_c
   when riding it, 0 at rest below it, so that a law at rest there starts again; a_c where
   v_c = 0). Above the terminal ceiling, at most -s_d'^2 / (2 (s_end - s)), the constant
   deceleration that stops exactly at the end (a speed gain alone leaves a tail of
   s_d' / k past it); past s_end, v_end = 0 and s_d' is brought to rest. Within the last
   2 D / k_end^2 of the path v_end is the line k_end (s_end - s) below the root, tracked with
   the gain k_end = 1 / (4 dt) (:data:`TERMINAL_SAMPLES`): the root's slope is infinite at the
   end, where a sampled law riding it chatters.
4. s_d'' = a_w clipped to [lo, hi] (to [hi, lo] when no s_d'' keeps every joint within its
   limit: the value nearest a_w between the two bounds), then to
   [max(-A, -s_d' / dt), min(A, (v_nom - s_d') / dt)]: so that s_d never runs backwards and
   never passes v_nom, and to |s_d''| <= A = k v_nom + max |a_topp| + D [m/s^2]
   (:attr:`Governed.bound`) whatever the torque asks.

The bounds hold by construction, at every sample: 0 <= s_d' <= v_nom and |s_d''| <= A. Where
the torque interval allows it, nothing is lost: s_d'' is a_w. docs/theory.md states what this
guarantees and what it does not.

The path error's dynamics keep their form: the kinematic stage's eq. (27) is written for any
xi_d with its derivative xi_dot_d, which the governor supplies (docs/theory.md).
"""

from __future__ import annotations

import math
from typing import Literal

import casadi as ca
import numpy as np
from pydantic import Field

from ..constants import constant
from ..exceptions import InvalidParameter
from ..path.timing import TimingSample
from ..schema import register
from .time_optimal import (
    JointLimitSpec,
    TimeOptimal,
    TimeOptimalProfile,
    TimeOptimalTiming,
    _number,
)

__all__ = ["Governed"]

UNBOUNDED = 1e12
"""The bound [m/s^2] of s_d'' that a joint whose torque does not depend on it imposes."""
SLOPE_FLOOR = 1e-12
"""|b_j| [N m s^2/m] below which joint j's torque is taken not to depend on s_d''."""
BRAKING_SHARE = 0.25
"""The share of the braking room that the terminal ceiling plans with: offline, of the torque
left to the nominal arm beside its weight and speed terms (|A D| <= share (limit - |B v^2 +
g|)); online, of the deceleration the current estimates allow at the sample. The rest is for
the feedback, which a hard stop excites, and for what the estimates do not know yet."""
CEILING_FLOOR = 1e-9
"""A ceiling speed [m/s] at or below which it counts as zero (the profile's start, past the
end)."""
TERMINAL_SAMPLES = 4.0
"""Near the end the terminal ceiling is the line k_end (s_end - s), k_end = 1 / (this many
control periods) [1/s]: s_d' then decays by a quarter of itself per period, not faster."""
BRAKING_FLOOR = 1e-3
"""The terminal ceiling's deceleration never falls below this share of the offline D (where
the estimates allow no braking at all at a sample, the ceiling is that low)."""


class Governed(TimeOptimal):
    """s_d governed online (the module's law): the largest path acceleration that keeps the
    law's torque within ``torque_limits`` times ``online_margin``, under the speed ceiling
    min(``speed``, the offline time-optimal profile).

    Args:
        speed: the nominal path speed v_nom [m/s] > 0.
        distance, s0, velocity_limits, acceleration_limits, velocity_margin,
            acceleration_margin, torque_margin, start_speed, end_speed, grid: the offline
            profile's, as :class:`~pfollow.planning.TimeOptimal` (``torque_margin`` is the
            share of the limits the offline profile plans with on the nominal model).
        torque_limits: ``"urdf"`` or one number per joint [N m, N]: the limits the governor
            keeps u within (and the offline profile's); ``"none"`` is refused.
        online_margin: the fraction in (0, 1] of ``torque_limits`` that u may use online.
        speed_gain: k [1/s] > 0, how fast s_d' returns to its ceiling.
    """

    state_names = ("timing.s_d", "timing.s_d_dot")

    def __init__(
        self,
        speed: float,
        distance: float,
        s0: float | None = None,
        velocity_limits="urdf",
        acceleration_limits="none",
        torque_limits="urdf",
        velocity_margin: float = 0.95,
        acceleration_margin: float = 1.0,
        torque_margin: float = 1.0,
        start_speed: float = 0.0,
        end_speed: float = 0.0,
        grid: int = 200,
        online_margin: float = 0.98,
        speed_gain: float = 20.0,
    ):
        super().__init__(
            distance, s0, velocity_limits, acceleration_limits, torque_limits, velocity_margin,
            acceleration_margin, torque_margin, start_speed, end_speed, grid,
        )  # fmt: skip
        self.speed = _number("speed", speed, positive=True)
        self.speed_gain = _number("speed_gain", speed_gain, positive=True)
        online_margin = float(online_margin)
        if not (math.isfinite(online_margin) and 0 < online_margin <= 1):
            raise InvalidParameter(f"{online_margin!r} must be in (0, 1]", name="online_margin")
        self.online_margin = online_margin
        if isinstance(torque_limits, str) and torque_limits == "none":
            raise InvalidParameter(
                "'none': a governed law keeps the torque within limits, so it needs them "
                "('urdf' or one number per joint [N m, N])",
                name="torque_limits",
            )
        self.dt = 1e-3
        self.state_symbols = ca.SX.sym("s_d_state", 2)
        """(s_d, s_d') as the symbols :meth:`symbolic` is written in."""
        self.acceleration_symbol = ca.SX.sym("s_d_ddot")
        """s_d'' as the symbol :meth:`symbolic` is written in (the governor's choice)."""
        self._clock = ca.SX.sym("t_state")
        self._ceiling: ca.Function | None = None
        self.deceleration = math.nan
        """D [m/s^2], the terminal ceiling's deceleration (:meth:`terminal_deceleration`)."""
        self.bound = math.nan
        """A [m/s^2], the bound on |s_d''| (the module's step 4)."""

    # ------------------------------------------------------------ the timing law
    def prepare(self, stage, q0, s0_hint: float = 0.0, dt: float = 1e-3) -> None:
        """Solve the offline profile (:meth:`TimeOptimal.prepare`); the governor's ceiling is
        its speed against s, and ``dt`` [s] the control period whose Euler step must not make
        s_d' negative."""
        super().prepare(stage, q0, s0_hint, dt)
        if self.limits is None or self.limits.torque is None:
            raise InvalidParameter(
                "a governed law keeps the torque within limits: give them ('urdf' or one "
                "number per joint [N m, N])",
                name="torque_limits",
            )
        self.dt = float(dt)
        self._ceiling = None
        self.deceleration = self.terminal_deceleration(stage.robot)
        timing = self._solved().timing
        squared = np.asarray(timing.s_dot, dtype=float) ** 2
        steepest = float(np.max(np.abs(np.diff(squared) / np.diff(timing.s)), initial=0.0))
        self.bound = self.speed_gain * self.speed + 0.5 * steepest + self.deceleration

    def terminal_deceleration(self, robot) -> float:
        """D [m/s^2]: the largest deceleration such that, at every point s of the offline grid
        where v_end(s) = sqrt(2 D (s_end - s)) is below min(v_nom, v_topp(s)), and at the point
        before each (where the braking starts, between two points), the nominal ``robot``
        braking at -D keeps |tau| within ``torque_margin`` times the torque limits, at rest
        and at min(v_end, v_nom, v_topp) (tau is affine in s_d'^2, so the two ends cover every
        speed between): tau = A(s) s_d'' + B(s) s_d'^2 + g(q(s)), A = M q', B = M q'' + C(q, q') q'.
        Found by bisection (to 1e-6 relative) up to the speed ceiling's own: the steepest the
        nominal speed allows, v_nom^2 / (2 distance) at least."""
        import pinocchio as pin  # deferred, start-up: pinocchio only when used

        path, profile, limits = self.path, self._solved(), self.limits
        if path is None or limits is None or limits.torque is None:
            raise InvalidParameter("the offline profile comes first", name="timing")
        model, data = robot.model, robot.model.createData()
        zero = np.zeros(robot.nv)
        coefficients = []
        for q, d1, d2 in zip(path.q, path.dq_ds, path.d2q_ds2, strict=True):
            g = pin.rnea(model, data, q, zero, zero).copy()
            coefficients.append((pin.rnea(model, data, q, zero, d1) - g,
                                 pin.rnea(model, data, q, d1, d2) - g, g))  # fmt: skip
        A, B, G = (np.array(x) for x in zip(*coefficients, strict=True))
        s = np.asarray(path.s, dtype=float)
        remaining = np.maximum(s[-1] - s, 0.0)
        ceiling = np.minimum(self.speed, np.asarray(profile.timing.s_dot, dtype=float))
        limit = self.margins[2] * limits.torque

        def feasible(D: float) -> bool:
            v_end = np.sqrt(2.0 * D * remaining)
            binds = v_end <= ceiling
            binds[:-1] |= binds[1:]  # and the point before each: braking starts between them
            top = np.minimum(v_end, ceiling)
            for speed in (np.zeros_like(v_end), top):
                rest = (speed**2)[:, None] * B + G  # what the motion takes besides braking
                room = BRAKING_SHARE * (limit - np.abs(rest))
                if np.any((np.abs(D * A) > room)[binds]):
                    return False
            return True

        lo, hi = 0.0, max(1.0, self.speed**2 / (2.0 * self.distance)) * 1e3
        if feasible(hi):
            return hi
        while hi - lo > 1e-6 * hi:
            middle = 0.5 * (lo + hi)
            lo, hi = (middle, hi) if feasible(middle) else (lo, middle)
        if lo <= 0.0:
            raise InvalidParameter(
                "the nominal arm cannot brake to rest at the path's end within "
                "torque_margin x torque_limits (its weight alone takes them there); relax the "
                "limits or end elsewhere",
                name="distance",
            )
        return lo

    def held(self, sample, s_min: float, s_max: float):
        """The sample as it is: the terminal ceiling brings s_d to rest at s0 + distance, at
        most the path's end, so nothing is held (and the torque stays affine in s_d'')."""
        return sample

    def expression(self, t):
        """s_d about the present state: s_d + s_d' (t - t0) + s_d'' (t - t0)^2 / 2 with t0
        the law's own clock, set to the run's t by :meth:`at_time`. Its first and second
        time derivatives there are s_d' and s_d'', so that the kinematic stage's automatic
        differentiation along the motion sees the governed rates."""
        tau = t - self._clock
        s, s_dot = self.state_symbols[0], self.state_symbols[1]
        return s + s_dot * tau + 0.5 * self.acceleration_symbol * tau * tau

    def planned(self, t) -> TimingSample:
        """The offline time-optimal profile (s_d as planned: at most as fast)."""
        return self._solved().timing.symbolic(t)

    def at_time(self, expressions: list, t) -> list:
        return ca.substitute([ca.SX(x) for x in expressions], [self._clock], [t])

    def _solved(self) -> TimeOptimalProfile:
        """The offline profile, once :meth:`prepare` has solved it."""
        if self.profile is None or self.limits is None:
            raise InvalidParameter(
                "the governed law is solved for an arm and a path first "
                "(Governed.prepare(stage, q0))",
                name="timing",
            )
        return self.profile

    def initial_state(self) -> np.ndarray:
        """(s_d(0), s_d'(0)): the offline profile's start and ``start_speed``."""
        return np.array([float(self._solved().grid[0]), self.start_speed])

    # ------------------------------------------------------------ the governor
    def _ceiling_at(self, s) -> tuple:
        """(v_topp(s), a_topp(s)) for an SX expression s: the offline profile's speed and
        its path acceleration d(v^2/2)/ds, from v^2 linear in s between the grid's points
        (exact for constant acceleration in time); the end's speed and no acceleration
        outside the profile. One call of :meth:`_ceiling_function`."""
        ceiling = self._ceiling
        if ceiling is None:
            ceiling = self._ceiling = self._ceiling_function()
        speed, acceleration = ceiling.call([s], False, True)  # a call, not inlined
        return speed, acceleration

    def _ceiling_function(self) -> ca.Function:
        """s [m] -> (v_topp, a_topp) [m/s, m/s^2]. On the profile's uniform grid the interval
        is found by arithmetic and its two numbers (v^2 at its first point and its slope) are
        read from tables by that index: two array reads in the generated code (an
        interpolant's general lookup cost about a tenth of a compiled RTR step)."""
        timing = self._solved().timing
        grid = np.asarray(timing.s, dtype=float)
        lo, hi, n = float(grid[0]), float(grid[-1]), len(grid) - 1
        step = np.diff(grid)
        if not np.allclose(step, step.mean(), rtol=1e-9, atol=0.0):  # np.linspace: uniform
            raise InvalidParameter("the offline profile's grid is not uniform", name="grid")
        squared = np.asarray(timing.s_dot, dtype=float) ** 2
        slopes = np.diff(squared) / step
        h = (hi - lo) / n
        s = ca.MX.sym("s")
        inside = ca.fmin(ca.fmax(s, lo), hi)
        index = ca.fmin(ca.floor((inside - lo) * (1.0 / h)), n - 1)  # in 0 .. n-1
        value = ca.MX(ca.DM(squared[:-1]))[index] + ca.MX(ca.DM(slopes))[index] * (
            inside - (lo + index * h)
        )
        slope = ca.if_else(ca.logic_and(s >= lo, s < hi), ca.MX(ca.DM(slopes))[index], 0.0)
        return ca.Function(
            "pfollow_governor_ceiling", [s], [ca.sqrt(ca.fmax(value, 0.0)), 0.5 * slope],
            ["s"], ["speed", "acceleration"],
        )  # fmt: skip

    def symbolic_acceleration(self, u0, b, s, s_dot):
        """The governor's s_d'' [m/s^2] for the torque u = u0 + b s_d'' [N m, N] at the
        timing state (s, s_dot) [m, m/s], as CasADi expressions (steps 2-4 of the module)."""
        self._solved()
        limits = self.limits
        torque = None if limits is None else limits.torque
        limit = constant(torque, "timing.torque_limits")
        limit = constant(self.online_margin, "timing.online_margin") * limit
        relevant = ca.fabs(b) > SLOPE_FLOOR
        inverse = 1.0 / ca.if_else(relevant, b, 1.0)  # one division per joint, not two
        one, two = (-limit - u0) * inverse, (limit - u0) * inverse
        lows = ca.if_else(relevant, ca.fmin(one, two), -UNBOUNDED)
        highs = ca.if_else(relevant, ca.fmax(one, two), UNBOUNDED)
        lo, hi = ca.mmax(lows), ca.mmin(highs)
        v_topp, a_topp = self._ceiling_at(s)
        v_nom = constant(self.speed, "timing.speed")
        k = constant(self.speed_gain, "timing.speed_gain")
        # the terminal ceiling's deceleration: the offline D, at most the share BRAKING_SHARE
        # of what the current estimates allow now (-lo: the most negative s_d'' within the
        # limits), so that the arm the law believes in can ride it
        offline = constant(self.deceleration, "timing.terminal_deceleration")
        share = constant(BRAKING_SHARE, "timing.braking_share")
        D = ca.fmin(offline, ca.fmax(-share * lo, BRAKING_FLOOR * offline))
        end = constant(float(self._solved().grid[-1]), "timing.s_end")
        rate = constant(1.0 / self.dt, "timing.control_rate")  # 1/dt [1/s]: no division
        # sqrt(2 D (s_end - s)), and within the last 2 D / k_end^2 of the path the line
        # k_end (s_end - s) below it (k_end = rate / TERMINAL_SAMPLES): the square root's slope
        # is infinite at the end, where a sampled law riding it would chatter (a round-off's
        # difference doubling every period); a_end = v_end d v_end / ds, -D on the root
        remaining = ca.fmax(end - s, 0.0)
        k_end = rate * (1.0 / TERMINAL_SAMPLES)
        root, line = ca.sqrt(2.0 * D * remaining), k_end * remaining
        near = line < root
        v_end = ca.if_else(near, line, root)
        a_end = ca.if_else(near, -k_end * line, -D)
        profile_binds = v_topp < v_nom
        v_c = ca.if_else(profile_binds, v_topp, v_nom)
        a_c = ca.if_else(profile_binds, a_topp, 0.0)
        end_binds = v_end <= v_c  # past the end both are 0: the terminal ceiling then
        v_c, a_c = ca.if_else(end_binds, v_end, v_c), ca.if_else(end_binds, a_end, a_c)
        # the ceiling's own rate along the motion, d v_c / dt = (d v_c / ds) s_d' = a_c s_d' / v_c
        # (a_c = d(v_c^2 / 2) / ds), at most a_c: riding the ceiling it is a_c, at rest below
        # it 0 (so that a law at rest there starts again); where v_c = 0 (the profile's start,
        # past the end) a_c itself
        along = ca.if_else(v_c > CEILING_FLOOR, ca.fmin(1.0, s_dot / ca.fmax(v_c, CEILING_FLOOR)),
                           1.0)  # fmt: skip
        gain = ca.if_else(ca.logic_and(end_binds, near), k_end, k)  # near the end: k_end
        wanted = a_c * along + gain * (v_c - s_dot)
        # above the terminal ceiling, the constant deceleration that stops exactly at the end,
        # s_d'^2 / (2 (s_end - s)): D on the ceiling, more above it (a speed gain alone would
        # leave an exponential tail of s_d' / k past the end)
        stopping = -s_dot * s_dot / (2.0 * ca.fmax(remaining, CEILING_FLOOR))
        wanted = ca.if_else(ca.logic_and(end_binds, s_dot > v_end), ca.fmin(wanted, stopping),
                            wanted)  # fmt: skip
        # clipped to [lo, hi]; when empty (lo > hi), to [hi, lo]: the nearest between them
        chosen = ca.fmin(ca.fmax(wanted, ca.fmin(lo, hi)), ca.fmax(lo, hi))
        # the bounds by construction: s_d' in [0, v_nom] after the period, |s_d''| <= A
        bound = constant(self.bound, "timing.acceleration_bound")
        lowest = ca.fmax(-bound, -s_dot * rate)
        highest = ca.fmin(bound, (v_nom - s_dot) * rate)
        return ca.fmin(ca.fmax(chosen, lowest), highest)

    def __repr__(self) -> str:
        done = "" if self.profile is None else f", offline {self.profile.traversal_time:.4g} s"
        return f"Governed(speed={self.speed:g} m/s, distance={self.distance:g} m{done})"


class GovernedTiming(TimeOptimalTiming):
    """``timing.kind: governed``: s_d' as fast as the torque limits allow online, on the
    controller's estimates, under min(``speed``, the offline time-optimal profile)."""

    kind: Literal["governed"]  # type: ignore[assignment]
    speed: float = Field(gt=0)
    torque_limits: JointLimitSpec = "urdf"
    torque_margin: float = Field(1.0, gt=0, le=1)
    online_margin: float = Field(0.98, gt=0, le=1)
    speed_gain: float = Field(20.0, gt=0)


register(
    "timing",
    GovernedTiming,
    lambda c, ctx: Governed(
        c.speed, c.distance, c.s0, c.velocity_limits, c.acceleration_limits, c.torque_limits,
        c.velocity_margin, c.acceleration_margin, c.torque_margin, c.start_speed, c.end_speed,
        c.grid, c.online_margin, c.speed_gain,
    ),
)  # fmt: skip
