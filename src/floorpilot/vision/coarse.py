"""floorpilot mode, coarse to fine: candidate regions on the half-resolution frame, then the
full-resolution blobs inside them.

The half-resolution search uses lenient thresholds (thin far circles are diluted there) and
labels each colour only inside the bounding box of its pixels; a candidate is kept where its
width could be a pattern circle's at its place in the image, or where its rim cut leaves a
part that could be (a far home or destination seen at an angle, or a circle and a rug of its
colour, join into one piece there). The candidates' boxes are merged into regions, each
segmented and labelled once at full resolution.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config, PatternsConfig
from floorpilot.geometry.camera import CameraModel
from floorpilot.vision.blobs import (
    BlobCandidate,
    Prefilter,
    RimCut,
    component_crop,
    components,
    find_colour_blobs,
)
from floorpilot.vision.circles import expected_width_px
from floorpilot.vision.result import RejectedBlob
from floorpilot.vision.segment import (
    Thresholds,
    adaptive_thresholds,
    image_noise,
    label_image,
    subsampled,
    thresholds_from,
    to_hsv,
)

__all__ = [
    "Box",
    "coarse_boxes",
    "coarse_thresholds",
    "merge_boxes",
    "refine",
    "search_regions",
    "size_prefilter",
]

Image = NDArray[Any]
Box = tuple[int, int, int, int]  # u0, v0, u1, v1 inclusive


def coarse_thresholds(thr: Thresholds, config: Config) -> Thresholds:
    """Lenient thresholds for the half-resolution search: thin far circles are diluted."""
    colours = config.patterns.colours
    values = [c.segment_by == "value" for c in colours.values()]
    s_min = [0 if v else int(s * 0.6) for v, s in zip(values, thr.s_min, strict=True)]
    gates = [
        min(255, int(g * 1.6) + 10) if v else 0 for v, g in zip(values, thr.v_gate, strict=True)
    ]
    return thresholds_from(colours, s_min, gates)


def coarse_boxes(
    frame: Image, config: Config, camera: CameraModel, *, min_grain_v: float = 0.0
) -> tuple[dict[str, list[Box]], Thresholds]:
    """Half-resolution search for regions worth a full-resolution look, per colour. A region
    is kept when its width could be a pattern circle's at its place in the image; one too
    wide is kept whole where its cut at its own rim level (`RimCut`, as at full resolution;
    not in a grainy frame) leaves a part that could be: the full-resolution search cuts it
    again, and a box round the part alone cut short a circle still joined to a rug there.
    The frame's grain (`image_noise`, measured here) is taken as at least `min_grain_v`."""
    small = cv2.resize(frame, None, fx=0.5, fy=0.5, interpolation=cv2.INTER_AREA)
    hsv = to_hsv(small)
    grain = max(image_noise(hsv[..., 2]), min_grain_v)
    thr = adaptive_thresholds(
        subsampled(hsv, 2),
        config.patterns.colours,
        noise_v=grain,
        s_max=config.detector.adaptive_s_max,
    )
    coarse = coarse_thresholds(thr, config)
    labels = label_image(hsv, coarse)
    rim = None  # as at full resolution: a component too wide is cut at its own rim level
    if config.detector.rim_level > 0 and not thr.noisy:
        rim = RimCut(
            hsv[..., 1], hsv[..., 2], coarse.dark_bits, coarse.strengths, config.detector.rim_level
        )
    h, w = frame.shape[:2]
    p = config.patterns
    min_area = max(2, config.detector.t_min_area_px // 8)
    boxes: dict[str, list[Box]] = {}
    for name in thr.names:
        # the colour's bit itself, not a 0/255 mask: counting, bounding and labelling read
        # only which pixels are non-zero, and an AND is a seventh of a table lookup's time
        mask = cv2.bitwise_and(labels, coarse.bit(name))  # type: ignore[call-overload]
        if cv2.countNonZero(mask) < min_area:
            continue  # no component could be large enough
        bx, by, bw, bh = cv2.boundingRect(mask)  # label only where this colour is
        n, labels_cc, stats, centroids = components(mask[by : by + bh, bx : bx + bw])
        stats[:, 0] += bx
        stats[:, 1] += by
        keep = np.flatnonzero(stats[1:n, 4] >= min_area) + 1
        if len(keep) == 0:
            continue
        centroids = centroids + np.array([bx, by], np.float64)
        per_m = expected_width_px(np.asarray(2 * centroids[keep] + 0.5, np.float64), camera)
        width = 2.0 * stats[keep, 2]
        lo, hi = _circle_widths_px(per_m, p)
        ok = (width >= lo) & (width <= hi)
        rows = stats[keep[ok]]
        if rim is not None and np.any(width > hi):
            k = thr.names.index(name)
            parted = [
                i
                for i in keep[width > hi].tolist()
                if _parts_a_circle(rim, labels_cc, stats, i, (bx, by), k, min_area, camera, config)
            ]
            rows = np.vstack([rows, stats[parted]])
        x, y, bw, bh = (rows[:, j].astype(np.int64) for j in range(4))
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
        boxes[name] = merge_boxes([tuple(b) for b in found.tolist()])
    return boxes, thr


def _parts_a_circle(
    rim: RimCut,
    labels: Image,
    stats: NDArray[np.int32],
    i: int,
    offset: tuple[int, int],
    k: int,
    min_area: int,
    camera: CameraModel,
    config: Config,
) -> bool:
    """Whether the rim cut (`RimCut.parts`, colour `k`) of component `i` of the labelled
    crop `labels` (at `offset`; `stats` in half-resolution pixels), too wide for a circle,
    leaves a part as wide as a pattern circle could be where it is. The lenient, blurrier
    half-resolution mask joins a far home or destination seen at an angle, or a circle and
    a rug of its colour beside its sheet, into one such piece."""
    x, y, w, h = (int(v) for v in stats[i, :4])
    u0, v0 = x - offset[0], y - offset[1]
    comp = component_crop(labels, i, u0, v0, w, h)
    parts = rim.parts(comp, x, y, k, min_area)
    if not parts:
        return False
    rows = np.array([row for _, row in parts])
    centres = rows[:, :2] + rows[:, 2:4] / 2.0
    per_m = expected_width_px(np.asarray(2 * centres + 0.5, np.float64), camera)
    width = 2.0 * rows[:, 2]
    lo, hi = _circle_widths_px(per_m, config.patterns)
    return bool(np.any((width >= lo) & (width <= hi)))


def _circle_widths_px(
    per_m: NDArray[np.float64], patterns: PatternsConfig
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The least and greatest width (full-resolution pixels, lenient) of a pattern circle's
    candidate at `per_m` pixels per metre across the view."""
    return 0.35 * patterns.small_diameter_m * per_m, 1.9 * patterns.large_diameter_m * per_m + 6


def merge_boxes(boxes: list[Box]) -> list[Box]:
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


_FEW_COMPONENTS = 16  # up to this many components are judged in plain floats


def size_prefilter(camera: CameraModel, config: Config) -> Prefilter:
    """Drop components whose width cannot be a pattern circle's where they are."""
    p = config.patterns
    lo_per_m, hi_per_m = 0.4 * p.small_diameter_m, 1.9 * p.large_diameter_m

    def ok(stats: NDArray[np.int32], centroids: NDArray[np.float64]) -> NDArray[np.bool_]:
        per_m = expected_width_px(centroids, camera)
        if len(per_m) <= _FEW_COMPONENTS:  # the same comparisons in plain floats
            pairs = zip(stats[:, 2].tolist(), per_m.tolist(), strict=True)
            return np.array([lo_per_m * k - 2 <= w <= hi_per_m * k + 4 for w, k in pairs], bool)
        width = stats[:, 2].astype(np.float64)
        return np.asarray((width >= lo_per_m * per_m - 2) & (width <= hi_per_m * per_m + 4))

    return ok


def search_regions(boxes: dict[str, list[Box]], size: tuple[int, int]) -> list[Box]:
    """The regions searched at full resolution: unions of overlapping candidate boxes of
    every colour, or the whole frame when they would cover most of it (one pass is cheaper)."""
    w, h = size
    regions = merge_boxes([b for bs in boxes.values() for b in bs])
    if sum((b[2] - b[0] + 1) * (b[3] - b[1] + 1) for b in regions) > 0.5 * w * h:
        return [(0, 0, w - 1, h - 1)]
    return regions


def refine(
    frame: Image, boxes: dict[str, list[Box]], thr: Thresholds, config: Config, camera: CameraModel
) -> tuple[dict[str, list[BlobCandidate]], list[RejectedBlob]]:
    """Full-resolution blobs inside the candidate boxes: HSV, labels and one labelling of
    all colours per region."""
    det = config.detector
    h, w = frame.shape[:2]
    regions = search_regions(boxes, (w, h))
    every = ((1 << len(thr.names)) - 1) | thr.extra_bits
    colour_boxes = [(thr.bit(name), b) for name, bs in boxes.items() for b in bs]
    prefilter = size_prefilter(camera, config)
    weak_bits = thr.dark_bits | thr.extra_bits if thr.noisy else 0
    current = thr.strengths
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
                hsv[..., 2],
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
