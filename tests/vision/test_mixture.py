"""Ink found by its mix with the paper: the colour line, the mask, and the far circles it
finds that a hue-and-saturation mask misses."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.blobs import find_blobs
from floorpilot.vision.coarse import coarse_thresholds
from floorpilot.vision.group import Grouping, Ring
from floorpilot.vision.mixture import InkLine, ink_line, mixture_mask, remix
from floorpilot.vision.partner import find_partners
from floorpilot.vision.per_colour import colour_groupings
from floorpilot.vision.result import Blob, BlobRejection
from floorpilot.vision.segment import thresholds_from
from floorpilot.vision.verify import colour_ink, complete_triples, third_circle

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)
GREEN = np.array([70.0, 150.0, 35.0])  # BGR ink
PAPER = np.array([150.0, 200.0, 205.0])  # a warm paper: its tint pulls a blend's hue


def _blend(alpha: float, ink: np.ndarray = GREEN, paper: np.ndarray = PAPER) -> np.ndarray:
    return np.round(alpha * ink + (1 - alpha) * paper).astype(np.uint8)


colour = st.lists(st.integers(0, 255), min_size=3, max_size=3).map(np.array)


@settings(max_examples=200, deadline=None)
@given(ink=colour, paper=colour, alpha=st.floats(0.3, 1.0))
def test_a_blend_of_paper_and_ink_is_in_the_mask_and_paper_is_not(ink, paper, alpha):
    line = InkLine(paper.astype(np.float32), ink.astype(np.float32))
    if line.contrast < 40:
        return  # too little contrast for rounding to the byte to stay near the line
    blends = np.stack([_blend(alpha, ink, paper), _blend(0.0, ink, paper)])[None]
    inside, bare = mixture_mask(blends, line)[0]
    assert inside
    assert not bare


def test_grey_and_other_inks_are_off_a_green_line():
    line = InkLine(PAPER.astype(np.float32), GREEN.astype(np.float32))
    grey = np.round(0.6 * PAPER).astype(np.uint8)  # a darker floor, of the paper's own tint
    red = _blend(0.6, np.array([40.0, 35.0, 205.0]))
    dark = np.array([5, 5, 5], np.uint8)  # darker than the ink itself by far
    pixels = np.stack([grey, red, dark])[None]
    assert not mixture_mask(pixels, line).any()


def _draw(frame: np.ndarray, centre_m: tuple[float, float], radius_m: float, bgr) -> None:
    t = np.linspace(0, math.tau, 64, endpoint=False)
    rim = np.column_stack([centre_m[0] + radius_m * np.cos(t), centre_m[1] + radius_m * np.sin(t)])
    uv = CAMERA.ground_to_pixel(rim).uv_px
    cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], [float(c) for c in bgr], cv2.LINE_AA)


def _found(frame: np.ndarray, centre_m: tuple[float, float], size: CircleSize) -> Ring:
    """The drawn circle at `centre_m` as segmentation measures it."""
    mask = (np.linalg.norm(frame.astype(float) - GREEN, axis=2) < 60).astype(np.uint8) * 255
    blobs, _ = find_blobs(mask, "green", t_min_area_px=10)
    uv = CAMERA.ground_to_pixel([centre_m]).uv_px[0]
    blob = min((c.blob for c in blobs), key=lambda b: math.dist(b.centroid_px, uv))
    d = CFG.patterns.small_diameter_m if size is CircleSize.SMALL else CFG.patterns.large_diameter_m
    return Ring(blob, centre_m, d / 2, size, 1.0)


def _thresholds():
    cols = CFG.patterns.colours
    s = [0 if c.segment_by == "value" else 60 for c in cols.values()]
    v = [40 if c.segment_by == "value" else 20 for c in cols.values()]
    return thresholds_from(cols, s, v)


def _far_path(small_alpha: float) -> tuple[np.ndarray, tuple[float, float], tuple[float, float]]:
    """A path pattern 3.3 m away on warm paper, its small circle drawn as a blend."""
    frame = np.full((480, 640, 3), PAPER.astype(np.uint8), np.uint8)
    large, small = (3.3, 0.3), (3.55, 0.3)
    _draw(frame, large, CFG.patterns.large_diameter_m / 2, GREEN)
    _draw(frame, small, CFG.patterns.small_diameter_m / 2, _blend(small_alpha))
    return frame, large, small


def test_the_line_of_a_found_circle_is_its_ink_and_its_paper():
    frame, large, _ = _far_path(1.0)
    line = ink_line(frame, _found(frame, large, CircleSize.LARGE).blob)
    assert line is not None
    assert np.abs(line.paper_bgr - PAPER).max() <= 2
    assert np.abs(line.ink_bgr - GREEN).max() <= 25  # the core of a 6-px-high sliver


def test_no_line_where_the_circle_is_out_of_view_or_is_the_paper():
    blob = Blob("green", 50.0, (-80.0, -80.0), (0, 0, 1, 1), (20.0, 4.0), 0.0, False)
    frame = np.full((480, 640, 3), PAPER.astype(np.uint8), np.uint8)
    assert ink_line(frame, blob) is None
    on_paper = Blob("green", 50.0, (320.0, 240.0), (300, 238, 340, 242), (40.0, 4.0), 0.0, False)
    assert ink_line(frame, on_paper) is None  # no ink: nothing to draw a line to


def test_a_washed_out_far_small_circle_is_found_as_the_large_ones_partner():
    frame, large, small = _far_path(0.45)
    thr = _thresholds()
    found = _found(frame, large, CircleSize.LARGE)
    # the blend's saturation is under the threshold: the colour mask alone misses it
    r_small = CFG.patterns.small_diameter_m / 2
    assert third_circle(frame, thr, "green", small, r_small, CircleSize.SMALL, CAMERA) is None
    (pair,) = find_partners([found], frame, thr, CFG.patterns, CAMERA, 0.2)
    partner, same = pair
    assert same is found
    assert math.dist(partner.ground_m, small) < 0.03
    assert partner.size is CircleSize.SMALL
    # a grainy frame looks by the mix alone, and finds it the same
    (again,) = find_partners([found], frame, thr, CFG.patterns, CAMERA, 0.2, by_colour=False)
    assert again[0].blob.bbox_px == partner.blob.bbox_px


def test_a_grainy_frames_partner_is_sought_by_colour_too_where_a_small_circle_is_big_enough():
    """High gain: noise of σ 35 DN on every channel (seeded) pushes the far small circle's
    pixels off the line from the paper to the large circle's ink, so the mix alone misses
    it; the lenient colour mask still shows it, where a small circle images to T pixels or
    more (`within_m`), and only there."""
    frame, large, small = _far_path(1.0)
    rng = np.random.default_rng(2)
    grainy = np.clip(frame + rng.normal(0.0, 35.0, frame.shape), 0, 255).astype(np.uint8)
    found = _found(frame, large, CircleSize.LARGE)
    thr = _thresholds()
    args = ([found], grainy, thr, CFG.patterns, CAMERA, 0.2)
    assert find_partners(*args, by_colour=False) == []  # by the mix alone: missed
    (pair,) = find_partners(*args, grainy=True)
    assert math.dist(pair[0].ground_m, small) < 0.03
    assert pair[1] is found
    assert find_partners(*args, grainy=True, within_m=3.0) == []  # beyond the range given


def test_a_grainy_frames_range_for_partners_is_the_pairs_not_the_large_circles():
    """`within_m` holds for the pair: a large circle beyond it is searched round when its
    small one may lie within it (up to one spacing nearer), and that small circle is kept
    only where it does (or the large one does)."""
    rng = np.random.default_rng(2)
    lr = CFG.patterns.large_diameter_m / 2
    for small_x, kept in ((3.05, True), (3.55, False)):  # outbound, then inbound
        frame = np.full((480, 640, 3), PAPER.astype(np.uint8), np.uint8)
        _draw(frame, (3.3, 0.3), lr, GREEN)
        _draw(frame, (small_x, 0.3), CFG.patterns.small_diameter_m / 2, GREEN)
        grainy = np.clip(frame + rng.normal(0.0, 35.0, frame.shape), 0, 255).astype(np.uint8)
        found = _found(frame, (3.3, 0.3), CircleSize.LARGE)
        args = ([found], grainy, _thresholds(), CFG.patterns, CAMERA, 0.2)
        assert len(find_partners(*args, grainy=True)) == 1  # found with no range given
        near = math.hypot(small_x, 0.3) + 0.05  # the small circle within it, the large not
        pairs = find_partners(*args, grainy=True, within_m=min(near, 3.25))
        assert len(pairs) == kept
        if kept:
            assert math.dist(pairs[0][0].ground_m, (small_x, 0.3)) < 0.03
        # a large circle more than a spacing beyond the range is not searched round
        assert find_partners(*args, grainy=True, within_m=3.0) == []


def test_the_places_one_spacing_away_on_ink_are_the_small_circles():
    """`partner._on_spacing_circle` (a grainy frame's partner search by place): of the
    places one spacing round a large circle, those whose pixel is ink; here the ink is the
    small circle alone, so every place given lies on it, and bare paper gives none."""
    from floorpilot.vision.partner import _MAX_SCANS, _on_spacing_circle

    frame, large, small = _far_path(1.0)
    ring = _found(frame, large, CircleSize.LARGE)
    ink = np.zeros(frame.shape[:2], np.uint8)
    _draw(ink, small, CFG.patterns.small_diameter_m / 2, [1])
    places = _on_spacing_circle(ink, (0, 0), ring, CAMERA, CFG.patterns.spacing_m)
    assert 1 <= len(places) <= _MAX_SCANS
    assert all(math.dist(p, small) < CFG.patterns.small_diameter_m / 2 for p in places)
    assert _on_spacing_circle(np.zeros_like(ink), (0, 0), ring, CAMERA, 0.25) == []


def test_no_partner_on_bare_paper():
    frame, large, _ = _far_path(0.0)  # the small circle is paper: not drawn at all
    found = _found(frame, large, CircleSize.LARGE)
    assert find_partners([found], frame, _thresholds(), CFG.patterns, CAMERA, 0.2) == []


def test_a_far_homes_washed_out_third_circle_completes_it_from_its_range():
    frame = np.full((480, 640, 3), PAPER.astype(np.uint8), np.uint8)
    small, large, third = (2.95, 0.3), (3.2, 0.3), (3.45, 0.3)
    r_small, r_large = CFG.patterns.small_diameter_m / 2, CFG.patterns.large_diameter_m / 2
    _draw(frame, small, r_small, GREEN)
    _draw(frame, large, r_large, GREEN)
    _draw(frame, third, r_small, _blend(0.45))
    rings = (_found(frame, small, CircleSize.SMALL), _found(frame, large, CircleSize.LARGE))
    pair = Grouping(PatternKind.PATH, "green", rings, None, 0.8)
    thr = _thresholds()
    (kept,) = complete_triples([pair], frame, thr, CFG.patterns, CAMERA)
    assert kept.kind is PatternKind.PATH  # by colour alone the third is not there
    (near,) = complete_triples([pair], frame, thr, CFG.patterns, CAMERA, mixture_from_m=4.0)
    assert near.kind is PatternKind.PATH  # nor by its mix, nearer than the range given
    (home,) = complete_triples([pair], frame, thr, CFG.patterns, CAMERA, mixture_from_m=2.5)
    assert home.kind is PatternKind.HOME
    far = max(home.rings, key=lambda r: math.hypot(*r.ground_m))
    assert math.dist(far.ground_m, third) < 0.04


def _grainy_ellipse(seed: int) -> tuple[np.ndarray, np.ndarray]:
    """A green ellipse on paper beside a dark floor, the ink's pixels half washed out by
    chroma noise (as at full gain in the dark): the frame, and the mask of the ink pixels a
    saturation threshold keeps (one in two at random, one in seven at the blotched end)."""
    rng = np.random.default_rng(seed)
    frame = np.full((120, 200, 3), PAPER.astype(np.uint8), np.uint8)
    frame[:20] = (40, 45, 55)  # the floor beyond the sheet's edge: dark, of little colour
    ink = np.zeros((120, 200), np.uint8)
    cv2.ellipse(ink, (100, 60), (60, 18), 0, 0, 360, 1, -1)
    frame[ink > 0] = GREEN.astype(np.uint8)
    noisy = frame.astype(np.float32) + rng.normal(0, 6, frame.shape)
    frame = np.clip(noisy, 0, 255).astype(np.uint8)
    keep = np.where(np.arange(200) < 70, 0.15, 0.5)  # a chroma blotch thins the left end
    kept = ((ink > 0) & (rng.random(ink.shape) < keep)).astype(np.uint8) * 255
    return frame, kept


def test_a_grainy_frames_half_segmented_circle_is_remixed_whole():
    frame, kept = _grainy_ellipse(3)
    blobs, _ = find_blobs(
        cv2.morphologyEx(kept, cv2.MORPH_CLOSE, np.ones((3, 3))), "green", t_min_area_px=30
    )
    part = max(blobs, key=lambda c: c.blob.area_px)
    again = remix(part, frame, (200, 120))
    assert again is not None
    u0, v0, u1, v1 = again.blob.bbox_px
    assert abs(u0 - 40) <= 3  # the blotched end filled in
    assert abs(u1 - 160) <= 3
    assert abs(v0 - 42) <= 2  # and none of the floor above it
    assert abs(v1 - 78) <= 2
    assert part.blob.axes_px[0] < 110  # the blotch had cut the blob short ...
    major, minor = again.blob.axes_px  # ... the ink's blend with the paper gives it back
    assert abs(major - 121) < 4
    assert abs(minor - 37) < 3
    assert again.blob.area_px > part.blob.area_px


def test_nothing_to_remix_without_ink_or_beyond_a_whole_blob():
    frame, kept = _grainy_ellipse(4)
    blank = np.full_like(frame, PAPER.astype(np.uint8))
    blobs, _ = find_blobs(kept, "green", t_min_area_px=5)
    part = max(blobs, key=lambda c: c.blob.area_px)
    assert remix(part, blank, (200, 120)) is None  # paper only: no line to blend along
    whole, _ = find_blobs(
        (np.linalg.norm(frame.astype(float) - GREEN, axis=2) < 40).astype(np.uint8) * 255,
        "green",
        t_min_area_px=30,
    )
    solid = max(whole, key=lambda c: c.blob.area_px)
    filled = cv2.morphologyEx(solid.mask, cv2.MORPH_CLOSE, np.ones((5, 5), np.uint8))
    assert filled.sum() > 0.9 * solid.mask.size * math.pi / 4  # already the whole ellipse
    again = remix(solid, frame, (200, 120))
    assert again is None or again.blob.area_px <= 1.1 * filled.sum()


def _draw_floor_ellipse(
    frame: np.ndarray, centre_m: tuple[float, float], along_m: float, across_m: float, bgr
) -> None:
    """A floor ellipse, `along_m` along the view (x) and `across_m` across it (y), semi-axes."""
    t = np.linspace(0, math.tau, 96, endpoint=False)
    rim = np.column_stack([centre_m[0] + along_m * np.cos(t), centre_m[1] + across_m * np.sin(t)])
    uv = CAMERA.ground_to_pixel(rim).uv_px
    cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], [float(c) for c in bgr], cv2.LINE_AA)


def _faded_far_path(tips_alpha: float) -> tuple[np.ndarray, tuple[float, float]]:
    """A path pattern 3.6 m away on grey paper: its large circle's middle two thirds
    across in full ink, its tips a blend `tips_alpha` of the way from the paper to the ink
    (under the frame's saturation threshold, over the lenient one)."""
    paper = np.array([200.0, 200.0, 200.0])
    frame = np.full((480, 640, 3), paper.astype(np.uint8), np.uint8)
    large, small = (3.6, 0.0), (3.35, 0.0)
    r_large = CFG.patterns.large_diameter_m / 2
    _draw(frame, large, r_large, _blend(tips_alpha, GREEN, paper))
    _draw_floor_ellipse(frame, large, r_large, 0.65 * r_large, GREEN)
    _draw(frame, small, CFG.patterns.small_diameter_m / 2, GREEN)
    return frame, large


def _groupings_of(frame: np.ndarray):
    thr = _thresholds()
    ink = colour_ink(thr, "green")(frame).astype(np.uint8) * 255
    cands, _ = find_blobs(ink, "green", t_min_area_px=CFG.detector.t_min_area_px)
    return colour_groupings(cands, frame, thr, CFG, CAMERA, lambda: coarse_thresholds(thr, CFG))


def test_a_far_large_circle_whose_tips_washed_out_is_sized_with_them():
    frame, large = _faded_far_path(0.3)
    # the threshold keeps only its fully inked middle: between the classes
    groupings, rejected, _ = _groupings_of(frame)
    (path,) = groupings
    assert path.kind is PatternKind.PATH
    _small, found = path.rings
    assert found.size is CircleSize.LARGE
    assert math.dist(found.ground_m, large) < 0.05
    assert found.radius_m == pytest.approx(0.1, abs=0.012)  # the tips counted
    assert not [r for r in rejected if r.reason is BlobRejection.WRONG_SIZE]
    # without the faded tips (paper there) the middle alone is no circle: no pattern
    bare, rejected, _ = _groupings_of(_faded_far_path(0.0)[0])
    assert bare == []  # (and its small circle is left alone)
    assert [r.reason for r in rejected] == [BlobRejection.WRONG_SIZE, BlobRejection.UNGROUPED]


def test_a_partner_must_be_ink_like_its_large_circles_not_a_tint_the_mask_passes():
    """A pale green tint one spacing from a lone large circle passes the colour mask (its
    saturation is over the threshold, its hue green) and fills the small circle's place,
    but lies near the paper on the line from the paper to the large circle's ink: no
    partner. The same place drawn as a blend of the ink itself (a washed-out far sliver)
    is still found."""
    from floorpilot.vision.partner import _LEAST_REACH
    from floorpilot.vision.verify import ink_reach

    tint = np.array([190.0, 250.0, 180.0])  # BGR: HSV saturation 71, hue green (64)
    frame, large, small = _far_path(1.0)
    _draw(frame, small, CFG.patterns.small_diameter_m / 2, tint)
    thr = _thresholds()
    found = _found(frame, large, CircleSize.LARGE)
    r_small = CFG.patterns.small_diameter_m / 2
    # the premise: the mask takes the tint for a small circle, and it is hardly ink
    tinted = third_circle(frame, thr, "green", small, r_small, CircleSize.SMALL, CAMERA)
    assert tinted is not None
    line = ink_line(frame, found.blob)
    assert line is not None
    assert ink_reach(np.full((1, 1, 3), tint, np.uint8), np.ones((1, 1), bool), line) < (
        _LEAST_REACH
    )
    assert find_partners([found], frame, thr, CFG.patterns, CAMERA, 0.2) == []
    inked, _, _ = _far_path(0.45)
    (pair,) = find_partners([found], inked, thr, CFG.patterns, CAMERA, 0.2)
    assert math.dist(pair[0].ground_m, small) < 0.03
