"""What a run says of itself: the summary lines of ``pfollow run`` (and a recording's
``repr``), the compact HTML summary that Jupyter shows for a recording, a run's result and a
sweep's summary (``_repr_html_``), and the viewer page inline in a notebook (:func:`show`).

Nothing here computes: every number is a series or attribute of the
:class:`~pfollow.io.recording.Recording`."""

from __future__ import annotations

import base64
import html
import io
import math
from typing import TYPE_CHECKING

import numpy as np

from ..engines.events import JOINT_EVENTS

if TYPE_CHECKING:
    from ..simulation.engine_report import EngineReport
    from .record import RecordingData as Recording  # the record (recording.py presents it)

__all__ = ["InlineView", "engine_line", "recording_html", "show", "summary_lines", "sweep_html"]

INLINE_HEIGHT = 480
"""The inline viewer's height [px]."""


def engine_line(engine: EngineReport) -> str:
    """How the run was computed, e.g. ``compiled (C, built in 0.9 s)``."""
    how = f"{'loaded from the cache' if engine.cached else 'built'} in {engine.build_time:.2g} s"
    c = engine.backend == "c"
    if engine.name != "compiled":
        backend = "stages as C" if c else "stages on CasADi's VM"
        line = f"{engine.name} ({backend}{f', {how}' if c else ''})"
        return line + (f"; auto fell back: {engine.fallback}" if engine.fallback else "")
    if c:
        if not engine.traced:
            return f"compiled (C, {how}; the trace kept from an earlier run)"
        return f"compiled (C, {how}; tracing {engine.symbolic_time:.2g} s)"
    return "compiled (CasADi virtual machine, no C compiler used; one makes it about 5x faster)"


def _error_line(rec: Recording, e: np.ndarray) -> str:
    """The final path errors, or a joint trajectory's tracking error."""
    error = rec.trajectory_error
    if error is None:
        return f"  final path errors: e_s = {e[0]:+.3e} m, e2 = {e[1]:+.3e} m, e3 = {e[2]:+.3e} m"
    last = error[-1] if len(error) else np.full(len(rec.joint_names), np.nan)
    joints = ", ".join(f"{x:+.3e}" for x in last)
    units = "rad" if set(rec.joint_units) == {"rad"} else "rad, m"
    return f"  joint trajectory: final tracking error q - q_d = [{joints}] {units}"


def summary_lines(rec: Recording) -> list[str]:
    """The run's summary as ``pfollow run`` prints it: status and speed, the final path
    errors, the engine, the joint events, the smallest distance to an obstacle, the path's end,
    each estimate against its true value, the estimates' physical consistency."""
    e = rec.e_xi[-1] if len(rec.t) else np.full(3, np.nan)
    lines = [
        f"{rec.name}: {rec.message}; {rec.simulated_time:.3g} s simulated in "
        f"{rec.wall_time:.3g} s (real-time factor {rec.real_time_factor:.3g})",
        _error_line(rec, e),
        f"  engine: {engine_line(rec.engine)}",
    ]
    for event in JOINT_EVENTS:
        times, starts = getattr(rec, event.time), getattr(rec, event.start)
        if times is None:
            continue
        hits = [(name, times[j], starts[j]) for j, name in enumerate(rec.joint_names) if times[j]]
        for name, total, start in hits:
            lines.append(
                f"  {event.label}: {name} for {total:.4g} s in all, first at t = {start:.4g} s"
            )
        if not hits:
            lines.append(f"  {event.never}")
    if rec.clearance is not None and len(rec.t):
        k = int(np.argmin(rec.clearance))
        lines.append(
            f"  smallest distance to an obstacle: {1e3 * rec.clearance[k]:.4g} mm at t = "
            f"{rec.t[k]:.4g} s" + (" (in contact)" if rec.clearance[k] <= 0 else "")
        )
    t_end = rec.path_end_time
    if t_end is not None:
        lines.append(
            f"  the path ended: s_d reached its end (s = {rec.s_d[-1]:.4g} m) at t = {t_end:.4g} s "
            "and was held there"
        )
    final_error = rec.a_hat[-1] - rec.a_true if len(rec.t) else ()  # (a_tilde's last row)
    for j, name in enumerate(rec.estimate_names if len(rec.t) else ()):
        lines.append(
            f"  estimate {name}: {rec.a_hat[-1, j]:.6g} (true {rec.a_true[j]:.6g}, "
            f"error {final_error[j]:+.3e})"
        )
    for body, c in rec.consistency.items():
        lowest = "" if math.isnan(c.lowest) else (
            f"; lowest lambda_min(J) {c.lowest:.3g} kg m^2 at t = {c.lowest_at:.4g} s")  # fmt: skip
        if c.total > 0:
            lines.append(
                f"  estimate of {body}: not physically consistent for {c.total:.4g} s of the "
                f"recorded samples, first at t = {c.first:.4g} s{lowest}"
            )
        else:
            lines.append(f"  estimate of {body}: physically consistent throughout{lowest}")
    return lines


def _summary_png(rec: Recording) -> bytes:
    """One row of the summary: the path, e_s, e2, e3 and the estimate errors (the panels of
    :func:`pfollow.io.plotting.plot_recordings`' summary sheet without the torques), as a
    small PNG for the HTML summary."""
    from matplotlib.figure import Figure  # deferred, start-up: matplotlib.figure only when used

    # deferred, start-up: matplotlib only when used
    from .plotting import labelled, plot_error, plot_estimate_errors, plot_path

    runs = labelled([rec])
    fig = Figure(figsize=(14, 3.2))
    plot_path(runs, fig.add_subplot(1, 5, 1, projection="3d"))
    for i in range(3):
        plot_error(runs, fig.add_subplot(1, 5, 2 + i), i)
    plot_estimate_errors(runs, fig.add_subplot(1, 5, 5))
    fig.tight_layout()
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=72)
    return buffer.getvalue()


def _table(rows: list[tuple], header: tuple) -> str:
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in row) + "</tr>" for row in rows
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


def recording_html(rec: Recording, figure: bool = True) -> str:
    """The compact HTML summary of a recording (what Jupyter shows for it): status, engine,
    final errors, estimates against their true values, the summary sheet inline."""
    e = rec.e_xi[-1] if len(rec.t) else np.full(3, np.nan)
    color = "#2a7" if rec.status == "complete" else "#c33"
    parts = [
        f"<div class='pfollow-recording'><b>{html.escape(rec.name)}</b> "
        f"<span style='color:{color}'>{html.escape(rec.message)}</span>; "
        f"{rec.simulated_time:.3g} s simulated in {rec.wall_time:.3g} s, "
        f"{len(rec.t)} samples, {len(rec.joint_names)} joints<br>",
        f"engine: {html.escape(engine_line(rec.engine))}<br>",
        html.escape(_error_line(rec, e).strip()),
    ]
    if rec.estimate_names and len(rec.t):
        # deferred, start-up: casadi only when used
        from ..simulation.excitation import parameter_unit

        final_error = rec.a_hat[-1] - rec.a_true  # (a_tilde's last row)
        rows = [
            (name, parameter_unit(name), f"{rec.a_hat[-1, j]:.6g}", f"{rec.a_true[j]:.6g}",
             f"{final_error[j]:+.3e}")
            for j, name in enumerate(rec.estimate_names)
        ]  # fmt: skip
        parts.append(_table(rows, ("estimate", "unit", "final", "true", "error")))
    if figure and len(rec.t):
        data = base64.b64encode(_summary_png(rec)).decode()
        parts.append(f"<img src='data:image/png;base64,{data}' style='max-width:100%'>")
    return "".join(parts) + "</div>"


def sweep_html(summary) -> str:
    """A sweep's :class:`~pfollow.study.sweep.SweepSummary` as HTML."""
    rows = [(status, n) for status, n in sorted(summary.statuses.items())]
    return (
        f"<div><b>sweep {html.escape(str(summary.folder))}</b>: {summary.status}, "
        f"{summary.points} points ({summary.ran} run now), {html.escape(summary.not_complete())}; "
        f"{summary.wall_time:.3g} s on {html.escape(summary.cluster)}"
        f"{_table(rows, ('status', 'rows'))}</div>"
    )


class InlineView:
    """The viewer page of a recording embedded in a notebook (an ``iframe`` whose ``srcdoc``
    is the whole standalone page: no server, so it works wherever the notebook runs)."""

    def __init__(self, page: str, height: int = INLINE_HEIGHT):
        self.page = page
        """The standalone page (HTML)."""
        self.height = int(height)

    @property
    def size(self) -> int:
        """The page's size [bytes]."""
        return len(self.page.encode())

    def _repr_html_(self) -> str:
        return (
            f'<iframe srcdoc="{html.escape(self.page, quote=True)}" '
            f"style='width:100%;height:{self.height}px;border:0' "
            "></iframe>"
        )

    def __repr__(self) -> str:
        return f"InlineView({self.size / 1e6:.1f} MB page; shown in a notebook)"


def show(rec: Recording, fps: float = 25.0, speed: float = 1.0, height: int = INLINE_HEIGHT):
    """The recording's viewer page inline (:class:`InlineView`): in Jupyter the robot, the
    path and the tool's trace, animated; ``rec.show()`` calls it. The page embeds at most
    :data:`pfollow.io.viewer.MAX_FRAMES` animation frames (a long run plays faster)."""
    # deferred, start-up: casadi, pinocchio, pydantic ... only when used
    from .viewer import static_page

    return InlineView(static_page(rec, fps=fps, speed=speed), height)
