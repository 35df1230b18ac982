"""The working resolution: frames taller than `detector.work_height_px` are searched reduced."""

from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.vision import detect
from floorpilot.vision.result import Blob, BlobRejection, FrameResult, RejectedBlob
from floorpilot.vision.scale import Scale, working_scale
from floorpilot.vision.segment import frame_grain, image_noise, to_hsv
from vision.scenes import found, scenes_in_front

GOLDEN = Path(__file__).resolve().parents[1] / "sim" / "golden"
CFG = load_config()
NATIVE = load_config(overrides={"detector.work_height_px": 0})


def golden(name: str) -> np.ndarray:
    image = cv2.imread(str(GOLDEN / f"{name}.jpg"))
    assert image is not None
    return image


def test_working_scale_sizes():
    assert working_scale((640, 480), 480) is None
    assert working_scale((320, 240), 480) is None
    assert working_scale((1920, 1080), 0) is None  # 0: every frame as it is
    hd = working_scale((1920, 1080), 480)
    assert hd is not None
    assert hd.work_px == (853, 480)
    assert working_scale((1280, 720), 480).work_px == (853, 480)  # type: ignore[union-attr]
    assert working_scale((1280, 960), 480).work_px == (640, 480)  # type: ignore[union-attr]
    assert working_scale((2560, 1440), 720).work_px == (1280, 720)  # type: ignore[union-attr]


@pytest.mark.parametrize("size", [(1280, 720), (1920, 1080), (1280, 960), (2000, 1501)])
def test_reduce_gives_the_working_size_and_keeps_levels(size):
    scale = working_scale(size, 480)
    assert scale is not None
    rng = np.random.default_rng(3)
    frame = rng.integers(0, 256, (size[1], size[0], 3), dtype=np.uint8)
    small = scale.reduce(frame)
    assert (small.shape[1], small.shape[0]) == scale.work_px
    assert small.dtype == np.uint8
    assert small.shape[2] == 3
    assert abs(float(small.mean()) - float(frame.mean())) < 1.0  # means, not samples
    assert float(small.std()) < 0.75 * float(frame.std())  # i.i.d. noise averages away
    flat = np.full_like(frame, 77)
    assert np.all(scale.reduce(flat) == 77)


def _blob(u: float, v: float, box: tuple[int, int, int, int]) -> Blob:
    return Blob(
        colour="red",
        area_px=120.0,
        centroid_px=(u, v),
        bbox_px=box,
        axes_px=(14.0, 9.0),
        angle_rad=0.3,
        touches_edge=False,
    )


@given(
    u=st.floats(0, 852),
    v=st.floats(0, 479),
    size=st.sampled_from([(1280, 720), (1920, 1080), (1366, 768), (3840, 2160)]),
)
def test_pixel_fields_round_trip(u, v, size):
    scale = working_scale(size, 480)
    assert scale is not None
    w, h = scale.work_px
    u0, v0 = int(min(u, w - 1)), int(min(v, h - 1))
    box = (u0, v0, min(w - 1, u0 + 5), min(h - 1, v0 + 3))
    work = FrameResult(
        w,
        h,
        "floorpilot",
        rejected_blobs=(RejectedBlob(_blob(u, v, box), BlobRejection.NOT_ELLIPSE),),
    )
    full = scale.to_full(work)
    assert (full.width_px, full.height_px) == size
    fb = full.rejected_blobs[0].blob
    # pixel centres at integers: the image's edge (-0.5) maps onto the edge
    assert fb.centroid_px[0] == pytest.approx((u + 0.5) * size[0] / w - 0.5)
    assert fb.centroid_px[1] == pytest.approx((v + 0.5) * size[1] / h - 0.5)
    assert fb.area_px == pytest.approx(120.0 * size[0] * size[1] / (w * h))
    # the full box covers every full pixel that the working box's pixels cover
    su, sv = size[0] / w, size[1] / h
    assert fb.bbox_px[0] <= box[0] * su
    assert fb.bbox_px[1] <= box[1] * sv
    assert fb.bbox_px[2] >= min(size[0] - 1, (box[2] + 1) * su - 1 - 1e-9)
    assert fb.bbox_px[3] >= min(size[1] - 1, (box[3] + 1) * sv - 1 - 1e-9)
    assert 0 <= fb.bbox_px[0] <= fb.bbox_px[2] < size[0]
    assert 0 <= fb.bbox_px[1] <= fb.bbox_px[3] < size[1]
    back = scale.to_work(full)
    bb = back.rejected_blobs[0].blob
    assert (back.width_px, back.height_px) == (w, h)
    assert bb.centroid_px == pytest.approx((u, v), abs=1e-9)
    assert bb.area_px == pytest.approx(120.0)
    assert bb.axes_px == pytest.approx((14.0, 9.0), rel=1e-3)
    assert all(abs(a - b) <= 1 for a, b in zip(bb.bbox_px, box, strict=True))


def test_hd_frame_is_searched_at_the_working_size_and_reported_in_its_own():
    image = golden("harsh_bright")
    big = cv2.resize(image, (1920, 1440), interpolation=cv2.INTER_LINEAR)
    scale = working_scale((1920, 1440), CFG.detector.work_height_px)
    assert isinstance(scale, Scale)
    result = detect(big, CFG)
    assert (result.width_px, result.height_px) == (1920, 1440)
    # exactly the reduced frame's search, mapped into the frame's pixels
    reduced = scale.to_full(detect(scale.reduce(big), CFG))
    assert replace(result, time_ms=0.0) == replace(reduced, time_ms=0.0)
    small = detect(image, CFG)
    assert [(p.kind, p.colour) for p in result.patterns] == [
        (p.kind, p.colour) for p in small.patterns
    ]
    for a, b in zip(result.patterns, small.patterns, strict=True):
        assert a.position_m == pytest.approx(b.position_m, abs=max(0.01, 0.01 * b.d_l_m))
        for ca, cb in zip(a.circles, b.circles, strict=True):
            assert ca.centroid_px[0] == pytest.approx(3 * cb.centroid_px[0] + 1, abs=3.0)
            assert ca.centroid_px[1] == pytest.approx(3 * cb.centroid_px[1] + 1, abs=3.0)
            assert ca.axes_px[0] == pytest.approx(3 * cb.axes_px[0], rel=0.15, abs=3.0)
            u0, v0, u1, v1 = ca.bbox_px
            assert u0 <= ca.centroid_px[0] <= u1
            assert v0 <= ca.centroid_px[1] <= v1
    # 0 searches the frame as it is: the same patterns, found at its own size
    native = detect(big, NATIVE)
    assert {(p.kind, p.colour) for p in native.patterns} >= {
        (p.kind, p.colour) for p in small.patterns if p.d_l_m < 2.5
    }
    assert replace(native, time_ms=0.0) != replace(result, time_ms=0.0)


def test_tracking_at_hd():
    big = cv2.resize(golden("harsh_dim_pan"), (1920, 1440), interpolation=cv2.INTER_LINEAR)
    first = detect(big, CFG)
    assert first.patterns
    again = detect(big, CFG, previous=first)
    assert again.tracked
    assert (again.width_px, again.height_px) == (1920, 1440)
    assert [(p.kind, p.colour) for p in again.patterns] == [
        (p.kind, p.colour) for p in first.patterns
    ]
    for a, b in zip(again.patterns, first.patterns, strict=True):
        assert a.position_m == pytest.approx(b.position_m, abs=max(1e-3, 0.003 * b.d_l_m))
        assert a.circles[0].centroid_px == pytest.approx(b.circles[0].centroid_px, abs=3.0)


def test_frame_grain_is_image_noise_at_half_resolution():
    rng = np.random.default_rng(5)
    for h, w, sigma in ((480, 640, 8.0), (1080, 1920, 3.0), (720, 1280, 12.0)):
        frame = np.clip(rng.normal(70, sigma, (h, w, 3)), 0, 255).astype(np.uint8)
        half = cv2.resize(frame, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
        assert frame_grain(frame) == image_noise(to_hsv(half)[..., 2])
    image = golden("clean_dark")
    half = cv2.resize(image, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
    assert frame_grain(image) == image_noise(to_hsv(half)[..., 2])
    assert frame_grain(np.zeros((1, 5, 3), np.uint8)) == 0.0


def test_dark_native_hd_frames_read_as_grainy_and_find_the_pattern():
    """A 1920×1080 camera at 7 lx and full gain: reduced to 480 rows its grain averages away
    (the reduced frame alone does not read as grainy), but its hue casts and chroma blotches
    stay. The gain is read at full size, and the pattern 0.8–1.3 m ahead is found."""
    over = {
        "simulator.seed": 11,
        "simulator.routes": 2,
        "camera.resolution_px": [1920, 1080],
        "camera.vfov_deg": math.degrees(2 * math.atan(math.tan(math.radians(45.3 / 2)) * 0.5625)),
    }
    cfg = load_config(None, over)
    scale = working_scale((1920, 1080), cfg.detector.work_height_px)
    assert scale is not None
    hits, scenes, smooth = 0, 0, 0
    for frame, truth, colour in scenes_in_front(cfg, 7.0):
        result = detect(frame.image, cfg)
        assert result.thresholds.noisy
        smooth += not detect(scale.reduce(frame.image), cfg).thresholds.noisy
        scenes += 1
        hits += found(result, truth, colour)
    assert scenes >= 8
    assert smooth >= scenes // 2  # what the full-size reading is for
    assert hits >= 0.9 * scenes, f"{hits} of {scenes}"
