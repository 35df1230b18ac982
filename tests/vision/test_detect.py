"""detect(): golden frames against ground truth, bad frames, JSON, tracking, paper mode."""

from __future__ import annotations

import json
import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

import floorpilot
from floorpilot.config import load_config
from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision import FrameIssue, detect
from floorpilot.vision.result import BlobRejection, DetectedCircle
from vision.scenes import found, scenes_in_front

GOLDEN = Path(__file__).resolve().parents[1] / "sim" / "golden"
CFG = load_config()


def golden(name: str) -> tuple[np.ndarray, dict]:
    image = cv2.imread(str(GOLDEN / f"{name}.jpg"))
    meta = yaml.safe_load((GOLDEN / f"{name}.yaml").read_text())
    return image, meta


def truth_near(meta: dict, max_range_m: float) -> list[dict]:
    return [
        p
        for p in meta["truth"]["patterns"]
        if p["visibility"] == "full" and math.hypot(*p["robot_xy_m"]) <= max_range_m
    ]


@pytest.mark.parametrize(
    ("name", "max_range_m"), [("clean_full", 2.8), ("clean_dark", 1.5), ("harsh_bright", 2.0)]
)
def test_golden_frames_find_the_near_patterns(name, max_range_m):
    image, meta = golden(name)
    result = detect(image, CFG)
    assert result.issue is FrameIssue.NONE
    for t in truth_near(meta, max_range_m):
        match = [
            p
            for p in result.patterns
            if p.colour == t["route"]
            and p.kind.value == t["kind"]
            and math.hypot(
                p.position_m[0] - t["robot_xy_m"][0], p.position_m[1] - t["robot_xy_m"][1]
            )
            < 0.05
        ]
        assert match, (t, [(p.kind, p.colour, p.position_m) for p in result.patterns])
        # D_L within 1 % of the distance
        rng = math.hypot(*t["robot_xy_m"])
        assert abs(match[0].d_l_m - rng) < 0.01 * rng


def test_direction_and_target():
    image, _ = golden("clean_full")
    result = detect(image, CFG)
    kinds = {p.kind for p in result.patterns}
    assert PatternKind.HOME in kinds
    path = [p for p in result.patterns if p.kind is PatternKind.PATH]
    assert path
    assert path[0].direction is Travel.OUTBOUND  # standing at home looking along the route
    target = result.target("black", Travel.OUTBOUND)
    assert target is not None
    assert result.patterns[target].colour == "black"
    assert result.target("red", Travel.OUTBOUND) is None


def test_json_schema():
    image, _ = golden("clean_full")
    d = detect(image, CFG, image="clean_full.jpg").to_dict()
    keys = {"schema", "image", "width", "height", "time_ms", "mode", "patterns", "target"}
    assert set(d) == keys | {"issue"}
    assert d["schema"] == "floorpilot.detections/1"
    assert d["issue"] is None
    assert (d["width"], d["height"], d["image"]) == (640, 480, "clean_full.jpg")
    p = d["patterns"][0]
    assert set(p) == {
        "kind",
        "colour",
        "direction",
        "position_m",
        "D_L_m",
        "A_L_deg",
        "theta_R_deg",
        "turn_deg",
        "score",
        "partial",
        "circles",
    }
    assert set(p["circles"][0]) == {"size", "centroid_px", "bbox_px", "axes_px", "ground_m"}
    path = next(q for q in d["patterns"] if q["kind"] == "path")
    assert path["theta_R_deg"] is not None
    home = next(q for q in d["patterns"] if q["kind"] == "home")
    assert home["direction"] is None
    assert home["theta_R_deg"] is None


def _plain(value: object) -> bool:
    """True when `value` holds only JSON's own Python types (no NumPy scalars)."""
    if isinstance(value, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in value.items())
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    return value is None or type(value) in (bool, int, float, str)


def test_json_holds_plain_types_even_from_numpy_measures():
    circle = DetectedCircle(
        CircleSize.LARGE,
        "red",
        (np.float64(320.123), np.float64(240.5)),
        (np.int64(300), np.int64(230), np.int64(340), np.int64(250)),  # type: ignore[arg-type]
        (np.float64(40.0), np.float64(20.0)),
        (np.float64(1.5), np.float64(-0.25)),
        np.float64(0.05),  # type: ignore[arg-type]
        np.float64(0.9),  # type: ignore[arg-type]
    )
    d = circle.to_dict()
    assert _plain(d), d
    assert json.loads(json.dumps(d)) == d
    for name in ("clean_full", "harsh_bright", "harsh_dim_pan"):
        image, _ = golden(name)
        result = detect(image, CFG)
        frame = result.to_dict()
        assert _plain(frame)
        assert json.loads(json.dumps(frame)) == frame
        # the result itself holds Python ints for pixel boxes (those a partner search or a
        # third-circle check placed too): users hash, compare and serialise them
        boxes = [v for p in result.patterns for c in p.circles for v in c.bbox_px]
        assert boxes
        assert all(type(v) is int for v in boxes)


@pytest.mark.parametrize(
    ("frame", "issue"),
    [
        (None, FrameIssue.MISSING),
        (np.zeros((0, 640, 3), np.uint8), FrameIssue.EMPTY),
        (np.zeros((480, 640, 3), np.float32), FrameIssue.BAD_DTYPE),
        (np.zeros((480, 640), np.uint8), FrameIssue.BAD_SHAPE),
        (np.zeros((480, 640, 4), np.uint8), FrameIssue.BAD_SHAPE),
        ("not an image", FrameIssue.BAD_SHAPE),
        (np.zeros((480, 640, 3), np.uint8), FrameIssue.TOO_DARK),
        (np.full((480, 640, 3), 255, np.uint8), FrameIssue.TOO_BRIGHT),
        (np.full((2, 2, 3), 128, np.uint8), FrameIssue.TOO_SMALL),
        (np.full((480, 8, 3), 128, np.uint8), FrameIssue.TOO_SMALL),
    ],
)
def test_bad_frames_give_a_reason_not_an_exception(frame, issue):
    result = detect(frame, CFG)
    assert result.issue is issue
    assert result.patterns == ()
    assert result.to_dict()["patterns"] == []
    assert result.to_dict()["issue"] == issue.value  # said in the JSON too


@pytest.mark.parametrize("shape", [(32, 32, 3), (40, 3000, 3), (3000, 40, 3), (33, 47, 3)])
def test_odd_sizes_never_raise(shape):
    frame = np.random.default_rng(1).integers(60, 200, shape, dtype=np.uint8)
    for cfg in (CFG, load_config(overrides={"detector.mode": "paper"})):
        result = detect(frame, cfg)
        assert result.issue in (FrameIssue.NONE, FrameIssue.INTERNAL_ERROR)


def test_noise_frame_finds_nothing_and_does_not_crash():
    rng = np.random.default_rng(0)
    noise = rng.integers(0, 256, (480, 640, 3), dtype=np.uint8)
    result = detect(noise, CFG)
    assert result.issue is FrameIssue.NONE
    assert result.patterns == ()


def test_tracking_reuses_the_previous_result_and_falls_back():
    image, _ = golden("clean_full")
    first = detect(image, CFG)
    again = detect(image, CFG, previous=first)
    assert again.tracked
    assert [(p.kind, p.colour) for p in again.patterns] == [
        (p.kind, p.colour) for p in first.patterns
    ]
    for a, b in zip(again.patterns, first.patterns, strict=True):
        # a circle 5 m away images 2 px tall: a pixel of its rim moves it by centimetres
        assert a.position_m == pytest.approx(b.position_m, abs=max(1e-3, 0.003 * b.d_l_m))
    # every `full_search_every` frames the whole frame is searched again
    chain, tracked = first, []
    for _ in range(CFG.detector.full_search_every + 1):
        chain = detect(image, CFG, previous=chain)
        tracked.append(chain.tracked)
    n = CFG.detector.full_search_every
    assert tracked[:n] == [True] * (n - 1) + [False]  # the n-th frame after a full search
    other, _ = golden("harsh_bright")
    fallback = detect(other, CFG, previous=first)  # nothing where the patterns were
    assert not fallback.tracked
    assert fallback.patterns


def test_colour_restriction():
    image, _ = golden("harsh_bright")
    only = detect(image, CFG, colours=["green"])
    assert only.patterns
    assert {p.colour for p in only.patterns} == {"green"}
    with pytest.raises(ValueError, match="'pink' is not configured"):
        detect(image, CFG, colours=["pink"])


def test_other_resolutions_scale_the_camera():
    image, _ = golden("clean_full")
    big = cv2.resize(image, (1280, 960), interpolation=cv2.INTER_LINEAR)
    small = detect(image, CFG)
    large = detect(big, CFG)
    assert large.patterns
    assert large.patterns[0].position_m == pytest.approx(small.patterns[0].position_m, abs=0.02)


def test_paper_mode_runs_and_measures():
    image, meta = golden("clean_full")
    paper = load_config(overrides={"detector.mode": "paper"})
    result = detect(image, paper)
    assert result.mode == "paper"
    homes = [p for p in result.patterns if p.kind is PatternKind.HOME and p.colour == "black"]
    assert homes
    # the paper's centroid-based floor position is biased: worse than floorpilot's
    ours = next(p for p in detect(image, CFG).patterns if p.kind is PatternKind.HOME)
    truth = next(p for p in meta["truth"]["patterns"] if p["kind"] == "home")
    err_paper = math.dist(homes[0].position_m, truth["robot_xy_m"])
    err_ours = math.dist(ours.position_m, truth["robot_xy_m"])
    assert err_ours < err_paper


def test_top_level_export():
    assert floorpilot.detect is detect


def test_dark_grainy_frames_find_the_pattern_in_front():
    """7 lx, full camera gain, JPEG: colour casts and chroma blotches move ink hues out of
    their bands and speckle the ink; the pattern 0.8–1.3 m ahead is still found."""
    cfg = load_config(None, {"simulator.seed": 11, "simulator.routes": 2})
    hits, scenes, grainy = 0, 0, 0
    for frame, truth, colour in scenes_in_front(cfg, 7.0):
        result = detect(frame.image, cfg)
        grainy += result.thresholds.noisy
        scenes += 1
        hits += found(result, truth, colour)
    assert scenes >= 8
    assert grainy == scenes
    assert hits >= 0.8 * scenes, f"{hits} of {scenes}"


def test_every_dropped_blob_has_a_reason():
    frame = np.full((480, 640, 3), 235, np.uint8)
    cv2.rectangle(frame, (250, 300), (330, 330), (40, 35, 205), -1)  # red tape, not a circle
    result = detect(frame, CFG)
    assert not result.patterns
    assert any(
        r.reason is BlobRejection.NOT_ELLIPSE and r.blob.colour == "red"
        for r in result.rejected_blobs
    )


def test_a_circle_mostly_outside_the_frame_is_cut_by_the_edge():
    frame = np.full((480, 640, 3), 235, np.uint8)
    cv2.ellipse(frame, (320, 494), (70, 16), 0, 0, 360, (40, 35, 205), -1)  # 2 rows show
    result = detect(frame, CFG)
    assert not result.patterns
    assert [r.reason for r in result.rejected_blobs] == [BlobRejection.CUT_BY_EDGE]
