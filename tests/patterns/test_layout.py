"""Pattern layouts: circle positions, sizes and the outbound arrow."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from floorpilot.config import PatternsConfig, load_config
from floorpilot.patterns import CircleSize, PatternKind, PatternPose, layout_pattern
from floorpilot.patterns.layout import pattern_extent_m

GEOM = PatternsConfig()


@given(st.floats(-5, 5), st.floats(-5, 5), st.floats(-math.pi, math.pi))
def test_path_arrow_points_small_to_large_along_heading(x, y, heading):
    layout = layout_pattern(PatternKind.PATH, PatternPose(x, y, heading), GEOM)
    small, large = layout.circles
    assert (small.size, large.size) == (CircleSize.SMALL, CircleSize.LARGE)
    assert layout.reference is large
    assert (large.x_m, large.y_m) == pytest.approx((x, y))
    dx, dy = large.x_m - small.x_m, large.y_m - small.y_m
    assert math.hypot(dx, dy) == pytest.approx(0.25)
    assert math.cos(math.atan2(dy, dx) - heading) == pytest.approx(1.0)


def test_home_and_destination_layouts():
    home = layout_pattern(PatternKind.HOME, PatternPose(1.0, 2.0, 0.0), GEOM, "red")
    assert [c.size for c in home.circles] == [CircleSize.SMALL, CircleSize.LARGE, CircleSize.SMALL]
    assert home.reference.centre_m == pytest.approx((1.0, 2.0))
    assert [c.x_m for c in home.circles] == pytest.approx([0.75, 1.0, 1.25])
    dest = layout_pattern(PatternKind.DESTINATION, PatternPose(0.0, 0.0, math.pi / 2), GEOM)
    assert [c.diameter_m for c in dest.circles] == pytest.approx([0.2, 0.1, 0.2])
    assert [c.y_m for c in dest.circles] == pytest.approx([-0.25, 0.0, 0.25])


def test_extents_match_design_defaults():
    assert pattern_extent_m(PatternKind.PATH, GEOM) == pytest.approx((0.40, 0.20))
    assert pattern_extent_m(PatternKind.HOME, GEOM) == pytest.approx((0.60, 0.20))
    assert pattern_extent_m(PatternKind.DESTINATION, GEOM) == pytest.approx((0.70, 0.20))


def test_rim_points_lie_on_the_circle():
    circle = layout_pattern(PatternKind.PATH, PatternPose(1, 1, 0.3), GEOM).circles[1]
    rim = circle.rim_m(32)
    assert all(math.hypot(px - 1, py - 1) == pytest.approx(0.1) for px, py in rim)


def test_unknown_colour_refused_and_custom_colour_accepted():
    with pytest.raises(ValueError, match="'pink' is not configured"):
        layout_pattern(PatternKind.PATH, PatternPose(0, 0), GEOM, "pink")
    cfg = load_config(overrides={"patterns.colours.yellow.ink_rgb": [230, 200, 30]})
    assert layout_pattern(PatternKind.PATH, PatternPose(0, 0), cfg.patterns, "yellow").colour == (
        "yellow"
    )
