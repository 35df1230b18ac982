"""Stage tests on drawn shapes: known ellipses measured back, thresholds, shape tests."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import circle_image
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision import detect as floorpilot_detect
from floorpilot.vision.blobs import (
    RimCut,
    components,
    find_blobs,
    find_colour_blobs,
    measure_component,
    reclose,
    reopen,
)
from floorpilot.vision.circles import (
    deviation_allowed_px,
    lateral_radius_m,
    ring_from_fit,
    rings_of,
)
from floorpilot.vision.ellipses import (
    ellipse_deviation_px,
    ellipse_deviations_px,
    eq17_residual,
    fit_circle,
    fit_circles,
    fit_floor_circle,
)
from floorpilot.vision.group import Ring, group_metric, known_score
from floorpilot.vision.pipeline import _detect_paper
from floorpilot.vision.result import Blob, BlobRejection, GroupRejection
from floorpilot.vision.segment import (
    _floor_level,
    adaptive_thresholds,
    close_mask,
    image_noise,
    is_noisy,
    label_image,
    paper_thresholds,
    pixels_to_hsv,
    to_hsv,
)
from floorpilot.vision.split import _percentiles, split_merged, split_rows
from vision.supersampled import Floor, red_path_needing

CFG = load_config()


def drawn_ellipse(
    cx: float, cy: float, a: float, b: float, angle_deg: float, size: tuple[int, int] = (200, 160)
) -> np.ndarray:
    """Pixels whose centre lies inside the ellipse (an exact raster, unlike cv2.ellipse)."""
    yy, xx = np.mgrid[0 : size[1], 0 : size[0]].astype(np.float64)
    t = math.radians(angle_deg)
    du, dv = xx - cx, yy - cy
    x = du * math.cos(t) + dv * math.sin(t)
    y = -du * math.sin(t) + dv * math.cos(t)
    return (((x / a) ** 2 + (y / b) ** 2) <= 1.0).astype(np.uint8) * 255


@settings(max_examples=40, deadline=None)
@given(
    st.floats(60, 140),
    st.floats(50, 110),
    st.floats(10, 40),
    st.floats(0.3, 1.0),
    st.floats(0, 180),
)
def test_known_ellipse_measured_back(cx, cy, a, ratio, angle_deg):
    b = a * ratio  # ≥ 4.8 px: smaller rasters are too coarse for these tolerances
    kept, _ = find_blobs(drawn_ellipse(cx, cy, a, b, angle_deg), "red", t_min_area_px=10)
    assert len(kept) == 1
    blob = kept[0].blob
    assert blob.centroid_px == pytest.approx((cx, cy), abs=0.35)  # raster quantisation
    assert blob.axes_px[0] == pytest.approx(2 * a, rel=0.03, abs=1.0)
    assert blob.axes_px[1] == pytest.approx(2 * b, rel=0.03, abs=1.0)
    if ratio < 0.75:  # rounder rasters have no well-defined axis
        diff = (math.degrees(blob.angle_rad) - angle_deg + 90) % 180 - 90
        assert abs(diff) < 2.0
    assert ellipse_deviation_px(kept[0]) <= deviation_allowed_px(blob.axes_px[1])  # shape test
    assert eq17_residual(kept[0]) < 0.1


def test_shape_tests_reject_a_rectangle_and_a_strip():
    mask = np.zeros((120, 200), np.uint8)
    cv2.rectangle(mask, (40, 30), (120, 80), 255, -1)
    rect = find_blobs(mask, "red", t_min_area_px=10)[0][0]
    assert ellipse_deviation_px(rect) > 2 * deviation_allowed_px(rect.blob.axes_px[1])
    strip = np.zeros((120, 200), np.uint8)
    cv2.line(strip, (10, 20), (190, 100), 255, 5)
    blob = find_blobs(strip, "red", t_min_area_px=10)[0][0]
    assert ellipse_deviation_px(blob) > 2 * deviation_allowed_px(blob.blob.axes_px[1])


def test_batched_shape_test_matches_one_blob_at_a_time():
    mask = np.zeros((200, 300), np.uint8)
    cv2.ellipse(mask, (60, 60), (30, 14), 20, 0, 360, 255, -1)
    cv2.rectangle(mask, (150, 30), (230, 90), 255, -1)
    cv2.line(mask, (20, 150), (280, 190), 255, 5)
    kept = find_blobs(mask, "red", t_min_area_px=10)[0]
    assert len(kept) == 3
    batched = ellipse_deviations_px(kept)
    one_by_one = [float(np.std(_radial(c))) for c in kept]
    assert batched == pytest.approx(one_by_one, rel=1e-9, abs=1e-12)
    assert ellipse_deviations_px([]).shape == (0,)


def _radial(c):
    """Each outline point's radial distance to the blob's moment ellipse (reference)."""
    b = c.blob
    ca, sa = math.cos(b.angle_rad), math.sin(b.angle_rad)
    du, dv = c.contour_px[:, 0] - b.centroid_px[0], c.contour_px[:, 1] - b.centroid_px[1]
    x, y = du * ca + dv * sa, -du * sa + dv * ca
    norm = np.sqrt((x / (b.axes_px[0] / 2)) ** 2 + (y / (b.axes_px[1] / 2)) ** 2)
    return np.hypot(x, y) * (1 - 1 / norm)


@given(st.lists(st.integers(0, 255), min_size=1, max_size=300))
def test_percentiles_match_numpy(values):
    v = np.array(values, np.uint8)
    qs = (30.0, 50.0, 70.0)
    assert _percentiles(v, qs) == pytest.approx(np.percentile(v, qs), abs=1e-9)


def random_masks(least: int, most: int, density: tuple[float, float]):
    """Seeded random 0/1 uint8 masks of `least`..`most` rows and columns."""
    return st.builds(
        lambda h, w, d, seed: (np.random.default_rng(seed).random((h, w)) < d).astype(np.uint8),
        st.integers(least, most),
        st.integers(least, most),
        st.floats(*density),
        st.integers(0, 2**32 - 1),
    )


@settings(max_examples=60, deadline=None)
@given(random_masks(1, 90, (0.05, 0.7)))
def test_components_match_plain_int32_labelling(mask):
    """uint16 labels (Spaghetti) number the components exactly as BBDT's int32 ones do."""
    n, labels, stats, centroids = components(mask)
    m, want, want_stats, want_centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask, 8, cv2.CV_32S, cv2.CCL_BBDT
    )
    assert n == m
    assert labels.dtype == np.uint16
    assert np.array_equal(labels.astype(np.int32), want)
    assert np.array_equal(stats, want_stats)
    assert np.allclose(centroids[1:], want_centroids[1:])


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 40),
    st.integers(1, 130),
    st.integers(0, 50),
    st.integers(0, 40),
    st.integers(0, 2**32 - 1),
)
def test_hsv_of_any_crop_is_opencvs_hsv_of_the_whole_frame(h, w, top, left, seed):
    """A crop of any width, narrow ones laid out as one row, gets exactly the HSV values
    the whole frame gets there; so do pixels gathered from it."""
    frame = np.random.default_rng(seed).integers(0, 256, (100, 180, 3), np.uint8)
    want = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[top : top + h, left : left + w]
    crop = frame[top : top + h, left : left + w]
    got = to_hsv(crop)
    assert got.shape == crop.shape
    assert got.dtype == np.uint8
    assert np.array_equal(got, want)
    assert np.array_equal(pixels_to_hsv(crop.reshape(-1, 3)), want.reshape(-1, 3))
    assert pixels_to_hsv(np.zeros((0, 3), np.uint8)).shape == (0, 3)


@settings(max_examples=40, deadline=None)
@given(random_masks(2, 60, (0.1, 0.9)))
def test_a_components_moments_are_its_binary_moments(mask):
    """A component's 0/1 crop is measured with the moments OpenCV's binaryImage flag gives."""
    h, w = mask.shape
    mask[h // 2, w // 2] = 1
    row = np.array([3, 4, w, h, int(mask.sum())], np.int32)
    blob = measure_component(mask, row, "red", (10, 20), (640, 480)).blob
    m = cv2.moments(mask * 255, binaryImage=True)
    assert blob.area_px == pytest.approx(m["m00"])
    assert blob.centroid_px == pytest.approx((m["m10"] / m["m00"] + 13, m["m01"] / m["m00"] + 24))
    assert blob.bbox_px == (13, 24, 13 + w - 1, 24 + h - 1)


@settings(max_examples=60, deadline=None)
@given(random_masks(2, 50, (0.05, 0.6)))
def test_a_rim_cuts_pieces_are_its_labelled_components(mask):
    """The rim cut's pieces (one bounded without labelling statistics, several labelled)
    are the components of T pixels or more, as `_pieces` labels them."""
    from floorpilot.vision.blobs import _cut_pieces, _pieces

    mask = mask * 255
    mask = cv2.dilate(mask, None) if mask.mean() < 0.3 * 255 else mask
    t_px = 6
    got = _cut_pieces(mask, 7, 9, t_px)
    want = _pieces(mask, 7, 9, t_px)
    assert len(got) == len(want)
    for (part, row), (want_part, want_row, _) in zip(got, want, strict=True):
        assert row.tolist() == want_row.tolist()
        assert np.array_equal(part, want_part)


def test_components_count_every_isolated_pixel_in_either_label_type():
    """The most components an image can hold (one pixel in each 2 × 2 block): a
    half-resolution mask fits uint16 labels, a 1920 × 1080 one needs int32."""
    for h, w, dtype in ((240, 320, np.uint16), (1080, 1920, np.int32)):
        mask = np.zeros((h, w), np.uint8)
        mask[::2, ::2] = 1
        n, labels, stats, _ = components(mask)
        assert n == (h // 2) * (w // 2) + 1
        assert labels.dtype == dtype
        assert int(labels.max()) == n - 1
        assert np.all(stats[1:, 4] == 1)


def test_too_small_blobs_are_reported():
    mask = np.zeros((50, 50), np.uint8)
    mask[10:14, 10:14] = 255  # 16 px < T = 30
    kept, rejected = find_blobs(mask, "red", t_min_area_px=30)
    assert kept == []
    assert rejected[0].reason is BlobRejection.TOO_SMALL


def test_circle_fits():
    t = np.linspace(0, math.tau, 40, endpoint=False)
    pts = np.column_stack([1.5 + 0.1 * np.cos(t), -0.3 + 0.1 * np.sin(t)])
    centre, r, res = fit_circle(pts)
    assert centre == pytest.approx((1.5, -0.3))
    assert r == pytest.approx(0.1)
    assert res < 1e-9
    centres, radii, _ = fit_circles(np.stack([pts, pts * 2]))
    assert centres[1] == pytest.approx((3.0, -0.6))
    assert radii == pytest.approx([0.1, 0.2])


def test_floor_circle_is_perspective_correct():
    """The centroid of an imaged circle is not the image of its centre; the fit is."""
    cam = CameraModel.from_config(CFG.camera)
    t = np.linspace(0, math.tau, 720, endpoint=False)
    centre = (1.2, 0.15)
    rim = np.column_stack([centre[0] + 0.1 * np.cos(t), centre[1] + 0.1 * np.sin(t)])
    uv = cam.ground_to_pixel(rim).uv_px
    mask = np.zeros((480, 640), np.uint8)
    cv2.fillPoly(mask, [np.round(uv * 16).astype(np.int32)], 255, cv2.LINE_8, 4)
    cand = find_blobs(mask, "black", t_min_area_px=30)[0][0]
    naive = cam.pixel_to_ground([cand.blob.centroid_px]).xy_m[0]
    fitted = fit_floor_circle(cand, cam)
    assert fitted is not None
    naive_err = math.hypot(naive[0] - centre[0], naive[1] - centre[1])
    fit_err = math.hypot(fitted.centre_m[0] - centre[0], fitted.centre_m[1] - centre[1])
    assert fit_err < 0.003
    assert fit_err < naive_err / 2
    assert fitted.radius_m == pytest.approx(0.1, rel=0.03)


def test_black_ink_with_a_colour_cast_is_not_a_colour():
    """Very dark pixels have meaningless hue and high saturation: a black circle with a red
    cast (V 28, a quarter of the frame's median) is black, not red."""
    cols = CFG.patterns.colours
    frame = np.full((60, 80, 3), (118, 112, 110), np.uint8)  # grey floor, V about 118
    frame[20:40, 20:40] = (12, 8, 28)  # black ink with a reddish cast: H 174, S 182, V 28
    frame[20:40, 50:70] = (40, 35, 150)  # red ink in the same light
    hsv = to_hsv(frame)
    thr = adaptive_thresholds(hsv, cols)
    labels = label_image(hsv, thr)
    red, black = thr.bit("red"), thr.bit("black")
    assert np.all(labels[20:40, 20:40] & red == 0)
    assert np.all(labels[20:40, 20:40] & black)
    assert np.all(labels[20:40, 50:70] & red)


def test_label_bits_and_paper_thresholds():
    img = np.full((20, 40, 3), (200, 200, 200), np.uint8)
    img[:, :10] = (40, 35, 205)  # red (BGR)
    img[:, 10:20] = (70, 150, 35)  # green
    img[:, 20:30] = (190, 70, 35)  # blue
    img[:, 30:] = (28, 25, 25)  # black
    thr = paper_thresholds(CFG.patterns.colours)
    labels = label_image(to_hsv(img), thr)
    for col, name in ((5, "red"), (15, "green"), (25, "blue"), (35, "black")):
        assert labels[10, col] == thr.bit(name), name


def test_adaptive_thresholds_follow_the_light():
    bright = np.full((60, 80, 3), (180, 185, 190), np.uint8)
    dark = (bright * 0.2).astype(np.uint8)
    cols = CFG.patterns.colours
    t_bright = adaptive_thresholds(to_hsv(bright), cols)
    t_dark = adaptive_thresholds(to_hsv(dark), cols)
    k = list(cols).index("black")
    assert t_dark.v_gate[k] < t_bright.v_gate[k]
    assert all(s <= cols[n].s_min for s, n in zip(t_bright.s_min, cols, strict=True))


def test_closing_fills_holes():
    mask = drawn_ellipse(100, 80, 30, 20, 0)
    mask[80, 90:110:3] = 0
    assert np.count_nonzero(close_mask(mask, 1)) > np.count_nonzero(mask)


def test_grain_tells_a_high_gain_frame_from_a_textured_one():
    rng = np.random.default_rng(3)
    flat = np.full((240, 320), 70, np.uint8)
    grainy = np.clip(70 + rng.normal(0, 8, flat.shape), 0, 255).astype(np.uint8)
    stripes = np.tile(np.where(np.arange(320) % 16 < 8, 60, 80).astype(np.uint8), (240, 1))
    assert image_noise(flat) == 0
    assert image_noise(grainy) >= 6
    assert image_noise(stripes) <= 1  # texture at a coarser scale than the grain
    assert is_noisy(70, image_noise(grainy))
    assert not is_noisy(70, image_noise(stripes))
    assert not is_noisy(150, image_noise(grainy))  # a bright frame is never high gain


def test_floor_level_is_robust_to_ink_filling_the_band():
    rng = np.random.default_rng(4)
    floor = rng.normal(20, 5, 7000)
    ink = rng.normal(110, 15, 3000)  # a close pattern: 30 % of the band is ink
    values = np.clip(np.concatenate([floor, ink]), 0, 255).astype(np.uint8)
    hist = cv2.calcHist([values.reshape(-1, 1)], [0], None, [256], [0, 256])
    plain, robust = _floor_level(hist, robust=False), _floor_level(hist, robust=True)
    assert plain > 60  # the 75th percentile lands in the ink
    assert 20 < robust < 40  # the floor's top, from the lower half's spread
    only_floor = cv2.calcHist(
        [np.clip(floor, 0, 255).astype(np.uint8).reshape(-1, 1)], [0], None, [256], [0, 256]
    )
    assert abs(_floor_level(only_floor, robust=True) - _floor_level(only_floor, False)) <= 4


def test_noisy_thresholds_widen_the_bands_and_mark_possible_ink():
    cols = CFG.patterns.colours
    rng = np.random.default_rng(5)
    grey = np.clip(70 + rng.normal(0, 8, (120, 160, 3)), 0, 255).astype(np.uint8)
    calm = adaptive_thresholds(to_hsv(np.full_like(grey, 70)), cols)
    noisy = adaptive_thresholds(to_hsv(grey), cols)
    assert not calm.noisy
    assert calm.extra_bits == 0
    assert noisy.noisy
    assert noisy.extra_bits != 0
    assert noisy.dark_bits == calm.dark_bits == noisy.bit("black")
    # a hue 25° off green's centre: outside its band in good light, inside in a noisy frame
    off = cv2.cvtColor(np.array([[[(138 + 25) // 2, 200, 160]]], np.uint8), cv2.COLOR_HSV2BGR)
    green = noisy.bit("green")
    assert not label_image(to_hsv(off), calm) & green
    assert label_image(to_hsv(off), noisy) & green


def test_reclose_mends_a_grainy_ellipse():
    rng = np.random.default_rng(6)
    mask = drawn_ellipse(100, 80, 60, 18, 3)
    inside = np.argwhere(mask > 0)
    holes = inside[rng.random(len(inside)) < 0.12]
    mask[holes[:, 0], holes[:, 1]] = 0  # speckle holes
    for u in range(50, 150, 9):  # and notches bitten into the rim
        mask[95:99, u : u + 3] = 0
    kept, _ = find_blobs(mask, "green", t_min_area_px=10)
    cand = max(kept, key=lambda c: c.blob.area_px)
    mended = reclose(cand, (200, 160))
    assert mended is not None
    allowed = deviation_allowed_px(mended.blob.axes_px[1])
    assert ellipse_deviation_px(cand) > ellipse_deviation_px(mended)
    assert ellipse_deviation_px(mended) < allowed
    major, minor = mended.blob.axes_px
    assert abs(major - 120) < 4
    assert abs(minor - 36) < 3
    thin = find_blobs(drawn_ellipse(100, 80, 20, 3, 0), "green", t_min_area_px=10)[0][0]
    assert reclose(thin, (200, 160)) is None  # too thin to close without changing it


def test_reopen_parts_a_thin_bridge_and_its_floor_off_an_ellipse():
    mask = drawn_ellipse(100, 80, 40, 12, 0)
    mask[79:81, 135:170] = 255  # a 2-px bridge from its rim to a piece of the floor's colour
    mask[74:84, 166:186] = 255
    cand = find_blobs(mask, "red", t_min_area_px=10)[0][0]
    assert ellipse_deviation_px(cand) > deviation_allowed_px(cand.blob.axes_px[1])
    opened = reopen(cand, (200, 160))
    assert opened is not None
    assert ellipse_deviation_px(opened) < deviation_allowed_px(opened.blob.axes_px[1])
    assert opened.blob.centroid_px == pytest.approx((100, 80), abs=0.5)
    assert opened.blob.axes_px[0] == pytest.approx(80, abs=3)
    # an opening that only smooths an outline, or a blob too thin to open, is left alone
    plain = find_blobs(drawn_ellipse(100, 80, 40, 12, 0), "red", t_min_area_px=10)[0][0]
    assert reopen(plain, (200, 160)) is None
    thin = find_blobs(drawn_ellipse(100, 80, 20, 2, 0), "red", t_min_area_px=10)[0][0]
    assert reopen(thin, (200, 160)) is None


def test_a_grainy_inks_dark_pixels_join_its_colour():
    cols = CFG.patterns.colours
    thr = adaptive_thresholds(
        to_hsv(
            np.clip(70 + np.random.default_rng(7).normal(0, 8, (60, 80, 3)), 0, 255).astype(
                np.uint8
            )
        ),
        cols,
    )
    assert thr.noisy
    green, black = thr.bit("green"), thr.bit("black")
    ellipse = drawn_ellipse(100, 80, 50, 20, 0) > 0
    labels = np.zeros(ellipse.shape, np.uint8)
    labels[ellipse] = green
    labels[:80][ellipse[:80]] = black  # the ink's upper half fell below the darkness threshold
    names = thr.names
    weak = thr.dark_bits | thr.extra_bits
    kept, _, _ = find_colour_blobs(labels, names, s_se_px=1, t_min_area_px=30, weak_bits=weak)
    assert [c.blob.colour for c in kept] == ["green"]
    assert abs(kept[0].blob.area_px - ellipse.sum()) < 0.02 * ellipse.sum()
    split, _, _ = find_colour_blobs(labels, names, s_se_px=1, t_min_area_px=30)
    assert sorted(c.blob.colour for c in split) == ["black", "green"]  # good light: two inks


def test_rim_cut_sizes_blurred_ink_and_parts_joined_circles():
    """Two circles in line, blurred together; a lenient threshold joins them into one blob,
    the rim cut half-way between floor and ink gives back both at their true size."""
    a = drawn_ellipse(70, 80, 30, 10, 0) > 0
    b = drawn_ellipse(140, 80, 30, 10, 0) > 0
    sat = np.where(a | b, 200, 15).astype(np.float32)
    sat[76:85, 100:111] = 80  # ink bled across the gap (JPEG chroma)
    sat = cv2.GaussianBlur(sat, (0, 0), 2.0).astype(np.uint8)
    labels = np.where(sat >= 40, 1, 0).astype(np.uint8)  # one colour, bit 0
    names = ("red",)
    joined, _, _ = find_colour_blobs(labels, names, s_se_px=1, t_min_area_px=30)
    assert len(joined) == 1
    rim = RimCut(sat, np.zeros_like(sat), 0, (40.0,), 0.5)
    parts, _, _ = find_colour_blobs(labels, names, s_se_px=1, t_min_area_px=30, rim=rim)
    assert len(parts) == 2
    for part, truth in zip(sorted(parts, key=lambda c: c.blob.centroid_px[0]), (a, b), strict=True):
        assert abs(part.blob.area_px - truth.sum()) < 0.08 * truth.sum()
    calm = RimCut(sat, np.zeros_like(sat), 0, (110.0,), 0.5)  # threshold already at the rim
    kept, _, _ = find_colour_blobs(labels, names, s_se_px=1, t_min_area_px=30, rim=calm)
    assert len(kept) == 1


def _circle_by_a_rug() -> tuple[np.ndarray, np.ndarray]:
    """A red circle's pixels, and the saturation of it, a red rug beside it and a reddish
    wood's grain (90) joining them, on a floor of 15, blurred."""
    ellipse = drawn_ellipse(60, 80, 30, 10, 0) > 0
    sat = np.full(ellipse.shape, 15, np.float32)
    sat[70:90, 110:200] = 200  # the rug
    sat[78:83, 60:110] = 90  # the wood's grain between them
    sat[ellipse] = 200
    return ellipse, cv2.GaussianBlur(sat, (0, 0), 1.0).astype(np.uint8)


def test_a_circle_joined_to_the_floors_own_colour_is_cut_back_to_its_width():
    """A red circle on a reddish wood floor: the grain (saturation 90, over the frame's
    threshold of 40) joins it to a red rug beside the sheet, and the union is far wider
    than a circle could be. Its rim cut at its own ink level parts circle and rug, and the
    circle, a circle's width, is kept; the rug stays too wide."""
    ellipse, sat = _circle_by_a_rug()
    labels = np.where(sat >= 40, 1, 0).astype(np.uint8)

    def narrow(stats, centroids):
        return stats[:, 2] <= 80  # a circle here is at most 80 px wide

    rim = RimCut(sat, np.zeros_like(sat), 0, (40.0,), 0.5)
    args = dict(s_se_px=1, t_min_area_px=30, prefilter=narrow)
    kept, _, dropped = find_colour_blobs(labels, ("red",), **args)
    assert kept == []  # without the cut: one blob, too wide
    assert dropped == 1
    (circle,), _, _ = find_colour_blobs(labels, ("red",), rim=rim, **args)
    assert abs(circle.blob.centroid_px[0] - 60) < 1.5
    assert abs(circle.blob.area_px - ellipse.sum()) < 0.1 * ellipse.sum()


def test_a_circle_joined_to_the_floors_own_colour_beside_a_dark_tile_is_cut_back_too():
    """As above, but the rug lies on a dark checker tile, so the union holds two colours
    and is split by colour first: the red part, circle and rug, is still too wide, and its
    rim cut parts them (it was dropped for its width; a green circle beside a green rug on a
    checker floor was lost so)."""
    ellipse, sat = _circle_by_a_rug()
    labels = np.where(sat >= 40, 2, 0).astype(np.uint8)  # red: bit 1
    tile = np.zeros(ellipse.shape, bool)
    tile[90:130, 100:200] = True  # under the rug
    labels[tile & (labels == 0)] = 1  # black: bit 0
    value = np.where(tile, 30, 200).astype(np.uint8)

    def narrow(stats, centroids):
        return stats[:, 2] <= 80  # a circle here is at most 80 px wide

    rim = RimCut(sat, value, 1, (255.0 - 60.0, 40.0), 0.5)
    args = dict(s_se_px=1, t_min_area_px=30, prefilter=narrow, rim=rim)
    kept, _, _ = find_colour_blobs(labels, ("black", "red"), **args)
    (circle,) = [c for c in kept if c.blob.colour == "red"]
    assert abs(circle.blob.centroid_px[0] - 60) < 1.5
    assert abs(circle.blob.area_px - ellipse.sum()) < 0.1 * ellipse.sum()


def test_a_circle_touching_a_wide_dark_floor_is_judged_on_its_own_width():
    ellipse = drawn_ellipse(150, 80, 30, 12, 0) > 0
    labels = np.zeros(ellipse.shape, np.uint8)
    labels[:, :121] = 1  # black floor tile up to the circle's left rim (bit 0)
    labels[ellipse] = 2  # the red circle (bit 1)

    def narrow(stats, centroids):
        return stats[:, 2] <= 80  # a circle here is at most 80 px wide

    kept, rejected, dropped = find_colour_blobs(
        labels, ("black", "red"), s_se_px=1, t_min_area_px=30, prefilter=narrow
    )
    assert [c.blob.colour for c in kept] == ["red"]
    assert abs(kept[0].blob.area_px - ellipse.sum()) < 0.03 * ellipse.sum()
    assert dropped == 1  # the tile, reported with its reason
    assert [(r.blob.colour, r.reason) for r in rejected] == [("black", BlobRejection.WRONG_SIZE)]
    assert rejected[0].blob.bbox_px == (0, 0, 120, 159)


def _ring(x: float, y: float, size: CircleSize, fit: float = 1.0) -> Ring:
    d = CFG.patterns.large_diameter_m if size is CircleSize.LARGE else CFG.patterns.small_diameter_m
    blob = Blob(
        "red", 100.0, (320.0 + 100 * y, 300.0 - 50 * x), (0, 0, 1, 1), (20.0, 6.0), 0.0, False
    )
    return Ring(blob, (x, y), d / 2, size, fit)


@pytest.mark.parametrize(
    ("layout", "reason", "kinds"),
    [
        ([(1.0, 0.0, "s"), (1.33, 0.0, "l")], GroupRejection.SPACING, []),
        ([(1.0, 0.0, "s"), (1.25, 0.0, "s")], GroupRejection.SIZES, []),
        (
            [(1.25, 0.0, "s"), (1.5, 0.0, "l"), (1.5, 0.25, "s")],
            GroupRejection.NOT_IN_LINE,
            ["path"],
        ),
        ([(1.0, 0.0, "s"), (1.25, 0.0, "l"), (1.5, 0.0, "s")], GroupRejection.CONFLICT, ["home"]),
        ([(1.0, 0.0, "s", 0.05), (1.25, 0.0, "l", 0.05)], GroupRejection.LOW_SCORE, []),
        # a small circle 7.5 m away images to a few pixels, under half of T
        ([(7.5, 0.0, "s"), (7.75, 0.0, "l")], GroupRejection.TOO_FAR, []),
    ],
)
def test_every_grouping_rejection_has_its_reason(layout, reason, kinds):
    camera = CameraModel.from_config(CFG.camera)
    sizes = {"s": CircleSize.SMALL, "l": CircleSize.LARGE}
    rings = [_ring(x, y, sizes[s], *rest) for x, y, s, *rest in layout]
    chosen, rejected = group_metric(rings, CFG.patterns, CFG.detector, camera)
    assert sorted(g.kind.value for g in chosen) == sorted(kinds)
    assert reason in {r.reason for r in rejected}


def test_a_pair_whose_line_leaves_the_image_is_flagged_partial():
    camera = CameraModel.from_config(CFG.camera)
    small, large = CircleSize.SMALL, CircleSize.LARGE
    whole = [_ring(1.5, 0.0, small), _ring(1.75, 0.0, large)]
    cut = [_ring(0.6, 0.0, small), _ring(0.85, 0.0, large)]  # one spacing nearer: off the image
    (a,), _ = group_metric(whole, CFG.patterns, CFG.detector, camera)
    (b,), _ = group_metric(cut, CFG.patterns, CFG.detector, camera)
    assert not a.partial
    assert b.partial
    assert b.score == pytest.approx(0.8 * a.score, rel=0.02)


def test_too_far_is_where_a_small_circle_images_under_half_of_t():
    camera = CameraModel.from_config(CFG.camera)
    small, large = CircleSize.SMALL, CircleSize.LARGE
    near = [_ring(3.0, 0.0, small), _ring(3.25, 0.0, large)]
    far = [_ring(6.0, 0.0, small), _ring(6.25, 0.0, large)]
    (found,), _ = group_metric(near, CFG.patterns, CFG.detector, camera)
    assert found.kind.value == "path"
    assert group_metric(far, CFG.patterns, CFG.detector, camera)[0] == []
    t = np.linspace(0, math.tau, 64, endpoint=False)
    r = CFG.patterns.small_diameter_m / 2

    def area_px(x_m: float) -> float:
        uv = camera.ground_to_pixel(np.column_stack([x_m + r * np.cos(t), r * np.sin(t)])).uv_px
        return float(cv2.contourArea(uv.astype(np.float32)))

    assert area_px(3.0) >= CFG.detector.t_min_area_px / 2 > area_px(6.0)


def test_a_circle_cut_by_the_image_edge_is_as_sure_as_the_rim_it_shows():
    cam = CameraModel.from_config(CFG.camera)
    t = np.linspace(0, math.tau, 720, endpoint=False)
    fits = []
    for y_m in (0.0, 0.62):  # whole, then cut by the image's left edge
        rim = np.column_stack([1.2 + 0.1 * np.cos(t), y_m + 0.1 * np.sin(t)])
        uv = cam.ground_to_pixel(rim).uv_px
        mask = np.zeros((480, 640), np.uint8)
        cv2.fillPoly(mask, [np.round(uv * 16).astype(np.int32)], 255, cv2.LINE_8, 4)
        cands = find_blobs(mask, "red", t_min_area_px=30)[0]
        (ring,) = rings_of(cands, cam, CFG)
        assert isinstance(ring, Ring)
        assert ring.radius_m == pytest.approx(0.1, rel=0.1)
        fits.append((ring.fit, cands[0].blob.touches_edge))
    (whole, whole_cut), (cut, cut_cut) = fits
    assert not whole_cut
    assert cut_cut
    assert whole > 0.9
    assert 0.35 <= cut < 0.9


def test_a_pattern_with_a_circle_cut_by_the_border_needs_the_edge_score():
    """`detector.edge_min_score`: a pair scoring between min_score and it is a path while
    its circles are whole, and rejected (LOW_SCORE) once one is cut by the image border."""
    camera = CameraModel.from_config(CFG.camera)
    det = CFG.detector
    assert det.min_score < det.edge_min_score
    fit = 0.35  # pair score √(fit²) = 0.35: above min_score (0.15), under edge_min_score (0.45)
    small, large = _ring(2.0, 0.0, CircleSize.SMALL, fit), _ring(2.25, 0.0, CircleSize.LARGE, fit)
    (path,), _ = group_metric([small, large], CFG.patterns, det, camera)
    assert det.min_score < path.score < det.edge_min_score
    cut = replace(large, blob=replace(large.blob, touches_edge=True))
    chosen, rejected = group_metric([small, cut], CFG.patterns, det, camera)
    assert chosen == []
    assert GroupRejection.LOW_SCORE in {r.reason for r in rejected}
    assert known_score(PatternKind.PATH, (small, large), CFG.patterns, det) is not None
    assert known_score(PatternKind.PATH, (small, cut), CFG.patterns, det) is None
    # a cut pattern that fits well is kept
    sure = [replace(small, fit=1.0), replace(cut, fit=1.0)]
    (kept,), _ = group_metric(sure, CFG.patterns, det, camera)
    assert kept.score >= det.edge_min_score
    # edge_min_score 0 leaves min_score alone in charge
    lax = det.model_copy(update={"edge_min_score": 0.0})
    assert len(group_metric([small, cut], CFG.patterns, lax, camera)[0]) == 1


def test_a_pair_whose_radii_hardly_differ_is_not_a_path():
    """Floor motif discs sized between the two circles (one read as small, one as large)."""
    camera = CameraModel.from_config(CFG.camera)
    small, large = _ring(2.0, 0.0, CircleSize.SMALL), _ring(2.25, 0.0, CircleSize.LARGE)
    (path,), _ = group_metric([small, large], CFG.patterns, CFG.detector, camera)
    assert path.kind.value == "path"
    motif = [
        Ring(small.blob, small.ground_m, 0.062, CircleSize.SMALL, 1.0),
        Ring(large.blob, large.ground_m, 0.075, CircleSize.LARGE, 1.0),  # ratio 1.2 of 2
    ]
    chosen, rejected = group_metric(motif, CFG.patterns, CFG.detector, camera)
    assert chosen == []
    assert GroupRejection.SIZES in {r.reason for r in rejected}


def test_split_merged_gives_thin_far_circles_their_whole_rims():
    """A far path pair: two flat ellipses one above the other, joined across a blurred
    2-px seam into one blob that fills its bounding box. The split keeps each circle's
    outermost rows (a watershed marks its image's border pixels as boundaries) and does not
    let the floor flood a weakly inked rim."""
    h, w = 60, 160
    large = drawn_ellipse(80, 24, 22, 2.4, 0, (w, h)) > 0
    small = drawn_ellipse(80, 30.5, 11, 1.5, 0, (w, h)) > 0
    ink = np.where(large | small, 1.0, 0.0).astype(np.float32)
    ink = cv2.GaussianBlur(ink, (0, 0), 0.7)
    floor = np.array([150.0, 150.0, 150.0])
    red = np.array([40.0, 40.0, 170.0])
    frame = np.clip(floor + ink[..., None] * (red - floor), 0, 255).astype(np.uint8)
    sat = cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[..., 1]
    mask = (sat >= 30).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    assert n == 2  # one blob: the seam is inked
    x, y, bw, bh, area = (int(v) for v in stats[1])
    crop = np.ascontiguousarray((labels[y : y + bh, x : x + bw] == 1).astype(np.uint8))
    cand = measure_component(crop, stats[1], "red", (0, 0), (w, h))
    parts = split_merged(cand, frame, False, (w, h), t_min_area_px=20)
    assert len(parts) == 2
    top, bottom = sorted(parts, key=lambda c: c.blob.centroid_px[1])
    assert bottom.blob.bbox_px[3] == y + bh - 1  # the small circle keeps its lowest row
    assert top.blob.bbox_px[1] == y  # the large its highest
    assert bottom.blob.area_px + top.blob.area_px >= 0.9 * area
    assert abs(bottom.blob.centroid_px[1] - 30.5) < 0.6
    assert abs(top.blob.centroid_px[1] - 24) < 0.6


def test_a_pair_whose_third_circle_would_image_under_t_is_flagged_partial():
    """Outbound far pair: a home's third (small) circle one spacing beyond the large one
    would image under T, so a missing third says nothing: the pair may be a home."""
    camera = CameraModel.from_config(CFG.camera)
    small, large = CircleSize.SMALL, CircleSize.LARGE
    x = 3.0
    while circle_image(camera, x + 0.5, CFG.patterns.small_diameter_m).area_px >= 30:
        x += 0.05
    assert circle_image(camera, x, CFG.patterns.small_diameter_m).area_px >= 15
    (far,), _ = group_metric(
        [_ring(x, 0.0, small), _ring(x + 0.25, 0.0, large)], CFG.patterns, CFG.detector, camera
    )
    assert far.partial
    (near,), _ = group_metric(
        [_ring(2.5, 0.0, small), _ring(2.75, 0.0, large)], CFG.patterns, CFG.detector, camera
    )
    assert not near.partial


def _far_pair_frame(
    small_m: tuple[float, float],
    large_m: tuple[float, float],
    small_bgr: tuple[int, int, int] = (40, 35, 190),
) -> np.ndarray:
    """Grey floor, a pale sheet, a red far path pair: 4× supersampled and blurred like a
    webcam's optics, then quantised."""
    floor = Floor(CameraModel.from_config(CFG.camera))
    mid = ((small_m[0] + large_m[0]) / 2, (small_m[1] + large_m[1]) / 2)
    floor.disc(mid, 0.3, (205, 210, 212))  # the sheet
    floor.disc(small_m, CFG.patterns.small_diameter_m / 2, small_bgr)
    floor.disc(large_m, CFG.patterns.large_diameter_m / 2, (40, 35, 190))
    return floor.frame()


def test_a_far_small_circle_is_sized_across_the_view():
    """At 3.6 m a small circle images about 20 × 2 px; blur doubles its minor axis and the
    floor fit along the view, which read it as large. Its major axis sizes it right."""
    small_m, large_m = (3.6, 0.3), (3.85, 0.3)
    result = floorpilot_detect(_far_pair_frame(small_m, large_m), CFG)
    (path,) = [p for p in result.patterns if p.colour == "red"]
    assert path.kind.value == "path"
    assert path.direction is not None
    assert path.direction.value == "outbound"
    s, lg = path.circles
    assert s.size is CircleSize.SMALL
    assert math.dist(s.ground_m, small_m) < 0.05
    assert math.dist(lg.ground_m, large_m) < 0.05
    assert abs(s.radius_m - 0.05) < 0.01
    assert abs(lg.radius_m - 0.10) < 0.015


def test_laterally_measured_sizes_between_the_classes_are_no_circle():
    blob = Blob("red", 60.0, (300.0, 40.0), (290, 38, 310, 42), (20.0, 4.0), 0.0, False)
    assert lateral_radius_m(blob, 200.0) == pytest.approx(0.05)
    wide = Blob("red", 600.0, (300.0, 200.0), (280, 190, 320, 210), (40.0, 20.0), 0.0, False)
    assert lateral_radius_m(wide, 200.0) is None
    cases = [(0.05, CircleSize.SMALL), (0.074, None), (0.105, CircleSize.LARGE)]
    for lateral, size in cases:
        ring = ring_from_fit(blob, (3.6, 0.3), 0.08, 0.0, 1.0, CFG, lateral_radius_m=lateral)
        assert (ring.size if isinstance(ring, Ring) else None) is size
    # without the lateral measure the inflated fit radius reads as large
    assert ring_from_fit(blob, (3.6, 0.3), 0.08, 0.0, 1.0, CFG).size is CircleSize.LARGE


def test_a_lone_far_large_circle_finds_its_washed_out_small_one(monkeypatch):
    """The small circle's ink is too pale for the frame's threshold at 3.9 m but shows in
    the lenient mask one spacing from its large circle: the pair is still a path (and is
    not without the partner search)."""
    # side by side, and along the view (the small circle's ink then touches the large one's)
    for small_m, large_m in (((3.9, 0.05), (3.9, 0.3)), ((3.95, -0.2), (4.2, -0.2))):
        frame = _far_pair_frame(small_m, large_m, small_bgr=(150, 145, 175))
        path = red_path_needing(monkeypatch, "_lone_large", lambda *args, **kwargs: [], frame, CFG)
        small, large = path.circles
        assert small.size is CircleSize.SMALL
        assert math.dist(small.ground_m, small_m) < 0.06
        assert math.dist(large.ground_m, large_m) < 0.06


def test_split_rows_cuts_an_evenly_inked_far_pair_at_its_weakest_row():
    """Evenly inked (no weaker cores for `split_merged`), joined by a faint seam row."""
    h, w = 40, 120
    large = drawn_ellipse(60, 14, 22, 2.4, 0, (w, h)) > 0
    small = drawn_ellipse(55, 19, 11, 1.5, 0, (w, h)) > 0
    seam = np.zeros((h, w), bool)
    seam[17, 50:62] = True
    sat = np.where(large | small, 200, np.where(seam, 60, 0)).astype(np.uint8)
    frame = cv2.cvtColor(
        np.dstack([np.zeros_like(sat), sat, np.full_like(sat, 200)]), cv2.COLOR_HSV2BGR
    )
    mask = (large | small | seam).astype(np.uint8)
    n, _, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    assert n == 2
    x, y, bw, bh, _ = (int(v) for v in stats[1])
    cand = measure_component(
        np.ascontiguousarray(mask[y : y + bh, x : x + bw]), stats[1], "red", (0, 0), (w, h)
    )
    assert split_merged(cand, frame, False, (w, h), t_min_area_px=20) == []
    top, bottom = sorted(
        split_rows(cand, frame, False, (w, h), t_min_area_px=20),
        key=lambda c: c.blob.centroid_px[1],
    )
    assert top.blob.area_px == large.sum()
    assert bottom.blob.area_px == small.sum()
    assert top.blob.centroid_px[1] == pytest.approx(14, abs=0.05)
    assert bottom.blob.centroid_px[1] == pytest.approx(19, abs=0.05)
    one = measure_component(
        np.ascontiguousarray(large[6:23, 30:91].astype(np.uint8)),
        np.array([30, 6, 61, 17, int(large.sum())]),
        "red",
        (0, 0),
        (w, h),
    )
    assert split_rows(one, frame, False, (w, h), t_min_area_px=20) == []  # one ellipse: no seam


def test_flat_blobs_are_allowed_a_rougher_outline_but_a_flat_rectangle_is_no_ellipse():
    """Rendered circles five to eight times as wide as high measured up to 1.4 times the
    allowance of round blobs; a rectangle as flat still deviates by more."""
    flat = deviation_allowed_px(12.0)
    assert deviation_allowed_px(12.0, 30.0) == pytest.approx(flat)  # elongation 2.5
    assert deviation_allowed_px(12.0, 54.0) == pytest.approx(1.2 * flat)  # 4.5
    assert deviation_allowed_px(12.0, 72.0) == pytest.approx(1.4 * flat)  # 6
    assert deviation_allowed_px(12.0, 120.0) == pytest.approx(1.4 * flat)  # no further
    box = np.zeros((100, 200), np.uint8)
    cv2.rectangle(box, (62, 43), (138, 57), 255, -1)
    (rect,), _ = find_blobs(box, "red", t_min_area_px=10)
    major, minor = rect.blob.axes_px
    assert major / minor > 4.5
    assert ellipse_deviation_px(rect) > deviation_allowed_px(minor, major)


def test_a_pair_whose_third_circle_would_be_cut_by_the_image_edge_is_partial():
    """The third circle's centre in view but its rim not: the frame cannot show whether the
    circle is there (`third_circle` judges whole circles), so the pair may be a home."""
    camera = CameraModel.from_config(CFG.camera)
    lo, hi = 0.0, 2.0  # lateral offset where x = 1.2 m meets the image's left edge
    for _ in range(40):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if camera.ground_to_pixel([[1.2, mid]]).valid[0] else (lo, mid)
    edge = lo
    small, large = CircleSize.SMALL, CircleSize.LARGE
    rings = [_ring(1.2, edge - 0.53, small), _ring(1.2, edge - 0.28, large)]
    assert camera.ground_to_pixel([[1.2, edge - 0.03]]).valid[0]  # the home's third: centre in
    (pair,), _ = group_metric(rings, CFG.patterns, CFG.detector, camera)
    assert pair.partial
    inside = [_ring(1.2, 0.125, small), _ring(1.2, -0.125, large)]  # both thirds wholly in
    (whole,), _ = group_metric(inside, CFG.patterns, CFG.detector, camera)
    assert not whole.partial


def test_a_blob_above_the_horizon_is_off_the_floor():
    """A configured camera never sees the horizon (tilt must exceed α), but a camera model
    tilted less does: an ellipse above its horizon is no floor circle in either mode, and
    says why (`off_floor`); the same ellipse below it is a ring."""
    level = replace(CameraModel.from_config(CFG.camera), tilt_rad=math.radians(5.0))
    horizon_v = level.cy_px - level.fy_px * math.tan(level.tilt_rad)
    assert 100 < horizon_v < 200  # in view
    frame = np.full((480, 640, 3), 235, np.uint8)
    for v in (60, 330):  # above, and below, the horizon
        cv2.ellipse(frame, (320, v), (40, 14), 0, 0, 360, (20, 20, 20), -1)
    black = (drawn_ellipse(320, 60, 40, 14, 0, (640, 480)) > 0).astype(np.uint8)
    above = measure_component(
        black[46:75, 280:361], np.array([280, 46, 81, 29, 0]), "black", (0, 0), (640, 480)
    )
    (ring,) = rings_of([above], level, CFG)
    assert ring is BlobRejection.OFF_FLOOR
    paper = load_config(overrides={"detector.mode": "paper"})
    result = _detect_paper(frame, paper, level)
    above = [r.reason for r in result.rejected_blobs if r.blob.centroid_px[1] < horizon_v]
    below = [r.reason for r in result.rejected_blobs if r.blob.centroid_px[1] >= horizon_v]
    assert above == [BlobRejection.OFF_FLOOR]
    assert below == [BlobRejection.UNGROUPED]  # a circle, of no pattern
