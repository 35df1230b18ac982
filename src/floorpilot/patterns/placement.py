"""Placing patterns along a route (DESIGN.md, "Routing geometry").

A route is a polyline of floor waypoints from Home to Destination. Home sits on the first
waypoint, the Destination on the last, and a path pattern on every waypoint in between with
its axis along the route's tangent there — the bisector of the incoming and outgoing legs —
so its arrow points roughly to the next pattern outbound and, reversed, to the previous one
inbound.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
from numpy.typing import ArrayLike

from floorpilot.config import PatternsConfig
from floorpilot.patterns.layout import PatternKind, PatternLayout, PatternPose, layout_pattern

__all__ = ["place_route", "tangent_headings_rad"]


def tangent_headings_rad(waypoints_xy_m: ArrayLike) -> tuple[float, ...]:
    """Heading of the route tangent at each waypoint: the first and last legs' directions at
    the ends, the bisector of the incoming and outgoing legs in between."""
    pts = np.asarray(waypoints_xy_m, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] != 2 or len(pts) < 2:
        raise ValueError(f"waypoints_xy_m: expected (N ≥ 2, 2) points, got shape {pts.shape}")
    legs = np.diff(pts, axis=0)
    lengths = np.hypot(legs[:, 0], legs[:, 1])
    if np.any(lengths <= 0):
        raise ValueError("waypoints_xy_m: consecutive waypoints must differ")
    units = legs / lengths[:, None]
    headings = [math.atan2(units[0, 1], units[0, 0])]
    for incoming, outgoing in itertools.pairwise(units):
        bisector = incoming + outgoing
        if np.hypot(*bisector) < 1e-9:
            raise ValueError("waypoints_xy_m: the route doubles back on itself (a 180° turn)")
        headings.append(math.atan2(bisector[1], bisector[0]))
    headings.append(math.atan2(units[-1, 1], units[-1, 0]))
    return tuple(headings)


def place_route(
    waypoints_xy_m: ArrayLike, colour: str, geometry: PatternsConfig
) -> tuple[PatternLayout, ...]:
    """Home, path patterns and Destination along the waypoints, in outbound order."""
    pts = np.asarray(waypoints_xy_m, dtype=np.float64)
    headings = tangent_headings_rad(pts)
    last = len(pts) - 1
    layouts = []
    for i, ((x, y), heading) in enumerate(zip(pts, headings, strict=True)):
        kind = (
            PatternKind.HOME
            if i == 0
            else PatternKind.DESTINATION
            if i == last
            else (PatternKind.PATH)
        )
        layouts.append(
            layout_pattern(kind, PatternPose(float(x), float(y), heading), geometry, colour)
        )
    return tuple(layouts)
