"""Offline identification of a robot's base parameters from measured motion and torques.

The inverse dynamics are linear in the standard parameters, tau = Y(q, q', q'') pi, and in the
base parameters beta (:mod:`.identifiability`), tau = Y_1 beta. Given samples of q, v and the
torque u at a fixed rate, beta follows by least squares, in three steps:

- **The acceleration where u acted** (:data:`ACCELERATIONS`), from differences of the raw v:
  ``forward``, Y at (q_k, v_k) with (v_{k+1} - v_k) / h: the semi-implicit Euler step, under
  which u_k = Y_k pi holds exactly; ``midpoint``, Y at the interval's midpoint with the same
  mean acceleration: a torque held over each sample on a continuous arm (a real drive, RK4
  under sampled control), second order in h; ``central``, Y at (q_k, v_k) with
  (v_{k+1} - v_{k-1}) / 2h: a torque that varies continuously, second order. The wrong scheme
  costs O(h) (2.5 % of the largest parameter on the UR5's helix at 1 kHz).
- **The filtered regressor** (Gautier's parallel filtering): the same zero-phase low-pass
  (a Butterworth of order 4 run forwards and backwards, ``scipy.signal.filtfilt``) applied to
  every column of the stacked regressor and to u. A linear filter F keeps F[u] = F[Y] pi
  exactly, where filtering the regressor's inputs instead (Y(q, Fv, (Fv)')) does not: Y is
  nonlinear in q and v, and that bias was 11 % of the largest parameter on a noise-free run.
  The noise that differencing v amplifies sits above the cutoff, where F removes it from the
  acceleration columns (Y is linear in the acceleration). The filter's transients at the ends
  are cut (``edge`` samples each side).
- **Least squares** on every ``stride``-th filtered row (``numpy.linalg.lstsq``). The filtered
  residual is correlated over the filter's memory and across joints, so the standard
  deviations are the sandwich (A^-1 S A^-1, A = W^T W) with S the long-run covariance of the
  scores W_k^T r_k, Newey and West's Bartlett weights over the filter's memory (``edge``
  samples, in strided rows); the condition number is that of W, each column scaled to unit
  norm (so that it measures the excitation, not the units).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import pairwise

import numpy as np

from ..exceptions import InvalidParameter, literal
from .identifiability import BaseParameters
from .parametrization.friction import FRICTION_KINDS
from .robot import Robot

__all__ = [
    "ACCELERATIONS",
    "FRICTION_KINDS",
    "Identification",
    "LowPass",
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
ACCELERATIONS = ("forward", "midpoint", "central")
"""Where the regressor is evaluated and with which acceleration (the module's first step):
``forward`` (semi-implicit Euler), ``midpoint`` (a torque held over each sample on a
continuous arm), ``central`` (a continuously varying torque)."""


@dataclass(frozen=True)
class LowPass:
    """A zero-phase Butterworth low-pass of ``cutoff`` [Hz] at ``rate`` [Hz], run forwards and
    backwards along the first axis (its squared magnitude, no phase)."""

    cutoff: float
    rate: float
    order: int = FILTER_ORDER

    def __post_init__(self) -> None:
        nyquist = 0.5 * self.rate
        if not (math.isfinite(self.cutoff) and 0 < self.cutoff < nyquist):
            raise InvalidParameter(
                f"{self.cutoff!r} Hz must be in (0, {nyquist:g}) Hz (the samples' Nyquist "
                "frequency)",
                name="cutoff",
            )

    @property
    def memory(self) -> int:
        """Samples over which its output is correlated, and its transient at each end: three
        periods of the cutoff."""
        return math.ceil(3.0 * self.rate / self.cutoff)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        from scipy.signal import butter, filtfilt  # deferred, start-up: scipy.signal when used

        b, a = butter(self.order, 2.0 * self.cutoff / self.rate)
        return np.asarray(filtfilt(b, a, x, axis=0))


@dataclass(frozen=True)
class MotionSamples:
    """Samples of a motion where the regressor is evaluated, and the torque that acted there
    (:func:`filtered_motion`); with ``low_pass``, the regressor's columns and u go through it
    and ``edge`` samples are cut at each end (:func:`motion_regressor`,
    :meth:`torques`)."""

    t: np.ndarray
    """[s], (N,)."""
    q: np.ndarray
    """[rad, m], (N, nq)."""
    v: np.ndarray
    """Velocities [rad/s, m/s], (N, nv)."""
    a: np.ndarray
    """Accelerations [rad/s^2, m/s^2], (N, nv)."""
    u: np.ndarray
    """Torques [N m, N], (N, nv), unfiltered."""
    low_pass: LowPass | None = None
    edge: int = 0

    def kept(self, x: np.ndarray, stride: int = 1) -> np.ndarray:
        """``x`` (samples first) through the low-pass, its ends cut, every ``stride``-th
        sample."""
        y = x if self.low_pass is None else self.low_pass(x)
        return y[self.edge : len(y) - self.edge : stride]

    def torques(self, stride: int = 1) -> np.ndarray:
        """u as the least squares sees it: filtered, cut, strided [N m, N], (N', nv)."""
        return self.kept(self.u, stride)

    @property
    def times(self) -> np.ndarray:
        """t of the rows kept (stride 1) [s]."""
        return self.t[self.edge : len(self.t) - self.edge]


def filtered_motion(
    t, q, v, u, cutoff: float = DEFAULT_CUTOFF, edge: int | None = None, source: str = "data",
    acceleration: str = "central", robot: Robot | None = None,
) -> MotionSamples:  # fmt: skip
    """Samples of a motion ready for least squares: the ``acceleration`` scheme
        (:data:`ACCELERATIONS`) on the raw samples, then a zero-phase Butterworth low-pass of
        ``cutoff`` [Hz] for the regressor's columns and u, ``edge`` samples cut at each end after
        it (default: its memory, three periods of the cutoff). ``t`` must be evenly spaced [s];
    ``robot`` interpolates q for ``midpoint`` where q is not a vector (a continuous joint)."""
    t, q, v, u = (np.asarray(x, dtype=float) for x in (t, q, v, u))
    if t.ndim != 1 or len(t) < 3 or not (len(q) == len(v) == len(u) == len(t)):
        raise InvalidParameter(
            f"{source}: expected as many samples of t, q, v and u, at least 3; got "
            f"{len(t)}, {len(q)}, {len(v)}, {len(u)}",
            name="samples",
        )
    if acceleration not in ACCELERATIONS:
        raise InvalidParameter(
            f"{acceleration!r} is not one of {list(ACCELERATIONS)}", name="acceleration"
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
    low_pass = LowPass(float(cutoff), 1.0 / h)
    edge = low_pass.memory if edge is None else int(edge)
    if len(t) <= 2 * edge + 3 * (FILTER_ORDER + 1) + 2:
        raise InvalidParameter(
            f"{source}: {len(t)} samples are too few for a {cutoff:g} Hz filter at "
            f"{1 / h:g} Hz (it cuts {edge} samples at each end); record longer or raise the "
            "cutoff",
            name="samples",
        )
    forward = np.diff(v, axis=0) / h
    if acceleration == "forward":
        samples = (t[:-1], q[:-1], v[:-1], forward, u[:-1])
    elif acceleration == "midpoint":
        samples = (t[:-1] + 0.5 * h, _midpoints(q, v.shape[1], robot, source),
                   0.5 * (v[:-1] + v[1:]), forward, u[:-1])  # fmt: skip
    else:
        samples = (t[1:-1], q[1:-1], v[1:-1], 0.5 * (forward[:-1] + forward[1:]), u[1:-1])
    return MotionSamples(*samples, low_pass=low_pass, edge=edge)


def _midpoints(q: np.ndarray, nv: int, robot: Robot | None, source: str) -> np.ndarray:
    """The configurations halfway between successive samples of q."""
    if q.shape[1] == nv and (robot is None or robot.euclidean):
        return 0.5 * (q[:-1] + q[1:])
    if robot is None:
        raise InvalidParameter(
            f"{source}: q has {q.shape[1]} columns for {nv} velocities (a continuous joint); "
            "give the robot to interpolate it",
            name="robot",
        )
    import pinocchio as pin  # deferred, start-up: pinocchio only when used

    return np.array([pin.interpolate(robot.model, a, b, 0.5) for a, b in pairwise(q)])


@dataclass(frozen=True)
class Identification:
    """Base parameters identified by least squares (:func:`identify_base`)."""

    names: tuple[str, ...]
    """Each base parameter as a combination of standard ones, then the friction
    coefficients (``<joint>.viscous`` [N m s/rad], ``<joint>.coulomb`` [N m])."""
    estimate: np.ndarray
    """beta [the units of each combination's first term], then the friction coefficients."""
    std: np.ndarray
    """Its standard deviation: the sandwich over the filter's memory (the module's third
    step)."""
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
        """The filtered torques W beta of ``motion`` (its rows kept, x nv) [N m, N]."""
        W = _stack(robot, self.base, motion, 1, self.friction, self.smoothing)
        return (W @ self.estimate).reshape(-1, robot.nv)

    def relative_rms(self, robot: Robot, motion: MotionSamples) -> np.ndarray:
        """Per joint, RMS(u - W beta) / RMS(u) of the filtered torques of ``motion`` (a
        recording not used)."""
        u = motion.torques()
        error = u - self.predict(robot, motion)
        return np.sqrt(np.mean(error**2, axis=0)) / np.sqrt(np.mean(u**2, axis=0))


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
    """The inverse dynamics regressor Y(q, v, a) of every sample of ``motion``, then the
    ``friction`` columns (:func:`friction_columns`), each column through the motion's low-pass
    (the filtered regressor), its ends cut and every ``stride``-th sample kept, stacked
    ((N' nv) x (n_parameters + friction), standard parameters)."""
    n, nv = motion.v.shape
    Y = np.empty((n, nv, robot.n_parameters))
    for k, (q, v, a) in enumerate(zip(motion.q, motion.v, motion.a, strict=True)):
        Y[k] = robot.inverse_dynamics_regressor(q, v, a)
    F = friction_columns(motion.v, friction, smoothing).reshape(n, nv, -1)
    rows = motion.kept(np.concatenate([Y, F], axis=2), stride)
    return rows.reshape(-1, rows.shape[2])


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
    stacks = [_stack(robot, base, m, stride, friction, smoothing) for m in motions]
    W = np.vstack(stacks)
    tau = np.concatenate([m.torques(stride).reshape(-1) for m in motions])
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
    lags = [math.ceil(m.edge / stride) for m in motions]
    covariance = _sandwich(W, residual, [len(x) for x in stacks], robot.nv, lags)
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


def _sandwich(
    W: np.ndarray, residual: np.ndarray, sizes: Sequence[int], nv: int, lags: Sequence[int]
) -> np.ndarray:
    """The covariance of least squares' estimate when the residual is correlated across the
    nv joints of a sample and over ``lags`` samples of each motion (the stack's ``sizes``
    rows each): A^-1 S A^-1, A = W^T W, S = sum over lags l <= L of (1 - l / (L + 1))
    (G_l + G_l^T) (G_0 once), G_l = sum_k g_k g_{k+l}^T of the scores g_k = W_k^T r_k
    (Newey and West 1987: positive semi-definite by construction)."""
    p = W.shape[1]
    S = np.zeros((p, p))
    start = 0
    for size, lag in zip(sizes, lags, strict=True):
        Wm = W[start : start + size].reshape(-1, nv, p)
        rm = residual[start : start + size].reshape(-1, nv)
        start += size
        g = np.einsum("kjp,kj->kp", Wm, rm)
        S += g.T @ g
        for lag_k in range(1, min(lag, len(g) - 1) + 1):
            weight = 1.0 - lag_k / (lag + 1.0)
            G = g[:-lag_k].T @ g[lag_k:]
            S += weight * (G + G.T)
    A_inv = np.linalg.inv(W.T @ W)
    return A_inv @ S @ A_inv
