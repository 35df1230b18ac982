"""Scripted observations for navigator tests: FrameResults built from floor positions."""

from __future__ import annotations

import math

from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.result import DetectedCircle, DetectedPattern, FrameResult

S, L = CircleSize.SMALL, CircleSize.LARGE


def circle(size: CircleSize, xy: tuple[float, float], colour: str = "black") -> DetectedCircle:
    return DetectedCircle(
        size,
        colour,
        (320.0, 240.0),
        (310, 230, 330, 250),
        (20.0, 10.0),
        xy,
        0.05 if size is S else 0.1,
        1.0,
    )


def path(
    large_xy: tuple[float, float],
    heading_deg: float = 0.0,
    colour: str = "black",
    direction: Travel | None = None,
    *,
    partial: bool = False,
) -> DetectedPattern:
    """A path pattern whose large circle is at `large_xy` and whose arrow (small → large)
    points along `heading_deg` in the robot frame; `direction` as the detector would say;
    `partial` as the detector flags a pair that may be two circles of a home or destination."""
    h = math.radians(heading_deg)
    small_xy = (large_xy[0] - 0.25 * math.cos(h), large_xy[1] - 0.25 * math.sin(h))
    if direction is None:
        direction = (
            Travel.OUTBOUND if math.hypot(*small_xy) < math.hypot(*large_xy) else Travel.INBOUND
        )
    return DetectedPattern(
        PatternKind.PATH,
        colour,
        direction,
        (circle(S, small_xy, colour), circle(L, large_xy, colour)),
        large_xy,
        math.hypot(*large_xy),
        math.atan2(large_xy[1], large_xy[0]),
        None,
        None,
        1.0,
        partial,
    )


def goal(
    kind: PatternKind, middle_xy: tuple[float, float], colour: str = "black"
) -> DetectedPattern:
    x, y = middle_xy
    ends = (S, S) if kind is PatternKind.HOME else (L, L)
    mid = L if kind is PatternKind.HOME else S
    circles = (
        circle(ends[0], (x - 0.25, y), colour),
        circle(mid, (x, y), colour),
        circle(ends[1], (x + 0.25, y), colour),
    )
    return DetectedPattern(
        kind, colour, None, circles, middle_xy, math.hypot(x, y), math.atan2(y, x), None, None, 1.0
    )


def frame(*patterns: DetectedPattern) -> FrameResult:
    return FrameResult(640, 480, "floorpilot", patterns=tuple(patterns))


EMPTY = frame()
