"""Completing a path pair into the home or destination whose third circle was missed."""

from __future__ import annotations

import math
from dataclasses import replace

import cv2
import numpy as np
import pytest

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.group import Grouping, Ring
from floorpilot.vision.result import Blob, BlobRejection, GroupRejection
from floorpilot.vision.segment import thresholds_from
from floorpilot.vision.verify import (
    blob_paper_shares,
    complete_triples,
    paper_share,
    plainly_inked,
    third_circle,
)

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


def test_a_completion_with_a_circle_the_border_cuts_must_reach_the_edge_minimum():
    """As grouping judges it (`group.least_score`): a pair whose large circle the image
    border cuts completes only with a score of `edge_min_score` or more."""
    frame = np.full((480, 640, 3), 225, np.uint8)
    small, large = (3.0, 0.2), (3.25, 0.2)
    for centre, r in ((small, 0.05), (large, 0.10), ((3.5, 0.2), 0.05)):
        _draw(frame, centre, r, RED)
    cut = _ring(*large, CircleSize.LARGE)
    cut = replace(cut, blob=replace(cut.blob, touches_edge=True))
    pair = Grouping(PatternKind.PATH, "red", (_ring(*small, CircleSize.SMALL), cut), None, 0.4)
    args = ([pair], frame, _thresholds(), CFG.patterns, CAMERA, 0.15)
    (kept,) = complete_triples(*args, edge_min_score=0.45)  # 0.4 × 0.9 is under 0.45
    assert kept is pair
    (done,) = complete_triples(*args, edge_min_score=0.3)
    assert done.kind is PatternKind.HOME
    whole = replace(pair, rings=(pair.rings[0], _ring(*large, CircleSize.LARGE)))
    (home,) = complete_triples([whole], *args[1:], edge_min_score=0.45)  # nothing cut
    assert home.kind is PatternKind.HOME


def _path_scene(background_bgr, paper: bool, ink_bgr=RED) -> np.ndarray:
    frame = np.full((480, 640, 3), background_bgr, np.uint8)
    if paper:  # an A3 sheet under the pattern
        corners = [(0.95, -0.15), (0.95, 0.15), (1.50, 0.15), (1.50, -0.15)]
        uv = CAMERA.ground_to_pixel(np.array(corners)).uv_px
        cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], (235, 238, 240), cv2.LINE_AA)
    _draw(frame, (1.1, 0.0), 0.05, ink_bgr)
    _draw(frame, (1.35, 0.0), 0.10, ink_bgr)
    return frame


def test_paper_round_a_pattern_is_seen_and_a_floor_motif_has_none():
    rings = (_ring(1.1, 0.0, CircleSize.SMALL), _ring(1.35, 0.0, CircleSize.LARGE))
    pair = Grouping(PatternKind.PATH, "red", rings, None, 0.9)
    beige = (120, 170, 200)  # a tile's own colour: saturated about 102, brighter than ink
    on_paper = _path_scene(beige, paper=True)
    on_floor = _path_scene(beige, paper=False)
    median_v = float(np.median(cv2.cvtColor(on_floor, cv2.COLOR_BGR2HSV)[..., 2]))
    assert paper_share(pair, on_paper, median_v, CAMERA) > 0.9
    assert paper_share(pair, on_floor, median_v, CAMERA) == 0.0


def test_the_detector_drops_a_pattern_with_no_paper_round_it_unless_told_not_to():
    from floorpilot.vision import detect

    beige = (120, 170, 200)
    found = detect(_path_scene(beige, paper=True), CFG)
    assert [(p.kind, p.colour) for p in found.patterns] == [(PatternKind.PATH, "red")]
    motif = detect(_path_scene(beige, paper=False), CFG)
    assert motif.patterns == ()
    # both discs are thick enough to be judged alone, before any ring or grouping is made
    assert [r.reason for r in motif.rejected_blobs] == [BlobRejection.NO_PAPER] * 2
    assert motif.rejected_groups == ()
    painted = CFG.model_copy(
        update={"detector": CFG.detector.model_copy(update={"paper_min": 0.0})}
    )
    assert [p.kind for p in detect(_path_scene(beige, paper=False), painted).patterns] == [
        PatternKind.PATH
    ]


def test_a_far_thin_pair_is_judged_for_paper_as_a_grouping():
    """A path side by side 4 m away images as blobs under 6 px high, whose image ring lies
    in their blur: they are not judged alone, and their grouping is rejected without paper
    round it (and found on its sheet)."""
    from floorpilot.vision import detect

    def scene(paper: bool) -> np.ndarray:
        frame = np.full((480, 640, 3), (120, 170, 200), np.uint8)
        if paper:
            corners = [(3.8, -0.3), (3.8, 0.3), (4.2, 0.3), (4.2, -0.3)]
            uv = CAMERA.ground_to_pixel(np.array(corners)).uv_px
            cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], (235, 238, 240), cv2.LINE_AA)
        _draw(frame, (4.0, -0.125), 0.05, RED)
        _draw(frame, (4.0, 0.125), 0.10, RED)
        return frame

    found = detect(scene(paper=True), CFG)
    assert [(p.kind, p.colour) for p in found.patterns] == [(PatternKind.PATH, "red")]
    assert max(c.axes_px[1] for c in found.patterns[0].circles) < 6
    bare = detect(scene(paper=False), CFG)
    assert bare.patterns == ()
    # too thin to be dropped alone for no paper: both are circles, of no pattern
    assert [r.reason for r in bare.rejected_blobs] == [BlobRejection.UNGROUPED] * 2
    assert [g.reason for g in bare.rejected_groups] == [GroupRejection.NO_PAPER]


def test_blob_paper_shares_read_the_image_ring_round_each_blob():
    beige = (120, 170, 200)
    on_paper, on_floor = _path_scene(beige, paper=True), _path_scene(beige, paper=False)
    median_v = float(np.median(cv2.cvtColor(on_floor, cv2.COLOR_BGR2HSV)[..., 2]))
    large = CAMERA.ground_to_pixel([[1.35, 0.0]]).uv_px[0]
    blob = Blob(
        "red", 900.0, (float(large[0]), float(large[1])), (0, 0, 1, 1), (90.0, 30.0), 0.0, False
    )
    outside = replace(blob, centroid_px=(-500.0, -500.0))
    paper, floor, unseen = (
        blob_paper_shares([blob, outside], frame, median_v)
        for frame in (on_paper, on_floor, on_floor)
    )
    assert paper[0] is not None
    assert paper[0] > 0.8
    assert floor[0] == 0.0
    assert paper[1] is None  # no sample in view: nothing to judge
    assert unseen[1] is None
    assert blob_paper_shares([], on_paper, median_v) == []


def test_a_third_circle_without_paper_round_it_is_a_floor_motif():
    """A path pattern on its sheet, and a disc of the floor's own motif one spacing beyond
    its large circle: that disc is no home's third circle."""
    beige = (120, 170, 200)
    frame = np.full((480, 640, 3), beige, np.uint8)
    corners = [(0.95, -0.15), (0.95, 0.15), (1.42, 0.15), (1.42, -0.15)]  # ends before 1.55
    uv = CAMERA.ground_to_pixel(np.array(corners)).uv_px
    cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], (235, 238, 240), cv2.LINE_AA)
    small, large, motif = (1.05, 0.0), (1.3, 0.0), (1.55, 0.0)
    for centre, r in ((small, 0.05), (large, 0.10), (motif, 0.05)):
        _draw(frame, centre, r, RED)
    rings = (_ring(*small, CircleSize.SMALL), _ring(*large, CircleSize.LARGE))
    pair = Grouping(PatternKind.PATH, "red", rings, None, 0.9)
    median_v = float(np.median(cv2.cvtColor(frame, cv2.COLOR_BGR2HSV)[..., 2]))
    (home,) = complete_triples([pair], frame, _thresholds(), CFG.patterns, CAMERA)
    assert home.kind is PatternKind.HOME  # without the paper test
    (kept,) = complete_triples(
        [pair], frame, _thresholds(), CFG.patterns, CAMERA, paper=(median_v, 0.02)
    )
    assert kept is pair
    sheet = frame.copy()  # the same third circle printed on the sheet: a home
    wide = [(0.95, -0.15), (0.95, 0.15), (1.70, 0.15), (1.70, -0.15)]
    uv = CAMERA.ground_to_pixel(np.array(wide)).uv_px
    cv2.fillPoly(sheet, [np.round(uv).astype(np.int32)], (235, 238, 240), cv2.LINE_AA)
    for centre, r in ((small, 0.05), (large, 0.10), (motif, 0.05)):
        _draw(sheet, centre, r, RED)
    (done,) = complete_triples(
        [pair], sheet, _thresholds(), CFG.patterns, CAMERA, paper=(median_v, 0.02)
    )
    assert done.kind is PatternKind.HOME


@pytest.mark.parametrize("small_m", [1.1, 3.0])
def test_a_triple_with_a_circle_off_the_sheet_is_no_home(small_m):
    """A path pattern on its sheet along the view, and a tile's motif disc of the small size
    one spacing to each side of its large circle, across the view, on the bare floor: in
    line and at the spacing, the three would make a home that beats the pair. The discs show
    none of the paper round the large circle, so they are not on its sheet: near by, each
    disc is dropped alone for it (no paper round it at all); 3 m away, where the discs image
    under 6 px high and are not judged alone, the home grouping is (`off_sheet`)."""
    from floorpilot.vision import detect

    frame = np.full((480, 640, 3), (120, 170, 200), np.uint8)  # a beige tile
    corners = [(small_m - 0.15, -0.15), (small_m - 0.15, 0.15)]
    corners += [(small_m + 0.40, 0.15), (small_m + 0.40, -0.15)]
    uv = CAMERA.ground_to_pixel(np.array(corners)).uv_px
    cv2.fillPoly(frame, [np.round(uv).astype(np.int32)], (235, 238, 240), cv2.LINE_AA)
    _draw(frame, (small_m, 0.0), 0.05, RED)
    _draw(frame, (small_m + 0.25, 0.0), 0.10, RED)
    for side in (-0.25, 0.25):
        _draw(frame, (small_m + 0.25, side), 0.05, RED)
    found = detect(frame, CFG)
    assert [(p.kind, p.colour) for p in found.patterns] == [(PatternKind.PATH, "red")]
    small = found.patterns[0].circles[0]
    assert small.size is CircleSize.SMALL
    assert math.dist(small.ground_m, (small_m, 0.0)) < 0.05  # the pattern's own small circle
    if small_m < 2:
        assert [r.reason for r in found.rejected_blobs] == [BlobRejection.NO_PAPER] * 2
    else:  # too thin to be dropped alone: circles, but off the path's sheet
        assert [r.reason for r in found.rejected_blobs] == [BlobRejection.UNGROUPED] * 2
        assert GroupRejection.OFF_SHEET in {r.reason for r in found.rejected_groups}
    unjudged = CFG.model_copy(
        update={"detector": CFG.detector.model_copy(update={"paper_min": 0.0})}
    )
    assert [p.kind for p in detect(frame, unjudged).patterns] == [PatternKind.HOME]


def test_a_tint_of_the_pairs_ink_is_no_third_circle():
    """Where a home's third circle would be, the floor shows a faint tint of the pair's red
    (a third of the way from the paper to the ink), enough for a lenient colour mask: not
    ink like the pair's own, so no home. The same place printed in the pair's ink is one."""
    from floorpilot.vision.blobs import find_blobs

    paper = (235, 238, 240)
    small, large, third = (1.6, 0.1), (1.85, 0.1), (2.1, 0.1)

    def scene(third_bgr) -> np.ndarray:
        frame = np.full((480, 640, 3), paper, np.uint8)
        _draw(frame, small, 0.05, RED)
        _draw(frame, large, 0.10, RED)
        _draw(frame, third, 0.05, third_bgr)
        return frame

    def found(frame: np.ndarray, centre: tuple[float, float], size: CircleSize) -> Ring:
        mask = (np.linalg.norm(frame.astype(float) - RED, axis=2) < 60).astype(np.uint8) * 255
        blobs, _ = find_blobs(mask, "red", t_min_area_px=10)
        uv = CAMERA.ground_to_pixel([centre]).uv_px[0]
        blob = min((c.blob for c in blobs), key=lambda b: math.dist(b.centroid_px, uv))
        return replace(_ring(*centre, size), blob=blob)

    tint = tuple(round(0.33 * i + 0.67 * p) for i, p in zip(RED, paper, strict=True))
    thr = _thresholds()
    for third_bgr, kind in ((tint, PatternKind.PATH), (RED, PatternKind.HOME)):
        frame = scene(third_bgr)
        rings = (found(frame, small, CircleSize.SMALL), found(frame, large, CircleSize.LARGE))
        pair = Grouping(PatternKind.PATH, "red", rings, None, 0.8)
        (done,) = complete_triples([pair], frame, thr, CFG.patterns, CAMERA)
        assert done.kind is kind
    # the tint passes the colour mask and fills its place: only its reach tells it apart
    tinted = scene(tint)
    r = CFG.patterns.small_diameter_m / 2
    assert third_circle(tinted, thr, "red", third, r, CircleSize.SMALL, CAMERA) is not None


def test_a_pattern_of_near_black_tinted_ink_is_no_hue_pattern():
    """Two near-black discs with a faint red cast where a path pattern's circles would be (a
    dark floor tile tinted by JPEG's shared chroma beside a red mat): saturated enough for
    the red mask, V = 42, but of chroma a tenth of the frame's median brightness. The same
    pattern in red ink is found; the tinted one is a black pattern, not a red one."""
    from floorpilot.vision import detect
    from floorpilot.vision.result import GroupRejection

    grey = (130, 130, 130)
    frame = _path_scene(grey, paper=True)
    found = detect(frame, CFG)
    assert [(p.kind, p.colour) for p in found.patterns] == [(PatternKind.PATH, "red")]
    grey_ink = detect(_path_scene(grey, paper=True, ink_bgr=(28, 28, 42)), CFG)
    assert [(p.kind, p.colour) for p in grey_ink.patterns] == [(PatternKind.PATH, "black")]
    assert GroupRejection.GREY_INK in {r.reason for r in grey_ink.rejected_groups}


def _hsv(bgr: tuple[int, int, int]) -> tuple[int, int, int]:
    h, s, v = cv2.cvtColor(np.uint8([[bgr]]), cv2.COLOR_BGR2HSV)[0, 0]
    return int(h), int(s), int(v)


@pytest.mark.parametrize(
    ("ink_bgr", "grain_v", "inked"),
    [
        ((40, 35, 205), 0.0, True),  # printed red: S 211
        ((135, 135, 200), 0.0, True),  # S 83, over 0.8 of the colour's S (90): 72
        ((150, 150, 200), 0.0, False),  # S 63: a sliver that only just passed the mask
        ((150, 150, 200), 3.0, True),  # ... judged against 0.65 of 90 in a grainy frame
        ((160, 160, 200), 3.0, False),  # S 51
    ],
)
def test_a_hue_patterns_large_circle_must_be_about_as_saturated_as_its_ink(ink_bgr, grain_v, inked):
    """The core of a drawn large circle is measured back against the colour's own S."""
    grey = (130, 130, 130)
    frame = _path_scene(grey, paper=True)
    _draw(frame, (1.35, 0.0), 0.10, ink_bgr)
    rings = (_ring(1.1, 0.0, CircleSize.SMALL), _ring(1.35, 0.0, CircleSize.LARGE))
    pair = Grouping(PatternKind.PATH, "red", rings, None, 0.9)
    colour_s = float(CFG.patterns.colours["red"].s_min)
    assert _hsv(ink_bgr)[0] in (0, 179)  # red hue: only the saturation differs
    assert plainly_inked(pair, frame, 130.0, colour_s, grain_v) is inked
    assert plainly_inked(pair, frame, 130.0)  # no colour S given: chroma alone


def test_a_pattern_of_pale_ink_that_just_passes_the_mask_is_no_pattern():
    """A path pattern drawn in pale red (S 63) on its sheet: the frame's threshold (at most
    `detector.adaptive_s_max`, 50) finds both circles, but their ink is far less saturated
    than a printed red's, as the slivers that a wood floor's colour bleeds onto a white
    sheet's edge are. The same pattern in printed red is found."""
    from floorpilot.vision import detect

    grey = (130, 130, 130)
    found = detect(_path_scene(grey, paper=True), CFG)
    assert [(p.kind, p.colour) for p in found.patterns] == [(PatternKind.PATH, "red")]
    result = detect(_path_scene(grey, paper=True, ink_bgr=(150, 150, 200)), CFG)
    assert not [p for p in result.patterns if p.colour == "red"]
    assert GroupRejection.GREY_INK in {g.reason for g in result.rejected_groups}


def test_a_large_circle_cut_by_the_edge_must_fill_its_place_in_view():
    """A large ring at the image's left edge, sized from its arc: a blob filling most of
    where a large circle there images passes; a sliver filling 6 % of it (a tile motif's
    edge piece) is rejected as `cut_unfilled`."""
    from floorpilot.geometry.coverage import circle_image
    from floorpilot.vision.per_colour import _cut_filled
    from floorpilot.vision.result import GroupRejection
    from floorpilot.vision.verify import _visible_area_px, cut_circles_fill

    r_large = CFG.patterns.large_diameter_m / 2
    centre = (1.0, 0.45)
    whole = circle_image(CAMERA, centre[0], 2 * r_large, centre[1], rim_points=64)
    small_ring = _ring(1.0, 0.2, CircleSize.SMALL)
    probe = replace(_ring(*centre, CircleSize.LARGE), radius_m=r_large)
    seen = _visible_area_px(probe, r_large, CAMERA, (640, 480))
    assert 0 < seen < 0.8 * whole.area_px  # the edge cuts it

    def pair(area_px: float) -> Grouping:
        blob = replace(probe.blob, area_px=area_px, touches_edge=True)
        return Grouping(PatternKind.PATH, "red", (small_ring, replace(probe, blob=blob)), None, 0.6)

    filled, sliver = pair(0.9 * seen), pair(0.06 * seen)
    assert cut_circles_fill(filled, CAMERA, r_large, (640, 480))
    assert not cut_circles_fill(sliver, CAMERA, r_large, (640, 480))
    frame = np.zeros((480, 640, 3), np.uint8)
    kept, dropped = _cut_filled([filled, sliver], [], CAMERA, r_large, frame)
    assert kept == [filled]
    assert [d.reason for d in dropped] == [GroupRejection.CUT_UNFILLED]
    assert _cut_filled([sliver], [sliver], CAMERA, r_large, frame) == ([sliver], [])  # known


def test_blob_paper_shares_read_a_view_as_its_copy():
    """A frame handed in as a view into a larger image (not contiguous) reads the same."""
    beige = (120, 170, 200)
    on_paper = _path_scene(beige, paper=True)
    wide = np.zeros((480, 700, 3), np.uint8)
    wide[:, 30:670] = on_paper
    view = wide[:, 30:670]
    assert not view.flags.c_contiguous
    large = CAMERA.ground_to_pixel([[1.35, 0.0]]).uv_px[0]
    blob = Blob(
        "red", 900.0, (float(large[0]), float(large[1])), (0, 0, 1, 1), (90.0, 30.0), 0.0, False
    )
    assert blob_paper_shares([blob], view, 120.0) == blob_paper_shares([blob], on_paper, 120.0)


@pytest.mark.parametrize(
    ("centre", "radius_m"),
    [((0.8, 0.1), 0.05), ((0.8, 0.1), 0.1), ((1.0, 0.3), 0.1), ((1.5, -0.2), 0.1)],
)
def test_a_third_circles_centre_is_perspective_correct(centre, radius_m):
    """A circle found where it is expected is placed on the floor as every ring is: its rim
    back-projected and fitted, not its centroid (which is not the image of its centre)
    back-projected, which lands 3-11 mm off here."""
    frame = np.full((480, 640, 3), 225, np.uint8)
    _draw(frame, centre, radius_m, RED)
    ring = third_circle(frame, _thresholds(), "red", centre, radius_m, CircleSize.SMALL, CAMERA)
    assert ring is not None
    by_centroid = CAMERA.pixel_to_ground([ring.blob.centroid_px]).xy_m[0]
    assert math.dist(ring.ground_m, centre) < 2e-3
    assert math.dist(ring.ground_m, centre) < math.dist(by_centroid, centre) / 3
