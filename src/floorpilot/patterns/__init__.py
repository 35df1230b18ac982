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

__all__ = [
    "Circle",
    "CircleSize",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "layout_pattern",
    "pattern_extent_m",
]
