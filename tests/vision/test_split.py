"""Joined far circles cut back into them: a large circle split off alone from a washed-out
small one, which the partner search then finds whole."""

from __future__ import annotations

import math

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize
from floorpilot.vision.blobs import BlobCandidate, measure_component
from floorpilot.vision.group import Ring
from floorpilot.vision.per_colour import _lone_part
from floorpilot.vision.result import Blob, BlobRejection
from floorpilot.vision.split import split_merged
from vision.supersampled import Floor, red_path_needing

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)
RED_BGR = (40, 35, 190)


def _washed_out_pair(
    small_m: tuple[float, float], large_m: tuple[float, float], inked_share: float
) -> NDArray[np.uint8]:
    """Grey floor, a pale sheet, a red far path pair whose small circle keeps its ink only
    on its far side (beyond `1 - inked_share` of its width) and is pale elsewhere, as JPEG
    and blur wash out a far sliver's tips: 4× supersampled and blurred, then quantised."""
    floor = Floor(CAMERA)
    polygon, big = floor.polygon, floor.big

    mid = ((small_m[0] + large_m[0]) / 2, (small_m[1] + large_m[1]) / 2)
    cv2.fillPoly(big, [polygon(mid, 0.3)], (205, 210, 212))  # the sheet
    small = polygon(small_m, CFG.patterns.small_diameter_m / 2)
    cv2.fillPoly(big, [small], (150, 145, 175))  # washed out, under the frame's threshold
    inked = np.zeros(big.shape[:2], np.uint8)
    cv2.fillPoly(inked, [small], 1)
    u0, u1 = int(small[:, 0].min()), int(small[:, 0].max())
    inked[:, : u0 + round((1 - inked_share) * (u1 - u0))] = 0
    big[inked > 0] = RED_BGR
    cv2.fillPoly(big, [polygon(large_m, CFG.patterns.large_diameter_m / 2)], RED_BGR)
    return floor.frame()


def test_a_large_circle_split_from_a_washed_out_small_one_finds_it(monkeypatch):
    """At 4.3 m the small circle's inked side joins its large circle into one blob that is
    no ellipse; its cores part the large circle from a sliver under T pixels. The large
    ring alone is kept, and the partner search finds the small circle whole in the
    lenient mask: a path (none without the lone ring)."""
    small_m, large_m = (4.3 - math.sqrt(0.25**2 - 0.1**2), -0.1), (4.3, -0.2)
    frame = _washed_out_pair(small_m, large_m, inked_share=0.4)
    path = red_path_needing(monkeypatch, "_lone_part", lambda *args, **kwargs: False, frame, CFG)
    small, large = path.circles
    assert small.size is CircleSize.SMALL
    assert math.dist(small.ground_m, small_m) < 0.1
    assert math.dist(large.ground_m, large_m) < 0.06


def _far_ring(axes_px: tuple[float, float], size: CircleSize = CircleSize.LARGE) -> Ring:
    """A ring at 4.1 m straight ahead with the given image axes (major, minor)."""
    uv = CAMERA.ground_to_pixel([[4.1, 0.0]]).uv_px[0]
    u, v = float(uv[0]), float(uv[1])
    bbox = (round(u - axes_px[0] / 2), round(v - 2), round(u + axes_px[0] / 2), round(v + 2))
    blob = Blob("red", 100.0, (u, v), bbox, axes_px, 0.0, False)
    return Ring(blob, (4.1, 0.0), 0.1, size, 0.9)


def test_a_lone_split_part_is_a_large_circle_only_when_it_is_high_enough():
    """At 4.1 m a large circle images about 40 × 3.2 px (blur adds a pixel); a 2-px stripe
    of a floor's tile edge as wide is no circle, nor is a small ring alone, nor a large one
    whose other part holds T pixels or more (a second shape, not a washed-out sliver)."""
    whole, stripe = _far_ring((40.0, 4.0)), _far_ring((41.0, 2.1))
    small = _far_ring((20.0, 3.0), CircleSize.SMALL)
    t_min = CFG.detector.t_min_area_px
    left = BlobRejection.WRONG_SIZE  # what `rings_of` made of the other part

    def part(area_px: float) -> BlobCandidate:
        blob = Blob("red", area_px, (0.0, 0.0), (0, 0, 1, 1), (9.0, 3.0), 0.0, False)
        return BlobCandidate(blob, np.ones((2, 2), np.uint8))

    assert _lone_part(whole, [part(100.0), part(t_min - 1)], [whole, left], CFG, CAMERA)
    assert _lone_part(whole, [part(100.0)], [whole], CFG, CAMERA)
    assert not _lone_part(stripe, [part(55.0), part(16.0)], [stripe, left], CFG, CAMERA)
    assert not _lone_part(whole, [part(100.0), part(t_min)], [whole, left], CFG, CAMERA)
    assert not _lone_part(small, [part(50.0)], [small], CFG, CAMERA)


def test_split_merged_keeps_the_one_part_its_cores_leave_over_half_of_t():
    """A flat ellipse, inkiest in its middle, with a sliver of a few pixels hanging off its
    rim, inkier than the rim between them: two cores, but the sliver's part is under T/2,
    so the one part left is given back (it used to be nothing: the large circle of a far
    pair whose small one washed out)."""
    h, w = 40, 120
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    depth = 1.0 - ((xx - 60) / 22) ** 2 - ((yy - 14) / 2.4) ** 2  # 1 at the centre, 0 at the rim
    large = depth >= 0
    sliver = np.zeros((h, w), bool)
    sliver[16:18, 39:45] = True  # 12 px, inkier than the rim that joins it to the ellipse
    ink = np.where(large, 100 + 120 * np.clip(depth, 0, 1), np.where(sliver, 170, 0))
    sat = ink.astype(np.uint8)
    frame = cv2.cvtColor(
        np.dstack([np.zeros_like(sat), sat, np.full_like(sat, 200)]), cv2.COLOR_HSV2BGR
    )
    mask = (large | sliver).astype(np.uint8)
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    assert n == 2
    x, y, bw, bh, _ = (int(v) for v in stats[1])
    cand = measure_component(
        np.ascontiguousarray(mask[y : y + bh, x : x + bw]), stats[1], "red", (0, 0), (w, h)
    )
    (part,) = split_merged(cand, frame, False, (w, h), t_min_area_px=30)
    assert part.blob.area_px >= 0.9 * large.sum()
    assert abs(part.blob.centroid_px[1] - 14) < 0.3
