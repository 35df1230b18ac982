"""A quick map of a site for checking by eye: floor, clutter, routes with their arrows.

Drawn with matplotlib's Agg canvas (no pyplot, no global state), world frame in metres.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
from matplotlib.artist import Artist
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Ellipse, FancyArrowPatch, Patch, Polygon, Rectangle
from matplotlib.patheffects import withStroke

from floorpilot.patterns.layout import PatternKind
from floorpilot.sim.site import Clutter, ClutterKind, FloorKind, Site
from floorpilot.sim.world import cable_centreline_m

__all__ = ["add_legend", "plot_site", "site_figure"]

_FLOOR_RGB = {
    FloorKind.CLEAN: "#f3f3ee",
    FloorKind.WOOD: "#e3c9a0",
    FloorKind.CARPET: "#cfcac0",
    FloorKind.TILES: "#ece3d0",
    FloorKind.CHECKER: "#d8d8d8",
}
_HATCH = {ClutterKind.BOX: "//", ClutterKind.LOGO: "xx"}
_GREY, _EDGE = "darkgrey", "dimgrey"


def _legend_handle(kind: ClutterKind) -> Artist:
    """A fresh legend entry for a clutter kind (grey: clutter comes in many colours)."""
    if kind is ClutterKind.TAPE:
        return Line2D([], [], color=_GREY, lw=4, label="tape")
    if kind is ClutterKind.CABLE:
        return Line2D([], [], color=_GREY, lw=1.6, label="cable")
    if kind is ClutterKind.DISC:
        return Line2D(
            [], [], color=_GREY, marker="o", ls="", markersize=8, label="disc (wrong size)"
        )
    if kind is ClutterKind.STAIN:
        return Patch(facecolor=_GREY, alpha=0.55, label="stain")
    return Patch(facecolor=_GREY, edgecolor=_EDGE, hatch=_HATCH[kind], label=kind.value)


def _rgb(rgb: tuple[int, int, int]) -> tuple[float, float, float]:
    return (rgb[0] / 255, rgb[1] / 255, rgb[2] / 255)


def _rectangle(c: Clutter) -> Polygon:
    u = np.array([math.cos(c.heading_rad), math.sin(c.heading_rad)])
    v = np.array([-u[1], u[0]])
    half_l, half_w = c.size_m[0] / 2, c.size_m[1] / 2
    signs = ((1, 1), (-1, 1), (-1, -1), (1, -1))
    corners = np.array([(sl * half_l) * u + (sw * half_w) * v for sl, sw in signs])
    return Polygon(corners + np.array([c.x_m, c.y_m]), closed=True)


def _draw_clutter(ax: Axes, c: Clutter) -> None:
    colour = _rgb(c.rgb)
    edge = tuple(0.6 * ch for ch in colour)
    if c.kind is ClutterKind.CABLE:
        line = cable_centreline_m(c)
        ax.plot(line[:, 0], line[:, 1], color=colour, lw=1.6, solid_capstyle="round", zorder=2)
        return
    if c.kind is ClutterKind.DISC:
        patch: Patch = Circle((c.x_m, c.y_m), c.size_m[0] / 2)
    elif c.kind is ClutterKind.STAIN:
        patch = Ellipse((c.x_m, c.y_m), c.size_m[0], c.size_m[1], angle=math.degrees(c.heading_rad))
    else:
        patch = _rectangle(c)
    patch.set(
        facecolor=colour,
        edgecolor=edge,
        lw=0.6,
        hatch=_HATCH.get(c.kind, ""),
        zorder=2,
        alpha=0.55 if c.kind is ClutterKind.STAIN else 0.85,
    )
    ax.add_patch(patch)


def plot_site(
    site: Site, path: str | Path, *, size_px: tuple[int, int] = (1100, 900), dpi: int = 100
) -> Path:
    """Write a PNG map of `site` to `path` (exactly `size_px` pixels) and return the path.

    Floor outline in a tint of its kind; clutter as shapes in their colours (boxes hatched //,
    logos xx, stains translucent ellipses, cables lines, discs circles); each route's circles
    in its ink with the route polyline, an arrow small → large (outbound) ahead of every
    path pattern, path patterns numbered and Home (H) and Destination (D) labelled."""
    fig, _, handles = site_figure(site, size_px=size_px, dpi=dpi)
    add_legend(fig, handles)
    out = Path(path)
    fig.savefig(out, dpi=dpi)
    return out


def add_legend(fig: Figure, handles: list[Artist]) -> None:
    """The map's legend, right of the axes."""
    fig.legend(
        handles=handles, loc="center right", fontsize=9, title="H home, D destination", frameon=True
    )


def site_figure(
    site: Site, *, size_px: tuple[int, int] = (1100, 900), dpi: int = 100
) -> tuple[Figure, Axes, list[Artist]]:
    """The map of `plot_site` as a figure to draw more on: (figure, axes, legend handles)."""
    fig = Figure(figsize=(size_px[0] / dpi, size_px[1] / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    ax = fig.add_axes((0.07, 0.07, 0.66, 0.86))
    sx, sy = site.size_m
    ax.add_patch(
        Rectangle(
            (0, 0), sx, sy, facecolor=_FLOOR_RGB[site.floor], edgecolor="black", lw=1.5, zorder=0
        )
    )
    for c in site.clutter:
        _draw_clutter(ax, c)
    handles: list[Artist] = []
    halo = [withStroke(linewidth=3, foreground="white")]  # readable on any ink or clutter
    for route in site.routes:
        ink = _rgb(site.geometry.colours[route.colour].ink_rgb)
        refs = np.array([p.reference.centre_m for p in route.patterns])
        ax.plot(refs[:, 0], refs[:, 1], color=ink, lw=1.0, ls="--", alpha=0.7, zorder=3)
        for i, p in enumerate(route.patterns):
            for circle in p.circles:
                ax.add_patch(
                    Circle(
                        circle.centre_m,
                        circle.radius_m,
                        facecolor=ink,
                        edgecolor="white",
                        lw=0.6,
                        zorder=4,
                    )
                )
            ax_x, ax_y = p.pose.axis
            x, y = p.reference.centre_m
            if p.kind is PatternKind.PATH:
                r = p.reference.radius_m  # the arrow leaves the large circle, outbound
                tail = (x + (r + 0.02) * ax_x, y + (r + 0.02) * ax_y)
                head = (x + (r + 0.4) * ax_x, y + (r + 0.4) * ax_y)
                ax.add_patch(
                    FancyArrowPatch(
                        tail,
                        head,
                        arrowstyle="-|>",
                        mutation_scale=12,
                        color="black",
                        lw=1.0,
                        zorder=5,
                        path_effects=halo,
                    )
                )
                label, weight = str(i), "normal"
            else:
                label, weight = ("H" if p.kind is PatternKind.HOME else "D"), "bold"
            ax.text(
                x - 0.35 * ax_y,
                y + 0.35 * ax_x,
                label,
                color=ink,
                fontsize=8 if weight == "normal" else 11,
                fontweight=weight,
                ha="center",
                va="center",
                zorder=6,
                path_effects=halo,
            )
        handles.append(
            Line2D(
                [],
                [],
                color=ink,
                ls="--",
                marker="o",
                markersize=7,
                label=f"{route.colour} route: {len(route.patterns) - 2} path patterns",
            )
        )
    handles.append(Line2D([], [], color="black", marker=">", ls="-", label="outbound arrow"))
    kinds = sorted({c.kind for c in site.clutter}, key=list(ClutterKind).index)
    handles += [_legend_handle(kind) for kind in kinds]
    pad = 0.3
    ax.set_xlim(-pad, sx + pad)
    ax.set_ylim(-pad, sy + pad)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.grid(True, lw=0.3, alpha=0.5)
    title = (
        f"{site.floor.value} floor {sx:g} × {sy:g} m, texture seed {site.seed}, "
        f"{len(site.routes)} route(s), {len(site.clutter)} clutter items"
    )
    ax.set_title(title, fontsize=10)
    return fig, ax, handles
