"""One colour's blobs to its patterns: which lone large circles seek their partner, and the
paper judged round a grouping's circles."""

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


def _wood_frame() -> np.ndarray:
    """A rendered frame (the seed-11 accuracy set's 535th, bright light): a red path 1.93 m
    away whose small circle lies at its sheet's far edge on a reddish wood floor, and another
    path at 0.4 m."""
    from floorpilot.sim.render import Renderer, RenderOptions
    from floorpilot.sim.site import Pose
    from floorpilot.sim.world import generate_site

    seed = 11500
    cfg = load_config(
        overrides={"simulator.floor": "harsh", "simulator.routes": 1, "simulator.seed": seed}
    )
    site = generate_site(cfg, np.random.default_rng(seed))
    pose = Pose(10.864721144808145, 9.629159769390492, 3.0389374975698367)
    renderer = Renderer(site, CAMERA, options=RenderOptions.ip_camera())
    frame = renderer.render(pose, 0.0, 1201.5, np.random.default_rng([11, 1, 1, 40, 0]))
    return np.asarray(frame.image)


def test_a_circle_joined_to_a_floor_of_its_colour_by_a_thin_bridge_is_opened_off_it(
    monkeypatch,
):
    import floorpilot.vision.per_colour as per_colour
    from floorpilot.vision import detect
    from floorpilot.vision.result import BlobRejection

    frame = _wood_frame()
    far = [p for p in detect(frame, CFG).patterns if p.d_l_m > 1.5]
    assert [(p.kind, p.colour) for p in far] == [(PatternKind.PATH, "red")]
    assert far[0].d_l_m == pytest.approx(1.93, abs=0.05)
    small = far[0].circles[0]
    assert small.size is CircleSize.SMALL
    monkeypatch.setattr(per_colour, "reopen", lambda cand, size: None)
    unopened = detect(frame, CFG)
    assert [p for p in unopened.patterns if p.d_l_m > 1.5] == []
    # without the opening the small circle's blob, joined to the wood, is no ellipse
    assert any(
        r.reason is BlobRejection.NOT_ELLIPSE
        and r.blob.bbox_px[0] <= small.centroid_px[0] <= r.blob.bbox_px[2]
        and r.blob.bbox_px[1] <= small.centroid_px[1] <= r.blob.bbox_px[3]
        for r in unopened.rejected_blobs
    )


def test_a_circle_of_no_pattern_is_reported_ungrouped():
    """A circle that no pattern takes is a rejected blob with its reason (`ungrouped`), in
    both modes; the circles of a found pattern are not."""
    from floorpilot.vision import detect
    from floorpilot.vision.result import BlobRejection
    from vision.supersampled import Floor

    floor = Floor(CAMERA)
    floor.fill([(0.9, -0.6), (0.9, 0.6), (1.6, 0.6), (1.6, -0.6)], (235, 238, 240))  # sheets
    red = (40, 35, 205)
    floor.disc((1.1, -0.3), 0.05, red)  # a path: small, then large one spacing on
    floor.disc((1.35, -0.3), 0.1, red)
    floor.disc((1.25, 0.35), 0.1, red)  # a large circle alone on its sheet
    frame = floor.frame()
    alone_uv = CAMERA.ground_to_pixel([[1.25, 0.35]]).uv_px[0]

    def ungrouped(mode: str) -> tuple[int, list[Blob]]:
        result = detect(frame, load_config(overrides={"detector.mode": mode}))
        blobs = [r.blob for r in result.rejected_blobs if r.reason is BlobRejection.UNGROUPED]
        assert any(math.dist(b.centroid_px, alone_uv) < 3.0 for b in blobs), mode
        return len(result.patterns), blobs

    patterns, blobs = ungrouped("floorpilot")
    assert patterns == 1  # the path, whose circles are not reported
    assert len(blobs) == 1
    assert blobs[0].area_px > 500  # the whole circle, measured
    patterns, blobs = ungrouped("paper")  # its size test (R, in pixels) turns the path down
    assert (patterns, len(blobs)) == (0, 3)


def test_a_partnered_pair_turned_down_says_why(monkeypatch):
    """The grouping of a lone large ring and the small circle the partner search found is
    judged like any other; turned down, it is reported with its reason."""
    import floorpilot.vision.per_colour as per_colour
    from floorpilot.vision.per_colour import _partnered
    from floorpilot.vision.result import GroupRejection

    large = _ring(3.3, CircleSize.LARGE)
    for gap_m, kinds, reasons in ((0.25, ["path"], []), (0.34, [], [GroupRejection.SPACING])):
        small = _ring(3.3 - gap_m, CircleSize.SMALL)
        monkeypatch.setattr(per_colour, "find_partners", lambda *a, s=small, **k: [(s, large)])
        frame = np.zeros((480, 640, 3), np.uint8)
        found, turned_down = _partnered([large], [], frame, None, CFG, CAMERA, None)
        assert [g.kind.value for g in found] == kinds
        assert [r.reason for r in turned_down] == reasons
