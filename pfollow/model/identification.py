"""Offline identification of a robot's base parameters from measured motion and torques.

The inverse dynamics are linear in the standard parameters, tau = Y(q, q', q'') pi, and in the
base parameters beta (:mod:`.identifiability`), tau = Y_1 beta. Given samples of q, v and the
torque u at a fixed rate, beta follows by least squares on the stacked Y_1, once the
acceleration is had:

- **Zero-phase filtering of v and u with the same filter.** v (and u) carry measurement noise;
  differentiating v amplifies it by the sample rate. A Butterworth low-pass of order 4 run
  forwards and backwards (``scipy.signal.filtfilt``: zero phase, squared magnitude) smooths v,
  the acceleration is the central difference of the filtered v, and u passes through the very
  same filter. The same filter on both sides of tau = Y beta keeps them consistent where the
  dynamics vary: filtering u and not the regressor's inputs would lag one against the other;
  and with zero phase, nothing lags (the filtered regressor of a causal filter would need the
  filter inside Y, Gautier's way; zero phase needs none offline). The filter's transients at the
  ends are cut (``edge`` samples each side).
- Then, every ``stride``-th sample (the filtered signals are smooth at the cutoff: denser rows
  add time, not information), Y_1 and u are stacked and solved by least squares
  (``numpy.linalg.lstsq``). The standard deviations are those of ordinary least squares,
  sigma^2 (W^T W)^-1 with sigma^2 the residual's variance, the noise taken white and equal on
  every joint; the condition number is that of W, each column scaled to unit norm (so that it
  measures the excitation, not the units).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidParameter, literal
from .identifiability import BaseParameters
from .parametrization.friction import FRICTION_KINDS
from .robot import Robot

__all__ = [
    "FRICTION_KINDS",
    "Identification",
    "MotionSamples",
    "condition_number",
    "filtered_motion",
    "friction_columns",
    "identify_base",
    "motion_regressor",
    "unit_columns",
]

FILTER_ORDER = 4
"""The Butterworth low-pass's order (applied twice: forwards and backwards)."""
DEFAULT_CUTOFF = 10.0
"""The low-pass's cutoff [Hz]: the path-following runs move below 2 Hz, measurement noise
sits at the sample rate."""
UNEXCITED_RATIO = 1e-6
"""A direction of the scaled W whose singular value is below this times the largest is
unexcited: the data cannot tell its parameters apart."""


@dataclass(frozen=True)
class MotionSamples:
    """Filtered motion and torque, on a common time grid (:func:`filtered_motion`)."""

    t: np.ndarray
    """[s], (N,)."""
    q: np.ndarray
    """[rad, m], (N, nq)."""
    v: np.ndarray
    """Filtered velocities [rad/s, m/s], (N, nv)."""
    a: np.ndarray
    """Their central differences [rad/s^2, m/s^2], (N, nv)."""
    u: np.ndarray
    """Filtered torques [N m, N], (N, nv)."""


def filtered_motion(
    t, q, v, u, cutoff: float = DEFAULT_CUTOFF, edge: int | None = None, source: str = "data"
) -> MotionSamples:
    """v and u through the same zero-phase Butterworth low-pass of ``cutoff`` [Hz], the
    acceleration by central differences of the filtered v, ``edge`` samples cut at each end
    (default: three periods of the cutoff). ``t`` must be evenly spaced [s]."""
    from scipy.signal import butter, filtfilt  # deferred, start-up: scipy.signal only when used

    t, q, v, u = (np.asarray(x, dtype=float) for x in (t, q, v, u))
    if t.ndim != 1 or len(t) < 3 or not (len(q) == len(v) == len(u) == len(t)):
        raise InvalidParameter(
            f"{source}: expected as many samples of t, q, v and u, at least 3; got "
            f"{len(t)}, {len(q)}, {len(v)}, {len(u)}",
            name="samples",
        )
    dt = np.diff(t)
    h = float(np.median(dt))
    if not (h > 0 and np.allclose(dt, h, rtol=1e-6, atol=1e-12)):
        raise InvalidParameter(
            literal(f"{source}: the samples are not evenly spaced in time (steps from "
                    f"{dt.min():.3g} to {dt.max():.3g} s)")
            + "; record every step at a fixed dt ({record_every})",
            name="t",
            mentions=("record_every",),
        )  # fmt: skip
    nyquist = 0.5 / h
    if not (math.isfinite(cutoff) and 0 < cutoff < nyquist):
        raise InvalidParameter(
            f"{cutoff!r} Hz must be in (0, {nyquist:g}) Hz (the samples' Nyquist frequency)",
            name="cutoff",
        )
    edge = math.ceil(3.0 / (cutoff * h)) if edge is None else int(edge)
    if len(t) <= 2 * edge + 3 * (FILTER_ORDER + 1):
        raise InvalidParameter(
            f"{source}: {len(t)} samples are too few for a {cutoff:g} Hz filter at "
            f"{1 / h:g} Hz (it cuts {edge} samples at each end); record longer or raise the "
            "cutoff",
            name="samples",
        )
    b, a = butter(FILTER_ORDER, cutoff / nyquist)
    v_f = filtfilt(b, a, v, axis=0)
    u_f = filtfilt(b, a, u, axis=0)
    acc = np.gradient(v_f, h, axis=0)
    keep = slice(edge, len(t) - edge)
    return MotionSamples(t[keep], q[keep], v_f[keep], acc[keep], u_f[keep])


@dataclass(frozen=True)
class Identification:
    """Base parameters identified by least squares (:func:`identify_base`)."""

    names: tuple[str, ...]
    """Each base parameter as a combination of standard ones, then the friction
    coefficients (``<joint>.viscous`` [N m s/rad], ``<joint>.coulomb`` [N m])."""
    estimate: np.ndarray
    """beta [the units of each combination's first term], then the friction coefficients."""
    std: np.ndarray
    """Its standard deviation (ordinary least squares)."""
    model_values: np.ndarray
    """beta of the robot's own (URDF) parameters."""
    condition_number: float
    """cond(W), W the stacked base regressor with unit-norm columns."""
    rows: int
    """Samples used (stacked rows / nv)."""
    residual_rms: np.ndarray
    """RMS of u - W beta per joint on the identification data [N m, N]."""
    base: BaseParameters

    friction: tuple[str, ...] = ()
    """The friction kinds identified (their coefficients follow the base parameters)."""
    smoothing: float = 0.0

    def predict(self, robot: Robot, motion: MotionSamples) -> np.ndarray:
        """The torques W(q, v, a) beta of ``motion`` (N x nv) [N m, N]."""
        W = _stack(robot, self.base, motion, 1, self.friction, self.smoothing)
        return (W @ self.estimate).reshape(len(motion.t), robot.nv)

    def relative_rms(self, robot: Robot, motion: MotionSamples) -> np.ndarray:
        """Per joint, RMS(u - W beta) / RMS(u) over ``motion`` (a recording not used)."""
        error = motion.u - self.predict(robot, motion)
        return np.sqrt(np.mean(error**2, axis=0)) / np.sqrt(np.mean(motion.u**2, axis=0))


def friction_columns(v: np.ndarray, friction: Sequence[str], smoothing: float) -> np.ndarray:
    """The friction part of the regressor for the velocities v (N x nv): per kind in
    ``friction`` one column per joint, as (N nv) x (len(friction) nv) rows in the order of
    the stacked torques."""
    n, nv = v.shape
    blocks = []
    for kind in friction:
        if kind == "viscous":
            values = v
        elif kind == "coulomb":
            values = np.tanh(v / smoothing) if smoothing > 0 else np.sign(v)
        else:
            raise InvalidParameter(
                f"{kind!r} is not one of {list(FRICTION_KINDS)}", name="friction"
            )
        block = np.zeros((n, nv, nv))
        block[:, np.arange(nv), np.arange(nv)] = values
        blocks.append(block.reshape(n * nv, nv))
    return np.hstack(blocks) if blocks else np.zeros((n * nv, 0))


def motion_regressor(
    robot: Robot, motion: MotionSamples, stride: int = 1, friction: Sequence[str] = (),
    smoothing: float = 0.0,
) -> np.ndarray:  # fmt: skip
    """The inverse dynamics regressor Y(q, v, a) of every ``stride``-th sample of ``motion``
    stacked ((N nv) x n_parameters, standard parameters), then the ``friction`` columns
    (:func:`friction_columns`)."""
    rows = [
        robot.inverse_dynamics_regressor(q, v, a)
        for q, v, a in zip(motion.q[::stride], motion.v[::stride], motion.a[::stride], strict=True)
    ]
    return np.hstack([np.vstack(rows), friction_columns(motion.v[::stride], friction, smoothing)])


def _stack(
    robot: Robot, base: BaseParameters, motion: MotionSamples, stride: int,
    friction: Sequence[str] = (), smoothing: float = 0.0,
) -> np.ndarray:  # fmt: skip
    """:func:`motion_regressor` on the base parameters (the friction columns kept)."""
    Y = motion_regressor(robot, motion, stride, friction, smoothing)
    n = robot.n_parameters
    return np.hstack([base.regressor(Y[:, :n]), Y[:, n:]])


def unit_columns(W: np.ndarray) -> np.ndarray:
    """W with every nonzero column scaled to unit norm: the scale-free stack whose condition
    number identification reports and the excitation design minimises."""
    scale = np.linalg.norm(W, axis=0)
    return W / np.where(scale > 0, scale, 1.0)


def condition_number(W: np.ndarray, unit: bool = True) -> float:
    """cond(W) (of :func:`unit_columns` of W by default); infinite when W is rank
    deficient."""
    sv = np.linalg.svd(unit_columns(W) if unit else W, compute_uv=False)
    return float(sv[0] / sv[-1]) if sv[-1] > 0 else math.inf


def identify_base(
    robot: Robot,
    motions: Sequence[MotionSamples],
    base: BaseParameters,
    stride: int = 5,
    friction: Sequence[str] = (),
    smoothing: float = 0.0,
) -> Identification:
    """beta by least squares on the base regressor of ``robot`` stacked over ``motions``
    (every ``stride``-th sample), and with ``friction`` (:data:`FRICTION_KINDS`) the friction
    coefficients of every joint after it (named ``<joint>.viscous``, ``<joint>.coulomb``;
    Coulomb as tanh(v / ``smoothing``) when it is > 0). Raises :class:`InvalidParameter` for
    too few samples, and for a stack that leaves directions unexcited (naming their largest
    terms)."""
    friction = tuple(friction)
    W = np.vstack([_stack(robot, base, m, stride, friction, smoothing) for m in motions])
    tau = np.concatenate([m.u[::stride].reshape(-1) for m in motions])
    r = W.shape[1]
    if W.shape[0] < 2 * r:
        raise InvalidParameter(
            f"{W.shape[0] // robot.nv} samples are too few for {r} base parameters (at least "
            f"{-(-2 * r // robot.nv)}); record longer or lower the stride",
            name="samples",
        )
    sv, vt = np.linalg.svd(unit_columns(W), full_matrices=False)[1:]
    weak = sv < UNEXCITED_RATIO * sv[0]
    joints = robot.velocity_names
    names = (*base.combinations, *(f"{j}.{kind}" for kind in friction for j in joints))
    if weak.any():
        directions = []
        for row in vt[weak][:3]:
            top = np.argsort(-np.abs(row))[:3]
            directions.append(" ".join(f"{row[k]:+.2f} {names[k].split(' ')[0]}" for k in top))
        raise InvalidParameter(
            f"the data leave {int(weak.sum())} of {r} base directions unexcited, e.g. "
            f"{'; '.join(directions)}: excite them (pfollow excite designs a motion that "
            "does) or identify fewer parameters",
            name="recordings",
        )
    estimate, *_ = np.linalg.lstsq(W, tau, rcond=None)
    residual = tau - W @ estimate
    dof = max(1, len(tau) - r)
    sigma2 = float(residual @ residual) / dof
    covariance = sigma2 * np.linalg.inv(W.T @ W)
    per_joint = residual.reshape(-1, robot.nv)
    return Identification(
        names=names,
        estimate=estimate,
        std=np.sqrt(np.clip(np.diag(covariance), 0.0, None)),
        model_values=np.r_[
            base.values(robot.standard_parameters), np.zeros(W.shape[1] - base.rank)
        ],
        condition_number=float(sv[0] / sv[-1]),
        rows=len(tau) // robot.nv,
        residual_rms=np.sqrt(np.mean(per_joint**2, axis=0)),
        base=base,
        friction=friction,
        smoothing=float(smoothing),
    )
