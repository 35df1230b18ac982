"""Forward patterns, frame changes, and the odometry prediction fed to tracking."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from floorpilot import detect
from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.measures import Travel
from floorpilot.navigation.observe import forward_sightings
from floorpilot.navigation.predict import predict_frame
from floorpilot.patterns.layout import PatternKind
from floorpilot.sim.render import Renderer
from floorpilot.sim.site import Pose, to_robot, to_world
from floorpilot.sim.world import generate_site_seeded

from .scripted import frame, goal, path

coord = st.floats(-20, 20)


@given(coord, coord, st.floats(-math.pi, math.pi), coord, coord)
def test_world_robot_round_trip(x, y, h, px, py):
    pose = Pose(x, y, h)
    back = to_robot(pose, to_world(pose, (px, py)))
    assert back == pytest.approx((px, py), abs=1e-9)


def test_forward_sightings_by_travel_direction_nearest_first():
    seen = frame(
        path((3.0, 0.0)),  # outbound (small nearer)
        path((1.5, 0.2), heading_deg=180),  # inbound
        goal(PatternKind.DESTINATION, (2.0, -0.5)),
        goal(PatternKind.HOME, (1.0, 0.0)),
        path((1.0, 0.0), colour="red"),
    )
    out = forward_sightings(seen, "black", Travel.OUTBOUND)
    assert [s.kind for s in out] == [PatternKind.DESTINATION, PatternKind.PATH]
    inbound = forward_sightings(seen, "black", Travel.INBOUND)
    assert [s.kind for s in inbound] == [PatternKind.HOME, PatternKind.PATH]
    arrow = inbound[1].arrow_rad
    # its arrow (small → large) points at −x; travelling inbound means large → small: +x
    assert arrow is not None
    assert math.cos(arrow) == pytest.approx(1.0)


def test_turn_after_is_the_arrow_relative_to_the_drive():
    s = forward_sightings(frame(path((2.0, 2.0), heading_deg=90)), "black", Travel.OUTBOUND)[0]
    assert math.degrees(s.turn_after_rad()) == pytest.approx(45.0)


@pytest.fixture(scope="module")
def scene():
    cfg = load_config(None, {"simulator.seed": 3})
    site = generate_site_seeded(cfg)
    route = site.routes[0]
    p = route.patterns[1]
    x, y = p.reference.centre_m
    ax, ay = p.pose.axis
    # 2 m before the first path pattern, looking at it
    start = Pose(x - 2.0 * ax, y - 2.0 * ay, math.atan2(ay, ax))
    return cfg, Renderer(site, CameraModel.from_config(cfg.camera)), start


def test_prediction_lands_on_the_next_detection(scene):
    cfg, renderer, start = scene
    rng = np.random.default_rng(0)
    before = detect(renderer.render(start, 0.0, 1450, rng).image, cfg)
    assert before.patterns
    moved = Pose(
        start.x_m + 0.5 * math.cos(start.heading_rad),
        start.y_m + 0.5 * math.sin(start.heading_rad),
        start.heading_rad + math.radians(5),
    )
    # odometry in the frame of `start`: forward 0.5 m, turned 5°
    odo_before, odo_after = Pose(0.0, 0.0, 0.0), Pose(0.5, 0.0, math.radians(5))
    hint = predict_frame(before, odo_before, odo_after, CameraModel.from_config(cfg.camera))
    assert hint is not None
    after = detect(renderer.render(moved, 0.0, 1450, rng).image, cfg)
    matched = []
    for want in hint.patterns:
        got = min(
            (p for p in after.patterns if (p.kind, p.colour) == (want.kind, want.colour)),
            key=lambda p: math.dist(p.position_m, want.position_m),
        )
        matched.append(got)
        for a, b in zip(want.circles, got.circles, strict=True):
            assert math.dist(a.centroid_px, b.centroid_px) < 4.0
            assert math.dist(a.ground_m, b.ground_m) < 0.03
    # 0.5 m nearer, a pattern may come into range: only beyond every predicted one
    farthest = max(p.d_l_m for p in hint.patterns)
    assert all(p.d_l_m > farthest for p in after.patterns if not any(p is m for m in matched))
    tracked = detect(renderer.render(moved, 0.0, 1450, rng).image, cfg, previous=hint)
    assert tracked.tracked  # tracking looks where the prediction points, and finds it all
    assert sorted((p.kind, p.colour) for p in tracked.patterns) == sorted(
        (p.kind, p.colour) for p in hint.patterns
    )


def test_prediction_drops_what_leaves_the_view(scene):
    cfg, _, _ = scene
    seen = frame(path((2.0, 0.0)))
    camera = CameraModel.from_config(cfg.camera)
    assert predict_frame(seen, Pose(0, 0, 0), Pose(0, 0, math.pi), camera) is None
    assert predict_frame(seen, Pose(0, 0, 0), Pose(0.1, 0, 0), camera) is not None
