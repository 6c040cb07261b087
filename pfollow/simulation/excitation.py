"""How well a run excites the unknown parameters: the information matrix of its regressor.

Along a recorded run, the adaptive law's regressor Y1(q, v, theta_dot_ref, theta_ddot_ref)
(eq. 36) is evaluated at every sample and W(t) = integral over [t - T, t] of Y1^T Y1 dt is
formed for a sliding window of length T, and over the whole run. The run is persistently
exciting over T (the usual definition) when the smallest eigenvalue of W stays above a
positive bound alpha for every window; the eigenvectors of the smallest eigenvalues are the
directions of the parameter space that the motion leaves unexcited (along them the
estimates are never corrected, eq. 37, and may keep any error).
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from ..constants import lift_constants
from ..exceptions import InvalidParameter

EXCITED_RATIO = 1e-8
"""A window counts as exciting when lambda_min(W) > this times the run's largest
lambda_max(W): below it, the direction is numerically unexcited."""
WINDOW_TIME_CONSTANTS = 3.0
"""The default window: this many time constants 1/lambda_min(Kp) of the kinematic loop."""

UNITS = {
    "m": "kg", "mc_x": "kg m", "mc_y": "kg m", "mc_z": "kg m", "a4": "kg", "a5": "N m",
    "viscous": "N m s/rad", "coulomb": "N m",
}  # fmt: skip
"""Units by name suffix (a friction coefficient's as for a revolute joint)."""


def parameter_unit(name: str) -> str:
    """The unit of an estimate by its name (``link3.I_xx`` kg m^2, ``a5`` N m; a base
    combination has the unit of its first term)."""
    suffix = name.split(" ")[0].split(".")[-1]
    return "kg m^2" if suffix.startswith("I_") else UNITS.get(suffix, "")


def short_name(name: str) -> str:
    """A base combination by its first term (``link3.m + link2.m`` -> ``link3.m + ...``)."""
    return name.split(" ")[0] + (" + ..." if " " in name else "")


@dataclass(frozen=True)
class Excitation:
    """The excitation of one run's unknown parameters (:func:`excitation`)."""

    t: np.ndarray
    """The recorded sample times [s]."""
    window: float
    """The sliding window's length T [s]."""
    lambda_min: np.ndarray
    """lambda_min of W over [t - T, t] at each sample (NaN before the first full window)."""
    lambda_max: np.ndarray
    information: np.ndarray
    """W over the whole run (k x k)."""
    names: tuple[str, ...]
    units: tuple[str, ...]
    estimate_error: np.ndarray
    """a_hat - a_true at each sample (N x k)."""

    @property
    def ratio(self) -> np.ndarray:
        """lambda_min / lambda_max of W over the window ending at each sample (NaN before
        the first full window): how evenly the window excites every direction."""
        with np.errstate(invalid="ignore", divide="ignore"):
            return self.lambda_min / self.lambda_max

    @property
    def level(self) -> float:
        """alpha: the least lambda_min(W) over every full window (the PE lower bound)."""
        full = self.lambda_min[np.isfinite(self.lambda_min)]
        return float(full.min()) if full.size else float("nan")

    @property
    def persistently_exciting(self) -> bool:
        """Whether every full window has lambda_min(W) > EXCITED_RATIO times the largest
        lambda_max(W) of the run's windows."""
        top = np.nanmax(self.lambda_max) if np.isfinite(self.lambda_max).any() else np.nan
        return bool(self.level > EXCITED_RATIO * top)

    def directions(self) -> list[tuple[float, dict[str, float]]]:
        """The eigenpairs of the whole run's W, least excited first: (eigenvalue, the unit
        eigenvector by parameter name)."""
        values, vectors = np.linalg.eigh(self.information)
        return [
            (float(values[i]), dict(zip(self.names, vectors[:, i].tolist(), strict=True)))
            for i in range(len(values))
        ]

    def error_along_directions(self) -> np.ndarray:
        """Rows (eigenvalue, estimate error along its unit eigenvector at the start, at the
        end) for every eigenpair of the whole run's W, least excited first: the estimates
        converge along the excited directions only."""
        values, vectors = np.linalg.eigh(self.information)
        start, end = self.estimate_error[0] @ vectors, self.estimate_error[-1] @ vectors
        return np.column_stack([values, start, end])

    def unexcited(self) -> list[tuple[float, dict[str, float]]]:
        """The directions whose eigenvalue of the whole run's W is below EXCITED_RATIO times
        the largest."""
        pairs = self.directions()
        top = pairs[-1][0] if pairs else 0.0
        return [(lam, vec) for lam, vec in pairs if lam <= EXCITED_RATIO * top]

    def summary(self) -> str:
        """A few lines: window, PE verdict, the extreme eigenvalues, the unexcited
        directions with their largest components."""
        total = np.maximum(np.linalg.eigvalsh(self.information), 0.0)  # PSD: round-off
        verdict = (
            "persistently exciting" if self.persistently_exciting else "NOT persistently exciting"
        )
        lines = [
            f"excitation of {len(self.names)} unknown parameter(s), window T = {self.window:g} s: "
            f"{verdict} (alpha = min lambda_min(W_T) = {self.level:.3g})",
            f"  whole run: lambda_min(W) = {total[0]:.3g}, lambda_max(W) = {total[-1]:.3g}, "
            f"ratio {total[0] / total[-1] if total[-1] > 0 else float('nan'):.3g}",
        ]
        unexcited = self.unexcited()
        if unexcited:
            lines.append(f"  {len(unexcited)} direction(s) below {EXCITED_RATIO:g} lambda_max:")
        for lam, vec in self.directions()[: max(1, min(3, len(unexcited)))]:
            big = sorted(vec.items(), key=lambda kv: -abs(kv[1]))[:4]
            terms = " ".join(f"{c:+.3f} ({short_name(n)}) [{parameter_unit(n)}]" for n, c in big)
            lines.append(f"  least excited direction (eigenvalue {lam:.3g}): {terms}")
        table = self.error_along_directions()
        for label, (lam, a, b) in (("most", table[-1]), ("least", table[0])):
            lines.append(
                f"  estimate error along the {label} excited direction (eigenvalue {lam:.3g}): "
                f"{a:+.3g} at the start, {b:+.3g} at the end"
            )
        return "\n".join(lines)


def excitation_of(recording, experiment, window: float | None = None) -> Excitation:
    """The excitation of ``recording``'s unknown parameters over windows of ``window``
    seconds (default :data:`WINDOW_TIME_CONSTANTS` time constants of the kinematic loop, at
    most the run); ``experiment`` is the run's (:func:`pfollow.excitation` rebuilds it from
    the recording's configuration)."""
    dynamic = experiment.simulator.controller.dynamic
    par = getattr(dynamic, "parametrization", None)
    if par is None or not par.size:
        raise InvalidParameter("the run has no unknown parameters to excite", name="excitation")
    n = len(recording.t)
    if n < 2:
        raise InvalidParameter(f"the recording holds {n} sample(s), need two", name="excitation")
    recorded = recording.a_hat.shape[1] if recording.a_hat.ndim == 2 else 0
    if recorded < par.size:
        raise InvalidParameter(
            f"the configuration has {par.size} unknowns ({list(par.estimate_names)})"
            f" but the recording holds {recorded} estimates; it is a recording of another "
            "configuration",
            name="excitation",
        )
    Y = regressor_along(experiment, recording)
    h = np.diff(recording.t, prepend=recording.t[0])  # the rectangle rule, left to right
    h[0] = h[1] if n > 1 else 0.0
    YtY = np.einsum("nij,nik->njk", Y, Y) * h[:, None, None]
    cumulative = np.cumsum(YtY, axis=0)
    if window is None:
        kp = np.linalg.eigvalsh(np.atleast_2d(experiment.simulator.controller.kinematic.Kp))
        window = WINDOW_TIME_CONSTANTS / float(kp[0])
    window = float(min(window, recording.t[-1] - recording.t[0]))
    if not window > 0:
        raise InvalidParameter(f"--window: {window!r} must be > 0 s")
    start = np.searchsorted(recording.t, recording.t - window + 1e-12)
    W = cumulative - np.where((start > 0)[:, None, None], cumulative[start - 1], 0.0)
    full = recording.t - recording.t[0] >= window - 1e-9
    eig = np.linalg.eigvalsh(W)
    # W is positive semi-definite: a negative eigenvalue is round-off (-1e-17 on an
    # unexcited run), and reads 0
    eig = np.where(np.abs(eig) <= 1e-12 * np.abs(eig).max(axis=1, keepdims=True), 0.0, eig)
    eig = np.maximum(eig, 0.0)
    lam_min = np.where(full, eig[:, 0], np.nan)
    lam_max = np.where(full, eig[:, -1], np.nan)
    names = tuple(par.estimate_names)
    error = recording.a_hat.reshape(n, -1) - np.asarray(recording.a_true).reshape(1, -1)
    return Excitation(
        recording.t.copy(), window, lam_min, lam_max, cumulative[-1], names,
        tuple(parameter_unit(nm) for nm in names), error,
    )  # fmt: skip


def regressor_along(experiment, recording) -> np.ndarray:
    """Y1(q, v, theta_dot_ref, theta_ddot_ref) of the adaptive law at every sample of
    ``recording`` (N x nv x k), the reference recomputed from the recorded (t, q, v) and
    foot point by the stages' expressions on the symbolic arm, mapped over all samples in
    one call."""
    from ..engines.arm import CheckedArms  # deferred, start-up: pinocchio only when used
    from ..engines.cascade import controller_function  # deferred, start-up: pydantic only when used

    ctl = experiment.simulator.controller
    par = ctl.dynamic.parametrization
    arm_of = CheckedArms((ctl.kinematic.robot, ctl.dynamic.model))
    with lift_constants() as lifted:
        cascade = controller_function(ctl, arm_of, lifted)
    robot = ctl.kinematic.robot
    nq, nv, k = robot.nq, robot.nv, par.size
    t, s = ca.SX.sym("t"), ca.SX.sym("s")
    q, v, a = ca.SX.sym("q", nq), ca.SX.sym("v", nv), ca.SX.sym("a", k)
    x = ca.vertcat(a, ca.DM.zeros(ctl.state_size - k))  # a law's internal states: unused
    out = cascade.call({"t": t, "q": q, "v": v, "x": x, "s_hint": s, "constants": lifted.values})
    tau = par.symbolic_torque(arm_of(ctl.dynamic.model), q, v, out["theta_dot_ref"],
                              out["theta_ddot_ref"], a)  # fmt: skip
    Y1 = ca.jacobian(tau, a)
    fn = ca.Function("pfollow_excitation", [t, q, v, a, s], [ca.vec(Y1)])
    n = len(recording.t)
    mapped = fn.map(n)
    a_hat = recording.a_hat[:, :k].reshape(n, k)
    columns = mapped(recording.t, recording.q.T, recording.v.T, a_hat.T, recording.s)
    return np.asarray(columns).T.reshape(n, k, nv).transpose(0, 2, 1)
