"""The built-in metrics of a run, each a number (or a text) computed from its result."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np


def _path_errors(result) -> np.ndarray:
    return np.linalg.norm(result.e_xi, axis=1) if len(result.t) else np.full(1, np.nan)


def _normal_errors(result) -> np.ndarray:
    return np.linalg.norm(result.e_xi[:, 1:], axis=1) if len(result.t) else np.full(1, np.nan)


def _settling_time(result, threshold: float = 1e-3) -> float:
    """The first time [s] after which |e_xi| stays below ``threshold`` [m] (NaN if never)."""
    errors = _path_errors(result)
    above = np.nonzero(errors >= threshold)[0]
    if not len(above):
        return float(result.t[0]) if len(result.t) else float("nan")
    last = above[-1]
    return float(result.t[last + 1]) if last + 1 < len(result.t) else float("nan")


def _torque_variation(result, window: float = 2.0) -> float:
    """sum_k sum_j |u_j(k+1) - u_j(k)| over the recorded samples of the last ``window``
    seconds [N m, N]: the chattering of a switching law."""
    if len(result.t) < 2:
        return float("nan")
    last = result.t >= result.t[-1] - window
    return float(np.abs(np.diff(result.u[last], axis=0)).sum())


def _last_max_speed_error(result, window: float = 2.0) -> float:
    """max |v - theta_dot_ref| over the recorded samples of the last ``window`` seconds."""
    if not len(result.t):
        return float("nan")
    last = result.t >= result.t[-1] - window
    return float(np.abs(result.e_dot[last]).max())


def _per_joint(values: np.ndarray, prefix: str) -> dict[str, float]:
    return {f"{prefix}_{j}": float(x) for j, x in enumerate(values)}


METRICS: dict[str, Callable] = {
    "final_path_error": lambda r, e: float(_path_errors(r)[-1]),
    "rms_path_error": lambda r, e: float(np.sqrt(np.mean(_path_errors(r) ** 2))),
    "final_normal_error": lambda r, e: float(_normal_errors(r)[-1]),
    "final_e2": lambda r, e: float(r.e_xi[-1, 1]) if len(r.t) else float("nan"),
    "final_e3": lambda r, e: float(r.e_xi[-1, 2]) if len(r.t) else float("nan"),
    "settling_time": lambda r, e: _settling_time(r),
    "torque_variation": lambda r, e: _torque_variation(r),
    "final_speed_error": lambda r, e: _last_max_speed_error(r),
    "max_torque": lambda r, e: _per_joint(
        np.abs(r.u).max(axis=0) if len(r.t) else np.full(r.u.shape[1], np.nan), "max_torque"
    ),
    "saturation_time": lambda r, e: _per_joint(
        r.saturation_time if r.saturation_time is not None else np.zeros(r.u.shape[1]),
        "saturation_time",
    ),
    "final_estimate_error": lambda r, e: _per_joint(
        r.a_hat[-1] - e.a_true if len(r.t) else np.full(len(e.a_true), np.nan),
        "final_estimate_error",
    ),
    "status": lambda r, e: r.status,
    "wall_time": lambda r, e: float(r.wall_time),
    "build_time": lambda r, e: float(r.engine.build_time),
}
"""Each metric by name: (result, experiment) -> a value, or a mapping of columns (per joint
or per estimate: ``max_torque_0``, ...). Path errors are |xi - xi_d| [m]; the normal-plane
error |(e2, e3)| [m] and each of e2, e3 at the end, signed [m]; the settling time the first
time [s] after which |xi - xi_d| stays below 1 mm; the torque's total variation over the
recorded samples of the last 2 s (sum of |delta u| [N m, N]) and max |e_dot| there; max |u|
per joint [N m, N]; the time each
joint's torque was saturated [s]; the final estimate minus the true value per unknown
parameter; the run's status; its wall and build times [s]."""


def metric_values(names: list[str], result, experiment) -> dict[str, object]:
    """The metrics ``names`` of a run as one flat mapping of columns."""
    row: dict[str, object] = {}
    for name in names:
        value = METRICS[name](result, experiment)
        row.update(value if isinstance(value, dict) else {name: value})
    return row
