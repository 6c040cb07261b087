"""Figures of a sweep's results table (plots compute nothing: every point is a row)."""

from __future__ import annotations

from pathlib import Path

import yaml
from matplotlib.figure import Figure

from .sweep import load_sweep

WORST = 10
"""Rows in the table of the worst runs."""


def plot_sweep(folder: str | Path, out: str | Path) -> list[Path]:
    """Each numeric metric against each varied key (lines over a grid axis, one per value of
    a second grid axis; a scatter coloured by the second key for random axes), a histogram of
    each metric when an axis is random, and ``worst.csv``, the runs worst by the first
    metric. Returns the files written."""
    folder, out = Path(folder), Path(out)
    out.mkdir(parents=True, exist_ok=True)
    table = load_sweep(folder)
    spec = yaml.safe_load((folder / "sweep.yaml").read_text())
    axes = list(spec["axes"])
    kinds = {key: next(iter(k for k in axis if axis[k] is not None and k in
                            ("grid", "uniform", "log_uniform", "normal", "choice")))
             for key, axis in spec["axes"].items()}  # fmt: skip
    skip = {"point", "seconds", *axes}
    metrics = [c for c in table.columns if c not in skip and table[c].dtype.kind in "fi"]
    numeric_axes = [a for a in axes if a in table and table[a].dtype.kind in "fi"]
    written: list[Path] = []
    for metric in metrics:
        for key in numeric_axes:
            others = [a for a in numeric_axes if a != key]
            fig = Figure(figsize=(6, 4))
            ax = fig.subplots()
            if kinds[key] == "grid" and others and kinds[others[0]] == "grid":
                for value, group in table.groupby(others[0]):
                    group = group.sort_values(key)
                    ax.plot(group[key], group[metric], marker="o", label=f"{others[0]} = {value:g}")
                ax.legend(fontsize=7)
            elif kinds[key] == "grid":
                group = table.sort_values(key)
                ax.plot(group[key], group[metric], marker="o")
            else:
                colour = table[others[0]] if others else None
                points = ax.scatter(table[key], table[metric], c=colour, s=12)
                if others:
                    fig.colorbar(points, ax=ax, label=others[0])
            ax.set_xlabel(key)
            ax.set_ylabel(metric)
            if kinds[key] == "log_uniform":
                ax.set_xscale("log")
            ax.grid(alpha=0.3)
            path = out / f"{metric}_vs_{key}.png"
            fig.savefig(path, dpi=110, bbox_inches="tight")
            written.append(path)
        if any(kinds[a] != "grid" for a in axes):
            fig = Figure(figsize=(6, 4))
            ax = fig.subplots()
            ax.hist(table[metric].dropna(), bins=30)
            ax.set_xlabel(metric)
            ax.set_ylabel("runs")
            path = out / f"{metric}_histogram.png"
            fig.savefig(path, dpi=110, bbox_inches="tight")
            written.append(path)
    if metrics:
        first = metrics[0]
        worst = table.sort_values(first, ascending=False).head(WORST)
        path = out / "worst.csv"
        worst.to_csv(path, index=False)
        written.append(path)
    return written
