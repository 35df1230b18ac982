"""Tracking's fast path: each circle of the previous frame found again where it was (WhyCon).

Each previous circle's own window (its box, padded) is segmented in its colour alone with the
previous frame's thresholds, closed and labelled; the circle now is the component under its
last centroid (or the nearest one), cut at its own rim as a whole search cuts it, and it must
keep about its last area and axes. A far path pair joined into one blob (blur across the
paper between its circles) is split back as a whole search splits it, and a far path's small
circle too faint for its window's mask is checked where it should be now, as the partner
search checks it. A circle's floor circle is
measured as a whole search measures it (the moment ellipse's rim back-projected and fitted,
`ellipses.floor_circles`), and each pattern is kept only while its circles keep their size
classes, spacing and line (`group.known_score`). The moments stand in for the contour's
shape test, and each circle keeps the shape fit of the search that found it; the checks
that made it a pattern (paper round it, a third circle) are not repeated: the whole-frame
search every `detector.full_search_every` frames does them. A pattern whose circles are not
all found so is `lost`: tracking searches the regions round it in full
(`tracking.detect_tracked`), and the whole frame after that.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.blobs import (
    BlobCandidate,
    RimCut,
    component_crop,
    components,
    measure_component,
)
from floorpilot.vision.circles import expected_width_px, lateral_radius_m, ring_from_fit, rings_of
from floorpilot.vision.coarse import Box, coarse_thresholds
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
from floorpilot.vision.split import split_merged, split_rows
from floorpilot.vision.verify import third_circle

__all__ = ["Followed", "follow", "padded_box"]

Image = NDArray[Any]

_PAD_PX = 16  # search this far round each circle, or a third of its size (`padded_box`) ...
_PAD_MAX_PX = 32  # ... in its window up to this: circles moved at most 30 px between frames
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
    the module docstring); None when the frame cannot be followed at all: another camera's,
    or no thresholds to follow with."""
    thr = previous.thresholds
    h, w = frame.shape[:2]
    if thr is None or (w, h) != (previous.width_px, previous.height_px):
        return None
    lost: list[DetectedPattern] = []
    seen: list[tuple[DetectedPattern, list[BlobCandidate | None]]] = []
    taken: set[tuple[int, int, int, int]] = set()
    for p in previous.patterns:
        cands = _pattern_now(frame, p, thr, config, (w, h), taken)
        if cands is None:
            lost.append(p)
        else:
            seen.append((p, cands))
    flat = [c for _, cands in seen for c in cands if c is not None]
    then = [c for p, cands in seen for c, k in zip(p.circles, cands, strict=True) if k is not None]
    rings = iter(_rings(flat, then, camera, config))
    faint = functools.cache(lambda: coarse_thresholds(thr, config))
    found: list[DetectedPattern] = []
    for p, cands in seen:
        own = [None if c is None else next(rings) for c in cands]
        if p.kind is PatternKind.PATH and own[0] is None and own[1] is not None:
            # a path whose small circle washed out in its window
            own[0] = _faint_small(frame, p, own[1], faint(), config, camera)
        now = [r for r in own if r is not None]
        g = _regrouped(p, tuple(now), config) if len(now) == len(own) else None
        if g is None:
            lost.append(p)
        else:
            found.append(measure_grouping(g))
    return Followed(tuple(found), tuple(lost))


def _faint_small(
    frame: Image,
    p: DetectedPattern,
    large: Ring,
    lenient: Thresholds,
    config: Config,
    camera: CameraModel,
) -> Ring | None:
    """The small circle of path `p`, too faint for its window's mask (far away, where the
    partner search found it), checked where it should be now: one step of the robot keeps
    it where it was from its large circle (`large`, found again), and it is checked as the
    partner search checks it (`verify.third_circle`, in the lenient mask), whole."""
    (sx, sy), (lx, ly) = p.circles[0].ground_m, p.circles[1].ground_m
    centre = (large.ground_m[0] + sx - lx, large.ground_m[1] + sy - ly)
    r_small = config.patterns.small_diameter_m / 2
    small = third_circle(frame, lenient, p.colour, centre, r_small, CircleSize.SMALL, camera)
    return small if small is not None and not small.blob.touches_edge else None


def padded_box(
    bbox_px: tuple[int, int, int, int], size_px: tuple[int, int], most_px: int | None = None
) -> Box:
    """Where tracking looks for a circle of box `bbox_px` (u0, v0, u1, v1, inclusive): the box
    padded by `_PAD_PX` or a third of its size (at most `most_px`), within the image."""
    a0, b0, a1, b1 = bbox_px
    pad = max(_PAD_PX, (a1 - a0) // 3, (b1 - b0) // 3)
    if most_px is not None:
        pad = min(most_px, pad)
    w, h = size_px
    return max(0, a0 - pad), max(0, b0 - pad), min(w - 1, a1 + pad), min(h - 1, b1 + pad)


def _pattern_now(
    frame: Image,
    p: DetectedPattern,
    thr: Thresholds,
    config: Config,
    size_px: tuple[int, int],
    taken: set[tuple[int, int, int, int]],
) -> list[BlobCandidate | None] | None:
    """Pattern `p`'s circles now, in its order (each in its window, or a far path pair
    joined into one blob split back, `_Look.pair`), or None when one is not found or was
    taken by a pattern before it (`taken`: their boxes, which it adds its own to). A path's
    small circle alone may be missing (None): `follow` then checks it where it should be
    (`_faint_small`)."""
    if p.colour not in thr.names or p.colour not in config.patterns.colours:
        return None
    look = _Look(frame, thr, colour_ranges(thr, p.colour), config, size_px)
    windows = _shared([look.window((c,)) for c in p.circles])
    cands = [look.circle(c, window) for c, window in zip(p.circles, windows, strict=True)]
    if any(c is None for c in cands) and p.kind is PatternKind.PATH:
        pair = look.pair(p)
        if pair is not None:
            cands = list(pair)
    path_small_missing = p.kind is PatternKind.PATH and cands[0] is None
    found = [c for c in cands if c is not None]
    if len(found) < len(cands) - path_small_missing:
        return None
    if any(c.blob.bbox_px in taken for c in found):
        return None
    taken.update(c.blob.bbox_px for c in found)
    return cands


@dataclass(frozen=True)
class _Look:
    """One frame's windows searched for one colour: `ranges`, its `segment.colour_ranges`
    (None: its bit of the label image)."""

    frame: Image
    thr: Thresholds
    ranges: list[HsvRange] | None
    config: Config
    size_px: tuple[int, int]
    # each window's HSV and closed mask (`_segment`), segmented once for all its circles
    segmented: dict[Box, tuple[Image, Image]] = field(
        default_factory=dict, compare=False, repr=False
    )
    # each window's components (labels, stats, centroids), labelled only where asked for
    labelled: dict[Box, tuple[Image, NDArray[np.int32], NDArray[np.float64]]] = field(
        default_factory=dict, compare=False, repr=False
    )

    def circle(self, c: DetectedCircle, window: Box | None = None) -> BlobCandidate | None:
        """Circle `c` of the previous frame in its window now (`window`, else its own),
        or None when it is not found there: no component under or near its last centroid,
        one reaching the window's border inside the image (it moved further than the window
        reaches), or one whose area or axes changed more than a step of the robot changes
        them."""
        cand = self._blob_at(window or self.window((c,)), c.centroid_px, c.colour)
        return cand if cand is not None and _consistent(cand, c) else None

    def pair(self, p: DetectedPattern) -> list[BlobCandidate] | None:
        """A far path pair joined into one blob in its window (blur across the paper
        between the two circles, or the closing) split back as a whole search splits it
        (`split.split_merged`, else `split.split_rows`): its two parts, small then large,
        each consistent with the circle it was; None otherwise."""
        small, large = p.circles
        mid = tuple((a + b) / 2 for a, b in zip(small.centroid_px, large.centroid_px, strict=True))
        joined = self._blob_at(self.window(p.circles), (mid[0], mid[1]), p.colour)
        if joined is None:
            return None
        by_value = self.config.patterns.colours[p.colour].segment_by == "value"
        t_px = self.config.detector.t_min_area_px
        for splitter in (split_merged, split_rows):
            parts = splitter(joined, self.frame, by_value, self.size_px, t_min_area_px=t_px)
            if len(parts) == 2:
                break
        else:
            return None
        d = [math.dist(q.blob.centroid_px, small.centroid_px) for q in parts]
        ordered = parts if d[0] <= d[1] else parts[::-1]
        ok = all(_consistent(q, c) for q, c in zip(ordered, p.circles, strict=True))
        return ordered if ok else None

    def window(self, circles: Sequence[DetectedCircle]) -> Box:
        """The circles' boxes, each padded by `_PAD_PX` or a third of its size (at most
        `_PAD_MAX_PX`), joined."""
        boxes = [padded_box(c.bbox_px, self.size_px, _PAD_MAX_PX) for c in circles]
        return (
            min(b[0] for b in boxes),
            min(b[1] for b in boxes),
            max(b[2] for b in boxes),
            max(b[3] for b in boxes),
        )

    def _blob_at(
        self, window: Box, at_px: tuple[float, float], colour: str
    ) -> BlobCandidate | None:
        """The blob of `colour` under or nearest `at_px` in `window`, closed and cut at its
        own rim as a whole search does; None when there is none, or it reaches the window's
        border inside the image."""
        det, thr = self.config.detector, self.thr
        w, h = self.size_px
        u0, v0, u1, v1 = window
        if u1 - u0 < 2 or v1 - v0 < 2:
            return None  # a circle said to lie outside the image: nothing to look at
        if window not in self.segmented:
            self.segmented[window] = self._segment(window, colour)
        hsv, mask = self.segmented[window]
        found = self._component(window, mask, at_px)
        if found is None:
            return None
        comp, row = found
        x, y = int(row[0]), int(row[1])
        if det.rim_level > 0:  # the rim cut parts a circle from floor of its colour joining it
            rim = RimCut(hsv[..., 1], hsv[..., 2], thr.dark_bits, thr.strengths, det.rim_level)
            pieces = rim.parts(comp, x, y, thr.names.index(colour), det.t_min_area_px)
            if pieces:  # the piece nearest where the circle was
                comp, row = min(pieces, key=lambda q: _offset_px(q[1], (u0, v0), at_px))
        x, y, bw, bh = row[:4].tolist()
        rh, rw = mask.shape
        if (
            (x == 0 and u0 > 0)
            or (y == 0 and v0 > 0)
            or (x + bw == rw and u1 < w - 1)
            or (y + bh == rh and v1 < h - 1)
        ):
            return None
        return measure_component(comp, row, colour, (u0, v0), self.size_px)

    def _component(
        self, window: Box, mask: Image, at_px: tuple[float, float]
    ) -> tuple[Image, NDArray[np.int32]] | None:
        """The component of `window`'s closed `mask` under or nearest `at_px`
        (`_component_at`): its 0/1 crop and stats row. The one under it is flood-filled from
        there, a fifth to a third of labelling the whole window; the window is labelled
        only where no component of T pixels lies under it."""
        t_px = self.config.detector.t_min_area_px
        u, v = round(at_px[0]) - window[0], round(at_px[1]) - window[1]
        h, w = mask.shape
        if 0 <= v < h and 0 <= u < w and mask[v, u]:
            fill = np.zeros((h + 2, w + 2), np.uint8)
            flags = 8 | cv2.FLOODFILL_MASK_ONLY | (1 << 8)  # 8-connected, 1 in `fill`
            area, _, _, (x, y, bw, bh) = cv2.floodFill(mask, fill, (u, v), 0, 0, 0, flags)
            if area >= t_px:
                crop = np.ascontiguousarray(fill[1 + y : 1 + y + bh, 1 + x : 1 + x + bw])
                return crop, np.array([x, y, bw, bh, area], np.int32)
        if window not in self.labelled:
            self.labelled[window] = components(mask)[1:]
        labels, stats, centroids = self.labelled[window]
        j = _component_at(at_px, labels, stats, centroids, window[:2], t_px)
        if j is None:
            return None
        x, y, bw, bh = stats[j, :4].tolist()
        return component_crop(labels, j, x, y, bw, bh), stats[j]

    def _segment(self, window: Box, colour: str) -> tuple[Image, Image]:
        """The window's HSV and its mask of `colour`, closed."""
        u0, v0, u1, v1 = window
        hsv = to_hsv(self.frame[v0 : v1 + 1, u0 : u1 + 1])
        if self.ranges is None:
            mask = cv2.bitwise_and(label_image(hsv, self.thr), self.thr.bit(colour))  # type: ignore[call-overload]
        else:
            mask = colour_in_ranges(hsv, self.ranges)
        s_se = self.config.detector.s_se_px
        if s_se > 0:
            mask = cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((2 * s_se + 1,) * 2, np.uint8))
        return hsv, mask


def _shared(windows: list[Box]) -> list[Box]:
    """Each window, or the union of it and others of its pattern where that union holds
    fewer pixels than they do apart (a far pattern's circles' windows overlap mostly): the
    union is then segmented once for all of them."""
    out = list(windows)
    for i in range(len(out)):
        for j in range(i + 1, len(out)):
            a, b = out[i], out[j]
            union = (min(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), max(a[3], b[3]))
            if _area(union) < _area(a) + _area(b):
                out = [union if w in (a, b) else w for w in out]
    return out


def _area(box: Box) -> int:
    return (box[2] - box[0] + 1) * (box[3] - box[1] + 1)


def _consistent(cand: BlobCandidate, c: DetectedCircle) -> bool:
    """Whether blob `cand` could be circle `c` one step of the robot later: its area within
    `_AREA_RATIO` of the last and each axis within `_AXIS_RATIO` (± `_AXIS_SLACK_PX`)."""
    last = 0.25 * math.pi * c.axes_px[0] * c.axes_px[1]
    if not last / _AREA_RATIO <= cand.blob.area_px <= last * _AREA_RATIO:
        return False
    return all(
        then / _AXIS_RATIO - _AXIS_SLACK_PX <= now <= then * _AXIS_RATIO + _AXIS_SLACK_PX
        for now, then in zip(cand.blob.axes_px, c.axes_px, strict=True)
    )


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
