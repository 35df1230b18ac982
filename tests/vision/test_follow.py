"""Tracking's fast path: each previous circle found again round where it was."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import floorpilot.vision.pipeline as pipeline
from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose
from floorpilot.sim.world import generate_site_seeded
from floorpilot.vision import detect
from floorpilot.vision.follow import follow
from floorpilot.vision.segment import (
    colour_in_ranges,
    colour_ranges,
    label_image,
    thresholds_from,
)

GOLDEN = Path(__file__).resolve().parents[1] / "sim" / "golden"
CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)


def _golden(name: str) -> np.ndarray:
    return cv2.imread(str(GOLDEN / f"{name}.jpg"))


def _match(found, full):
    """Each pattern of `found` with the pattern of `full` of its kind and colour nearest it."""
    return [
        (
            p,
            min(
                (q for q in full if (q.kind, q.colour) == (p.kind, p.colour)),
                key=lambda q: math.dist(q.position_m, p.position_m),
            ),
        )
        for p in found
    ]


def test_the_same_frame_gives_the_same_patterns_back():
    image = _golden("clean_full")
    full = detect(image, CFG)
    followed = follow(image, CFG, CAMERA, full)
    assert followed is not None
    assert len(followed.found) >= 2  # the near home and path at least
    assert len(followed.found) + len(followed.lost) == len(full.patterns)
    assert all(p in full.patterns for p in followed.lost)  # as they were
    for a, b in _match(followed.found, full.patterns):
        assert a.direction is b.direction
        assert math.dist(a.position_m, b.position_m) < 0.002  # measured the same way
        for ca, cb in zip(a.circles, b.circles, strict=True):
            assert np.abs(np.subtract(ca.bbox_px, cb.bbox_px)).max() <= 1
            assert ca.fit == cb.fit  # the shape fit of the search that found it


def test_detect_with_previous_follows_and_searches_round_the_rest():
    image = _golden("clean_full")
    full = detect(image, CFG)
    followed = follow(image, CFG, CAMERA, full)
    assert followed is not None
    assert followed.lost  # far partial pairs joined in its window: searched in full
    tracked = detect(image, CFG, previous=full)
    assert tracked.tracked
    assert tracked.since_full == 1
    assert sorted((p.kind, p.colour) for p in tracked.patterns) == sorted(
        (p.kind, p.colour) for p in full.patterns
    )
    for p in followed.found:
        assert p in tracked.patterns


def _route_scene(step_m: float, turn_deg: float) -> tuple[np.ndarray, np.ndarray, object]:
    """Two frames of a seeded site, 1.2 m behind a path pattern and then `step_m` nearer and
    turned by `turn_deg`, and the second frame's truth."""
    cfg = load_config(None, {"simulator.seed": 5, "simulator.routes": 1})
    site = generate_site_seeded(cfg)
    renderer = Renderer(site, CameraModel.from_config(cfg.camera), options=RenderOptions())
    p = site.routes[0].patterns[2]
    x, y = p.reference.centre_m
    ax, ay = p.pose.axis
    heading = math.atan2(ay, ax)
    first = Pose(x - 1.2 * ax, y - 1.2 * ay, heading)
    second = Pose(
        first.x_m + step_m * ax, first.y_m + step_m * ay, heading + math.radians(turn_deg)
    )
    rng = np.random.default_rng(5)
    a = renderer.render(first, 0.0, 400.0, rng)
    b = renderer.render(second, 0.0, 400.0, rng)
    return a.image, b.image, b.truth


def test_a_step_forward_is_followed_as_a_whole_search_measures_it():
    before, after, truth = _route_scene(0.04, 0.8)
    first = detect(before, CFG)
    assert first.patterns
    followed = follow(after, CFG, CAMERA, first)
    assert followed is not None
    assert followed.found
    whole = detect(after, CFG)
    for a, b in _match(followed.found, whole.patterns):
        assert math.dist(a.position_m, b.position_m) < 0.005
        assert a.direction is b.direction
    for p in followed.found:  # and against the ground truth
        assert any(
            p.colour == t.route and math.dist(p.position_m, t.robot_xy_m) < 0.03
            for t in truth.patterns
        )


def test_a_far_small_circle_too_faint_for_its_window_is_checked_where_it_should_be():
    from floorpilot.patterns.layout import PatternKind
    from floorpilot.vision.follow import _Look

    image = _golden("clean_full")
    full = detect(image, CFG)
    assert full.thresholds is not None
    ranges = colour_ranges(full.thresholds, "black")
    look = _Look(image, full.thresholds, ranges, CFG, (640, 480))
    faint = [
        p
        for p in full.patterns
        if p.kind is PatternKind.PATH
        and look.circle(p.circles[0]) is None  # the window's mask misses the small circle
        and look.circle(p.circles[1]) is not None
    ]
    assert faint  # a path 4.5 m away whose small circle the partner search found
    followed = follow(image, CFG, CAMERA, full)
    assert followed is not None
    for b in faint:
        again = [q for q in followed.found if math.dist(q.position_m, b.position_m) < 0.05]
        assert len(again) == 1  # followed, small circle and all
        assert again[0].kind is PatternKind.PATH
        assert math.dist(again[0].circles[0].ground_m, b.circles[0].ground_m) < 0.01 * b.d_l_m


def test_a_lost_circle_loses_its_pattern_and_detect_searches_again():
    image = _golden("clean_full")
    full = detect(image, CFG)
    nearest = full.patterns[0]
    u0, v0, u1, v1 = nearest.circles[1].bbox_px
    painted = image.copy()
    painted[v0 - 2 : v1 + 3, u0 - 2 : u1 + 3] = np.median(image[v0 - 8 : v0 - 4], axis=(0, 1))
    followed = follow(painted, CFG, CAMERA, full)
    assert followed is not None
    assert nearest in followed.lost
    assert nearest not in followed.found
    again = detect(painted, CFG, previous=full)
    assert not again.tracked  # the region search found it gone too: the whole frame


def test_a_view_moved_beyond_the_windows_loses_every_pattern():
    image = _golden("clean_full")
    full = detect(image, CFG)
    moved = cv2.warpAffine(
        image, np.float32([[1, 0, 45], [0, 1, 0]]), (640, 480), borderMode=cv2.BORDER_REPLICATE
    )
    followed = follow(moved, CFG, CAMERA, full)
    assert followed is not None
    assert followed.found == ()
    assert followed.lost == full.patterns


def test_frames_it_does_not_follow():
    image = _golden("harsh_bright")
    full = detect(image, CFG)
    assert follow(image, CFG, CAMERA, replace(full, thresholds=None)) is None
    smaller = cv2.resize(image, (320, 240))
    assert follow(smaller, CFG, CAMERA, full) is None  # another camera size: search again
    only = pipeline._restrict_colours(CFG, ("green",))
    assert {p.colour for p in full.patterns} - {"green"}
    followed = follow(image, only, CAMERA, full)
    assert followed is not None
    assert {p.colour for p in followed.found} <= {"green"}  # no colour it no longer seeks
    assert [p for p in followed.lost if p.colour != "green"] == [
        p for p in full.patterns if p.colour != "green"
    ]


def test_a_previous_circle_outside_the_image_is_lost_not_an_error():
    image = _golden("clean_full")
    full = detect(image, CFG)
    p = full.patterns[0]
    away = replace(p.circles[0], bbox_px=(900, 700, 940, 720), centroid_px=(920.0, 710.0))
    odd = replace(full, patterns=(replace(p, circles=(away, *p.circles[1:])),))
    followed = follow(image, CFG, CAMERA, odd)
    assert followed is not None
    assert followed.lost == odd.patterns
    again = detect(image, CFG, previous=odd)
    assert again.issue.value == "none"
    assert again.patterns


def test_a_grainy_frame_is_followed_as_a_whole_search_measures_it():
    image = _golden("clean_dark")
    full = detect(image, CFG)
    assert full.thresholds is not None
    assert full.thresholds.noisy  # high gain: the whole search adds weak bits and recloses
    followed = follow(image, CFG, CAMERA, full)
    assert followed is not None
    assert followed.found
    for a, b in _match(followed.found, full.patterns):
        assert math.dist(a.position_m, b.position_m) < 0.01 * b.d_l_m


colour_names = tuple(CFG.patterns.colours)


@settings(max_examples=60, deadline=None)
@given(
    st.lists(st.integers(0, 120), min_size=len(colour_names), max_size=len(colour_names)),
    st.lists(st.integers(0, 200), min_size=len(colour_names), max_size=len(colour_names)),
    st.floats(0.5, 1.6),
    st.integers(0, 2**32 - 1),
)
def test_colour_ranges_pass_exactly_the_label_images_pixels(s_min, v_gate, band, seed):
    thr = thresholds_from(CFG.patterns.colours, s_min, v_gate, band)
    rng = np.random.default_rng(seed)
    hsv = rng.integers(0, 256, (24, 32, 3), dtype=np.uint8)
    hsv[..., 0] %= 180
    labels = label_image(hsv, thr)
    for name in colour_names:
        ranges = colour_ranges(thr, name)
        assert ranges is not None
        want = np.where(labels & thr.bit(name), 255, 0).astype(np.uint8)
        assert np.array_equal(colour_in_ranges(hsv, ranges), want), name


def test_colour_ranges_are_worked_out_once_per_thresholds():
    thr = thresholds_from(CFG.patterns.colours, [0, 60, 60, 60], [60, 30, 30, 30], 1.0)
    first = colour_ranges(thr, "red")
    assert colour_ranges(thr, "red") is first  # cached on the thresholds
    assert first is not None
    assert len(first) == 2  # red's hue band wraps round 0
    # other thresholds (a `replace` included) work theirs out afresh
    other = thresholds_from(CFG.patterns.colours, [0, 120, 60, 60], [60, 30, 30, 30], 1.0)
    assert colour_ranges(other, "red") != first
    assert colour_ranges(replace(thr, median_v=90.0), "red") == first
    assert colour_ranges(replace(thr, median_v=90.0), "red") is not first


def _drawn_pair() -> tuple[np.ndarray, object]:
    """A far black path pair seen end-on on paper, its two flat ellipses joined by a grey
    seam (blur across the paper between them), and the pattern a search found there."""
    from floorpilot.geometry.measures import Travel
    from floorpilot.patterns.layout import CircleSize, PatternKind
    from floorpilot.vision.result import DetectedCircle, DetectedPattern

    image = np.full((480, 640, 3), 225, np.uint8)
    cv2.ellipse(image, (320, 240), (20, 3), 0, 0, 360, (25, 25, 25), -1)  # large
    cv2.ellipse(image, (320, 233), (10, 2), 0, 0, 360, (25, 25, 25), -1)  # small
    image[236, 314:327] = 105  # the seam: dark enough to join them, weaker than the ink

    def circle(size, centre, half_axes):
        (cu, cv), (a, b) = centre, half_axes
        box = (int(cu) - a, int(cv) - b, int(cu) + a, int(cv) + b)
        return DetectedCircle(size, "black", centre, box, (2.0 * a, 2.0 * b), (0.0, 0.0), 0, 0.9)

    small = circle(CircleSize.SMALL, (320.0, 233.0), (10, 2))
    large = circle(CircleSize.LARGE, (320.0, 240.0), (20, 3))
    p = DetectedPattern(
        PatternKind.PATH, "black", Travel.INBOUND, (small, large), (4.0, 0.0), 4.0, 0, 0, 0, 0.5
    )
    return image, p


def test_a_joined_far_pair_is_split_back_into_its_two_circles():
    from floorpilot.vision.follow import _Look

    image, p = _drawn_pair()
    thr = thresholds_from(CFG.patterns.colours, [60] * len(colour_names), [120] * len(colour_names))
    ranges = colour_ranges(thr, "black")
    assert ranges is not None
    ink = colour_in_ranges(cv2.cvtColor(image, cv2.COLOR_BGR2HSV), ranges)
    assert cv2.connectedComponents(ink)[0] == 2  # one blob: the pair and its seam
    look = _Look(image, thr, ranges, CFG, (640, 480))
    assert all(look.circle(c) is None for c in p.circles)  # neither is found alone
    parts = look.pair(p)
    assert parts is not None
    for part, was in zip(parts, p.circles, strict=True):
        assert math.dist(part.blob.centroid_px, was.centroid_px) < 1.5
        assert part.blob.axes_px[0] == pytest.approx(was.axes_px[0], rel=0.2)


window = st.tuples(
    st.integers(0, 600), st.integers(0, 440), st.integers(2, 120), st.integers(2, 80)
).map(lambda t: (t[0], t[1], t[0] + t[2], t[1] + t[3]))


@given(st.lists(window, min_size=1, max_size=3))
def test_shared_windows_hold_their_own_and_save_pixels(windows):
    from floorpilot.vision.follow import _area, _shared

    shared = _shared(windows)
    assert len(shared) == len(windows)
    for own, used in zip(windows, shared, strict=True):
        assert all(u <= o for u, o in zip(used[:2], own[:2], strict=True))
        assert all(o <= u for u, o in zip(used[2:], own[2:], strict=True))
    distinct = set(shared)
    assert sum(_area(w) for w in distinct) <= sum(_area(w) for w in set(windows))


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.floats(0.02, 0.3),
    st.integers(0, 79),
    st.integers(0, 59),
)
def test_the_component_under_a_circle_is_the_labelled_one(seed, density, u, v):
    """Flood-filled from the circle's last centroid, or found by labelling where no
    component of T pixels lies under it: the crop and statistics of `_component_at`'s own
    labelled component either way."""
    from floorpilot.vision.blobs import component_crop, components
    from floorpilot.vision.follow import _component_at, _Look

    rng = np.random.default_rng(seed)
    mask = cv2.dilate((rng.random((60, 80)) < density).astype(np.uint8) * 255, None)
    window = (100, 50, 179, 109)
    at = (window[0] + u + 0.3, window[1] + v - 0.2)
    t_px = CFG.detector.t_min_area_px
    _, labels, stats, centroids = components(mask)
    j = _component_at(at, labels, stats, centroids, window[:2], t_px)
    thr = thresholds_from(CFG.patterns.colours, [60] * len(colour_names), [120] * len(colour_names))
    look = _Look(np.zeros((480, 640, 3), np.uint8), thr, None, CFG, (640, 480))
    got = look._component(window, mask, at)
    if j is None:
        assert got is None
        return
    assert got is not None
    crop, row = got
    x, y, w, h = stats[j, :4].tolist()
    assert row.tolist() == stats[j].tolist()
    assert np.array_equal(crop, component_crop(labels, j, x, y, w, h))
