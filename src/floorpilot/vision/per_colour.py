"""floorpilot mode, one colour's blobs to its patterns: rings, groupings, then the checks.

The blobs found twice are dropped, and so are those with no paper round them
(`verify.blob_paper_shares`); each is shape-tested and measured on the floor
(`circles.rings_of`), a non-elliptical blob that may be circles in line is split
(`split`) and its parts tested again, and one a thin bridge joins to the floor's own colour
is opened off it (`blobs.reopen`); the rings are grouped on the floor
(`group.group_metric`); a lone far large ring may find the small circle segmentation
missed (`partner`), a path pair whose line continues in view is checked for the third
circle of a home or destination (`verify.complete_triples`), and every grouping must show
paper round a circle (`verify.paper_share`).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.blobs import (
    BlobCandidate,
    component_crop,
    components,
    measure_component,
    reopen,
)
from floorpilot.vision.circles import expected_width_px, reclosed, retested, rings_of
from floorpilot.vision.group import (
    Grouping,
    PaperShares,
    Ring,
    group_metric,
    images_to_m,
    ungrouped,
)
from floorpilot.vision.mixture import ink_line, remix
from floorpilot.vision.partner import find_partners
from floorpilot.vision.result import BlobRejection, GroupRejection, RejectedBlob, RejectedGroup
from floorpilot.vision.segment import Thresholds
from floorpilot.vision.split import split_merged, split_rows
from floorpilot.vision.tracking import KnownPaths, is_known_path
from floorpilot.vision.verify import (
    blob_paper_shares,
    colour_ink,
    complete_triples,
    cut_circles_fill,
    looks_like_paper,
    on_paper,
    plainly_inked,
    ring_paper_shares,
)

__all__ = ["colour_groupings"]

Image = NDArray[Any]


def colour_groupings(
    cands: list[BlobCandidate],
    frame: Image,
    thr: Thresholds,
    config: Config,
    camera: CameraModel,
    lenient: Callable[[], Thresholds],
    known_paths: KnownPaths = (),
) -> tuple[list[Grouping], list[RejectedBlob], list[RejectedGroup]]:
    """The checked groupings of one colour's blobs `cands`, with the blobs and groupings
    rejected on the way. `lenient()`: the frame's lenient thresholds (the half-resolution
    search's), for the partner search and the third-circle check. `known_paths`: (colour,
    floor position) of path patterns the previous frame found; a pair at one of them is
    not checked again for a third circle."""
    rings, rejected = _rings(cands, frame, thr, config, camera, lenient)
    paper_of = _paper_of(frame, thr, camera, config)
    g, rg = group_metric(rings, config.patterns, config.detector, camera, paper_of)
    lone = _lone_large(rings, g, config, camera, grainy=thr.noisy)
    if lone:
        partnered, turned_down = _partnered(
            lone, g, frame, lenient(), config, camera, paper_of, grainy=thr.noisy
        )
        g += partnered
        rg += turned_down
    known = [x for x in g if is_known_path(x, known_paths, config.patterns.spacing_m)]
    fresh = [x for x in g if not any(x is k for k in known)]
    if any(x.kind is PatternKind.PATH and not x.partial for x in fresh):
        g = known + complete_triples(
            fresh,
            frame,
            lenient(),
            config.patterns,
            camera,
            config.detector.min_score,
            paper=(thr.median_v, config.detector.paper_min),
            mixture_from_m=_small_circle_range_m(config, camera, _PARTNER_AREA_T),
            edge_min_score=config.detector.edge_min_score,
        )
    by_hue = bool(g) and _by_hue(g[0].colour, config)
    colour_s = float(config.patterns.colours[g[0].colour].s_min) if g else 0.0
    g, unprinted = _printed(
        g, known, frame, thr, camera, config.detector.paper_min, by_hue, colour_s
    )
    g, unfilled = _cut_filled(g, known, camera, config.patterns.large_diameter_m / 2, frame)
    rg += unfilled
    rg += unprinted
    return g, rejected + ungrouped(rings, g), rg


def _rings(
    cands: list[BlobCandidate],
    frame: Image,
    thr: Thresholds,
    config: Config,
    camera: CameraModel,
    lenient: Callable[[], Thresholds] | None = None,
) -> tuple[list[Ring], list[RejectedBlob]]:
    """The rings of one colour's blobs (each found once), joined circles split, and the
    blobs rejected. With `lenient()` (the frame's lenient thresholds), a hue colour's thin
    blob sized between the classes is measured again with its faded tips
    (`_faded_major_px`)."""
    h, w = frame.shape[:2]
    t_min = config.detector.t_min_area_px
    rejected: list[RejectedBlob] = []
    unique = _dedupe(cands)
    if config.detector.paper_min > 0 and thr.median_v < 255:
        unique, bare = _on_some_paper(unique, frame, thr.median_v)
        rejected += [RejectedBlob(c.blob, BlobRejection.NO_PAPER) for c in bare]
    rings = []
    faded = None
    # a hue ink's far tips wash out towards the paper's hue; black's lenient mask (by value
    # alone) lengthens a dark floor's tiles and stripes just as well
    if lenient is not None and unique and _by_hue(unique[0].blob.colour, config):
        faded = functools.partial(
            _faded_major_px, frame=frame, lenient=lenient, median_v=thr.median_v
        )
    tested = rings_of(unique, camera, config, noisy=thr.noisy, faded_major_px=faded)
    if thr.noisy:
        tested = reclosed(unique, tested, camera, config, (w, h))
    # a hue colour only: to one segmented by darkness (black) a dark ink of any hue blends
    # with the paper just as well
    if thr.noisy and unique and _by_hue(unique[0].blob.colour, config):
        remixed = functools.partial(remix, frame=frame, image_size_px=(w, h))
        tested = retested(unique, tested, camera, config, remixed, most=_MAX_REMIXES)
    merged: list[BlobCandidate] = []
    for c, ring in zip(unique, tested, strict=True):
        if isinstance(ring, Ring):
            rings.append(ring)
        elif ring is BlobRejection.NOT_ELLIPSE and c.blob.area_px >= 2 * t_min:
            merged.append(c)
        else:
            rejected.append(RejectedBlob(c.blob, ring))
    in_line = _in_line_candidates(merged, camera, config)
    split = {id(c) for c in in_line}
    rejected += [
        RejectedBlob(c.blob, BlobRejection.NOT_ELLIPSE) for c in merged if id(c) not in split
    ]
    for c in in_line:
        # circles in line that blur or the closing joined: split and retry
        found = _split_rings(c, frame, thr.noisy, config, camera, (w, h))
        if found:
            rings.extend(found)
        else:
            rejected.append(RejectedBlob(c.blob, BlobRejection.NOT_ELLIPSE))
    if not thr.noisy:  # (a grainy frame's blobs were closed and opened already)
        rejected, opened = _reopened(rejected, unique, camera, config, (w, h))
        rings += opened
    return rings, rejected


_BARE_MINOR_PX = 6.0  # a blob at least this thick is dropped when no paper shows round it


def _on_some_paper(
    cands: list[BlobCandidate], frame: Image, median_v: float
) -> tuple[list[BlobCandidate], list[BlobCandidate]]:
    """The blobs that may be printed circles, and those that cannot: at least
    `_BARE_MINOR_PX` thick with not one pixel of the ring round them like paper
    (`verify.blob_paper_shares`). A floor's own motif discs of a route colour are dropped
    so before their shape is tested, split or partnered; `verify.on_paper` would reject
    every grouping of them in the end. A thinner, far blob's ring lies in its blur (two
    true far circles 1.2 and 2.7 px high showed no paper round them), and a grouping
    passes on the paper round any of its circles: such blobs are left to that test. In
    the seed-2024 accuracy set (every other frame) no blob of a found pattern this thick
    showed no paper but one floor disc that a misplaced path had taken; 60 % of the
    other blobs in full to medium light, 30 % in dim light and 5 % in the dark did."""
    thick = [c for c in cands if c.blob.axes_px[1] >= _BARE_MINOR_PX]
    if not thick:
        return cands, []
    shares = dict(
        zip(
            map(id, thick), blob_paper_shares([c.blob for c in thick], frame, median_v), strict=True
        )
    )
    bare = [c for c in cands if shares.get(id(c), 1.0) == 0.0]
    if not bare:
        return cands, []
    gone = {id(c) for c in bare}
    return [c for c in cands if id(c) not in gone], bare


def _reopened(
    rejected: list[RejectedBlob],
    cands: list[BlobCandidate],
    camera: CameraModel,
    config: Config,
    size: tuple[int, int],
) -> tuple[list[RejectedBlob], list[Ring]]:
    """The rejections left, and the rings of the whole non-elliptical blobs among them that
    an opening turns into circles (`blobs.reopen`: a circle at its sheet's edge joined to a
    floor of its own colour through a thin bridge). After the split: an opening took the
    thin small circle off a far pair joined along the view, and the path was lost. On three
    seeded accuracy sets: bright recall +0.19 points (two red paths at 1.9 and 2.4 m on a
    reddish wood floor), no other light changed, no more false positives."""
    by_blob = {id(c.blob): c for c in cands}
    kept: list[RejectedBlob] = []
    rings: list[Ring] = []
    for r in rejected:
        c = by_blob.get(id(r.blob)) if r.reason is BlobRejection.NOT_ELLIPSE else None
        part = reopen(c, size) if c is not None and not c.blob.touches_edge else None
        ring = rings_of([part], camera, config)[0] if part is not None else None
        if isinstance(ring, Ring):
            rings.append(ring)
        else:
            kept.append(r)
    return kept, rings


_LONE_MINOR = 0.75  # a large ring split off alone: at least this × a large circle's height there


def _split_rings(
    cand: BlobCandidate,
    frame: Image,
    noisy: bool,
    config: Config,
    camera: CameraModel,
    image_size_px: tuple[int, int],
) -> list[Ring]:
    """The rings of a blob that is circles in line, cut back into them: two or more by its
    ink cores (`split_merged`), else by its weakest row (`split_rows`); else one large ring
    (`_lone_part`) whose other parts each hold under T pixels: a far small circle's ink
    washes out at its tips, and what is left of it beside its large circle is a sliver that
    segmentation alone would drop. The partner search then looks for that small circle
    whole (`partner.find_partners`). [] when no split gives either."""
    by_value = config.patterns.colours[cand.blob.colour].segment_by == "value"
    t_min = config.detector.t_min_area_px
    lone: list[Ring] = []
    for splitter in (split_merged, split_rows):  # by ink cores, else weakest row
        parts = splitter(cand, frame, by_value, image_size_px, t_min_area_px=t_min)
        tested = rings_of(parts, camera, config, noisy=noisy) if parts else []
        found = [r for r in tested if isinstance(r, Ring)]
        if len(found) >= 2:
            return found
        if not lone and len(found) == 1 and _lone_part(found[0], parts, tested, config, camera):
            lone = found
    return lone


def _lone_part(
    ring: Ring,
    parts: list[BlobCandidate],
    tested: list[Ring | BlobRejection],
    config: Config,
    camera: CameraModel,
) -> bool:
    """Whether `ring`, the one ring among a split blob's `parts` (`tested` by
    `rings_of`), is a large circle whose far small one washed out: large, at least
    `_LONE_MINOR` of a large circle's image height where it is (a whole ellipse, not a
    2-px stripe of a floor's tile edge cut from a blob), and every other part under T
    pixels. On three seeded accuracy sets such rings measured 1.2-1.4 of that height
    (blur widens them by a pixel), the one stripe that passed otherwise 0.64."""
    if ring.size is not CircleSize.LARGE:
        return False
    t_min = config.detector.t_min_area_px
    if any(p.blob.area_px >= t_min for p, r in zip(parts, tested, strict=True) if r is not ring):
        return False
    per_m = float(expected_width_px(np.array([ring.blob.centroid_px]), camera)[0])
    # range = fx / per_m: the view's depression is height × per_m / fx
    height_px = config.patterns.large_diameter_m * per_m * camera.height_m * per_m / camera.fx_px
    return ring.blob.axes_px[1] >= _LONE_MINOR * height_px


_FADED_PAD = 0.3  # the tips are sought this share of a blob's width beyond it on each side ...
_FADED_PAD_PX = (2, 3)  # ... plus this many pixels across (u) and along (v) the image
_FADED_COVER = 0.9  # the lenient piece holds at least this share of the blob: it is the blob


def _faded_major_px(
    cand: BlobCandidate, frame: Image, lenient: Callable[[], Thresholds], median_v: float
) -> float | None:
    """The major axis of a thin far blob with the faint tips the frame's threshold cut off:
    the piece of the colour's lenient mask round it that holds the blob, where it ends in
    paper (`verify.looks_like_paper` past its tips: a faded tip blends into the paper, a
    floor's stripe or tile runs into the floor); None where there is no such piece, or it
    reaches the image's edge. The lenient mask is the half-resolution search's, which
    finds the far slivers the full-resolution threshold loses."""
    b = cand.blob
    u0, v0, u1, v1 = b.bbox_px
    h, w = frame.shape[:2]
    pad_u = int(_FADED_PAD * (u1 - u0 + 1)) + _FADED_PAD_PX[0]
    pad_v = _FADED_PAD_PX[1]
    wu0, wv0 = max(0, u0 - pad_u), max(0, v0 - pad_v)
    wu1, wv1 = min(w - 1, u1 + pad_u), min(h - 1, v1 + pad_v)
    crop = np.ascontiguousarray(frame[wv0 : wv1 + 1, wu0 : wu1 + 1])
    ink = colour_ink(lenient(), b.colour)(crop).astype(np.uint8)
    n, labels, stats, _ = components(ink)
    inside = np.zeros(ink.shape, bool)
    inside[v0 - wv0 : v1 - wv0 + 1, u0 - wu0 : u1 - wu0 + 1] = cand.mask > 0
    overlap = np.bincount(labels[inside], minlength=n)
    overlap[0] = 0
    best = int(np.argmax(overlap))
    if best == 0 or overlap[best] < _FADED_COVER * b.area_px:
        return None
    x, y, bw, bh = (int(v) for v in stats[best, :4])
    piece = component_crop(labels, best, x, y, bw, bh)
    whole = measure_component(piece, stats[best], b.colour, (wu0, wv0), (w, h)).blob
    if whole.touches_edge:
        return None
    line = ink_line(frame, whole)  # its paper: the median a few pixels past its tips
    if line is None or not looks_like_paper(line.paper_bgr, median_v):
        return None
    return float(whole.axes_px[0])


_MAX_REMIXES = 4  # a grainy frame's non-elliptical blobs segmented again, per colour, largest first
_PARTNER_AREA_T = 4.0  # partners are sought where a small circle images under 4 T pixels


def _by_hue(colour: str, config: Config) -> bool:
    return config.patterns.colours[colour].segment_by == "hue"


def _small_circle_range_m(config: Config, camera: CameraModel, times_t: float) -> float:
    """The range beyond which a small circle images under `times_t` × T pixels."""
    t_px = times_t * config.detector.t_min_area_px
    return images_to_m(config.patterns.small_diameter_m, camera, t_px)


def _lone_large(
    rings: list[Ring],
    groupings: list[Grouping],
    config: Config,
    camera: CameraModel,
    *,
    grainy: bool = False,
) -> list[Ring]:
    """Large rings in no grouping, far enough away that their small circle could have been
    missed (it would image under `_PARTNER_AREA_T` × T pixels; nearer, segmentation finds
    it, and nearly every partner found was beyond 3 m), or at any range in a `grainy`
    frame: at full gain noise breaks a small circle's blob up even 1.6–2.4 m away (dark
    recall +0.8 to +2.4 points on three seeded accuracy sets, no more false positives)."""
    used = {id(r) for g in groupings for r in g.rings}
    least_m = 0.0 if grainy else _small_circle_range_m(config, camera, _PARTNER_AREA_T)
    return [
        r
        for r in rings
        if r.size is CircleSize.LARGE
        and id(r) not in used
        and not r.blob.touches_edge  # a cut circle is too weak a start
        and math.hypot(*r.ground_m) >= least_m
    ]


def _partnered(
    lone: list[Ring],
    groupings: list[Grouping],
    frame: Image,
    lenient: Thresholds,
    config: Config,
    camera: CameraModel,
    paper_of: PaperShares | None,
    *,
    grainy: bool = False,
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """Patterns of lone large rings whose small circle segmentation missed
    (`partner.find_partners`), grouped and judged like any rings, with the groupings of
    them turned down: the two large circles of a destination find the same small one,
    which is taken once (and a small circle that is already part of a grouping not at
    all). In a `grainy` frame partners are sought only where a small circle images to T
    pixels or more (the pair within that range: `find_partners`), and also by place on
    the spacing circle."""
    taken = [r.ground_m for g in groupings for r in g.rings]
    within_m = math.inf
    if grainy:  # not where a small circle images under T pixels
        within_m = _small_circle_range_m(config, camera, 1.0)
    reach = config.patterns.small_diameter_m / 2
    smalls: list[Ring] = []
    larges: list[Ring] = []
    pairs = find_partners(
        lone,
        frame,
        lenient,
        config.patterns,
        camera,
        config.detector.spacing_tolerance,
        within_m=within_m,
        grainy=grainy,
    )
    for small, large in pairs:
        if any(math.dist(small.ground_m, p) < reach for p in taken):
            continue
        if not any(math.dist(small.ground_m, s.ground_m) < reach for s in smalls):
            smalls.append(small)
        larges.append(large)
    if not smalls:
        return [], []
    found, rejected = group_metric(
        smalls + larges, config.patterns, config.detector, camera, paper_of
    )
    return [x for x in found if x.kind is not PatternKind.HOME], rejected  # a home: one large


def _paper_of(
    frame: Image, thr: Thresholds, camera: CameraModel, config: Config
) -> PaperShares | None:
    """The paper round rings in this frame (`verify.ring_paper_shares`), for the grouping to
    judge whether a triple's circles share a sheet; None where paper is not judged (as in
    `verify.on_paper`: `paper_min` 0, or the frame's median brightness not measured). Each
    ring is taken at least as large as its printed size: a far circle measured small
    (0.037 m for 0.05) put its "paper" ring on its own ink and read as off the sheet."""
    if config.detector.paper_min <= 0 or thr.median_v >= 255:
        return None
    p = config.patterns
    printed_m = {CircleSize.SMALL: p.small_diameter_m / 2, CircleSize.LARGE: p.large_diameter_m / 2}

    def shares(rings: Sequence[Ring]) -> list[float | None]:
        at_least = [
            replace(r, radius_m=max(r.radius_m, printed_m.get(r.size, 0.0))) if r.size else r
            for r in rings
        ]
        return ring_paper_shares(at_least, frame, thr.median_v, camera)

    return shares


def _printed(
    groupings: list[Grouping],
    known: list[Grouping],
    frame: Image,
    thr: Thresholds,
    camera: CameraModel,
    paper_min: float,
    by_hue: bool = False,
    colour_s: float = 0.0,
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """The groupings with paper round a circle (`verify.paper_share` ≥ `paper_min`), and the
    others rejected as `no_paper`; of a colour segmented `by_hue`, in a frame not grainy,
    also those whose large circle shows hardly any of its colour, in chroma or against the
    colour's own S, `colour_s` (`verify.plainly_inked`), as `grey_ink` (in a grainy frame
    chroma noise and casts blur the measure: a true far green circle at 7 lx measured 0.07
    of the median). Paths the previous frame had (`known`) passed already; no paper is
    judged with paper_min 0 or a frame whose median brightness is not measured
    (`verify.on_paper`)."""
    kept, dropped = [], []
    judge_ink = by_hue and not thr.noisy
    for g in groupings:
        reason = None
        if any(g is k for k in known):
            pass
        elif not on_paper(g, frame, camera, thr.median_v, paper_min):
            reason = GroupRejection.NO_PAPER
        elif judge_ink and not plainly_inked(g, frame, thr.median_v, colour_s, thr.noise_v):
            reason = GroupRejection.GREY_INK
        if reason is None:
            kept.append(g)
        else:
            centroids = tuple(r.blob.centroid_px for r in g.rings)
            dropped.append(RejectedGroup(g.colour, centroids, reason))
    return kept, dropped


def _cut_filled(
    groupings: list[Grouping],
    known: list[Grouping],
    camera: CameraModel,
    large_radius_m: float,
    frame: Image,
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """The groupings whose large circles cut by the image edge fill their place
    (`verify.cut_circles_fill`), and the others rejected as `cut_unfilled`. Paths the
    previous frame had (`known`) passed already."""
    h, w = frame.shape[:2]
    kept, dropped = [], []
    for g in groupings:
        if any(g is k for k in known) or cut_circles_fill(g, camera, large_radius_m, (w, h)):
            kept.append(g)
        else:
            centroids = tuple(r.blob.centroid_px for r in g.rings)
            dropped.append(RejectedGroup(g.colour, centroids, GroupRejection.CUT_UNFILLED))
    return kept, dropped


def _in_line_candidates(
    merged: list[BlobCandidate], camera: CameraModel, config: Config
) -> list[BlobCandidate]:
    """The non-elliptical blobs worth splitting: about one circle wide where they are (circles
    joined along the line of sight) and taller than one circle could be. Clutter that is
    merely irregular is left alone, so the split costs nothing on most frames."""
    if not merged:
        return []
    p = config.patterns
    centroids = np.array([c.blob.centroid_px for c in merged])
    per_m = expected_width_px(centroids, camera)
    out = []
    for c, k in zip(merged, per_m, strict=True):
        u0, v0, u1, v1 = c.blob.bbox_px
        width, height = u1 - u0 + 1, v1 - v0 + 1
        if not np.isfinite(k):
            continue
        one_circle_height = width * camera.height_m * k / camera.fx_px  # width · sin(depression)
        if (
            0.5 * p.small_diameter_m * k <= width <= 1.3 * p.large_diameter_m * k + 4
            and height >= 1.4 * one_circle_height
        ):
            out.append(c)
    return out


def _dedupe(cands: list[BlobCandidate]) -> list[BlobCandidate]:
    """The blobs in order, less any within 1 px of one kept before it (found twice): kept
    centroids sit in 1-px cells, so only the 9 cells round a blob need comparing."""
    out: list[BlobCandidate] = []
    cells: dict[tuple[int, int], list[tuple[float, float]]] = {}
    for c in cands:
        cu, cv = c.blob.centroid_px
        iu, iv = math.floor(cu), math.floor(cv)
        near = [
            p for du in (-1, 0, 1) for dv in (-1, 0, 1) for p in cells.get((iu + du, iv + dv), ())
        ]
        if all(math.hypot(cu - pu, cv - pv) > 1.0 for pu, pv in near):
            out.append(c)
            cells.setdefault((iu, iv), []).append((cu, cv))
    return out
