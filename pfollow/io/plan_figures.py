"""Figures of a :class:`~pfollow.planning.PathPlan` along s: the singularity margins, the joint
positions against their limits, the joint speeds and torques against theirs and, with a
collision model, the distances of the closest pairs. Plots compute
nothing: every curve is a series of the plan."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ..planning.feasibility import PathPlan

__all__ = ["plot_plan"]


def _events(ax, plan: PathPlan, kinds: tuple[str, ...]) -> None:
    for event in plan.events:
        if event.kind in kinds:
            ax.axvline(event.s, color="tab:red", lw=0.8, ls=":")


def _per_joint(ax, plan: PathPlan, values: np.ndarray, limits, unit: str, title: str) -> None:
    """Each joint's |value| / limit (the axis cut at 3: near a singularity the need grows
    without bound), or the values themselves where there is no limit."""
    s = plan.path.s
    shown = values if limits is None else np.abs(values) / limits
    for j, name in enumerate(plan.limits.names):
        ax.plot(s, shown[:, j] if len(s) else [], lw=1.2, label=name)
    if limits is None:
        ax.set_ylabel(f"{title} [{unit}] (no limits)")
    else:
        ax.axhline(1.0, color="tab:red", lw=0.8, ls="--", label="limit")
        top = float(np.nanmax(shown)) if shown.size else 1.0
        ax.set_ylim(0, min(3.0, max(1.1, 1.05 * top)))
        ax.set_ylabel(f"|{title}| / limit")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper left")


def plot_plan(plan: PathPlan, out_dir: str | Path, title: str = "") -> list[Path]:
    """Write margins.png, positions.png, limits.png (speeds and torques) and, with a
    collision model, distances.png to ``out_dir``; a red dotted line marks each event's s.
    Returns the files written."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    s = plan.path.s
    written = []

    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    for name, margin in plan.path.margins.items():
        ax.plot(s, margin, lw=1.2, label=f"{name} margin")
    ax.axhline(plan.singularity_threshold, color="tab:red", lw=0.8, ls="--", label="threshold")
    _events(ax, plan, ("reach", "singularity"))
    ax.set_xlabel("s [m]")
    ax.set_ylabel("scale-free margin")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="upper right")
    ax.set_title(f"{title}: singularity margins along the path".strip(": "))
    written.append(_save(fig, out / "margins.png"))

    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    lim = plan.limits
    for j, name in enumerate(lim.names):
        k = int(lim.q_index[j])
        if k < 0:
            continue
        line = ax.plot(s, plan.path.q[:, k], lw=1.2, label=name)[0]
        for bound in (lim.lower[j], lim.upper[j]):
            if math.isfinite(bound):
                ax.axhline(bound, color=line.get_color(), lw=0.8, ls="--")
    _events(ax, plan, ("joint_limit",))
    ax.set_xlabel("s [m]")
    ax.set_ylabel("joint position [rad, m]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{title}: joint path q(s) and its position limits".strip(": "))
    written.append(_save(fig, out / "positions.png"))

    fig = Figure(figsize=(8, 6))
    (top, bottom) = fig.subplots(2, 1, sharex=True)
    _per_joint(top, plan, plan.velocity, lim.velocity, "rad/s, m/s", "joint speed")
    _per_joint(bottom, plan, plan.torque, lim.torque, "N m, N", "torque")
    _events(top, plan, ("velocity_limit",))
    _events(bottom, plan, ("torque_limit",))
    bottom.set_xlabel("s [m]")
    top.set_title(f"{title}: at the timing law's speed, against the limits".strip(": "))
    written.append(_save(fig, out / "limits.png"))
    if plan.distances is not None and len(s):
        written.append(_distances(plan, out / "distances.png", title))
    return written


SHOWN_PAIRS = 8
"""The most pairs drawn in distances.png: those that come closest."""


def _distances(plan: PathPlan, path: Path, title: str) -> Path:
    distances = plan.distances if plan.distances is not None else np.zeros((0, 0))
    fig = Figure(figsize=(8, 3.5))
    ax = fig.subplots()
    closest = sorted(plan.smallest_distances().items(), key=lambda x: x[1][0])[:SHOWN_PAIRS]
    index = {pair: j for j, pair in enumerate(plan.pairs)}
    for pair, _ in closest:
        ax.plot(plan.path.s, 1e3 * distances[:, index[pair]], lw=1.2, label=pair.label)
    ax.axhline(1e3 * plan.contact_margin, color="tab:red", lw=0.8, ls="--", label="contact")
    _events(ax, plan, ("collision",))
    ax.set_xlabel("s [m]")
    ax.set_ylabel("distance [mm]")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7, loc="upper right")
    ax.set_title(f"{title}: the {len(closest)} closest of {len(plan.pairs)} pairs".strip(": "))
    return _save(fig, path)


def _save(fig, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    return path
