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
from floorpilot.patterns.sheets import (
    Paper,
    SheetPlan,
    circle_placements,
    parse_paper,
    plan_sheets,
    render_sheets,
)

__all__ = [
    "Circle",
    "Paper",
    "SheetPlan",
    "CircleSize",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "layout_pattern",
    "pattern_extent_m",
    "circle_placements",
    "parse_paper",
    "place_route",
    "plan_sheets",
    "render_sheets",
    "tangent_headings_rad",
]
