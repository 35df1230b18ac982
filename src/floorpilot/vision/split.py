"""Joined circles: cutting a blob that is two or three touching circles back into them.

Far circles in line with the view (a path pattern or a home/destination seen end-on) are a few
pixels apart, and blur or JPEG's half-resolution chroma can join them into one blob. The ink is
stronger in the circles than in the bled seam: `split_merged` seeds a watershed from the blob's
strongest pixels; `split_rows` cuts a far pair of flat ellipses at its weakest row.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.vision.blobs import BlobCandidate, components, measure_component
from floorpilot.vision.segment import to_hsv

__all__ = ["split_merged", "split_rows"]

Image = NDArray[Any]


def split_merged(
    cand: BlobCandidate,
    frame: Image,
    by_value: bool,
    image_size_px: tuple[int, int],
    *,
    t_min_area_px: int,
    max_parts: int = 3,
) -> list[BlobCandidate]:
    """The circles of a blob that is several touching ones (far circles in line, joined by
    blur or JPEG's half-resolution chroma across the paper between them).

    The ink is stronger (saturation, or darkness for value-segmented colours) in the circles
    than in the bled gaps: cores are the blob's strongest pixels at rising levels; the first
    level that gives 2..`max_parts` cores seeds a watershed over the blob, which gives each
    circle back its rim. Where no level gives two parts of T/2 pixels or more, the one part
    the first such level leaves (a far large circle whose small one washed out to a
    sliver); [] when no level separates it at all."""
    crop, strength = _crop_strength(cand, frame, by_value)
    inside = cand.mask > 0
    values = strength[inside]
    if values.size < 2 * t_min_area_px:
        return []
    min_core = max(4, t_min_area_px // 6)
    levels = _percentiles(values, (30.0, 50.0, 70.0))
    if float(levels[-1] - levels[0]) < 6.0:  # evenly inked: no weaker seam to split along
        return []
    lone: list[BlobCandidate] = []
    for level in levels:
        core = (inside & (strength > level)).astype(np.uint8)
        n, labels, stats, _ = components(core)
        seeds = [i for i in range(1, n) if stats[i, 4] >= min_core]
        if not 2 <= len(seeds) <= max_parts:
            continue
        markers = _watershed_labels(crop, labels, seeds)
        parts: list[BlobCandidate] = []
        for k in range(len(seeds)):
            part = ((markers == k + 1) & inside).astype(np.uint8)
            area = int(part.sum())
            if area < t_min_area_px // 2:  # a part of a blob that passed T
                continue
            parts.append(_measured(part, area, cand, image_size_px))
        if len(parts) >= 2:
            return parts
        if parts and not lone:
            lone = parts
    return lone


_ROWS_MINOR_PX = 20.0


def split_rows(
    cand: BlobCandidate,
    frame: Image,
    by_value: bool,
    image_size_px: tuple[int, int],
    *,
    t_min_area_px: int,
) -> list[BlobCandidate]:
    """The two circles of a far pair seen along the view, joined across a blurred seam:
    both image as flat ellipses, one above the other, so the seam is the row between them
    whose ink is weakest. The blob is cut there when each side has a row at least twice as
    strongly inked; [] when no row separates it (or a side is under T/2), and at once for a
    blob `_ROWS_MINOR_PX` or more across (no far pair: clutter, which made most calls)."""
    v0, v1 = cand.blob.bbox_px[1], cand.blob.bbox_px[3]
    if v1 - v0 < 4 or cand.blob.axes_px[1] >= _ROWS_MINOR_PX:
        return []
    _, strength = _crop_strength(cand, frame, by_value)
    rows = (strength.astype(np.float64) * (cand.mask > 0)).sum(axis=1)
    inner = np.arange(1, len(rows) - 1)
    seams = [r for r in inner if 2 * rows[r] <= min(rows[:r].max(), rows[r + 1 :].max())]
    if not seams:
        return []
    seam = min(seams, key=lambda r: rows[r])
    parts: list[BlobCandidate] = []
    for lo, hi in ((0, seam), (seam + 1, len(rows))):
        part = np.zeros_like(cand.mask)
        part[lo:hi] = cand.mask[lo:hi] > 0
        area = int(part.sum())
        if area < t_min_area_px // 2:
            return []
        x, y, w, h = cv2.boundingRect(part)
        if components(np.ascontiguousarray(part[y : y + h, x : x + w]))[0] != 2:
            return []  # a side in pieces is not one circle
        parts.append(_measured(part, area, cand, image_size_px))
    return parts


def _crop_strength(cand: BlobCandidate, frame: Image, by_value: bool) -> tuple[Image, Image]:
    """The frame over the blob's bounding box, and its ink strength there: saturation, or
    darkness (255 − V) for value-segmented colours."""
    u0, v0, u1, v1 = cand.blob.bbox_px
    crop = np.ascontiguousarray(frame[v0 : v1 + 1, u0 : u1 + 1])
    hsv = to_hsv(crop)
    return crop, (255 - hsv[..., 2] if by_value else hsv[..., 1])


def _measured(
    part: Image, area: int, cand: BlobCandidate, image_size_px: tuple[int, int]
) -> BlobCandidate:
    """One part (a 0/1 mask over the blob's bounding box) measured as a blob of its own."""
    x, y, w, h = cv2.boundingRect(part)
    sub = np.ascontiguousarray(part[y : y + h, x : x + w])
    row = np.array([x, y, w, h, area], np.int32)
    u0, v0 = cand.blob.bbox_px[:2]
    return measure_component(sub, row, cand.blob.colour, (u0, v0), image_size_px)


def _watershed_labels(crop: Image, labels: Image, seeds: list[int]) -> NDArray[np.int32]:
    """Seed k+1 of the crop's pixels, by a watershed that only the seeds flood: the caller
    keeps the blob's pixels, so a background marker (which floods weakly inked rims of thin
    far blobs) is not needed. The crop is padded by a pixel first, because `cv2.watershed`
    marks the outermost pixels of its image as boundaries, and a blob's rim fills its crop."""
    markers = np.zeros((labels.shape[0] + 2, labels.shape[1] + 2), np.int32)
    inner = markers[1:-1, 1:-1]
    for k, i in enumerate(seeds):
        inner[labels == i] = k + 1
    padded = cv2.copyMakeBorder(crop, 1, 1, 1, 1, cv2.BORDER_REPLICATE)
    cv2.watershed(padded, markers)
    return np.ascontiguousarray(markers[1:-1, 1:-1])


def _percentiles(values: Image, qs: tuple[float, ...]) -> NDArray[np.float64]:
    """np.percentile's default (linear) percentiles of a small array, without its overhead."""
    ranked = np.sort(values.ravel()).astype(np.float64)
    pos = np.asarray(qs, np.float64) / 100.0 * (len(ranked) - 1)
    lo = np.floor(pos).astype(np.intp)
    hi = np.minimum(lo + 1, len(ranked) - 1)
    return np.asarray(ranked[lo] + (pos - lo) * (ranked[hi] - ranked[lo]), np.float64)
