"""The floor's drawable objects: paper sheets, pattern circles and clutter as polygons.

Every object is a polygon in the world frame (metres) with an sRGB albedo colour. Circles get
a small per-pattern print variation of their ink, so no two prints are identical.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorpilot.patterns.layout import Circle, PatternKind, PatternLayout
from floorpilot.sim.site import Clutter, ClutterKind, Site
from floorpilot.sim.world import cable_centreline_m

__all__ = ["SceneObject", "build_scene", "circle_polygon"]

F64 = NDArray[np.float64]

_PAPER_BGR = (228, 233, 236)
_SHEET_LONG_M, _SHEET_SHORT_M, _SHEET_OVERLAP_M = 0.420, 0.297, 0.03
_CIRCLE_VERTICES = 96


@dataclass(frozen=True)
class SceneObject:
    """A filled floor polygon (world frame) and its albedo colour (BGR, sRGB 0–255)."""

    polygon_m: F64
    bgr: tuple[int, int, int]
    label: str
    exact: bool = False  # measured by the vision (pattern circles): exact area coverage


def circle_polygon(x_m: float, y_m: float, radius_m: float, n: int = _CIRCLE_VERTICES) -> F64:
    """A regular polygon with the circle's area (vertices slightly outside the rim)."""
    t = np.linspace(0.0, math.tau, n, endpoint=False)
    r = radius_m * math.sqrt((math.tau / n) / math.sin(math.tau / n))  # equal area
    return np.column_stack([x_m + r * np.cos(t), y_m + r * np.sin(t)])


def _rect(cx: float, cy: float, heading: float, length: float, width: float) -> F64:
    c, s = math.cos(heading), math.sin(heading)
    local = np.array([[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]) * (length, width)
    return np.asarray(local @ np.array([[c, s], [-s, c]]) + (cx, cy), dtype=np.float64)


def _sheet(layout: PatternLayout) -> SceneObject:
    axis = np.array(layout.pose.axis)
    along = [np.dot(np.array(c.centre_m), axis) for c in layout.circles]
    lo = min(a - c.radius_m for a, c in zip(along, layout.circles, strict=True))
    hi = max(a + c.radius_m for a, c in zip(along, layout.circles, strict=True))
    extent = hi - lo
    n = (
        1
        if extent + 0.02 <= _SHEET_LONG_M
        else math.ceil((extent + 0.02 - _SHEET_OVERLAP_M) / (_SHEET_LONG_M - _SHEET_OVERLAP_M))
    )
    length = n * _SHEET_LONG_M - (n - 1) * _SHEET_OVERLAP_M
    mid = (lo + hi) / 2 - float(np.dot((layout.pose.x_m, layout.pose.y_m), axis))
    cx, cy = layout.pose.x_m + mid * axis[0], layout.pose.y_m + mid * axis[1]
    poly = _rect(cx, cy, layout.pose.heading_rad, length, _SHEET_SHORT_M)
    return SceneObject(poly, _PAPER_BGR, f"sheet:{layout.kind.value}")


def _ink(rgb: tuple[int, int, int], rng: np.random.Generator) -> tuple[int, int, int]:
    jitter = rng.normal(0, 6, size=3)
    r, g, b = (int(np.clip(v + j, 0, 255)) for v, j in zip(rgb, jitter, strict=True))
    return (b, g, r)


def _clutter_polygon(c: Clutter, rng: np.random.Generator) -> F64:
    length, width = c.size_m
    if c.kind is ClutterKind.DISC:
        return circle_polygon(c.x_m, c.y_m, length / 2, 64)
    if c.kind is ClutterKind.STAIN:  # a blob inside the length × width ellipse
        t = np.linspace(0, math.tau, 40, endpoint=False)
        wobble = 0.85 + 0.1 * np.sin(3 * t + rng.uniform(0, 6)) + 0.05 * rng.uniform(-1, 1, 40)
        local = np.column_stack([length / 2 * wobble * np.cos(t), width / 2 * wobble * np.sin(t)])
        ch, sh = math.cos(c.heading_rad), math.sin(c.heading_rad)
        return np.asarray(local @ np.array([[ch, sh], [-sh, ch]]) + (c.x_m, c.y_m), np.float64)
    if c.kind is ClutterKind.CABLE:  # the generator's centre line, thickened to its width
        centre = cable_centreline_m(c, 24)
        tangent = np.gradient(centre, axis=0)
        tangent /= np.hypot(tangent[:, 0], tangent[:, 1])[:, None]
        normal = np.column_stack([-tangent[:, 1], tangent[:, 0]]) * (width / 2)
        return np.vstack([centre + normal, (centre - normal)[::-1]])
    return _rect(c.x_m, c.y_m, c.heading_rad, length, width)


def build_scene(
    site: Site, rng: np.random.Generator, *, sheets: bool = True
) -> tuple[SceneObject, ...]:
    """All drawable objects of `site`, bottom to top: sheets, clutter, circles."""
    objects: list[SceneObject] = []
    layouts = [p for route in site.routes for p in route.patterns]
    if sheets:
        objects += [_sheet(p) for p in layouts]
    for c in site.clutter:
        bgr = (c.rgb[2], c.rgb[1], c.rgb[0])
        objects.append(SceneObject(_clutter_polygon(c, rng), bgr, f"clutter:{c.kind.value}"))
        if c.kind is ClutterKind.LOGO:  # a lighter emblem inside the logo's card
            inner = circle_polygon(c.x_m, c.y_m, 0.3 * min(c.size_m), 32)
            light = tuple(int(min(255, v + 90)) for v in bgr)
            objects.append(SceneObject(inner, (light[0], light[1], light[2]), "clutter:logo"))
    for layout in layouts:
        ink = site.geometry.colours[layout.colour].ink_rgb
        bgr = _ink(ink, rng)
        for circle in layout.circles:
            objects.append(
                SceneObject(_circle(circle), bgr, _label(layout.kind, circle), exact=True)
            )
    return tuple(objects)


def _circle(circle: Circle) -> F64:
    return circle_polygon(circle.x_m, circle.y_m, circle.radius_m)


def _label(kind: PatternKind, circle: Circle) -> str:
    return f"circle:{kind.value}:{circle.size.value}"
