"""Tracking between frames: search only round the previous frame's circles (the WhyCon idea).

First each previous circle is looked for in a small window round it (`follow`). A pattern
whose circles are not all found so (one cut by its window, one joined to clutter, a faint
one the partner search's check does not confirm) is searched for in the regions round its
circles: their boxes padded by 16 px or a third of the circle's size (`follow.padded_box`),
segmented in full with the previous frame's thresholds. The caller searches the whole frame
instead when that loses a previous pattern, or a circle reaches the border of the region it
was found in. A path pair where the previous frame had a path of its colour (`is_known_path`)
is not checked for a third circle again.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import PatternKind
from floorpilot.vision.coarse import Box, merge_boxes, search_regions
from floorpilot.vision.follow import follow, padded_box
from floorpilot.vision.group import Grouping
from floorpilot.vision.result import FrameResult
from floorpilot.vision.segment import Thresholds

__all__ = ["KnownPaths", "RegionSearch", "detect_tracked", "is_known_path"]

Image = NDArray[Any]
KnownPaths = Sequence[tuple[str, tuple[float, float]]]  # (colour, floor position of a path)
# the floorpilot-mode search of given regions: (frame, config, camera, boxes, thresholds,
# known paths) -> result
RegionSearch = Callable[
    [Image, Config, CameraModel, dict[str, list[Box]], Thresholds | None, KnownPaths],
    FrameResult,
]


def detect_tracked(
    frame: Image,
    config: Config,
    camera: CameraModel,
    previous: FrameResult,
    search: RegionSearch,
) -> FrameResult | None:
    """The previous patterns found again: each circle where it was (`follow.follow`), and
    the patterns that loses searched for (with `search`) round where they were; None when
    that loses any of them too."""
    h, w = frame.shape[:2]
    followed = follow(frame, config, camera, previous)
    found, lost = (followed.found, followed.lost) if followed else ((), previous.patterns)
    if not lost:
        return FrameResult(
            w,
            h,
            "floorpilot",
            tuple(sorted(found, key=lambda p: p.d_l_m)),
            tracked=True,
            since_full=previous.since_full + 1,
            thresholds=previous.thresholds,
        )
    rest = _search_round(frame, config, camera, replace(previous, patterns=lost), search)
    if rest is None or not found:
        return rest
    return replace(rest, patterns=tuple(sorted(found + rest.patterns, key=lambda p: p.d_l_m)))


def _search_round(
    frame: Image,
    config: Config,
    camera: CameraModel,
    previous: FrameResult,
    search: RegionSearch,
) -> FrameResult | None:
    """Search (with `search`) round the previous patterns only; None when that loses any of
    them or finds another."""
    h, w = frame.shape[:2]
    boxes: dict[str, list[Box]] = {}
    for p in previous.patterns:
        for c in p.circles:
            box = padded_box(c.bbox_px, (w, h))
            if box[0] < box[2] and box[1] < box[3]:  # not a circle said to be off the image
                boxes.setdefault(p.colour, []).append(box)
    boxes = {k: merge_boxes(v) for k, v in boxes.items()}
    paths = [(p.colour, p.position_m) for p in previous.patterns if p.kind is PatternKind.PATH]
    result = search(frame, config, camera, boxes, previous.thresholds, paths)
    want = sorted((p.kind, p.colour) for p in previous.patterns)
    got = sorted((p.kind, p.colour) for p in result.patterns)
    if got != want or _cut_by_region(result, search_regions(boxes, (w, h))):
        return None
    return replace(result, tracked=True, since_full=previous.since_full + 1)


def _cut_by_region(result: FrameResult, regions: list[Box]) -> bool:
    """Whether a circle of `result` reaches the border of the region it was found in (not
    an image border): it moved further than tracking searched and may be cut short."""
    w, h = result.width_px, result.height_px
    for p in result.patterns:
        for c in p.circles:
            u0, v0, u1, v1 = c.bbox_px
            for r0, s0, r1, s1 in regions:
                if r0 <= u0 and s0 <= v0 and u1 <= r1 and v1 <= s1:
                    if (
                        (u0 == r0 and r0 > 0)
                        or (v0 == s0 and s0 > 0)
                        or (u1 == r1 and r1 < w - 1)
                        or (v1 == s1 and s1 < h - 1)
                    ):
                        return True
                    break
    return False


def is_known_path(g: Grouping, known: KnownPaths, within_m: float) -> bool:
    """Whether `g` is a path pattern within `within_m` of a known path of its colour."""
    if g.kind is not PatternKind.PATH or not known:
        return False
    x, y = g.rings[1].ground_m  # the large circle: `DetectedPattern.position_m`
    return any(c == g.colour and math.hypot(x - px, y - py) <= within_m for c, (px, py) in known)
