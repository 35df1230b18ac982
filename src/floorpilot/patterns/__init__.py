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
    "CircleSize",
    "Paper",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "SheetPlan",
    "circle_placements",
    "layout_pattern",
    "parse_paper",
    "pattern_extent_m",
    "place_route",
    "plan_sheets",
    "render_sheets",
    "tangent_headings_rad",
]
