"""A run's record: its series and what it says of itself (:class:`RecordingData`), with
nothing of files or figures; :class:`~pfollow.io.recording.Recording` adds its presentation
(figures, the viewer, the summary) and :mod:`pfollow.io.recording` reads and writes it. The
display, plotting and viewer modules name this class, below the recording module that
imports them."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..engines.series import with_recorded_series
from ..model.fourier_trajectory import FourierTrajectory
from ..simulation.engine_report import EngineReport

__all__ = ["RecordingData"]


@dataclass
@with_recorded_series
class RecordingData:
    """A run's record, read back from (or about to be written to) an HDF5 file.

    Time series have one row per sample: one per recorded series
    (:data:`pfollow.engines.series.RECORDED`: ``t`` [s] (N), ``q``, ``v``, ``u`` (N x n),
    ``xi``, ``xi_d`` (N x 3) [m], ``theta_dot_ref`` (N x n), ``p`` tool position and ``r``
    foot point (N x 3) [m], ``rotation`` the path frame at the foot point (N x 3 x 3),
    ``orientation_error`` (N x 3) [rad], ``a_hat`` (N x k)), then ``s``, ``s_d`` (N) [m].
    ``a_true`` (k) and ``estimate_names`` (k) describe the unknown parameters.
    """

    if TYPE_CHECKING:  # the series' fields, added from the table

        def __getattr__(self, name: str) -> np.ndarray: ...

    s: np.ndarray
    s_d: np.ndarray
    a_true: np.ndarray
    estimate_names: list[str]
    """The unknown parameters' names (the dataset ``param_names``)."""
    joint_names: list[str]
    joint_units: list[str]
    """Units of each joint's coordinate: "rad" or "m"."""
    config: dict = field(default_factory=dict)
    files: dict[str, str] = field(default_factory=dict)
    """{path: text} of each URDF file the configuration names, as the run read it
    (:mod:`pfollow.io.recorded_files`): the readers rebuild the robots from it when a file
    moved or changed."""
    saturated: np.ndarray | None = None
    """(N, n) whether each joint's command exceeded its torque limit; None without limits."""
    saturation_time: np.ndarray | None = None
    """Per joint, total time the command was saturated [s] (counted every step)."""
    saturation_start: np.ndarray | None = None
    """Per joint, first time it saturated [s], NaN if never."""
    consistency: dict = field(default_factory=dict)
    """Per body whose standard parameters are estimated, a
    :class:`~pfollow.model.parametrization.Consistency`: the first time [s] (NaN if never) and
    total time [s] that the estimated body was not physically consistent (its pseudo-inertia
    not positive semi-definite), its lowest lambda_min [kg m^2] and when, over the recorded
    samples; empty when the estimates are not the parameters of bodies
    (:meth:`pfollow.Parametrization.consistency`)."""
    beyond_limits: np.ndarray | None = None
    """(N, n) whether each joint was outside its URDF position limits; None if not watched."""
    limit_time: np.ndarray | None = None
    """Per joint, total time outside its position limits [s] (counted every step)."""
    limit_start: np.ndarray | None = None
    """Per joint, first time it left its position limits [s], NaN if never."""
    q_measured: np.ndarray | None = None
    """(N, nq) the positions the controller measured (``plant.sensors``); None without."""
    v_measured: np.ndarray | None = None
    """(N, nv) the velocities the controller measured; None without sensors."""
    clearance: np.ndarray | None = None
    """(N,) the smallest distance of the arm to any obstacle at each sample [m] (the config's
    ``scene.obstacles``); None without obstacles."""
    path_range: tuple[float, float] = (-np.inf, np.inf)
    """(s_min, s_max) of the path [m]; infinite for an unbounded curve."""
    status: str = "complete"
    message: str = "complete"
    wall_time: float = 0.0
    engine: EngineReport = field(default_factory=EngineReport)
    """How the run was computed (:class:`~pfollow.simulation.engine_report.EngineReport`,
    saved whole: :data:`ENGINE_ATTRIBUTES`)."""
    pfollow_version: str = ""
    pinocchio_version: str = ""
    created: str = ""
    path: Path | None = None

    @property
    def six_d(self) -> bool:
        """Whether the run's task had an orientation (``controller.kinematic.orientation``):
        its ``orientation_error`` is then the task's, else zeros (or NaN, read from a file
        written before the series existed)."""
        kinematic = (self.config.get("controller") or {}).get("kinematic") or {}
        return kinematic.get("orientation") is not None

    @property
    def name(self) -> str:
        return str(self.config.get("name") or (self.path.stem if self.path else "run"))

    @property
    def e_xi(self) -> np.ndarray:
        """(e_s, e2, e3) = xi - xi_d [m]."""
        return self.xi - self.xi_d

    @property
    def joint_trajectory(self) -> FourierTrajectory | None:
        """The run's joint trajectory (its config's ``trajectory``), None for a path."""
        section = self.config.get("trajectory")
        if not section:
            return None
        return FourierTrajectory(section["period"], section["centre"], section["a"], section["b"])

    @property
    def trajectory_error(self) -> np.ndarray | None:
        """q - q_d(t) (N x n) [rad, m] of a joint-trajectory run, None for a path."""
        trajectory = self.joint_trajectory
        return None if trajectory is None else self.q - trajectory.sample(self.t)[0]

    @property
    def a_tilde(self) -> np.ndarray:
        """Estimate errors a_hat - a (N x k)."""
        return self.a_hat - self.a_true

    @property
    def simulated_time(self) -> float:
        return float(self.t[-1] - self.t[0]) if len(self.t) else 0.0

    @property
    def real_time_factor(self) -> float:
        """Simulated time per wall-clock second."""
        return self.simulated_time / self.wall_time if self.wall_time > 0 else float("inf")

    @property
    def path_end_time(self) -> float | None:
        """When s_d reached an end of a finite path (and was held there) [s], or None."""
        lo, hi = self.path_range
        s_d = self.s_d
        # an end counts once s_d arrives at it, not where it starts
        arrived_hi = (s_d >= hi) & (np.minimum.accumulate(s_d) < hi)
        arrived_lo = (s_d <= lo) & (np.maximum.accumulate(s_d) > lo)
        at_end = arrived_hi | arrived_lo
        return float(self.t[np.argmax(at_end)]) if at_end.any() else None

    @property
    def torque_units(self) -> list[str]:
        return ["N m" if u == "rad" else "N" for u in self.joint_units]
