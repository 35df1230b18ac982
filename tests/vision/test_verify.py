"""Completing a path pair into the home or destination whose third circle was missed."""

from __future__ import annotations

import math

import cv2
import numpy as np

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.group import Grouping, Ring
from floorpilot.vision.result import Blob
from floorpilot.vision.segment import thresholds_from
from floorpilot.vision.verify import complete_triples, third_circle

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)
RED = (40, 35, 205)


def _draw(frame: np.ndarray, centre_m: tuple[float, float], radius_m: float, bgr) -> None:
    t = np.linspace(0, math.tau, 64, endpoint=False)
    rim = np.column_stack([centre_m[0] + radius_m * np.cos(t), centre_m[1] + radius_m * np.sin(t)])
    uv = CAMERA.ground_to_pixel(rim).uv_px
    cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], bgr, lineType=cv2.LINE_AA)


def _ring(x: float, y: float, size: CircleSize) -> Ring:
    r = (
        CFG.patterns.small_diameter_m if size is CircleSize.SMALL else CFG.patterns.large_diameter_m
    ) / 2
    uv = CAMERA.ground_to_pixel([[x, y]]).uv_px[0]
    blob = Blob("red", 50.0, (float(uv[0]), float(uv[1])), (0, 0, 1, 1), (20.0, 4.0), 0.0, False)
    return Ring(blob, (x, y), r, size, 1.0)


def _thresholds():
    cols = CFG.patterns.colours
    s = [0 if c.segment_by == "value" else 40 for c in cols.values()]
    v = [40 if c.segment_by == "value" else 20 for c in cols.values()]
    return thresholds_from(cols, s, v)


def test_a_far_homes_third_circle_is_found_where_the_pair_points():
    frame = np.full((480, 640, 3), 225, np.uint8)
    small, large = (3.0, 0.2), (3.25, 0.2)
    _draw(frame, small, 0.05, RED)
    _draw(frame, large, 0.10, RED)
    _draw(frame, (3.5, 0.2), 0.05, RED)  # the home's far small circle
    pair = Grouping(
        PatternKind.PATH,
        "red",
        (_ring(*small, CircleSize.SMALL), _ring(*large, CircleSize.LARGE)),
        None,
        0.8,
    )
    (done,) = complete_triples([pair], frame, _thresholds(), CFG.patterns, CAMERA)
    assert done.kind is PatternKind.HOME
    assert done.direction is None
    assert done.score < pair.score
    far = max(done.rings, key=lambda r: math.hypot(*r.ground_m))
    assert math.dist(far.ground_m, (3.5, 0.2)) < 0.05


def test_no_ink_or_ink_everywhere_leaves_the_pair_a_path():
    blank = np.full((480, 640, 3), 225, np.uint8)
    assert (
        third_circle(blank, _thresholds(), "red", (3.5, 0.2), 0.05, CircleSize.SMALL, CAMERA)
        is None
    )
    flooded = blank.copy()
    flooded[:] = RED  # a red floor: the projected circle is not a circle of its own
    assert (
        third_circle(flooded, _thresholds(), "red", (3.5, 0.2), 0.05, CircleSize.SMALL, CAMERA)
        is None
    )
    out_of_view = third_circle(
        blank, _thresholds(), "red", (0.2, 0.0), 0.05, CircleSize.SMALL, CAMERA
    )
    assert out_of_view is None
    partial = Grouping(
        PatternKind.PATH,
        "red",
        (_ring(3.0, 0.2, CircleSize.SMALL), _ring(3.25, 0.2, CircleSize.LARGE)),
        None,
        0.8,
        True,
    )
    assert complete_triples([partial], flooded, _thresholds(), CFG.patterns, CAMERA) == [partial]


def test_a_completion_scoring_under_the_minimum_leaves_the_pair_a_path():
    frame = np.full((480, 640, 3), 225, np.uint8)
    small, large = (3.0, 0.2), (3.25, 0.2)
    for centre, r in ((small, 0.05), (large, 0.10), ((3.5, 0.2), 0.05)):
        _draw(frame, centre, r, RED)
    rings = (_ring(*small, CircleSize.SMALL), _ring(*large, CircleSize.LARGE))
    weak = Grouping(PatternKind.PATH, "red", rings, None, 0.16)  # × 0.9 falls under 0.15
    (kept,) = complete_triples([weak], frame, _thresholds(), CFG.patterns, CAMERA, 0.15)
    assert kept is weak
    (done,) = complete_triples([weak], frame, _thresholds(), CFG.patterns, CAMERA, 0.0)
    assert done.kind is PatternKind.HOME
