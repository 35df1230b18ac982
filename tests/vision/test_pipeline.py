"""The pipeline's own helpers: merging candidate boxes into regions."""

from __future__ import annotations

import math
from pathlib import Path

from hypothesis import given
from hypothesis import strategies as st

from floorpilot.vision.coarse import merge_boxes

box = st.tuples(
    st.integers(0, 600), st.integers(0, 440), st.integers(1, 80), st.integers(1, 60)
).map(lambda t: (t[0], t[1], t[0] + t[2], t[1] + t[3]))


def _overlap(a: tuple[int, ...], b: tuple[int, ...]) -> bool:
    return a[0] <= b[2] and b[0] <= a[2] and a[1] <= b[3] and b[1] <= a[3]


@given(st.lists(box, max_size=40))
def test_merged_boxes_cover_every_box_and_never_overlap(boxes):
    merged = merge_boxes(boxes)
    assert len(merged) <= len(boxes)
    for i, a in enumerate(merged):
        assert all(not _overlap(a, b) for b in merged[i + 1 :])
    for b in boxes:
        inside = [
            m for m in merged if m[0] <= b[0] and m[1] <= b[1] and b[2] <= m[2] and b[3] <= m[3]
        ]
        assert len(inside) == 1
    for m in merged:  # each region is exactly the bounding box of the boxes it holds
        held = [b for b in boxes if m[0] <= b[0] and m[1] <= b[1] and b[2] <= m[2] and b[3] <= m[3]]
        assert (min(b[0] for b in held), min(b[1] for b in held)) == m[:2]
        assert (max(b[2] for b in held), max(b[3] for b in held)) == m[2:]


def test_a_chain_of_overlaps_becomes_one_region():
    boxes = [(0, 0, 10, 10), (10, 10, 20, 20), (20, 20, 30, 30), (100, 100, 110, 110)]
    assert sorted(merge_boxes(boxes)) == [(0, 0, 30, 30), (100, 100, 110, 110)]


def test_boxes_that_overlap_only_after_a_merge_are_merged():
    # (0,0,10,10)+(5,5,40,12) span to x 40, which then overlaps (35,0,45,3)
    boxes = [(0, 0, 10, 10), (5, 5, 40, 12), (35, 0, 45, 3)]
    assert merge_boxes(boxes) == [(0, 0, 45, 12)]


def test_tracking_does_not_check_a_known_path_pair_again(monkeypatch):
    import cv2

    import floorpilot.vision.per_colour as per_colour
    import floorpilot.vision.pipeline as pipeline
    from floorpilot.config import load_config
    from floorpilot.patterns.layout import PatternKind

    golden = Path(__file__).resolve().parents[1] / "sim" / "golden" / "clean_full.jpg"
    image = cv2.imread(str(golden))
    config = load_config()
    full = pipeline.detect(image, config)
    assert any(p.kind is PatternKind.PATH for p in full.patterns)
    checked: list[PatternKind] = []
    real = per_colour.complete_triples

    def spy(groupings, *args, **kwargs):  # type: ignore[no-untyped-def]
        checked.extend(g.kind for g in groupings)
        return real(groupings, *args, **kwargs)

    monkeypatch.setattr(per_colour, "complete_triples", spy)
    tracked = pipeline.detect(image, config, previous=full)
    assert tracked.tracked
    assert PatternKind.PATH not in checked  # each path pair sits where the last frame had one
    assert [(p.kind, p.colour) for p in tracked.patterns] == [
        (p.kind, p.colour) for p in full.patterns
    ]
    checked.clear()
    pipeline.detect(image, config)  # a whole-frame search checks every pair
    assert PatternKind.PATH in checked


def test_tracking_falls_back_to_the_whole_frame_when_circles_moved_out_of_reach():
    import cv2
    import numpy as np

    from floorpilot.config import load_config
    from floorpilot.vision.pipeline import detect

    golden = Path(__file__).resolve().parents[1] / "sim" / "golden" / "clean_full.jpg"
    image = cv2.imread(str(golden))
    config = load_config()
    full = detect(image, config)
    nudged = detect(image, config, previous=full)
    assert nudged.tracked
    # the view shifted 40 px down: circles leave the regions tracking searches
    moved = cv2.warpAffine(
        image, np.float32([[1, 0, 0], [0, 1, 40]]), (640, 480), borderMode=cv2.BORDER_REPLICATE
    )
    again = detect(moved, config, previous=full)
    assert not again.tracked
    whole = detect(moved, config)
    assert [p.to_dict()["circles"] for p in again.patterns] == [
        p.to_dict()["circles"] for p in whole.patterns
    ]


def test_a_circle_at_a_region_border_is_cut():
    from floorpilot.patterns.layout import CircleSize, PatternKind
    from floorpilot.vision.result import DetectedCircle, DetectedPattern, FrameResult
    from floorpilot.vision.tracking import _cut_by_region

    def result(bbox: tuple[int, int, int, int]) -> FrameResult:
        c = DetectedCircle(
            CircleSize.LARGE, "red", (0.0, 0.0), bbox, (1.0, 1.0), (1.0, 0.0), 0.1, 1.0
        )
        p = DetectedPattern(
            PatternKind.HOME, "red", None, (c,), (1.0, 0.0), 1.0, 0.0, None, None, 1.0
        )
        return FrameResult(640, 480, "floorpilot", (p,))

    regions = [(100, 100, 200, 200), (0, 300, 50, 479)]
    assert not _cut_by_region(result((120, 120, 180, 180)), regions)
    assert _cut_by_region(result((100, 120, 180, 180)), regions)  # at the region's left edge
    assert _cut_by_region(result((120, 120, 180, 200)), regions)  # at its bottom edge
    assert not _cut_by_region(result((0, 400, 20, 479)), regions)  # at the image's own edges


@given(st.lists(st.tuples(st.floats(0, 30), st.floats(0, 30)), max_size=40))
def test_dedupe_keeps_the_first_of_blobs_within_a_pixel(points):
    from floorpilot.vision.blobs import BlobCandidate
    from floorpilot.vision.per_colour import _dedupe
    from floorpilot.vision.result import Blob

    cands = [
        BlobCandidate(Blob("red", 10.0, p, (0, 0, 1, 1), (2.0, 1.0), 0.0, False), None)  # type: ignore[arg-type]
        for p in points
    ]
    expected: list[tuple[float, float]] = []  # the plain quadratic rule
    for p in points:
        if all(math.hypot(p[0] - q[0], p[1] - q[1]) > 1.0 for q in expected):
            expected.append(p)
    assert [c.blob.centroid_px for c in _dedupe(cands)] == expected
