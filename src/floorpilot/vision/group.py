"""Step 3 (i)–(v): group circles into patterns and recognise path, home and destination.

Two ways, one per `detector.mode`:

* `group_metric` (floorpilot): circles carry their floor centre and radius class; a path
  pattern is a small and a large circle one pattern spacing apart on the floor, home is
  small–large–small and destination large–small–large in line at that spacing. Every
  possible grouping is scored and the best consistent set is kept (triples before pairs, no
  circle in two patterns), so a home is never also read as a path pattern. A pair whose
  would-be third circle falls outside the image may be a cut-off home or destination: its
  score is halved. Direction is decided on the floor: outbound when the small circle is
  nearer than the large one.
* `group_paper` (paper): pixel thresholds Dp_max = V_R/n, LD_max = H_R/n between centroids,
  the size-difference test R_m = M_L − M_S ≥ R·M_L on major axes, home/destination as two
  pairs sharing a circle, and the image-row forward test (the small circle lower in the
  image is nearer: outbound).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from floorpilot.config import DetectorConfig, PatternsConfig
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import circle_image, circle_image_bounds
from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.result import (
    Blob,
    BlobRejection,
    GroupRejection,
    RejectedBlob,
    RejectedGroup,
)

__all__ = [
    "CIRCLE_SIZES",
    "Grouping",
    "PaperShares",
    "Ring",
    "group_metric",
    "group_paper",
    "known_score",
    "least_score",
    "least_score_of",
    "ungrouped",
]


@dataclass(frozen=True)
class Ring:
    """A circle candidate: its blob, floor centre and radius, and (metric mode) size class."""

    blob: Blob
    ground_m: tuple[float, float]
    radius_m: float
    size: CircleSize | None
    fit: float  # 0–1


@dataclass(frozen=True)
class Grouping:
    """A recognised pattern before measures: kind, its rings tail to head, direction, score."""

    kind: PatternKind
    colour: str
    rings: tuple[Ring, ...]
    direction: Travel | None
    score: float
    partial: bool = False  # a pair whose line runs out of the image (see DetectedPattern)


_TRIPLE_BONUS = 1.5


def _dist(a: Ring, b: Ring) -> float:
    return math.hypot(a.ground_m[0] - b.ground_m[0], a.ground_m[1] - b.ground_m[1])


def _range(r: Ring) -> float:
    return math.hypot(*r.ground_m)


def _spacing_score(d: float, spacing: float, tol: float) -> float:
    return math.exp(-(((d - spacing) / (tol * spacing)) ** 2))


def _size_score(r: Ring, patterns: PatternsConfig) -> float:
    """How well the ring's floor radius matches its size class (1 exact, falling off by 25 %)."""
    d = patterns.large_diameter_m if r.size is CircleSize.LARGE else patterns.small_diameter_m
    return math.exp(-(((r.radius_m - d / 2) / (0.25 * d / 2)) ** 2))


def _in_line(a: Ring, m: Ring, b: Ring) -> bool:
    """Whether a and b lie on opposite sides of m, in line on the floor (within about 20°)."""
    va = np.subtract(a.ground_m, m.ground_m)
    vb = np.subtract(b.ground_m, m.ground_m)
    return float(np.dot(va, vb) / (np.linalg.norm(va) * np.linalg.norm(vb))) <= -0.94


def _triple_score(a: Ring, m: Ring, b: Ring, patterns: PatternsConfig, tol: float) -> float:
    """Score of a home or destination a–m–b: spacings, shape fits and sizes, geometric mean."""
    sp = patterns.spacing_m
    product = (
        _spacing_score(_dist(a, m), sp, tol)
        * _spacing_score(_dist(b, m), sp, tol)
        * a.fit
        * m.fit
        * b.fit
        * _size_score(a, patterns)
        * _size_score(m, patterns)
        * _size_score(b, patterns)
    )
    return float(product ** (1 / 3))


def _pair_score(small: Ring, large: Ring, patterns: PatternsConfig, tol: float) -> float:
    """Score of a path pair (before a partial pair's discount): spacing, fits and sizes."""
    sizes = _size_score(small, patterns) * _size_score(large, patterns)
    d = _dist(small, large)
    product = _spacing_score(d, patterns.spacing_m, tol) * small.fit * large.fit * sizes
    return float(product**0.5)


_PARTIAL_DISCOUNT = 0.8  # a pair that could be a home or destination cut off by the view


def known_score(
    kind: PatternKind,
    rings: tuple[Ring, ...],
    patterns: PatternsConfig,
    detector: DetectorConfig,
    partial: bool = False,
) -> float | None:
    """The score `group_metric` gives rings already known to be a pattern of `kind` (path:
    small, large; home, destination: tail, middle, head), or None when they no longer pass
    its tests (size classes, spacing, line, size difference, least score)."""
    sp, tol = patterns.spacing_m, detector.spacing_tolerance
    want = CIRCLE_SIZES[kind]
    if len(rings) != len(want) or any(r.size is not z for r, z in zip(rings, want, strict=True)):
        return None
    if any(abs(_dist(a, b) - sp) > tol * sp for a, b in itertools.pairwise(rings)):
        return None
    if not all(_sizes_differ(a, b, patterns) for a, b in itertools.pairwise(rings)):
        return None
    if kind is PatternKind.PATH:
        score = _pair_score(rings[0], rings[1], patterns, tol)
        score *= _PARTIAL_DISCOUNT if partial else 1.0
    elif _in_line(rings[0], rings[1], rings[2]):
        score = _triple_score(rings[0], rings[1], rings[2], patterns, tol)
    else:
        return None
    return score if score >= least_score(rings, detector) else None


def least_score(rings: Sequence[Ring], detector: DetectorConfig) -> float:
    """The least score of a pattern of `rings`: `detector.min_score`, or
    `detector.edge_min_score` where one of them is cut by the image border (its floor
    circle measured from part of its outline: a black checker tile or clutter at the border
    made a path's large circle with another blob one spacing away)."""
    return least_score_of(rings, detector.min_score, detector.edge_min_score)


def least_score_of(rings: Sequence[Ring], min_score: float, edge_min_score: float) -> float:
    """`least_score` from the two scores: `edge_min_score` (at least `min_score`) where one
    of `rings` is cut by the image border, else `min_score`."""
    if any(r.blob.touches_edge for r in rings):
        return max(min_score, edge_min_score)
    return min_score


# each kind's circles tail to head (a grouping's rings, a detected pattern's circles)
CIRCLE_SIZES = {
    PatternKind.PATH: (CircleSize.SMALL, CircleSize.LARGE),
    PatternKind.HOME: (CircleSize.SMALL, CircleSize.LARGE, CircleSize.SMALL),
    PatternKind.DESTINATION: (CircleSize.LARGE, CircleSize.SMALL, CircleSize.LARGE),
}


_RATIO_FLOOR = 0.65  # least large/small floor radius ratio, as a share of the printed one


def _sizes_differ(a: Ring, b: Ring, patterns: PatternsConfig) -> bool:
    """Whether a small and a large ring (either order) differ in floor radius as a pattern's
    circles do. Floor motif discs sized between the two (one read as small, the next as
    large) made phantom paths at a 1.2–1.3 ratio; real pairs measure 1.36 and more of 2."""
    small, large = (a, b) if a.size is CircleSize.SMALL else (b, a)
    nominal = patterns.large_diameter_m / patterns.small_diameter_m
    return large.radius_m >= _RATIO_FLOOR * nominal * small.radius_m


def _third_seen(a: Ring, b: Ring, diameter_m: float, camera: CameraModel, least_px: float) -> bool:
    """Would a circle of `diameter_m` continuing the line a → b (one spacing beyond b) be
    wholly in the image, and image to at least `least_px` pixels? Only then can the frame
    tell whether it is there (`verify.third_circle` judges whole circles only; segmentation
    keeps no blob under T)."""
    x = 2 * b.ground_m[0] - a.ground_m[0]
    y = 2 * b.ground_m[1] - a.ground_m[1]
    bounds = circle_image_bounds(camera, x, diameter_m, y)  # most cases, without projecting
    if bounds is not None:
        if bounds.off_view or bounds.area_px_max < least_px:
            return False
        if bounds.in_view and bounds.area_px_min >= least_px:
            return True
    img = circle_image(camera, x, diameter_m, y, rim_points=32)  # one projection
    return img.fully_in_view and img.area_px >= least_px


def images_to_m(diameter_m: float, camera: CameraModel, area_px: float) -> float:
    """About the range where a floor circle of `diameter_m` images to `area_px` pixels:
    π r² fx fy h / d³ (a disc seen from height h at range d ≫ h)."""
    r = diameter_m / 2
    return float(
        (math.pi * r * r * camera.fx_px * camera.fy_px * camera.height_m / area_px) ** (1 / 3)
    )


# the share of paper round each of some rings (None: not enough of it in view), e.g.
# `verify.ring_paper_shares` bound to a frame
PaperShares = Callable[[Sequence[Ring]], list[float | None]]
_OFF_SHEET = 0.1  # a circle with under this share of paper round it, in a triple ...
_ON_SHEET = 0.5  # ... with a circle showing this much, is not on that pattern's sheet


def _off_sheet(shares: list[float | None]) -> bool:
    """Whether one circle of a triple shows (almost) none of the paper another one shows
    plenty of. A pattern's circles are printed on one sheet: a tile's motif disc on each side
    of a path pattern's large circle, across the view, made a "home" that beat the true pair
    (all seven such false homes in the accuracy sets, and none of 810 true triples, had one
    circle under 0.1 beside one over 0.5; pairs are not judged so, as a far small circle's
    ring lies within its blur)."""
    seen = [s for s in shares if s is not None]
    return bool(seen) and min(seen) < _OFF_SHEET and max(seen) >= _ON_SHEET


def group_metric(
    rings: list[Ring],
    patterns: PatternsConfig,
    detector: DetectorConfig,
    camera: CameraModel,
    paper_of: PaperShares | None = None,
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """Metric grouping of one colour's rings (all of `rings` share a colour). With
    `paper_of`, a triple with a circle off the others' sheet (`_off_sheet`) is rejected."""
    if not rings:
        return [], []
    colour = rings[0].blob.colour
    sp, tol = patterns.spacing_m, detector.spacing_tolerance
    small = [r for r in rings if r.size is CircleSize.SMALL]
    large = [r for r in rings if r.size is CircleSize.LARGE]
    cands: list[tuple[int, float, Grouping]] = []
    rejected: list[RejectedGroup] = []

    def reject(members: tuple[Ring, ...], reason: GroupRejection) -> None:
        rejected.append(RejectedGroup(colour, tuple(m.blob.centroid_px for m in members), reason))

    def near(d: float) -> bool:
        return abs(d - sp) <= tol * sp

    for middle, ends, kind in (
        (large, small, PatternKind.HOME),
        (small, large, PatternKind.DESTINATION),
    ):
        for m in middle:
            partners = [e for e in ends if near(_dist(e, m))]
            for a, b in itertools.combinations(partners, 2):
                if not _in_line(a, m, b):
                    reject((a, m, b), GroupRejection.NOT_IN_LINE)
                    continue
                if not (_sizes_differ(a, m, patterns) and _sizes_differ(b, m, patterns)):
                    reject((a, m, b), GroupRejection.SIZES)
                    continue
                if paper_of is not None and _off_sheet(paper_of((a, m, b))):
                    reject((a, m, b), GroupRejection.OFF_SHEET)
                    continue
                s = _triple_score(a, m, b, patterns, tol)
                tail, head = (a, b) if _range(a) <= _range(b) else (b, a)
                cands.append((3, s, Grouping(kind, colour, (tail, m, head), None, s)))
    for s_ring, l_ring in itertools.product(small, large):
        d = _dist(s_ring, l_ring)
        if not near(d):
            if abs(d - sp) <= 2 * tol * sp:
                reject((s_ring, l_ring), GroupRejection.SPACING)
            continue
        if not _sizes_differ(s_ring, l_ring, patterns):
            reject((s_ring, l_ring), GroupRejection.SIZES)
            continue
        score = _pair_score(s_ring, l_ring, patterns, tol)
        t_px = detector.t_min_area_px
        partial = not (
            _third_seen(s_ring, l_ring, patterns.small_diameter_m, camera, t_px)  # home's
            and _third_seen(l_ring, s_ring, patterns.large_diameter_m, camera, t_px)  # dest.
        )
        if partial:
            score *= _PARTIAL_DISCOUNT  # a home or destination's third circle may be out of view
        direction = Travel.OUTBOUND if _range(s_ring) < _range(l_ring) else Travel.INBOUND
        path = Grouping(PatternKind.PATH, colour, (s_ring, l_ring), direction, score, partial)
        cands.append((2, score, path))
    for a, b in itertools.combinations(rings, 2):  # same sizes at pattern spacing
        if a.size is b.size and near(_dist(a, b)):
            reject((a, b), GroupRejection.SIZES)
    far = _too_far(small, patterns, camera, detector.t_min_area_px / 2)
    for c in cands:
        if any(id(r) in far for r in c[2].rings):
            reject(c[2].rings, GroupRejection.TOO_FAR)
        elif c[1] < least_score(c[2].rings, detector):
            reject(c[2].rings, GroupRejection.LOW_SCORE)  # clutter that happens to line up
    kept = [
        c
        for c in cands
        if c[1] >= least_score(c[2].rings, detector) and not far & {id(r) for r in c[2].rings}
    ]
    return _select(kept, rejected)


def _too_far(
    small: list[Ring], patterns: PatternsConfig, camera: CameraModel, least_px: float
) -> set[int]:
    """The small rings (ids) so far away that a small circle there would image under
    `least_px` pixels: segmentation keeps no blob under T, so a blob found there that is big
    enough is not that circle (clutter, or blur of something larger)."""
    # only rings beyond 0.7 of the range where a small circle images to about `least_px`
    # need projecting
    d = patterns.small_diameter_m
    d_least = images_to_m(d, camera, least_px)
    return {
        id(ring)
        for ring in small
        if _range(ring) >= 0.7 * d_least and _images_under(ring.ground_m, d, camera, least_px)
    }


def _images_under(
    centre_m: tuple[float, float], diameter_m: float, camera: CameraModel, least_px: float
) -> bool:
    """Whether a floor circle there images under `least_px` pixels (`circle_image` with 32
    rim points, decided without projecting them where its bounds tell)."""
    x, y = centre_m
    bounds = circle_image_bounds(camera, x, diameter_m, y)
    if bounds is not None:
        if bounds.area_px_max < least_px:
            return True
        if bounds.area_px_min >= least_px:
            return False
    return circle_image(camera, x, diameter_m, y, rim_points=32).area_px < least_px


def _select(
    cands: list[tuple[int, float, Grouping]], rejected: list[RejectedGroup]
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """Best consistent set by score, no ring used twice. A triple (home, destination) counts
    `_TRIPLE_BONUS` times its score, so a whole one beats the pairs inside it, while three
    circles that only roughly fit (a pattern's circle and two of the floor's own motif discs)
    lose to a pair that fits well."""
    used: set[int] = set()
    chosen: list[Grouping] = []
    ranked = sorted(cands, key=lambda c: c[1] * (_TRIPLE_BONUS if c[0] == 3 else 1.0), reverse=True)
    for _, _, g in ranked:
        ids = {id(r) for r in g.rings}
        if ids & used:
            rejected.append(
                RejectedGroup(
                    g.colour, tuple(r.blob.centroid_px for r in g.rings), GroupRejection.CONFLICT
                )
            )
            continue
        used |= ids
        chosen.append(g)
    return chosen, rejected


def group_paper(
    rings: list[Ring], detector: DetectorConfig, image_size_px: tuple[int, int]
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """The paper's Step 3 on one colour's rings, in pixel space."""
    if not rings:
        return [], []
    colour = rings[0].blob.colour
    width, height = image_size_px
    dp_max, ld_max = height / detector.n_max_pairs, width / detector.n_max_pairs
    pairs: list[tuple[Ring, Ring]] = []  # (small, large)
    rejected: list[RejectedGroup] = []
    for a, b in itertools.combinations(rings, 2):
        (ua, va), (ub, vb) = a.blob.centroid_px, b.blob.centroid_px
        if abs(va - vb) >= dp_max or abs(ua - ub) >= ld_max:
            continue
        s, lg = (a, b) if a.blob.axes_px[0] < b.blob.axes_px[0] else (b, a)
        m_l, m_s = lg.blob.axes_px[0], s.blob.axes_px[0]
        if m_l - m_s < detector.r_ratio * m_l:  # Step 3 (iii): similar sizes removed
            rejected.append(
                RejectedGroup(
                    colour, (s.blob.centroid_px, lg.blob.centroid_px), GroupRejection.SIZES
                )
            )
            continue
        pairs.append((s, lg))
    return _select_paper(pairs, colour, rejected)


_MAX_CONFLICTS = 64  # paper mode: groupings passed over for a shared circle, reported per colour


def _select_paper(
    pairs: list[tuple[Ring, Ring]], colour: str, rejected: list[RejectedGroup]
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """Step 3 (iv)–(v) and the choice: two pairs that share their small circle make a
    destination (large–small–large), two that share their large one a home, in the order of
    the pairs; then each pair is a path (the image-row forward test). As `_select` ranks
    them (every paper grouping scores 1, a triple counts `_TRIPLE_BONUS`), each is taken
    unless it shares a circle with one taken before. Only the pairs that share a circle are
    combined, and a pair's other triples are passed over once one of its circles is taken:
    a dark frame's floor noise made 274 black rings at 1920 × 1080 and 771,000 triples,
    every one of them built, ranked and reported as a conflict (5-39 s a frame). The
    first `_MAX_CONFLICTS` conflicts are reported."""
    by_small: dict[int, list[int]] = {}
    by_large: dict[int, list[int]] = {}
    for k, (s, lg) in enumerate(pairs):
        by_small.setdefault(id(s), []).append(k)
        by_large.setdefault(id(lg), []).append(k)
    used: set[int] = set()
    chosen: list[Grouping] = []
    reported = 0

    def take(g: Grouping) -> None:
        nonlocal reported
        ids = {id(r) for r in g.rings}
        if ids.isdisjoint(used):
            used.update(ids)
            chosen.append(g)
        elif reported < _MAX_CONFLICTS:
            centroids = tuple(r.blob.centroid_px for r in g.rings)
            rejected.append(RejectedGroup(colour, centroids, GroupRejection.CONFLICT))
            reported += 1

    for i, p in enumerate(pairs):
        later = sorted(j for j in by_small[id(p[0])] + by_large[id(p[1])] if j > i)
        for j in later:
            if reported >= _MAX_CONFLICTS and not used.isdisjoint((id(p[0]), id(p[1]))):
                break  # every later triple of this pair is a conflict, no longer reported
            q = pairs[j]
            if p[0] is q[0]:  # shared small: large–small–large
                ends = sorted((p[1], q[1]), key=lambda r: -r.blob.centroid_px[1])
                take(Grouping(PatternKind.DESTINATION, colour, (ends[0], p[0], ends[1]), None, 1.0))
            else:  # shared large: small–large–small
                ends = sorted((p[0], q[0]), key=lambda r: -r.blob.centroid_px[1])
                take(Grouping(PatternKind.HOME, colour, (ends[0], p[1], ends[1]), None, 1.0))
    for s, lg in pairs:  # Step 3 (v): the image-row forward test
        direction = (
            Travel.OUTBOUND if lg.blob.centroid_px[1] < s.blob.centroid_px[1] else Travel.INBOUND
        )
        take(Grouping(PatternKind.PATH, colour, (s, lg), direction, 1.0))
    return chosen, rejected


def ungrouped(rings: Sequence[Ring], groupings: Sequence[Grouping]) -> list[RejectedBlob]:
    """The rings of no grouping in `groupings`, rejected as `ungrouped` (either mode): a
    lone far large circle whose small one the partner search did not find, a circle of a
    grouping the checks turned down, a floor's disc of the colour."""
    used = {id(r.blob) for g in groupings for r in g.rings}
    return [RejectedBlob(r.blob, BlobRejection.UNGROUPED) for r in rings if id(r.blob) not in used]
