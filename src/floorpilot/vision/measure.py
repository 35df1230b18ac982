"""Step 5: ground distances and angles of a recognised pattern (equations 1–5)."""

from __future__ import annotations

from floorpilot.geometry.measures import (
    Travel,
    bearing_rad,
    ground_distance_m,
    separation_m,
    theta_r_rad,
    travel_turn_rad,
)
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.group import CIRCLE_SIZES, Grouping, Ring
from floorpilot.vision.result import DetectedCircle, DetectedPattern

__all__ = ["measure_grouping"]


def _circle(ring: Ring, size: CircleSize) -> DetectedCircle:
    b = ring.blob
    return DetectedCircle(
        size=size,
        colour=b.colour,
        centroid_px=b.centroid_px,
        bbox_px=b.bbox_px,
        axes_px=b.axes_px,
        ground_m=ring.ground_m,
        radius_m=ring.radius_m,
        fit=ring.fit,
    )


def measure_grouping(g: Grouping) -> DetectedPattern:
    """D_L, A_L of the reference circle; θ_R (eq. 5) and the signed turn for path patterns."""
    ref = g.rings[1]
    d_l = ground_distance_m(ref.ground_m)
    theta_r = turn = None
    if g.kind is PatternKind.PATH:
        small = g.rings[0]
        d_s2l = separation_m(small.ground_m, ref.ground_m)
        if d_l > 0 and d_s2l > 0:
            theta_r = theta_r_rad(d_l, ground_distance_m(small.ground_m), d_s2l)
            turn = travel_turn_rad(ref.ground_m, small.ground_m, g.direction or Travel.OUTBOUND)
    return DetectedPattern(
        kind=g.kind,
        colour=g.colour,
        direction=g.direction,
        circles=tuple(_circle(r, z) for r, z in zip(g.rings, CIRCLE_SIZES[g.kind], strict=True)),
        position_m=ref.ground_m,
        d_l_m=d_l,
        a_l_rad=bearing_rad(ref.ground_m),
        theta_r_rad=theta_r,
        turn_rad=turn,
        score=g.score,
        partial=g.partial,
    )
