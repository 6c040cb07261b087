"""Figures of a recording, in the layout of the paper's Figs. 4-10. Plots compute nothing:
every curve is a series of the :class:`~pfollow.io.recording.Recording`."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from .recording import Recording

ERROR_LABELS = (
    ("e_s = s - s_d", "$e_s$ [m]"),
    ("e_2 = q_2 - q_{2d}", "$e_2$ [m]"),
    ("e_3 = q_3 - q_{3d}", "$e_3$ [m]"),
)


def plot_path(rec: Recording, ax) -> None:
    """The desired path (foot points r(s)) and the tool's trajectory p (Fig. 4a)."""
    ax.plot(*rec.r.T, color="tab:blue", lw=1.5, label="path r(s)")
    ax.plot(*rec.p.T, color="tab:red", lw=1.0, ls="--", label="tool p(t)")
    if len(rec.p):
        ax.scatter(*rec.p[0], color="tab:red", s=20, label="start")
    else:
        ax.text2D(0.5, 0.5, "no samples", ha="center", transform=ax.transAxes)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_zlabel("z [m]")
    ax.legend(loc="upper left", fontsize=8)


def plot_error(rec: Recording, ax, i: int) -> None:
    """One component of e_xi against time (Figs. 4b-d)."""
    ax.plot(rec.t, rec.e_xi[:, i], color="tab:blue", lw=1.2)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ERROR_LABELS[i][1])
    ax.grid(alpha=0.3)


def plot_estimate_errors(rec: Recording, ax) -> None:
    """a_hat - a for each unknown parameter (Figs. 5, 7, 10)."""
    for j, name in enumerate(rec.estimate_names):
        ax.plot(rec.t, rec.a_tilde[:, j], lw=1.2, label=f"{name}")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\hat a - a$ [parameter units]")
    if rec.estimate_names:
        ax.legend(fontsize=8)
    else:
        ax.text(0.5, 0.5, "no unknown parameters", ha="center", va="center", transform=ax.transAxes)
    ax.grid(alpha=0.3)


def plot_torques(rec: Recording, ax) -> None:
    """The commanded joint torques and forces."""
    for j, (name, unit) in enumerate(zip(rec.joint_names, rec.torque_units, strict=True)):
        ax.plot(rec.t, rec.u[:, j], lw=1.0, label=f"{name} [{unit}]")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("u [N m or N]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def plot_orientation_error(rec: Recording, ax) -> None:
    """log3(R_d^T R) against time, for a 6-D task."""
    for i, axis in enumerate("xyz"):
        ax.plot(rec.t, rec.orientation_error[:, i], lw=1.2, label=f"$e_{{R,{axis}}}$")
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\log_3(R_d^T R)$ [rad]")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)


def _title(rec: Recording) -> str:
    status = "" if rec.status == "complete" else f" ({rec.message})"
    return f"{rec.name}{status}"


def plot_recording(rec: Recording, out_dir: str | Path) -> list[Path]:
    """Write path.png, errors.png, estimates.png, torques.png and summary.png to out_dir, and
    orientation.png for a 6-D task."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written = []

    def save(fig, name):
        fig.suptitle(_title(rec), fontsize=10)
        fig.tight_layout()
        path = out / name
        fig.savefig(path, dpi=110)
        written.append(path)

    fig = Figure(figsize=(6, 5))
    plot_path(rec, fig.add_subplot(projection="3d"))
    save(fig, "path.png")

    fig = Figure(figsize=(7, 7))
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes):
        plot_error(rec, ax, i)
    save(fig, "errors.png")

    fig = Figure(figsize=(7, 3.5))
    ax = fig.subplots()
    plot_estimate_errors(rec, ax)
    save(fig, "estimates.png")

    fig = Figure(figsize=(7, 3.5))
    ax = fig.subplots()
    plot_torques(rec, ax)
    save(fig, "torques.png")

    if rec.orientation_error is not None and np.any(rec.orientation_error):
        fig = Figure(figsize=(7, 3.5))
        ax = fig.subplots()
        plot_orientation_error(rec, ax)
        save(fig, "orientation.png")

    fig = Figure(figsize=(14, 8))
    plot_path(rec, fig.add_subplot(2, 3, 1, projection="3d"))
    for i in range(3):
        plot_error(rec, fig.add_subplot(2, 3, 2 + i), i)
    plot_estimate_errors(rec, fig.add_subplot(2, 3, 5))
    plot_torques(rec, fig.add_subplot(2, 3, 6))
    save(fig, "summary.png")
    return written


def plot_excitation(ex, out_dir: str | Path, title: str = "") -> list[Path]:
    """``excitation.png``: lambda_min and lambda_max of the windowed information matrix W
    against time, their ratio, and the estimate errors below them; ``direction.png``: the
    least excited direction of the whole run's W, by parameter. ``ex`` is an
    :class:`~pfollow.simulation.excitation.Excitation`."""
    from ..simulation.excitation import short_name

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
