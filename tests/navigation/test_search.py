"""Step 4: the sweep of equations (18)–(19) and the diamond / zig-zag legs."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from floorpilot.mission.sinks import dead_reckon
from floorpilot.navigation.commands import Move, Pan, Rotate
from floorpilot.navigation.search import (
    diamond_leg,
    search_leg,
    sweep_increments_rad,
    sweep_pans_rad,
    zigzag_leg,
)
from floorpilot.sim.site import Pose

R = math.radians


def deg(values):
    return [round(math.degrees(v), 9) for v in values]


def test_paper_sweep_looks_left_and_right_out_to_theta_max():
    assert deg(sweep_pans_rad(R(30), R(90))) == [30, -30, 60, -60, 90, -90]


def test_increments_are_equations_18_and_19_in_ccw_sign():
    # paper (clockwise +): SR_T even → θ_Left = −θs·SR_T − θs; odd → θ_Right = θs·SR_T + θs
    paper = [-30, 60, -90, 120, -150, 180]
    assert deg(sweep_increments_rad(R(30), R(90))) == [-p for p in paper]


@pytest.mark.parametrize(
    ("search", "limit", "pans"),
    [
        (45, 100, [45, -45, 90, -90]),
        (30, 29, []),
        (20, 60, [20, -20, 40, -40, 60, -60]),
    ],
)
def test_sweep_stops_at_theta_max(search, limit, pans):
    assert deg(sweep_pans_rad(R(search), R(limit))) == pans


def test_sweep_rejects_non_positive_angles():
    with pytest.raises(ValueError, match="must be > 0"):
        sweep_pans_rad(0.0, R(90))


def _walk(commands, pose=None):
    pose = Pose(0.0, 0.0, 0.0) if pose is None else pose
    for c in commands:
        pose = dead_reckon(pose, c)
    return pose


def test_diamond_legs_stop_right_left_and_ahead_of_the_line():
    m = 0.5
    stops = []
    pose = Pose(0.0, 0.0, 0.0)
    for k in range(3):
        leg = diamond_leg(k, m)
        assert leg[0] == Pan(0.0)
        assert isinstance(leg[1], Rotate)
        assert isinstance(leg[2], Move)
        assert isinstance(leg[3], Rotate)
        assert leg[1].angle_rad == pytest.approx(-leg[3].angle_rad)
        pose = _walk(leg, pose)
        stops.append((round(pose.x_m, 9), round(pose.y_m, 9), round(pose.heading_rad, 9)))
    r = m / math.sqrt(2)
    assert stops == [
        pytest.approx((r, -r, 0.0)),
        pytest.approx((r, r, 0.0)),
        pytest.approx((2 * r, 0.0, 0.0)),
    ]
    assert deg([diamond_leg(0, m)[1].angle_rad, diamond_leg(1, m)[1].angle_rad]) == [-45, 90]
    assert diamond_leg(1, m)[2] == Move(pytest.approx(2 * m * math.sin(math.pi / 4)))


def test_zigzag_crosses_the_line():
    m = 0.5
    pose = Pose(0.0, 0.0, 0.0)
    ys = []
    for k in range(4):
        pose = _walk(zigzag_leg(k, m), pose)
        ys.append(round(pose.y_m, 9))
    r = m / math.sqrt(2)
    assert ys == pytest.approx([-r, r, -r, r])
    assert pose.heading_rad == pytest.approx(0.0)


@given(st.integers(0, 50), st.floats(0.05, 3.0), st.floats(-math.pi, math.pi))
def test_every_search_leg_keeps_the_heading(k, m, heading):
    for strategy in ("hemisphere_diamond", "zigzag"):
        end = _walk(search_leg(strategy, k, m), Pose(1.0, 2.0, heading))
        assert math.cos(end.heading_rad - heading) == pytest.approx(1.0)


@given(st.floats(0.05, 3.0), st.floats(-math.pi, math.pi))
def test_a_diamond_cycle_advances_m_root2_along_the_heading(m, heading):
    start = Pose(0.0, 0.0, heading)
    end = _walk([c for k in range(3) for c in diamond_leg(k, m)], start)
    assert end.x_m == pytest.approx(m * math.sqrt(2) * math.cos(heading), abs=1e-9)
    assert end.y_m == pytest.approx(m * math.sqrt(2) * math.sin(heading), abs=1e-9)


def test_bad_legs_are_refused():
    with pytest.raises(ValueError, match="sr_z"):
        diamond_leg(3, 0.5)
    with pytest.raises(ValueError, match="step_m"):
        zigzag_leg(0, 0.0)
    with pytest.raises(ValueError, match="search"):
        search_leg("spiral", 0, 0.5)
