"""The mission's trajectory plot: the site and its routes, the true and the believed path,
where each target was seen, and where the robot arrived (matplotlib, Agg, no pyplot)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.artist import Artist
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from floorpilot.mission.record import Track
from floorpilot.sim.mapplot import add_legend, site_figure
from floorpilot.sim.site import Pose, Site

__all__ = ["outcome_line", "plot_trajectory"]


def _xy(poses: list[Pose]) -> np.ndarray[Any, np.dtype[np.float64]]:
    return np.array([(p.x_m, p.y_m) for p in poses], dtype=np.float64).reshape(-1, 2)


def outcome_line(summary: dict[str, Any]) -> str:
    """One line for people: the outcome and its figures."""
    v = summary.get("verdict") or {}
    parts = [str(summary.get("outcome", "?")).upper()]
    reason = summary.get("failure") or (v.get("reason") if v.get("reason") != "none" else None)
    if reason:
        parts.append(str(reason))
    for key, name in (("destination_error_m", "destination"), ("home_error_m", "home")):
        if v.get(key) is not None:
            parts.append(f"{name} {100 * v[key]:.1f} cm")
    parts.append(f"{summary.get('mission_time_s', 0):.0f} s, {summary.get('distance_m', 0):.1f} m")
    parts.append(f"{summary.get('steps', 0)} steps, {summary.get('sweeps', 0)} sweeps")
    return " · ".join(parts)


def plot_trajectory(
    track: Track,
    path: str | Path,
    *,
    site: Site | None,
    title: str,
    summary: dict[str, Any] | None = None,
    dpi: int = 100,
) -> Path:
    """Write the plot of a mission's `track` (`MissionRecorder.track`) to `path`."""
    if site is not None:
        fig, ax, handles = site_figure(site, size_px=(1200, 900), dpi=dpi)
    else:  # hardware: no map, only the odometry path
        fig = Figure(figsize=(9, 8), dpi=dpi)
        FigureCanvasAgg(fig)
        ax = fig.add_axes((0.08, 0.08, 0.65, 0.85))
        ax.set_aspect("equal")
        ax.grid(True, lw=0.3, alpha=0.5)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        handles = []
    extra: list[Artist] = []
    believed, true = _xy(track.believed), _xy(track.true)
    if len(true):
        ax.plot(true[:, 0], true[:, 1], "-", color="black", lw=1.8, zorder=8)
        ax.plot(true[:, 0], true[:, 1], ".", color="black", ms=3, zorder=8)
        extra.append(Line2D([], [], color="black", lw=1.8, marker=".", label="true path (frames)"))
    if len(believed):
        ax.plot(believed[:, 0], believed[:, 1], "--", color="darkorange", lw=1.3, zorder=9)
        extra.append(Line2D([], [], color="darkorange", ls="--", label="believed path (odometry)"))
        start = true[0] if len(true) else believed[0]
        ax.plot(*start, marker="*", color="gold", mec="black", ms=16, zorder=11)
        extra.append(
            Line2D([], [], color="gold", mec="black", marker="*", ls="", ms=12, label="start")
        )
    if track.sightings:
        s = np.array(track.sightings)
        ax.plot(s[:, 0], s[:, 1], "x", color="magenta", ms=7, mew=1.6, zorder=10)
        extra.append(
            Line2D([], [], color="magenta", marker="x", ls="", mew=1.6, label="target as measured")
        )
    for label, pose in track.arrivals:
        ax.plot(pose.x_m, pose.y_m, marker="o", mfc="none", mec="crimson", ms=14, mew=2, zorder=12)
        ax.annotate(
            label,
            (pose.x_m, pose.y_m),
            xytext=(8, 8),
            textcoords="offset points",
            color="crimson",
            fontsize=9,
            fontweight="bold",
            zorder=12,
        )
    if track.arrivals:
        extra.append(
            Line2D(
                [],
                [],
                color="crimson",
                marker="o",
                mfc="none",
                ls="",
                mew=2,
                label="arrival (true)",
            )
        )
    if site is None and len(believed):
        ax.set_xlim(believed[:, 0].min() - 1, believed[:, 0].max() + 1)
        ax.set_ylim(believed[:, 1].min() - 1, believed[:, 1].max() + 1)
    add_legend(fig, [*handles, *extra])
    ax.set_position((0.07, 0.07, 0.66, 0.80))  # room above the axes for two title lines
    head = f"{title}\n{outcome_line(summary)}" if summary else title
    fig.suptitle(head, fontsize=11, y=0.985, va="top")
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out
