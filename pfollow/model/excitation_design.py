"""Excitation by design: a periodic joint trajectory whose base regressor is as well
conditioned as the arm's limits allow (Swevers, Ganseman, Tukel, De Schutter and Van Brussel,
1997).

Each joint moves on a finite Fourier series of the fundamental w = 2 pi / T,

    q_j(t) = c_j + sum_{l=1..L} a_jl / (l w) sin(l w t) - b_jl / (l w) cos(l w t),

so that v and a are closed forms and the motion is periodic. The series starts and ends at
rest: v(0) = sum_l a_jl = 0 and a(0) = w sum_l l b_jl = 0 (the first harmonic's coefficients
follow from the others), so a run can start from q(0) at rest. The coefficients and centres
minimise log cond(W_s) + log cond(W), W the base regressor stacked over samples of one period
and W_s the same with unit-norm columns (the measure ``pfollow identify`` reports). W_s alone
measures how distinct the columns are, not how large: a joint that hardly moves leaves its
columns small and well apart, with a fine cond(W_s) and estimates that noise swamps (on the
UR5: cond(W_s) 1.4, the base joint at 0.03 rad/s, 12 % errors of the joint-1 inertias under
encoder and current noise); W's own condition number keeps every column's torque up.
Subject to every sample within the joint
position limits (less a margin), the velocity limits and the torque limits of the model (its
inverse dynamics, Y pi), by sequential quadratic programming (SciPy's SLSQP) from several
random starts.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import cast

import numpy as np

from ..exceptions import InvalidParameter
from .fourier_trajectory import FourierTrajectory
from .identifiability import BaseParameters, base_parameters
from .identification import MotionSamples, condition_number, motion_regressor
from .limits import joint_limits
from .robot import Robot

__all__ = ["ExcitationDesign", "FourierTrajectory", "design_excitation"]


@dataclass(frozen=True)
class ExcitationDesign:
    """What :func:`design_excitation` found."""

    trajectory: FourierTrajectory
    condition_number: float
    """cond of the stacked base regressor over one period, unit-norm columns."""
    start_condition_number: float
    """The same of the best random start (before optimisation)."""
    peaks: dict
    """Largest use of each limit over the period, as a fraction: ``position`` (of the half
    range from the centre of the limits), ``velocity``, ``torque``."""
    success: bool
    message: str


def _limits(robot: Robot, margin: float):
    """(middle, half range, speed, effort) per joint within ``margin`` of the URDF's limits
    (:func:`pfollow.model.limits.joint_limits`; +-pi where a joint has no position limit)."""
    limits = joint_limits(robot, "urdf", "urdf", names=("limits", "limits", "limits"))
    lower = np.where(np.isnan(limits.lower), -math.pi, limits.lower)
    upper = np.where(np.isnan(limits.upper), math.pi, limits.upper)
    middle, half = 0.5 * (lower + upper), 0.5 * (upper - lower) * margin
    velocity, torque = cast(np.ndarray, limits.velocity), cast(np.ndarray, limits.torque)
    return middle, half, velocity * margin, torque * margin  # ("urdf" gives both, or raises)


def design_excitation(
    robot: Robot,
    period: float = 10.0,
    harmonics: int = 5,
    samples: int = 100,
    margin: float = 0.9,
    starts: int = 3,
    seed: int = 0,
    base: BaseParameters | None = None,
    max_iterations: int = 200,
) -> ExcitationDesign:
    """The Fourier trajectory of ``harmonics`` harmonics and ``period`` [s] that minimises
    the condition number of ``robot``'s base regressor over ``samples`` samples of a period,
    within ``margin`` of its URDF position (or +-pi), velocity and effort limits; the best of
    ``starts`` random starts (``seed``). Raises :class:`InvalidParameter` for bad arguments,
    an arm with continuous joints or without velocity and effort limits, and limits that no
    start can keep (``limits``)."""
    from scipy.optimize import minimize  # deferred, start-up: scipy.optimize only when used

    if robot.nq != robot.nv:
        raise InvalidParameter(
            f"{robot.name}: continuous joints are not designed for (q is not one angle per joint)",
            name="robot",
        )
    for name, value, low in (("period", period, 0.0), ("margin", margin, 0.0)):
        if not (math.isfinite(value) and value > low) or (name == "margin" and value > 1):
            raise InvalidParameter(f"{value!r} must be > {low:g}" + (" and <= 1" if name ==
                                   "margin" else ""), name=name)  # fmt: skip
    if harmonics < 2 or samples < 10 or starts < 1:
        raise InvalidParameter(
            f"harmonics {harmonics} (>= 2), samples {samples} (>= 10), starts {starts} (>= 1)",
            name="harmonics",
        )
    base = base_parameters(robot) if base is None else base
    middle, half, v_max, tau_max = _limits(robot, margin)
    nv, free = robot.nv, harmonics - 1
    t = np.linspace(0.0, period, samples, endpoint=False)
    pi = robot.standard_parameters
    cache: dict = {}

    def unpack(x) -> FourierTrajectory:
        a = x[nv : nv + nv * free].reshape(nv, free)
        b = x[nv + nv * free :].reshape(nv, free)
        return FourierTrajectory.at_rest(period, middle + x[:nv], a, b)

    def evaluate(x):
        key = x.tobytes()
        if key not in cache:
            cache.clear()
            q, v, acc = unpack(x).sample(t)
            Y = motion_regressor(robot, MotionSamples(t, q, v, acc, np.zeros_like(v)))
            W = base.regressor(Y)
            cond, raw_cond = condition_number(W), condition_number(W, unit=False)
            tau = (Y @ pi).reshape(samples, nv)
            cache[key] = (q, v, tau, cond, raw_cond)
        return cache[key]

    def objective(x):
        _, _, _, cond, raw = evaluate(x)
        value = math.log(cond) + math.log(raw)
        return value if math.isfinite(value) else 1e3

    def constraints(x):  # >= 0 where every sample is within its limits
        q, v, tau = evaluate(x)[:3]
        return np.concatenate([
            (half - np.abs(q - middle)).ravel() / half.max(),
            (v_max - np.abs(v)).ravel() / v_max.max(),
            (tau_max - np.abs(tau)).ravel() / tau_max.max(),
        ])  # fmt: skip

    rng = np.random.default_rng(seed)
    w = 2.0 * math.pi / period
    best = None
    for _ in range(starts):
        for shrink in (1.0, 0.5, 0.25, 0.1, 0.05):  # a start within the limits
            amplitude = shrink * np.minimum(half * w, v_max)[:, None] / harmonics
            x0 = np.concatenate([
                rng.uniform(-0.2, 0.2, nv) * half,
                (rng.uniform(-1, 1, (nv, free)) * amplitude).ravel(),
                (rng.uniform(-1, 1, (nv, free)) * amplitude).ravel(),
            ])  # fmt: skip
            if constraints(x0).min() >= 0:
                break
        else:
            continue
        start = evaluate(x0)[3]
        result = minimize(objective, x0, method="SLSQP",
                          constraints=[{"type": "ineq", "fun": constraints}],
                          options={"maxiter": max_iterations, "ftol": 1e-6})  # fmt: skip
        x = result.x if constraints(result.x).min() >= -1e-6 else x0
        cond = evaluate(x)[3]
        if best is None or cond < best[1]:
            best = (x, cond, start, bool(result.success), str(result.message))
    if best is None:
        raise InvalidParameter(
            f"{robot.name}: no start keeps the joints within {margin:g} of their position, "
            "velocity and effort limits (the effort limits may be below what holding the arm "
            "takes); widen the margin or lengthen the period",
            name="limits",
        )
    x, cond, start, success, message = best
    q, v, tau = evaluate(x)[:3]
    peaks = {
        "position": float((np.abs(q - middle) / (half / margin)).max()),
        "velocity": float((np.abs(v) / (v_max / margin)).max()),
        "torque": float((np.abs(tau) / (tau_max / margin)).max()),
    }
    return ExcitationDesign(unpack(x), cond, start, peaks, success, message)
