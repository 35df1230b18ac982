"""`detect(frame, config)`: the whole per-frame pipeline, and tracking between frames.

floorpilot mode works coarse to fine so that the full frame is touched only twice (one
2× reduction, one small HSV pass): candidate regions are found on the half-resolution frame
with lenient thresholds, then each region is segmented, measured and tested at full
resolution. With `previous`, only the regions around the previous frame's circles are
searched first (the WhyCon idea); when that does not find every previous pattern, the full
frame is searched. paper mode runs the published pipeline on the full frame.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import CameraConfig, Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.blobs import (
    BlobCandidate,
    Prefilter,
    RimCut,
    find_blobs,
    find_colour_blobs,
    split_merged,
    split_rows,
)
from floorpilot.vision.check import check_frame
from floorpilot.vision.circles import expected_width_px, reclosed, rings_of
from floorpilot.vision.ellipses import (
    eq17_residual,
)
from floorpilot.vision.group import Grouping, Ring, group_metric, group_paper, images_to_m
from floorpilot.vision.measure import measure_grouping
from floorpilot.vision.partner import find_partners
from floorpilot.vision.result import (
    BlobRejection,
    FrameIssue,
    FrameResult,
    GroupRejection,
    RejectedBlob,
    RejectedGroup,
)
from floorpilot.vision.segment import (
    Thresholds,
    adaptive_thresholds,
    close_mask,
    colour_mask,
    image_noise,
    label_image,
    paper_thresholds,
    thresholds_from,
    to_hsv,
)
from floorpilot.vision.verify import complete_triples, paper_share

__all__ = ["detect"]

Image = NDArray[Any]
Box = tuple[int, int, int, int]  # u0, v0, u1, v1 inclusive


@functools.lru_cache(maxsize=16)
def _camera(cfg: CameraConfig, model: str, size_px: tuple[int, int]) -> CameraModel:
    """The camera model for frames of `size_px`, scaled from the configured resolution."""
    cam = CameraModel.from_config(cfg.model_copy(update={"model": model}))
    w, h = size_px
    if (w, h) == (cam.width_px, cam.height_px):
        return cam
    sx, sy = w / cam.width_px, h / cam.height_px
    return replace(
        cam,
        width_px=w,
        height_px=h,
        fx_px=cam.fx_px * sx,
        fy_px=cam.fy_px * sy,
        cx_px=(cam.cx_px + 0.5) * sx - 0.5,
        cy_px=(cam.cy_px + 0.5) * sy - 0.5,
    )


def detect(
    frame: Any,
    config: Config,
    *,
    previous: FrameResult | None = None,
    colours: Sequence[str] | None = None,
    image: str | None = None,
) -> FrameResult:
    """Every pattern in `frame` (BGR uint8), measured on the floor. Never raises on a bad
    frame: the result then has no patterns and `issue` says why.

    `previous`: the last frame's result, to search around its patterns first (tracking).
    `colours`: only these configured colours (default all), e.g. the route being followed.
    `image`: a name recorded in the result."""
    t0 = time.perf_counter()
    if colours is not None:
        config = _restrict_colours(config, tuple(colours))
    det = config.detector
    issue = check_frame(frame)
    if issue is not FrameIssue.NONE:
        shape = getattr(frame, "shape", (0, 0))
        h = int(shape[0]) if len(shape) > 0 else 0
        w = int(shape[1]) if len(shape) > 1 else 0
        return FrameResult(
            w, h, det.mode, issue=issue, image=image, time_ms=1e3 * (time.perf_counter() - t0)
        )
    h, w = frame.shape[:2]
    try:
        result = _search(frame, config, previous, (w, h))
    except cv2.error as exc:  # an input OpenCV refuses part-way: a value, not a crash
        message = str(exc).strip().splitlines()[-1] if str(exc).strip() else repr(exc)
        result = FrameResult(w, h, det.mode, issue=FrameIssue.INTERNAL_ERROR, error=message)
    return replace(result, image=image, time_ms=1e3 * (time.perf_counter() - t0))


def _search(
    frame: Image, config: Config, previous: FrameResult | None, size: tuple[int, int]
) -> FrameResult:
    if config.detector.mode == "paper":
        return _detect_paper(frame, config, _camera(config.camera, "paper", size))
    camera = _camera(config.camera, config.camera.model, size)
    tracked = None
    if (
        previous is not None
        and previous.patterns
        and previous.issue is FrameIssue.NONE
        and previous.since_full + 1 < config.detector.full_search_every
    ):  # a whole-frame search now and then finds patterns that came into view
        tracked = _detect_tracked(frame, config, camera, previous)
    return tracked if tracked is not None else _detect_floorpilot(frame, config, camera, None)


@functools.lru_cache(maxsize=32)
def _restricted(config: Config, colours: tuple[str, ...]) -> Config:
    unknown = [c for c in colours if c not in config.patterns.colours]
    if unknown:
        allowed = ", ".join(config.patterns.colours)
        raise ValueError(f"colours: {unknown[0]!r} is not configured; allowed: {allowed}")
    kept = {c: config.patterns.colours[c] for c in colours}
    patterns = config.patterns.model_copy(update={"colours": kept})
    return config.model_copy(update={"patterns": patterns})


def _restrict_colours(config: Config, colours: tuple[str, ...]) -> Config:
    try:
        return _restricted(config, colours)
    except TypeError:  # an unhashable config (a mutable colour map): no caching
        return _restricted.__wrapped__(config, colours)


# ---- floorpilot mode ------------------------------------------------------------------------


def _coarse_thresholds(thr: Thresholds, config: Config) -> Thresholds:
    """Lenient thresholds for the half-resolution search: thin far circles are diluted."""
    colours = config.patterns.colours
    values = [c.segment_by == "value" for c in colours.values()]
    s_min = [0 if v else int(s * 0.6) for v, s in zip(values, thr.s_min, strict=True)]
    gates = [
        min(255, int(g * 1.6) + 10) if v else 0 for v, g in zip(values, thr.v_gate, strict=True)
    ]
    return thresholds_from(colours, s_min, gates)


def _coarse_boxes(
    frame: Image, config: Config, camera: CameraModel
) -> tuple[dict[str, list[Box]], Thresholds]:
    """Half-resolution search for regions worth a full-resolution look, per colour. A region
    is kept when its width could be a pattern circle's at its place in the image."""
    small = cv2.resize(frame, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
    hsv = to_hsv(small)
    grain = image_noise(hsv[..., 2])
    thr = adaptive_thresholds(
        hsv[::2, ::2],
        config.patterns.colours,
        noise_v=grain,
        s_max=config.detector.adaptive_s_max,
    )
    coarse = _coarse_thresholds(thr, config)
    labels = label_image(hsv, coarse)
    h, w = frame.shape[:2]
    p = config.patterns
    min_area = max(2, config.detector.t_min_area_px // 8)
    boxes: dict[str, list[Box]] = {}
    for name in thr.names:
        mask = colour_mask(labels, coarse.bit(name))
        if cv2.countNonZero(mask) < min_area:
            continue  # no component could be large enough
        bx, by, bw, bh = cv2.boundingRect(mask)  # label only where this colour is
        n, _, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
            mask[by : by + bh, bx : bx + bw], 8, cv2.CV_32S, cv2.CCL_GRANA
        )
        stats[:, 0] += bx
        stats[:, 1] += by
        keep = np.flatnonzero(stats[1:n, 4] >= min_area) + 1
        if len(keep) == 0:
            continue
        centroids = centroids + np.array([bx, by], np.float64)
        per_m = expected_width_px(np.asarray(2 * centroids[keep] + 0.5, np.float64), camera)
        width = 2.0 * stats[keep, 2]
        ok = (width >= 0.35 * p.small_diameter_m * per_m) & (
            width <= 1.9 * p.large_diameter_m * per_m + 6
        )
        x, y, bw, bh = (stats[keep[ok], j].astype(np.int64) for j in range(4))
        if len(x) == 0:
            continue
        pad = 3 + np.maximum(bw, bh) // 8
        found = np.column_stack(
            [
                np.maximum(0, 2 * (x - pad)),
                np.maximum(0, 2 * (y - pad)),
                np.minimum(w - 1, 2 * (x + bw + pad)),
                np.minimum(h - 1, 2 * (y + bh + pad)),
            ]
        )
        boxes[name] = _merge_boxes([tuple(b) for b in found.tolist()])
    return boxes, thr


def _merge_boxes(boxes: list[Box]) -> list[Box]:
    """Union of overlapping boxes, so no pixel is searched twice for one colour."""
    merged = sorted(boxes)
    changed = True
    while changed:
        changed = False
        out: list[Box] = []
        for b in merged:
            for i, o in enumerate(out):
                if b[0] <= o[2] and o[0] <= b[2] and b[1] <= o[3] and o[1] <= b[3]:
                    out[i] = (min(b[0], o[0]), min(b[1], o[1]), max(b[2], o[2]), max(b[3], o[3]))
                    changed = True
                    break
            else:
                out.append(b)
        merged = out
    return merged


def _size_prefilter(camera: CameraModel, config: Config) -> Prefilter:
    """Drop components whose width cannot be a pattern circle's where they are."""
    p = config.patterns

    def ok(stats: NDArray[np.int32], centroids: NDArray[np.float64]) -> NDArray[np.bool_]:
        per_m = expected_width_px(centroids, camera)
        width = stats[:, 2].astype(np.float64)
        return np.asarray(
            (width >= 0.4 * p.small_diameter_m * per_m - 2)
            & (width <= 1.9 * p.large_diameter_m * per_m + 4)
        )

    return ok


def _regions(boxes: dict[str, list[Box]], size: tuple[int, int]) -> list[Box]:
    """The regions searched at full resolution: unions of overlapping candidate boxes of
    every colour, or the whole frame when they would cover most of it (one pass is cheaper)."""
    w, h = size
    regions = _merge_boxes([b for bs in boxes.values() for b in bs])
    if sum((b[2] - b[0] + 1) * (b[3] - b[1] + 1) for b in regions) > 0.5 * w * h:
        return [(0, 0, w - 1, h - 1)]
    return regions


def _refine(
    frame: Image, boxes: dict[str, list[Box]], thr: Thresholds, config: Config, camera: CameraModel
) -> tuple[dict[str, list[BlobCandidate]], list[RejectedBlob]]:
    """Full-resolution blobs inside the candidate boxes: HSV, labels and one labelling of
    all colours per region."""
    det = config.detector
    h, w = frame.shape[:2]
    regions = _regions(boxes, (w, h))
    every = ((1 << len(thr.names)) - 1) | thr.extra_bits
    colour_boxes = [(thr.bit(name), b) for name, bs in boxes.items() for b in bs]
    prefilter = _size_prefilter(camera, config)
    weak_bits = thr.dark_bits | thr.extra_bits if thr.noisy else 0
    current = tuple(
        255.0 - g if thr.dark_bits & thr.bit(name) else float(s)
        for name, s, g in zip(thr.names, thr.s_min, thr.v_gate, strict=True)
    )
    found: dict[str, list[BlobCandidate]] = {}
    rejected: list[RejectedBlob] = []
    for u0, v0, u1, v1 in regions:
        hsv = to_hsv(frame[v0 : v1 + 1, u0 : u1 + 1])
        labels = label_image(hsv, thr)
        if cv2.countNonZero(labels) < det.t_min_area_px // 2:
            continue  # the coarse candidate was faint clutter: too little ink for any blob
        rim = None
        if det.rim_level > 0 and not thr.noisy:
            rim = RimCut(
                hsv[..., 1],
                cv2.bitwise_not(hsv[..., 2]),
                thr.dark_bits,
                current,
                det.rim_level,
            )
        # only the colours that have a candidate here: ink of another colour (a dark tile
        # beside a red circle) would join its blobs and need splitting off again; a noisy
        # frame keeps them all, as its weak bits join the colour that dominates a blob
        wanted = every
        if not thr.noisy:
            wanted = thr.extra_bits
            for bit, (b0, b1, b2, b3) in colour_boxes:
                if u0 <= b0 and v0 <= b1 and b2 <= u1 and b3 <= v1:
                    wanted |= bit
        if wanted != every:
            labels = cv2.bitwise_and(labels, wanted)  # type: ignore[call-overload]
        kept, rej, _ = find_colour_blobs(
            labels,
            thr.names,
            s_se_px=det.s_se_px,
            t_min_area_px=det.t_min_area_px,
            offset_px=(u0, v0),
            image_size_px=(w, h),
            prefilter=prefilter,
            weak_bits=weak_bits,
            extra_bits=thr.extra_bits,
            rim=rim,
        )
        for c in kept:
            found.setdefault(c.blob.colour, []).append(c)
        rejected.extend(rej)
    return found, rejected


def _detect_floorpilot(
    frame: Image,
    config: Config,
    camera: CameraModel,
    boxes: dict[str, list[Box]] | None,
    thr: Thresholds | None = None,
    known_paths: Sequence[tuple[str, tuple[float, float]]] = (),
) -> FrameResult:
    """`known_paths`: (colour, floor position) of path patterns the previous frame found; a
    pair at one of them is not checked again for a third circle (the whole-frame search,
    every `detector.full_search_every` frames, checks it again)."""
    h, w = frame.shape[:2]
    if boxes is None:
        boxes, thr = _coarse_boxes(frame, config, camera)
    elif thr is None:
        sample = np.ascontiguousarray(frame[::4, ::4])
        thr = adaptive_thresholds(
            to_hsv(sample), config.patterns.colours, s_max=config.detector.adaptive_s_max
        )
    candidates, rejected = _refine(frame, boxes, thr, config, camera)
    groupings: list[Grouping] = []
    rejected_groups: list[RejectedGroup] = []
    t_min = config.detector.t_min_area_px
    lenient: Thresholds | None = None  # for the third-circle check, built once when needed
    for cands in candidates.values():
        unique = _dedupe(cands)
        rings = []
        tested = rings_of(unique, camera, config, noisy=thr.noisy)
        if thr.noisy:
            tested = reclosed(unique, tested, camera, config, (w, h))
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
            by_value = config.patterns.colours[c.blob.colour].segment_by == "value"
            found: list[Ring] = []
            for splitter in (split_merged, split_rows):  # by ink cores, else weakest row
                parts = splitter(c, frame, by_value, (w, h), t_min_area_px=t_min)
                part_rings = rings_of(parts, camera, config, noisy=thr.noisy) if parts else []
                found = [r for r in part_rings if isinstance(r, Ring)]
                if len(found) >= 2:
                    break
            if len(found) >= 2:
                rings.extend(found)
            else:
                rejected.append(RejectedBlob(c.blob, BlobRejection.NOT_ELLIPSE))
        g, rg = group_metric(rings, config.patterns, config.detector, camera)
        # not in a grainy frame: lone floor motifs found a "small circle" in its speckle as
        # often as lone large circles found their own
        lone = [] if thr.noisy else _lone_large(rings, g, config, camera)
        if lone:
            lenient = lenient or _coarse_thresholds(thr, config)
            g += _partnered(lone, g, frame, lenient, config, camera)
        known = [x for x in g if _is_known_path(x, known_paths, config.patterns.spacing_m)]
        fresh = [x for x in g if not any(x is k for k in known)]
        if any(x.kind is PatternKind.PATH and not x.partial for x in fresh):
            lenient = lenient or _coarse_thresholds(thr, config)
            g = known + complete_triples(
                fresh,
                frame,
                lenient,
                config.patterns,
                camera,
                config.detector.min_score,
                paper=(thr.median_v, config.detector.paper_min),
            )
        g, unprinted = _printed(g, known, frame, thr, camera, config.detector.paper_min)
        rg += unprinted
        groupings += g
        rejected_groups += rg
    return _result((w, h), "floorpilot", groupings, rejected, rejected_groups, thr)


_PARTNER_AREA_T = 4.0  # partners are sought where a small circle images under 4 T pixels


def _lone_large(
    rings: list[Ring], groupings: list[Grouping], config: Config, camera: CameraModel
) -> list[Ring]:
    """Large rings in no grouping, far enough away that their small circle could have been
    missed (it would image under `_PARTNER_AREA_T` × T pixels; nearer, segmentation finds
    it, and nearly every partner found was beyond 3 m)."""
    used = {id(r) for g in groupings for r in g.rings}
    least_m = images_to_m(
        config.patterns.small_diameter_m, camera, _PARTNER_AREA_T * config.detector.t_min_area_px
    )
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
) -> list[Grouping]:
    """Patterns of lone large rings whose small circle segmentation missed
    (`partner.find_partners`), grouped and judged like any rings: the two large circles of
    a destination find the same small one, which is taken once (and a small circle that is
    already part of a grouping not at all)."""
    taken = [r.ground_m for g in groupings for r in g.rings]
    reach = config.patterns.small_diameter_m / 2
    smalls: list[Ring] = []
    larges: list[Ring] = []
    pairs = find_partners(
        lone, frame, lenient, config.patterns, camera, config.detector.spacing_tolerance
    )
    for small, large in pairs:
        if any(math.dist(small.ground_m, p) < reach for p in taken):
            continue
        if not any(math.dist(small.ground_m, s.ground_m) < reach for s in smalls):
            smalls.append(small)
        larges.append(large)
    if not smalls:
        return []
    found, _ = group_metric(smalls + larges, config.patterns, config.detector, camera)
    return [x for x in found if x.kind is not PatternKind.HOME]  # a home has one large


def _printed(
    groupings: list[Grouping],
    known: list[Grouping],
    frame: Image,
    thr: Thresholds,
    camera: CameraModel,
    paper_min: float,
) -> tuple[list[Grouping], list[RejectedGroup]]:
    """The groupings with paper round a circle (`verify.paper_share` ≥ `paper_min`), and the
    others rejected as `no_paper`. Paths the previous frame had (`known`) passed already;
    nothing is judged with paper_min 0 or a frame whose median brightness is not measured."""
    if paper_min <= 0 or thr.median_v >= 255:
        return groupings, []
    kept, dropped = [], []
    for g in groupings:
        if any(g is k for k in known) or paper_share(g, frame, thr.median_v, camera) >= paper_min:
            kept.append(g)
        else:
            centroids = tuple(r.blob.centroid_px for r in g.rings)
            dropped.append(RejectedGroup(g.colour, centroids, GroupRejection.NO_PAPER))
    return kept, dropped


def _is_known_path(
    g: Grouping, known: Sequence[tuple[str, tuple[float, float]]], within_m: float
) -> bool:
    if g.kind is not PatternKind.PATH or not known:
        return False
    x, y = g.rings[1].ground_m  # the large circle: `DetectedPattern.position_m`
    return any(c == g.colour and math.hypot(x - px, y - py) <= within_m for c, (px, py) in known)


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


def _detect_tracked(
    frame: Image, config: Config, camera: CameraModel, previous: FrameResult
) -> FrameResult | None:
    """Search around the previous patterns only; None when that loses any of them."""
    h, w = frame.shape[:2]
    boxes: dict[str, list[Box]] = {}
    for p in previous.patterns:
        for c in p.circles:
            u0, v0, u1, v1 = c.bbox_px
            pad = max(_TRACK_PAD_PX, (u1 - u0) // 3, (v1 - v0) // 3)
            boxes.setdefault(p.colour, []).append(
                (max(0, u0 - pad), max(0, v0 - pad), min(w - 1, u1 + pad), min(h - 1, v1 + pad))
            )
    boxes = {k: _merge_boxes(v) for k, v in boxes.items()}
    paths = [(p.colour, p.position_m) for p in previous.patterns if p.kind is PatternKind.PATH]
    result = _detect_floorpilot(frame, config, camera, boxes, previous.thresholds, paths)
    want = sorted((p.kind, p.colour) for p in previous.patterns)
    got = sorted((p.kind, p.colour) for p in result.patterns)
    if got != want or _cut_by_region(result, _regions(boxes, (w, h))):
        return None
    return replace(result, tracked=True, since_full=previous.since_full + 1)


_TRACK_PAD_PX = 16  # tracking: search this far (or a third of its size) round each circle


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


def _result(
    size: tuple[int, int],
    mode: str,
    groupings: list[Grouping],
    rejected: list[RejectedBlob],
    rejected_groups: list[RejectedGroup],
    thr: Thresholds,
) -> FrameResult:
    """Measure the groupings (Step 5) and assemble the frame's result, nearest first."""
    patterns = tuple(sorted((measure_grouping(g) for g in groupings), key=lambda p: p.d_l_m))
    return FrameResult(
        size[0],
        size[1],
        mode,
        patterns,
        rejected_blobs=tuple(rejected),
        rejected_groups=tuple(rejected_groups),
        thresholds=thr,
    )


# ---- paper mode -----------------------------------------------------------------------------


def _detect_paper(frame: Image, config: Config, camera: CameraModel) -> FrameResult:
    det = config.detector
    h, w = frame.shape[:2]
    thr = paper_thresholds(config.patterns.colours)
    labels = label_image(to_hsv(frame), thr)
    groupings: list[Grouping] = []
    rejected: list[RejectedBlob] = []
    rejected_groups: list[RejectedGroup] = []
    for name in thr.names:
        mask = colour_mask(labels, thr.bit(name))
        mask = close_mask(mask, det.s_se_px)
        kept, rej = find_blobs(mask, name, t_min_area_px=det.t_min_area_px)
        rejected += rej
        rings = []
        for c in kept:
            if eq17_residual(c) > det.ellipse_tolerance:
                rejected.append(RejectedBlob(c.blob, BlobRejection.NOT_ELLIPSE))
                continue
            ground = camera.pixel_to_ground([c.blob.centroid_px])
            if not ground.valid[0]:
                rejected.append(RejectedBlob(c.blob, BlobRejection.OFF_FLOOR))
                continue
            gx, gy = ground.xy_m[0]
            rings.append(Ring(c.blob, (float(gx), float(gy)), 0.0, None, 1.0))
        g, rg = group_paper(rings, det, (w, h))
        groupings += g
        rejected_groups += rg
    return _result((w, h), "paper", groupings, rejected, rejected_groups, thr)
