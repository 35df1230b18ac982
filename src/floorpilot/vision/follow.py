"""Tracking's fast path: each circle of the previous frame found again where it was (WhyCon).

Each previous circle's own window (its box, padded) is segmented in its colour alone with the
previous frame's thresholds, closed and labelled; the circle now is the component under its
last centroid (or the nearest one), cut at its own rim as a whole search cuts it, and it must
keep about its last area and axes. Its floor circle is measured as a whole search measures it
(the moment ellipse's rim back-projected and fitted, `ellipses.floor_circles`), and each
pattern is kept only while its circles keep their size classes, spacing and line
(`group.known_score`). The moments stand in for the contour's shape test, and each circle
keeps the shape fit of the search that found it; the checks that made it a pattern (paper
round it, a third circle) are not repeated: the whole-frame search every
`detector.full_search_every` frames does them. `follow` gives None as soon as any circle is
not found so; tracking then searches the regions round the patterns in full
(`tracking.detect_tracked`), and the whole frame after that.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import PatternKind
from floorpilot.vision.blobs import BlobCandidate, RimCut, components, measure_component
from floorpilot.vision.circles import expected_width_px, lateral_radius_m, ring_from_fit, rings_of
from floorpilot.vision.ellipses import floor_circles
from floorpilot.vision.group import Grouping, Ring, known_score
from floorpilot.vision.measure import measure_grouping
from floorpilot.vision.result import DetectedCircle, DetectedPattern, FrameResult
from floorpilot.vision.segment import (
    HsvRange,
    Thresholds,
    colour_in_ranges,
    colour_ranges,
    label_image,
    to_hsv,
)

__all__ = ["Followed", "follow"]

Image = NDArray[Any]

_PAD_PX = 16  # search this far round each circle (or a third of its size), as tracking does
_AREA_RATIO = 1.6  # a circle's area may change by this factor between frames, either way
_AXIS_RATIO = 1.3  # ... and each of its axes by this one, give or take `_AXIS_SLACK_PX`
_AXIS_SLACK_PX = 2.0


@dataclass(frozen=True)
class Followed:
    """The previous frame's patterns found again (`found`, measured now) and those not
    found so (`lost`, as they were), for the region search."""

    found: tuple[DetectedPattern, ...]
    lost: tuple[DetectedPattern, ...]


def follow(
    frame: Image, config: Config, camera: CameraModel, previous: FrameResult
) -> Followed | None:
    """Each of the previous frame's patterns found again round its circles, or lost (see
    the module docstring); None when the frame cannot be followed at all: a grainy one (its
    ink needs the whole search's weak bits and reclosing), another camera's, or no
    thresholds to follow with."""
    thr = previous.thresholds
    h, w = frame.shape[:2]
    if thr is None or thr.noisy or (w, h) != (previous.width_px, previous.height_px):
        return None
    lost: list[DetectedPattern] = []
    seen: list[tuple[DetectedPattern, list[BlobCandidate]]] = []
    taken: set[tuple[int, int, int, int]] = set()
    for p in previous.patterns:
        cands = _pattern_now(frame, p, thr, config, (w, h), taken)
        if cands is None:
            lost.append(p)
        else:
            seen.append((p, cands))
    flat = [c for _, cands in seen for c in cands]
    rings = _rings(flat, [c for p, _ in seen for c in p.circles], camera, config)
    found: list[DetectedPattern] = []
    start = 0
    for p, cands in seen:
        own = rings[start : start + len(cands)]
        start += len(cands)
        g = None if None in own else _regrouped(p, tuple(r for r in own if r), config)
        if g is None:
            lost.append(p)
        else:
            found.append(measure_grouping(g))
    return Followed(tuple(found), tuple(lost))


def _pattern_now(
    frame: Image,
    p: DetectedPattern,
    thr: Thresholds,
    config: Config,
    size_px: tuple[int, int],
    taken: set[tuple[int, int, int, int]],
) -> list[BlobCandidate] | None:
    """Pattern `p`'s circles now, in its order, or None when one is not found (`_circle_now`)
    or was taken by a pattern before it (`taken`: their boxes, which it adds its own to)."""
    if p.colour not in thr.names or p.colour not in config.patterns.colours:
        return None
    ranges = colour_ranges(thr, p.colour)
    cands = []
    for c in p.circles:
        cand = _circle_now(frame, c, thr, ranges, config, size_px)
        if cand is None or cand.blob.bbox_px in taken:
            return None
        cands.append(cand)
    taken.update(c.blob.bbox_px for c in cands)
    return cands


def _circle_now(
    frame: Image,
    c: DetectedCircle,
    thr: Thresholds,
    ranges: list[HsvRange] | None,
    config: Config,
    size_px: tuple[int, int],
) -> BlobCandidate | None:
    """Circle `c` of the previous frame in its window now (its colour's pixels: `ranges`,
    its `segment.colour_ranges`), or None when it is not found
    there: no component under or near its last centroid, one reaching the window's border
    inside the image (it moved further than the window reaches), or one whose area or axes
    changed more than a step of the robot changes them."""
    det = config.detector
    w, h = size_px
    a0, b0, a1, b1 = c.bbox_px
    pad = max(_PAD_PX, (a1 - a0) // 3, (b1 - b0) // 3)
    u0, v0, u1, v1 = max(0, a0 - pad), max(0, b0 - pad), min(w - 1, a1 + pad), min(h - 1, b1 + pad)
    hsv = to_hsv(frame[v0 : v1 + 1, u0 : u1 + 1])
    if ranges is None:
        mask = cv2.bitwise_and(label_image(hsv, thr), thr.bit(c.colour))  # type: ignore[call-overload]
    else:
        mask = colour_in_ranges(hsv, ranges)
    if det.s_se_px > 0:
        k = 2 * det.s_se_px + 1
        mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
    _, labels, stats, centroids = components(mask)
    j = _component_at(c.centroid_px, labels, stats, centroids, (u0, v0), det.t_min_area_px)
    if j is None:
        return None
    x, y, bw, bh = stats[j, :4].tolist()
    comp: Image = (labels[y : y + bh, x : x + bw] == j).view(np.uint8)
    row = stats[j]
    if det.rim_level > 0:  # the rim cut parts a circle from floor of its colour joining it
        rim = RimCut(hsv[..., 1], hsv[..., 2], thr.dark_bits, thr.strengths, det.rim_level)
        pieces = rim.parts(comp, x, y, thr.names.index(c.colour), det.t_min_area_px)
        if pieces:  # the piece nearest where the circle was
            comp, row = min(pieces, key=lambda q: _offset_px(q[1], (u0, v0), c.centroid_px))
    x, y, bw, bh, area = row[:5].tolist()
    rh, rw = mask.shape
    if (
        (x == 0 and u0 > 0)
        or (y == 0 and v0 > 0)
        or (x + bw == rw and u1 < w - 1)
        or (y + bh == rh and v1 < h - 1)
    ):
        return None
    last = 0.25 * math.pi * c.axes_px[0] * c.axes_px[1]
    if not last / _AREA_RATIO <= area <= last * _AREA_RATIO:
        return None
    cand = measure_component(comp, row, c.colour, (u0, v0), size_px)
    if not all(
        then / _AXIS_RATIO - _AXIS_SLACK_PX <= now <= then * _AXIS_RATIO + _AXIS_SLACK_PX
        for now, then in zip(cand.blob.axes_px, c.axes_px, strict=True)
    ):
        return None
    return cand


def _offset_px(row: NDArray[np.int32], origin: tuple[int, int], to: tuple[float, float]) -> float:
    """Distance from the centre of a stats row's box (region pixels at `origin`) to `to`."""
    cu = origin[0] + row[0] + row[2] / 2.0
    cv = origin[1] + row[1] + row[3] / 2.0
    return math.hypot(cu - to[0], cv - to[1])


def _component_at(
    centroid_px: tuple[float, float],
    labels: Image,
    stats: NDArray[np.int32],
    centroids: NDArray[np.float64],
    origin: tuple[int, int],
    t_min_area_px: int,
) -> int | None:
    """The component (label) of at least T pixels under `centroid_px`, else the one whose
    centroid is nearest it within `_PAD_PX`; None when there is none."""
    u = round(centroid_px[0]) - origin[0]
    v = round(centroid_px[1]) - origin[1]
    if 0 <= v < labels.shape[0] and 0 <= u < labels.shape[1]:
        j = int(labels[v, u])
        if j > 0 and stats[j, 4] >= t_min_area_px:
            return j
    idx = np.flatnonzero(stats[:, 4] >= t_min_area_px)
    idx = idx[idx > 0]
    if len(idx) == 0:
        return None
    d = np.hypot(centroids[idx, 0] - u, centroids[idx, 1] - v)
    best = int(np.argmin(d))
    return int(idx[best]) if d[best] <= _PAD_PX else None


def _rings(
    cands: list[BlobCandidate], then: list[DetectedCircle], camera: CameraModel, config: Config
) -> list[Ring | None]:
    """The rings of the circles found again (`then`: each one's last measure); None for one
    no longer a circle of a pattern's size. A whole circle's floor circle is fitted as a
    whole search fits it and keeps its last shape fit; one the image edge cuts is measured
    from its contour (`circles.rings_of`)."""
    out: list[Ring | None] = [None] * len(cands)
    whole = [i for i, c in enumerate(cands) if not c.blob.touches_edge]
    if whole:
        blobs = [cands[i].blob for i in whole]
        per_m = expected_width_px(np.array([b.centroid_px for b in blobs]), camera).tolist()
        centres, radii, residuals = floor_circles(blobs, camera)
        for k, i in enumerate(whole):
            ring = ring_from_fit(
                blobs[k],
                (float(centres[k, 0]), float(centres[k, 1])),
                float(radii[k]),
                float(residuals[k]),
                1.0,
                config,
                lateral_radius_m=lateral_radius_m(blobs[k], per_m[k]),
            )
            out[i] = replace(ring, fit=then[i].fit) if isinstance(ring, Ring) else None
    cut = [i for i, c in enumerate(cands) if c.blob.touches_edge]
    if cut:
        for i, ring in zip(cut, rings_of([cands[i] for i in cut], camera, config), strict=True):
            out[i] = ring if isinstance(ring, Ring) else None
    return out


def _regrouped(p: DetectedPattern, rings: tuple[Ring, ...], config: Config) -> Grouping | None:
    """Pattern `p` again from its circles' rings now (in `p`'s order), or None when they no
    longer make it. A path's direction is decided on the floor again; a home's or a
    destination's ends are ordered by range again."""
    if p.kind is not PatternKind.PATH and math.hypot(*rings[0].ground_m) > math.hypot(
        *rings[2].ground_m
    ):
        rings = (rings[2], rings[1], rings[0])
    score = known_score(p.kind, rings, config.patterns, config.detector, p.partial)
    if score is None:
        return None
    direction = None
    if p.kind is PatternKind.PATH:
        small, large = rings
        nearer = math.hypot(*small.ground_m) < math.hypot(*large.ground_m)
        direction = Travel.OUTBOUND if nearer else Travel.INBOUND
    return Grouping(p.kind, p.colour, rings, direction, score, p.partial)
