"""One colour's blobs to its patterns: which lone large circles seek their partner, and the
paper judged round a grouping's circles."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.group import Grouping, Ring
from floorpilot.vision.per_colour import _lone_large, _paper_of
from floorpilot.vision.result import Blob
from floorpilot.vision.segment import thresholds_from
from floorpilot.vision.verify import ring_paper_shares

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)


def _ring(x: float, size: CircleSize) -> Ring:
    uv = CAMERA.ground_to_pixel([[x, 0.0]]).uv_px[0]
    blob = Blob("red", 400.0, (float(uv[0]), float(uv[1])), (0, 0, 1, 1), (60.0, 12.0), 0.0, False)
    radius = (CFG.patterns.large_diameter_m if size is CircleSize.LARGE else 0.1) / 2
    return Ring(blob, (x, 0.0), radius, size, 1.0)


def test_near_lone_large_circles_seek_a_partner_only_in_a_grainy_frame():
    near, far, paired = (
        _ring(1.8, CircleSize.LARGE),
        _ring(3.2, CircleSize.LARGE),
        _ring(1.2, CircleSize.LARGE),
    )
    small = _ring(0.95, CircleSize.SMALL)
    path = Grouping(PatternKind.PATH, "red", (small, paired), None, 0.9)
    rings = [near, far, paired, small]
    assert _lone_large(rings, [path], CFG, CAMERA) == [far]  # nearer, segmentation finds it
    assert _lone_large(rings, [path], CFG, CAMERA, grainy=True) == [near, far]


def test_paper_is_judged_round_a_circle_at_least_its_printed_size():
    """A circle measured smaller than printed (far away, its faint rim lost) would put its
    "paper" ring on its own ink; the grouping's sheet test takes it at its printed size."""
    frame = np.full((480, 640, 3), (60, 70, 80), np.uint8)  # a dark floor
    sheet = CAMERA.ground_to_pixel([[1.2, -0.3], [1.2, 0.3], [2.0, 0.3], [2.0, -0.3]]).uv_px
    cv2.fillPoly(frame, [np.round(sheet).astype(np.int32)], (235, 238, 240))
    t = np.linspace(0, math.tau, 64, endpoint=False)
    rim = np.column_stack([1.6 + 0.05 * np.cos(t), 0.05 * np.sin(t)])
    cv2.fillPoly(
        frame, [np.round(CAMERA.ground_to_pixel(rim).uv_px).astype(np.int32)], (40, 35, 205)
    )
    shrunk = _ring(1.6, CircleSize.SMALL)
    shrunk = Ring(shrunk.blob, shrunk.ground_m, 0.037, CircleSize.SMALL, 1.0)
    median_v = float(np.median(cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[..., 2]))
    (raw,) = ring_paper_shares([shrunk], frame, median_v, CAMERA)
    cols = CFG.patterns.colours
    thr = thresholds_from(cols, [40] * len(cols), [20] * len(cols))
    paper_of = _paper_of(frame, replace(thr, median_v=median_v), CAMERA, CFG)
    assert paper_of is not None
    (printed,) = paper_of([shrunk])
    assert raw is not None
    assert printed is not None
    assert raw < 0.3
    assert printed > 0.9
