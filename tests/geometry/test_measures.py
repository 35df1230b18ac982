"""Equations (1)–(5) and the signed turn by vectors."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from floorpilot.geometry.measures import (
    Travel,
    bearing_rad,
    ground_distance_m,
    measure_pair,
    outbound_turn_eq5_rad,
    paper_turn_sign,
    separation_m,
    theta_r_rad,
    travel_turn_rad,
    wrap_angle_rad,
)


def test_distances_and_bearing_known_values():
    assert ground_distance_m([3.0, 4.0]) == pytest.approx(5.0)
    assert bearing_rad([1.0, 1.0]) == pytest.approx(math.pi / 4)  # left is positive
    assert bearing_rad([1.0, -1.0]) == pytest.approx(-math.pi / 4)
    assert separation_m([1.0, 1.0], [4.0, 5.0]) == pytest.approx(5.0)


def test_theta_r_is_the_angle_at_the_large_circle():
    # right triangle: robot (0,0), large (1,0), small (1,1): angle at large = 90°
    assert theta_r_rad(1.0, math.sqrt(2), 1.0) == pytest.approx(math.pi / 2)


@settings(max_examples=300, deadline=None)
@given(
    st.floats(0.6, 6.0),
    st.floats(-0.6, 0.6),
    st.floats(-math.pi, math.pi),
    st.floats(0.1, 0.5),
)
def test_eq5_equals_vector_outbound_turn(range_m, bearing, axis_heading, spacing_m):
    large = np.array([range_m * math.cos(bearing), range_m * math.sin(bearing)])
    small = large - spacing_m * np.array([math.cos(axis_heading), math.sin(axis_heading)])
    # outbound, the small circle is the nearer one (DESIGN.md: forward in ground coordinates)
    assume(ground_distance_m(small) < ground_distance_m(large))
    assume(abs(bearing_rad(small) - bearing_rad(large)) > 1e-6)  # the paper's rule needs a side
    expected = travel_turn_rad(large, small, Travel.OUTBOUND)
    assert outbound_turn_eq5_rad(large, small) == pytest.approx(expected, abs=1e-9)


def test_turn_signs_constructed():
    large = [1.0, 0.0]
    # small to the left of the line of sight → arrow points right → clockwise (negative)
    assert travel_turn_rad(large, [0.8, 0.15], Travel.OUTBOUND) < 0
    assert paper_turn_sign(bearing_rad(large), bearing_rad([0.8, 0.15])) == -1
    # straight ahead pattern: no turn outbound
    assert travel_turn_rad([2.0, 0.0], [1.75, 0.0], Travel.OUTBOUND) == pytest.approx(0.0)


@pytest.mark.parametrize(
    ("large", "small", "expected_deg"),
    [
        ([1.0, 0.0], [1.25, 0.0], 0.0),  # inbound, aligned: arrow large → small points ahead
        ([1.0, 0.0], [1.0, 0.25], 90.0),  # small to the left of the large circle: turn left
        ([1.0, 0.0], [1.0, -0.25], -90.0),  # to the right: turn right
        ([1.0, 1.0], [1.0, 1.25], 45.0),  # seen at 45°, arrow along +y
        ([2.0, 0.0], [1.75, 0.0], 180.0),  # seen outbound-facing while inbound: turn round
    ],
)
def test_inbound_turn_constructed(large, small, expected_deg):
    got = math.degrees(travel_turn_rad(large, small, Travel.INBOUND))
    if expected_deg == 180.0:
        assert abs(got) == pytest.approx(180.0)
    else:
        assert got == pytest.approx(expected_deg)


def test_inbound_is_outbound_reversed():
    large, small = [1.3, 0.4], [1.1, 0.55]
    out = travel_turn_rad(large, small, Travel.OUTBOUND)
    inn = travel_turn_rad(large, small, Travel.INBOUND)
    assert wrap_angle_rad(inn - out) == pytest.approx(math.pi) or wrap_angle_rad(
        inn - out
    ) == pytest.approx(-math.pi)


def test_measure_pair_collects_everything():
    m = measure_pair([1.0, 0.0], [0.8, 0.15], Travel.OUTBOUND)
    assert m.d_l_m == pytest.approx(1.0)
    assert m.d_s2l_m == pytest.approx(0.25)
    assert m.turn_rad == pytest.approx(-m.theta_r_rad)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="floor point"):
        ground_distance_m([1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="stands on"):
        travel_turn_rad([0.0, 0.0], [0.2, 0.0], Travel.OUTBOUND)


@given(st.floats(-100, 100))
def test_wrap_angle_range(a):
    w = wrap_angle_rad(a)
    assert -math.pi < w <= math.pi
    assert math.isclose(math.cos(w), math.cos(a), abs_tol=1e-9)
