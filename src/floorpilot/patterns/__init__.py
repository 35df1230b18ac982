"""Floor patterns: layouts, printable sheets, placement along a route."""

from floorpilot.patterns.layout import (
    Circle,
    CircleSize,
    PatternKind,
    PatternLayout,
    PatternPose,
    layout_pattern,
    pattern_extent_m,
)
from floorpilot.patterns.placement import place_route, tangent_headings_rad

__all__ = [
    "Circle",
    "CircleSize",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "layout_pattern",
    "pattern_extent_m",
    "place_route",
    "tangent_headings_rad",
]
