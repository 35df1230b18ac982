"""Sheet ink: far circles in a dark, grainy frame found between the paper of their sheet and
coloured relative to it."""

from __future__ import annotations

import math

import cv2
import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import PatternKind
from floorpilot.vision import detect
from floorpilot.vision.blobs import measure_component
from floorpilot.vision.coarse import size_prefilter
from floorpilot.vision.result import BlobRejection
from floorpilot.vision.sheets import (
    FAR_WIDTH_PX,
    between_paper,
    far_band,
    named_bits,
    paper_level,
    paper_mask,
    relative_colours,
    sheet_candidates,
    with_sheet_ink,
)
from vision.supersampled import Floor

CFG = load_config()
OFF = load_config(None, {"detector.sheet_ink": False})
CAMERA = CameraModel.from_config(CFG.camera)
FLOOR_BGR = (45, 48, 50)
PAPER_BGR = (74, 77, 73)
WASHED_GREEN_BGR = (38, 50, 36)  # a green ink at full gain in the dark, blurred with its paper


def _grainy(floor: Floor, sigma: float, seed: int) -> np.ndarray:
    """The floor's frame with i.i.d. sensor noise of `sigma` DN (seeded), then JPEG at 75."""
    image = floor.frame().astype(np.float32)
    image += np.random.default_rng(seed).normal(0.0, sigma, image.shape)
    noisy = np.clip(np.round(image), 0, 255).astype(np.uint8)
    ok, jpeg = cv2.imencode(".jpg", noisy, [cv2.IMWRITE_JPEG_QUALITY, 75])
    assert ok
    return np.asarray(cv2.imdecode(jpeg, cv2.IMREAD_COLOR))


def _far_path(range_m: float, seed: int) -> tuple[np.ndarray, tuple[float, float]]:
    """A dark floor, a sheet, a washed-out green path across the view `range_m` ahead."""
    floor = Floor(CAMERA)
    floor.big[:] = FLOOR_BGR
    large, small = (range_m, 0.12), (range_m, -0.13)
    floor.disc((range_m, 0.0), 0.3, PAPER_BGR)  # the sheet
    floor.disc(large, CFG.patterns.large_diameter_m / 2, WASHED_GREEN_BGR)
    floor.disc(small, CFG.patterns.small_diameter_m / 2, WASHED_GREEN_BGR)
    return _grainy(floor, 7.0, seed), large


def _found(result, large_m: tuple[float, float]) -> bool:
    return any(
        p.kind is PatternKind.PATH
        and p.colour == "green"
        and math.dist(p.position_m, large_m) < 0.05
        for p in result.patterns
    )


def test_a_washed_out_far_path_is_found_between_its_paper():
    """3.6 m ahead at full gain: the thresholds find the path in one of four seeded frames,
    the sheet ink in all four, within 5 cm."""
    with_sheets, without = 0, 0
    for seed in range(4):
        frame, large = _far_path(3.6, seed)
        result = detect(frame, CFG)
        assert result.thresholds is not None
        assert result.thresholds.noisy
        with_sheets += _found(result, large)
        without += _found(detect(frame, OFF), large)
    assert with_sheets == 4
    assert without <= 1


def test_sheet_ink_too_narrow_for_a_circle_is_rejected_with_its_reason():
    """A green tape strip 5 px wide on a sheet 2.4 m ahead is ink between paper, too narrow
    for any circle there: the sheet pass reports it as a rejected blob (`wrong_size`) beside
    what the thresholds report, in each of four seeded frames."""
    x_m = 2.4
    floor = Floor(CAMERA)
    floor.big[:] = FLOOR_BGR
    floor.fill(
        [(x_m - 0.15, -0.21), (x_m + 0.15, -0.21), (x_m + 0.15, 0.21), (x_m - 0.15, 0.21)],
        PAPER_BGR,
    )
    (u, _), (_, v_far), (_, v_near) = CAMERA.ground_to_pixel(
        np.array([[x_m, 0.0], [x_m + 0.15, 0.0], [x_m - 0.15, 0.0]])
    ).uv_px
    k = 4  # Floor's supersampling
    strip = (
        (round(k * (u - 2.5)), round(k * (v_far + 2))),
        (round(k * (u + 2.5)), round(k * (v_near - 2))),
    )
    cv2.rectangle(floor.big, *strip, (30, 52, 30), -1)

    def narrow(result) -> int:
        return sum(
            r.blob.colour == "green"
            and r.reason is BlobRejection.WRONG_SIZE
            and abs(r.blob.centroid_px[0] - u) < 5
            for r in result.rejected_blobs
        )

    for seed in range(4):
        frame = _grainy(floor, 7.0, seed)
        assert narrow(detect(frame, CFG)) == narrow(detect(frame, OFF)) + 1


def test_a_neutral_checker_floor_gives_no_sheet_ink():
    """Dark tiles between light ones are 'ink between paper', but of no colour and far
    darker than any coloured ink in its own channel: no candidate, no pattern."""
    floor = Floor(CAMERA)
    light = (76, 78, 80)
    floor.big[:] = light
    for i in range(1, 20):  # tiles from 0.4 m ahead to the horizon
        for j in range(-10, 10):
            if (i + j) % 2:
                x, y = 0.4 * i, 0.4 * j
                dark = tuple(round(0.22 * c) for c in light)
                floor.fill([(x, y), (x + 0.4, y), (x + 0.4, y + 0.4), (x, y + 0.4)], dark)
    frame = _grainy(floor, 7.0, 3)
    result = detect(frame, CFG)
    assert result.thresholds is not None
    assert result.thresholds.noisy
    cands, _ = sheet_candidates(frame, result.thresholds, CFG, CAMERA, size_prefilter(CAMERA, CFG))
    assert cands == []
    assert result.patterns == ()


@given(
    paper=st.tuples(*[st.integers(100, 255)] * 3),
    reflect=st.tuples(*[st.floats(0.05, 1.0)] * 3),
    cast=st.tuples(*[st.floats(0.6, 1.4)] * 3),
)
def test_relative_colour_does_not_see_the_cast(paper, reflect, cast):
    """An ink of reflectance `reflect` on a paper, under a light of any per-channel `cast`:
    the colour relative to the paper is the reflectance's own."""
    paper_bgr = np.array([paper], np.float64) * cast
    ink_bgr = paper_bgr * reflect
    seen = relative_colours(ink_bgr, paper_bgr)
    plain = relative_colours(np.array([reflect], np.float64), np.ones((1, 3)))
    hue, chroma, light = (x[0] for x in seen)
    assert abs(chroma - plain[1][0]) < 1e-5
    assert abs(light - plain[2][0]) < 1e-5
    if plain[1][0] > 1e-3:  # hue is defined
        assert abs((hue - plain[0][0] + 180) % 360 - 180) < 0.05


def test_relative_colours_name_the_inks():
    """The route inks on their paper, half blended with it (far and blurred): red near 0°,
    green near 138°, blue near 226°, each of some chroma; a grey ink has none."""
    paper = np.array([228.0, 233.0, 236.0])
    inks = np.array([(40, 35, 205), (70, 150, 35), (190, 70, 35), (120, 122, 124)], np.float64)
    hue, chroma, light = relative_colours(0.5 * inks + 0.5 * paper, np.tile(paper, (4, 1)))
    for h, want in zip(hue[:3], (358.0, 138.0, 226.0), strict=True):
        assert abs((h - want + 180) % 360 - 180) < 15
    assert np.all(chroma[:3] > 0.2)
    assert chroma[3] < 0.02
    assert np.all(light > 0.7)


def test_colours_are_named_and_a_washed_out_neighbour_takes_one():
    """A green large circle is named by its hue; a washed-out component beside it (one
    spacing on) takes its colour, a dark one there does not, nor one four spacings away,
    nor one as large as it; a hueless component alone stays unnamed."""
    thr = detect(np.full((480, 640, 3), 120, np.uint8), CFG).thresholds
    assert thr is not None
    width_px = 40.0  # a large circle's image width there: 0.25 m spacing is 50 px
    hue = np.array([138.0, 60.0, 60.0, 60.0, 60.0, 60.0])
    chroma = np.array([0.3, 0.02, 0.02, 0.02, 0.02, 0.02])
    light = np.array([0.6, 0.8, 0.2, 0.8, 0.8, 0.8])
    centroids = np.array([[100, 50], [150, 52], [60, 52], [300, 50], [100, 90], [500, 50]], float)
    areas = np.array([200, 60, 60, 60, 200, 60])
    bits = named_bits(
        (hue, chroma, light), centroids, areas, np.full(6, width_px), CFG, thr
    ).tolist()
    green = thr.bit("green")
    assert bits == [green, green, 0, 0, 0, 0]


def test_between_paper_needs_paper_on_both_sides_within_reach():
    paper = np.zeros((9, 40), np.uint8)
    paper[:, :10] = 1
    paper[:, 20:] = 1  # a gap of 10 px between two paper pieces
    assert between_paper(paper, 11, 1)[4, 10:20].all()
    short = between_paper(paper, 10, 1)  # the gap's edge pixels see only their own side
    assert not short[4, 10]
    assert not short[4, 19]
    assert short[4, 11:19].all()
    assert not between_paper(paper, 5, 1)[4, 15]
    one_side = np.zeros_like(paper)
    one_side[:, :10] = 1
    assert not between_paper(one_side, 30, 30)[4, 10:].any()
    rows = np.zeros((20, 5), np.uint8)
    rows[:5] = 1
    rows[12:] = 1  # above and below, 7 px apart
    assert between_paper(rows, 1, 8)[5:12, 2].all()
    assert not between_paper(rows, 1, 7)[5, 2]  # paper below only 7 px on, past its reach


def test_paper_level_is_the_brightest_pale_surface():
    """On a dark coloured floor, 1.5 × the median; on a light pale floor nearly as bright as
    the paper, the 98th percentile of the pale pixels' V (the paper's); with under 100 pale
    pixels, 1.5 × the median again."""
    dark = np.zeros((10, 100, 3), np.uint8)
    dark[...] = (10, 120, 40)  # a dark, coloured floor
    dark[:2] = (0, 20, 80)  # paper
    assert paper_level(dark, 40.0) == 60.0
    light = np.zeros((10, 100, 3), np.uint8)
    light[...] = (0, 20, 68)
    light[0, :30] = (0, 15, 76)  # 3 % of the pixels: paper
    assert paper_level(light, 68.0) == 76.0
    few = light[:1, :90]
    assert paper_level(few, 68.0) == 1.5 * 68.0


def test_paper_mask_is_bright_pale_and_not_speckle():
    hsv = np.zeros((5, 12, 3), np.uint8)
    hsv[..., 2] = 40  # the floor at the median
    hsv[1, 2:8] = (0, 20, 90)  # paper: bright, pale
    hsv[2, 2:8] = (60, 120, 90)  # bright but coloured
    hsv[3, 2:8] = (0, 20, 55)  # pale but under the paper level
    hsv[4, 10] = (0, 20, 90)  # a lone bright speckle
    mask = paper_mask(hsv, 60.0)
    assert mask[1, 2:8].all()
    assert not mask[2:].any()


def test_the_far_band_is_where_a_large_circle_images_narrow():
    widths = far_band(CAMERA, CFG.patterns.large_diameter_m, (640, 480))
    assert np.isfinite(widths).all()  # the horizon is above this camera's view
    assert np.all(np.diff(widths) > 0)  # wider nearer the camera
    far = np.flatnonzero(widths <= FAR_WIDTH_PX)
    assert far[0] == 0
    assert 0 < len(far) < 480
    assert np.all(np.diff(far) == 1)
    v = int(far[-1])  # a large circle there on the middle column, seen side-on, is as wide
    centre = CAMERA.pixel_to_ground(np.array([[319.5, float(v)]])).xy_m[0]
    x, y = float(centre[0]), float(centre[1])
    rim = CAMERA.ground_to_pixel(np.array([[x, y - 0.1], [x, y + 0.1]])).uv_px
    assert abs(abs(rim[1, 0] - rim[0, 0]) - widths[v]) < 0.05 * widths[v]


def _candidate(colour: str, box: tuple[int, int, int, int]):
    u0, v0, u1, v1 = box
    comp = np.ones((v1 - v0 + 1, u1 - u0 + 1), np.uint8)
    stats = np.array([0, 0, u1 - u0 + 1, v1 - v0 + 1, comp.size], np.int32)
    return measure_component(comp, stats, colour, (u0, v0), (640, 480))


def test_sheet_ink_replaces_only_smaller_pieces_of_itself():
    piece = _candidate("green", (100, 50, 110, 53))  # a fragment the thresholds found
    whole = _candidate("green", (95, 48, 130, 55))  # the sheet ink round it
    elsewhere = _candidate("green", (300, 50, 320, 54))
    red = _candidate("red", (100, 50, 110, 53))
    merged = with_sheet_ink({"green": [piece, elsewhere], "red": [red]}, [whole])
    assert merged["green"] == [elsewhere, whole]
    assert merged["red"] == [red]
    bigger = _candidate("green", (90, 46, 140, 58))
    kept = with_sheet_ink({"green": [bigger]}, [whole])
    assert kept["green"] == [bigger]
    new = with_sheet_ink({}, [whole])
    assert new == {"green": [whole]}
