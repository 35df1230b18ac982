"""Placement along a route: kinds in order, axes along the route's tangent."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from floorpilot.config import PatternsConfig
from floorpilot.patterns import PatternKind
from floorpilot.patterns.placement import place_route, tangent_headings_rad


def test_kinds_and_reference_positions():
    pts = [(0.0, 0.0), (2.0, 0.0), (2.0, 2.0), (4.0, 2.0)]
    route = place_route(pts, "red", PatternsConfig())
    assert [p.kind for p in route] == [
        PatternKind.HOME,
        PatternKind.PATH,
        PatternKind.PATH,
        PatternKind.DESTINATION,
    ]
    for layout, (x, y) in zip(route, pts, strict=True):
        assert layout.reference.centre_m == pytest.approx((x, y))
        assert layout.colour == "red"


def test_bisector_at_a_right_angle_turn():
    headings = tangent_headings_rad([(0, 0), (2, 0), (2, 2)])
    assert math.degrees(headings[1]) == pytest.approx(45.0)


@given(st.lists(st.tuples(st.floats(0.5, 3.0), st.floats(-2.0, 2.0)), min_size=2, max_size=8))
def test_path_arrows_point_forward_along_the_route(legs):
    """Outbound, each path pattern's arrow has a positive component along both of its legs
    as long as turns stay below 180°."""
    heading, pts = 0.0, [np.zeros(2)]
    for length, turn in legs:
        heading += turn
        pts.append(pts[-1] + length * np.array([math.cos(heading), math.sin(heading)]))
    assume(all(abs(t) < 2.9 for _, t in legs[1:]))
    route = place_route(np.array(pts), "black", PatternsConfig())
    for i in range(1, len(route) - 1):
        small, large = route[i].circles
        arrow = np.array(large.centre_m) - np.array(small.centre_m)
        assert np.dot(arrow, pts[i] - pts[i - 1]) > 0
        assert np.dot(arrow, pts[i + 1] - pts[i]) > 0


def test_bad_routes_are_refused():
    with pytest.raises(ValueError, match="N ≥ 2"):
        tangent_headings_rad([(0, 0)])
    with pytest.raises(ValueError, match="must differ"):
        tangent_headings_rad([(0, 0), (0, 0)])
    with pytest.raises(ValueError, match="doubles back"):
        tangent_headings_rad([(0, 0), (1, 0), (0, 0)])
