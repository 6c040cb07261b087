"""Figures of a recording, or of several overlaid, in the layout of the paper's Figs. 4-10.
Plots compute nothing: every curve is a series of a :class:`~pfollow.io.recording.Recording`."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure

if TYPE_CHECKING:  # a type only: Recording.plot() imports this module
    from .record import RecordingData as Recording  # the record (recording.py presents it)

ERROR_LABELS = (
    ("e_s = s - s_d", "$e_s$ [m]"),
    ("e_2 = q_2 - q_{2d}", "$e_2$ [m]"),
    ("e_3 = q_3 - q_{3d}", "$e_3$ [m]"),
)


Runs = Sequence[tuple[str, "Recording"]]
"""Recordings with the label each is drawn under (its run's name)."""


def labelled(recs: Sequence[Recording]) -> list[tuple[str, Recording]]:
    """Each recording with its run's name as label (the file's stem added where two share a
    name)."""
    names = [rec.name for rec in recs]
    out = []
    for rec, name in zip(recs, names, strict=True):
        if names.count(name) > 1 and rec.path is not None:
            name = f"{name} ({rec.path.stem})"
        out.append((name, rec))
    return out


def same_robot(runs: Runs) -> bool:
    """Whether every run is of one robot (same joints, same robot section): joint plots
    overlay only then."""
    first = runs[0][1]
    return all(
        rec.joint_names == first.joint_names
        and rec.config.get("robot") == first.config.get("robot")
        for _, rec in runs
    )


def _equal_axes(ax, points: np.ndarray) -> None:
    """Equal scale on the three axes of a 3-D plot: the box of the points, cubed."""
    if not len(points):
        return
    lo, hi = points.min(axis=0), points.max(axis=0)
    centre, half = 0.5 * (lo + hi), 0.5 * float(np.max(hi - lo)) or 0.5
    for set_lim, c in zip((ax.set_xlim, ax.set_ylim, ax.set_zlim), centre, strict=True):
        set_lim(c - half, c + half)
    ax.set_box_aspect((1.0, 1.0, 1.0))


def plot_path(runs: Runs, ax) -> None:
    """The desired path (foot points r(s)) and the tool's trajectory p (Fig. 4a), one tool
    curve per run; the axes equal-scaled."""
    single = len(runs) == 1
    paths_differ = any(rec.config.get("path") != runs[0][1].config.get("path") for _, rec in runs)
    for k, (label, rec) in enumerate(runs):
        color = "tab:red" if single else f"C{k}"
        if (k == 0 or paths_differ) and rec.joint_trajectory is None:
            ax.plot(*rec.r.T, color="tab:blue" if single else "0.4", lw=1.5,
                    label="path r(s)" if k == 0 else None)  # fmt: skip
        ax.plot(*rec.p.T, color=color, lw=1.0, ls="--", label="tool p(t)" if single else label)
        if len(rec.p):
            ax.scatter(*rec.p[0], color=color, s=20, label="start" if single else None)
    if not any(len(rec.p) for _, rec in runs):
        ax.text2D(0.5, 0.5, "no samples", ha="center", transform=ax.transAxes)
    points = np.concatenate([np.r_[rec.r, rec.p] for _, rec in runs])
    _equal_axes(ax, points[np.isfinite(points).all(axis=1)])  # (no path: r is NaN)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=8)


def plot_error(runs: Runs, ax, i: int) -> None:
    """One component of e_xi against time (Figs. 4b-d), one curve per run."""
    for k, (label, rec) in enumerate(runs):
        ax.plot(rec.t, rec.e_xi[:, i], color="tab:blue" if len(runs) == 1 else f"C{k}",
                lw=1.2, label=label)  # fmt: skip
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ERROR_LABELS[i][1])
    if len(runs) > 1:
        ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def plot_tracking_error(runs: Runs, ax) -> None:
    """A joint trajectory's tracking error q - q_d per joint against time, for the runs
    without a path (:attr:`Recording.trajectory_error`)."""
    styles = ("-", "--", ":", "-.")
    for k, (label, rec) in enumerate(runs):
        error = rec.trajectory_error
        if error is None:
            continue
        for j, name in enumerate(rec.joint_names):
            ax.plot(rec.t, error[:, j], color=f"C{j}", ls=styles[k % len(styles)], lw=1.0,
                    label=name if len(runs) == 1 else f"{label}: {name}")  # fmt: skip
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("q - q_d [rad, m]")
    ax.legend(fontsize=7, ncol=2)
    ax.grid(alpha=0.3)


def estimate_units(runs: Runs) -> list[str]:
    """The units of the runs' estimates, in order of appearance (kg, kg m, kg m^2, N m; an
    estimate whose unit is not known by its name under "")."""
    from ..simulation.excitation import parameter_unit  # deferred, start-up: casadi only when used

    units: list[str] = []
    for _, rec in runs:
        for name in rec.estimate_names:
            unit = parameter_unit(name)
            if unit not in units:
                units.append(unit)
    return units


def plot_estimate_errors(runs: Runs, ax, unit: str | None = None) -> None:
    """a_hat - a for each unknown parameter of the unit ``unit`` (Figs. 5, 7, 10; all of them
    when None), labelled by parameter (and run, when several)."""
    from ..simulation.excitation import parameter_unit  # deferred, start-up: casadi only when used

    drawn = 0
    for label, rec in runs:
        for j, name in enumerate(rec.estimate_names):
            if unit is not None and parameter_unit(name) != unit:
                continue
            text = name if len(runs) == 1 else f"{label}: {name}"
            ax.plot(rec.t, rec.a_tilde[:, j], lw=1.2, label=text)
            drawn += 1
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\hat a - a$" + (f" [{unit}]" if unit else ""))
    if drawn:
        ax.legend(fontsize=7, ncol=2 if drawn > 6 else 1)
    else:
        ax.text(0.5, 0.5, "no unknown parameters", ha="center", va="center", transform=ax.transAxes)
    ax.grid(alpha=0.3)


def plot_torques(runs: Runs, ax) -> None:
    """The commanded joint torques and forces (runs of one robot)."""
    rec0 = runs[0][1]
    for k, (label, rec) in enumerate(runs):
        for j, (name, unit) in enumerate(zip(rec.joint_names, rec0.torque_units, strict=True)):
            text = f"{name} [{unit}]" if len(runs) == 1 else f"{label}: {name}"
            ls = "-" if len(runs) == 1 else ("-", "--", ":", "-.")[k % 4]
            ax.plot(rec.t, rec.u[:, j], lw=1.0, ls=ls, color=f"C{j}", label=text)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u [N m or N]")
    ax.legend(fontsize=7)
    ax.grid(alpha=0.3)


def plot_orientation_error(runs: Runs, ax) -> None:
    """log3(R_d^T R) against time, for a 6-D task."""
    for k, (label, rec) in enumerate(runs):
        if not rec.six_d:
            continue
        for i, axis in enumerate("xyz"):
            text = f"$e_{{R,{axis}}}$" + ("" if len(runs) == 1 else f" {label}")
            ax.plot(rec.t, rec.orientation_error[:, i], lw=1.2, color=f"C{i}",
                    ls=("-", "--", ":", "-.")[k % 4], label=text)  # fmt: skip
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\log_3(R_d^T R)$ [rad]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _title(runs: Runs) -> str:
    if len(runs) > 1:
        return " vs ".join(label for label, _ in runs)
    rec = runs[0][1]
    status = "" if rec.status == "complete" else f" ({rec.message})"
    return f"{rec.name}{status}"


def plot_recording(rec: Recording, out_dir: str | Path) -> list[Path]:
    """Write path.png, errors.png, estimates.png, torques.png and summary.png to out_dir, and
    orientation.png for a 6-D task (:func:`plot_recordings` of one run)."""
    return plot_recordings([rec], out_dir)


def plot_recordings(recs: Sequence[Recording], out_dir: str | Path) -> list[Path]:
    """The figures of one run, or of several overlaid and labelled by run name, as the
    paper's Figs. 7-10 compare runs: path.png (equal-scaled), errors.png, estimates.png (one
    axis per unit), torques.png (runs of one robot only), orientation.png (6-D tasks) and
    summary.png, written to ``out_dir``."""
    if not recs:
        raise ValueError("plot_recordings: no recording")
    runs = labelled(recs)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []
    joints = same_robot(runs)
    six_d = any(rec.six_d for _, rec in runs)
    units: list[str | None] = [*estimate_units(runs)] or [None]

    def save(fig, name):
        fig.suptitle(_title(runs), fontsize=10)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        written.append(path)

    fig = Figure(figsize=(6, 5))
    plot_path(runs, fig.add_subplot(projection="3d"))
    save(fig, "path.png")

    tracking = all(rec.joint_trajectory is not None for _, rec in runs)
    if tracking:  # joint trajectories: no path errors
        fig = Figure(figsize=(7, 3.5))
        plot_tracking_error(runs, fig.subplots())
    else:
        fig = Figure(figsize=(7, 7))
        for i, ax in enumerate(fig.subplots(3, 1, sharex=True)):
            plot_error(runs, ax, i)
    save(fig, "errors.png")

    fig = Figure(figsize=(7, 0.5 + 3.0 * len(units)))
    for unit, ax in zip(
        units, np.atleast_1d(fig.subplots(len(units), 1, sharex=True)), strict=True
    ):
        plot_estimate_errors(runs, ax, unit)
    save(fig, "estimates.png")

    if joints:
        fig = Figure(figsize=(7, 3.5))
        plot_torques(runs, fig.subplots())
        save(fig, "torques.png")

    if six_d:
        fig = Figure(figsize=(7, 3.5))
        plot_orientation_error(runs, fig.subplots())
        save(fig, "orientation.png")

    panels: list[Callable[..., None]] = [lambda ax, i=i: plot_error(runs, ax, i) for i in range(3)]
    if tracking:
        panels = [lambda ax: plot_tracking_error(runs, ax)]
    panels += [lambda ax, u=u: plot_estimate_errors(runs, ax, u) for u in units]
    if joints:
        panels.append(lambda ax: plot_torques(runs, ax))
    if six_d:
        panels.append(lambda ax: plot_orientation_error(runs, ax))
    rows = -(-(1 + len(panels)) // 3)
    fig = Figure(figsize=(14, 4 * rows))
    plot_path(runs, fig.add_subplot(rows, 3, 1, projection="3d"))
    for k, panel in enumerate(panels):
        panel(fig.add_subplot(rows, 3, 2 + k))
    save(fig, "summary.png")
    return written


def plot_excitation(ex, out_dir: str | Path, title: str = "") -> list[Path]:
    """``excitation.png``: lambda_min and lambda_max of the windowed information matrix W
    against time, their ratio, and the estimate errors below them; ``direction.png``: the
    least excited direction of the whole run's W, by parameter. ``ex`` is an
    :class:`~pfollow.simulation.excitation.Excitation`."""
    from ..simulation.excitation import short_name  # deferred, start-up: casadi only when used

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    fig = Figure(figsize=(8, 8))
    (top, middle, bottom) = fig.subplots(3, 1, sharex=True)
    middle.semilogy(ex.t, np.clip(ex.ratio, 1e-300, None), color="tab:purple")
    middle.set_ylabel(r"$\lambda_{min} / \lambda_{max}$")
    middle.grid(True, which="both", alpha=0.3)
    top.semilogy(ex.t, ex.lambda_min, color="tab:blue", label=r"$\lambda_{min}(W_T)$")
    top.semilogy(ex.t, ex.lambda_max, color="tab:gray", lw=0.8, label=r"$\lambda_{max}(W_T)$")
    top.set_ylabel(f"eigenvalues of W over T = {ex.window:g} s")
    top.legend(fontsize=8)
    top.grid(True, which="both", alpha=0.3)
    for j, name in enumerate(ex.names):
        label = f"{short_name(name)} [{ex.units[j]}]"
        bottom.plot(ex.t, ex.estimate_error[:, j], lw=1.0, label=label)
    bottom.axhline(0.0, color="0.6", lw=0.6)
    bottom.set_xlabel("t [s]")
    bottom.set_ylabel("estimate error")
    bottom.legend(fontsize=7, ncol=2 if len(ex.names) > 4 else 1)
    fig.suptitle(title or "excitation of the unknown parameters", fontsize=10)
    fig.tight_layout()
    paths = [out / "excitation.png", out / "direction.png"]
    fig.savefig(paths[0], dpi=110)
    lam, vec = ex.directions()[0]
    fig = Figure(figsize=(8, 0.6 + 0.35 * len(vec)))
    ax = fig.subplots()
    ax.barh(range(len(vec)), list(vec.values()), color="tab:blue")
    labels = [f"{short_name(n)} [{u}]" for n, u in zip(vec, ex.units, strict=True)]
    ax.set_yticks(range(len(vec)), labels, fontsize=7)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel(f"least excited direction of the run's W (eigenvalue {lam:.3g})")
    fig.tight_layout()
    fig.savefig(paths[1], dpi=110)
    return paths
