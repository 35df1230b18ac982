"""Step 2 (vii)–(viii): connected blobs of one colour, their size, centroid, bounds and axes.

Blob measures come from the image moments of each component (centroid, and the ellipse of
equal second moments: full axes 4·√λ with the pixel's own 1/12 variance added), so they are
sub-pixel and need no contour. The outer contour is kept for the paper's eq. (17) and for
circles cut by the image edge.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.vision.result import Blob, BlobRejection, RejectedBlob

__all__ = [
    "BlobCandidate",
    "Prefilter",
    "RimCut",
    "component_crop",
    "components",
    "find_blobs",
    "find_colour_blobs",
    "measure_component",
    "moment_ellipse",
    "reclose",
    "reopen",
    "touches_border",
]

Image = NDArray[Any]


@dataclass(frozen=True)
class BlobCandidate:
    """A blob with what later stages need beyond its measures: its filled mask over its
    bounding box, and its outer contour (N, 2) in full-image pixels, traced from the mask
    when first asked for (most clutter is rejected on its moments alone)."""

    blob: Blob
    mask: Image

    @functools.cached_property
    def contour_px(self) -> NDArray[np.float64]:
        contours, _ = cv2.findContours(
            self.mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE, offset=self.blob.bbox_px[:2]
        )  # integer pixels, placed in the image exactly
        outline: NDArray[np.float64] = max(contours, key=len).reshape(-1, 2).astype(np.float64)
        return outline


def touches_border(bbox_px: tuple[int, int, int, int], size_px: tuple[int, int]) -> bool:
    """Whether a bounding box (u0, v0, u1, v1, inclusive) reaches the image's border."""
    u0, v0, u1, v1 = bbox_px
    return u0 <= 0 or v0 <= 0 or u1 >= size_px[0] - 1 or v1 >= size_px[1] - 1


def moment_ellipse(m: dict[str, float]) -> tuple[tuple[float, float], tuple[float, float], float]:
    """(centroid, full axes (major, minor), major-axis angle) from cv2.moments of a region."""
    m00 = m["m00"]
    cu, cv = m["m10"] / m00, m["m01"] / m00
    a, b, c = m["mu20"] / m00 + 1 / 12, m["mu11"] / m00, m["mu02"] / m00 + 1 / 12
    root = math.sqrt(max(((a - c) / 2) ** 2 + b * b, 0.0))
    l1, l2 = (a + c) / 2 + root, max((a + c) / 2 - root, 1e-12)
    angle = 0.5 * math.atan2(2 * b, a - c)
    return (cu, cv), (4 * math.sqrt(l1), 4 * math.sqrt(l2)), angle


_MAX_REPORTED = 32  # rejected blobs reported per call, at most
Prefilter = Callable[[NDArray[np.int32], NDArray[np.float64]], NDArray[np.bool_]]


@dataclass(frozen=True)
class RimCut:
    """Cut each blob again `level` of the way from the floor round it to its own ink.

    A blurred ink edge crosses half its contrast at the true rim, while a threshold low
    enough for faint far circles sits near the floor: it inflates near blobs and joins
    circles in line. The floor level is the median strength in the blob's bounding-box
    corners (the paper round the ink), the ink level its 90th percentile; the cut is kept
    when it is well above the frame's own threshold. A value colour's strength, darkness
    (255 − V), is taken over each of its blobs' boxes only: most regions hold no value
    colour's blob, and inverting the whole region's V was a pass over it for nothing."""

    saturation: Image  # the region's S channel: strength of hue colours
    value: Image  # the region's V channel: 255 − V is the strength of value colours
    value_bits: int  # the colours whose strength is darkness
    current: tuple[float, ...]  # per colour the frame's threshold, in strength units
    level: float  # 0 = floor, 1 = ink

    def parts(
        self, comp: Image, x: int, y: int, k: int, t_min_area_px: int
    ) -> list[tuple[Image, NDArray[np.int32]]] | None:
        """The parts (mask, stats row in region pixels) of component `comp` (at x, y, colour
        k) above its cut; None to keep it as it is."""
        h, w = comp.shape
        if self.value_bits & (1 << k):
            strength = cv2.bitwise_not(self.value[y : y + h, x : x + w])
        else:
            strength = self.saturation[y : y + h, x : x + w]
        inside = comp > 0
        around, values = strength[~inside], strength[inside]
        if around.size < 8 or values.size == 0:
            return None
        floor = float(np.partition(around, around.size // 2)[around.size // 2])
        q = int(0.9 * (values.size - 1))
        peak = float(np.partition(values, q)[q])
        cut = floor + self.level * (peak - floor)
        if cut <= self.current[k] + 5:  # the frame's threshold is already about there
            return None
        above = cv2.compare(strength, cut, cv2.CMP_GE)  # type: ignore[call-overload]
        # 255 × (0 or 1): the cut within the component, in one pass
        return _cut_pieces(np.multiply(above, comp), x, y, t_min_area_px) or None


def _cut_pieces(
    mask: Image, x: int, y: int, t_min_area_px: int
) -> list[tuple[Image, NDArray[np.int32]]]:
    """`_pieces` of a rim cut, without centroids. Most cuts leave one piece: its box and
    count are read off the mask, and the per-pixel statistics pass of labelling, most of
    its time, is made only where the cut leaves several."""
    count = cv2.countNonZero(mask)
    if count < t_min_area_px:
        return []
    n, labels = _labels(mask)
    if n != 2:
        return [(part, row) for part, row, _ in _pieces(mask, x, y, t_min_area_px)]
    bx, by, bw, bh = cv2.boundingRect(mask)
    part = component_crop(labels, 1, bx, by, bw, bh)
    return [(part, np.array([bx + x, by + y, bw, bh, count], np.int32))]


def _pieces(
    mask: Image, x: int, y: int, t_min_area_px: int
) -> list[tuple[Image, NDArray[np.int32], NDArray[np.float64]]]:
    """The components of `mask` (a crop at x, y of its region) of at least T pixels: each
    one's 0/1 crop, its stats row and centroid in region pixels; none where the whole mask
    holds under T pixels (no component can have more), as for half the split colours and
    a sixth of the rim cuts: no labelling then."""
    if cv2.countNonZero(mask) < t_min_area_px:
        return []
    n, labels, stats, centroids = components(mask)
    out = []
    for j in (np.flatnonzero(stats[1:n, 4] >= t_min_area_px) + 1).tolist():
        sx, sy, sw, sh = stats[j, :4].tolist()
        part = component_crop(labels, j, sx, sy, sw, sh)
        row = stats[j].copy()
        row[0] += x
        row[1] += y
        out.append((part, row, centroids[j] + (x, y)))
    return out


def component_crop(labels: Image, j: int, x: int, y: int, w: int, h: int) -> Image:
    """Component `j`'s 0/1 uint8 mask over its box (x, y, w, h) of a label image: the
    comparison's own (contiguous) bytes, read as uint8, with no copy."""
    crop: Image = (labels[y : y + h, x : x + w] == j).view(np.uint8)
    return crop


# An 8-connected image holds at most one component per 2 × 2 block of pixels: up to this many
# blocks (with the background's label) a uint16 label image numbers them all.
_U16_BLOCKS = 65534


def _label_type(mask: Image) -> tuple[int, int]:
    """(label type, algorithm) for labelling `mask` (see `components`)."""
    h, w = mask.shape[:2]
    if ((h + 1) // 2) * ((w + 1) // 2) <= _U16_BLOCKS:
        return cv2.CV_16U, cv2.CCL_SPAGHETTI
    return cv2.CV_32S, cv2.CCL_BBDT


def _labels(mask: Image) -> tuple[int, Image]:
    """8-connected components of `mask` without their statistics: count and labels."""
    ltype, algorithm = _label_type(mask)
    n, labels = cv2.connectedComponentsWithAlgorithm(mask, 8, ltype, algorithm)
    return int(n), labels


def components(mask: Image) -> tuple[int, Image, NDArray[np.int32], NDArray[np.float64]]:
    """8-connected components of `mask`: count (background included), labels, stats rows
    and centroids. The labels are uint16 where the image cannot hold more components than
    that numbers, labelled by Spaghetti (Bolelli et al. 2019): the same labels as BBDT in
    int32, about a fifth faster here on the half-resolution masks (fewer bytes written)."""
    ltype, algorithm = _label_type(mask)
    n, labels, stats, centroids = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask, 8, ltype, algorithm
    )
    return int(n), labels, np.asarray(stats, np.int32), np.asarray(centroids, np.float64)


def measure_component(
    comp: Image,
    stats_row: NDArray[np.int32],
    colour: str,
    offset: tuple[int, int],
    size: tuple[int, int],
) -> BlobCandidate:
    """Moments and ellipse of one component given as a 0/1 crop (its contour on demand).
    The crop's own 0/1 values are its weights: OpenCV's `binaryImage` flag, which gives the
    same moments of such a crop, costs two to four times as long."""
    x, y, w, h = stats_row[:4].tolist()
    ou, ov = offset
    bbox = (x + ou, y + ov, x + ou + w - 1, y + ov + h - 1)
    edge = touches_border(bbox, size)
    m = cv2.moments(comp, binaryImage=False)  # its 0/1 values weigh as binaryImage would
    (cu, cv), axes, angle = moment_ellipse(m)
    blob = Blob(colour, float(m["m00"]), (cu + x + ou, cv + y + ov), bbox, axes, angle, edge)
    return BlobCandidate(blob, comp)


def _near_misses(
    stats: NDArray[np.int32],
    idx: NDArray[np.intp],
    colour: str,
    offset: tuple[int, int],
    limit: int = 32,
    reason: BlobRejection = BlobRejection.TOO_SMALL,
) -> list[RejectedBlob]:
    """Rejected blobs measured from their component statistics only (no moments)."""
    out = []
    ou, ov = offset
    for i in idx[:limit]:
        x, y, w, h, area = (int(v) for v in stats[i])
        blob = Blob(
            colour,
            float(area),
            (x + ou + w / 2, y + ov + h / 2),
            (x + ou, y + ov, x + ou + w - 1, y + ov + h - 1),
            (float(max(w, h)), float(min(w, h))),
            0.0,
            False,
        )
        out.append(RejectedBlob(blob, reason))
    return out


def find_blobs(
    mask: Image,
    colour: str,
    *,
    t_min_area_px: int,
    offset_px: tuple[int, int] = (0, 0),
    image_size_px: tuple[int, int] | None = None,
) -> tuple[list[BlobCandidate], list[RejectedBlob]]:
    """Blobs of `mask` (uint8, non-zero = colour) of at least T pixels; `offset_px` places a
    region of interest in the full image of `image_size_px` (width, height)."""
    n, labels, stats, _ = components(mask)
    size = image_size_px or (mask.shape[1], mask.shape[0])
    areas = stats[1:n, 4]
    big = np.flatnonzero(areas >= t_min_area_px) + 1
    small = np.flatnonzero((areas < t_min_area_px) & (areas >= max(4, t_min_area_px // 4))) + 1
    kept = []
    for i in big:
        x, y, w, h = (int(v) for v in stats[i, :4])
        comp = np.ascontiguousarray((labels[y : y + h, x : x + w] == i).astype(np.uint8))
        kept.append(measure_component(comp, stats[i], colour, offset_px, size))
    return kept, _near_misses(stats, small, colour, offset_px)


def _dominant(region: Image, strong: int, names: tuple[str, ...]) -> str | None:
    """The colour (of the `strong` bits) that a component's labels are mostly made of: it
    covers a third of the component and any other at most a fifth as much; else None."""
    counts = [
        (int(np.count_nonzero(region & (1 << k))), k)
        for k in range(len(names))
        if strong & (1 << k)
    ]
    counts.sort(reverse=True)
    best, k = counts[0]
    if best < region.size / 3 or (len(counts) > 1 and counts[1][0] > best / 5):
        return None
    return names[k]


def find_colour_blobs(
    labels: Image,
    names: tuple[str, ...],
    *,
    s_se_px: int,
    t_min_area_px: int,
    offset_px: tuple[int, int] = (0, 0),
    image_size_px: tuple[int, int] | None = None,
    prefilter: Prefilter | None = None,
    weak_bits: int = 0,
    extra_bits: int = 0,
    rim: RimCut | None = None,
) -> tuple[list[BlobCandidate], list[RejectedBlob], int]:
    """Blobs of every colour of a label image (bit k = colour `names[k]`) in one pass: one
    closing and one labelling of the union, then each component's colour from its bits.
    `prefilter(stats, centroids)` may drop components cheaply, before any measuring.
    `extra_bits`: label bits that are no colour (`names`). `weak_bits`: bits (a dark colour's,
    or extra ones) whose pixels join a component's colour when one colour of the others covers
    a third of it and every other at most a fifth as much (`_dominant`) — in a noisy frame a
    coloured ink's grainy pixels fall below the darkness threshold or out of its hue band, and
    patterns never overlap, so they are one ink.
    `rim`: cut each blob again at its own rim before measuring it (`RimCut`).
    Returns (blobs, rejected, number of components dropped by the prefilter); the first
    `_MAX_REPORTED` dropped ones are in `rejected` as `WRONG_SIZE`."""
    union = cv2.compare(labels, 0, cv2.CMP_GT)  # type: ignore[call-overload]
    k_se = 2 * s_se_px + 1
    if s_se_px > 0:
        union = cv2.morphologyEx(union, cv2.MORPH_CLOSE, np.ones((k_se, k_se), np.uint8))
    n, cc, stats, centroids = components(union)
    size = image_size_px or (labels.shape[1], labels.shape[0])
    areas = stats[1:n, 4]
    big = np.flatnonzero(areas >= t_min_area_px) + 1
    plausible = np.ones(n, bool)
    offset = np.asarray(offset_px, np.float64)
    if prefilter is not None and len(big):
        plausible[big] = prefilter(stats[big], centroids[big] + offset)
    dropped = 0
    kept: list[BlobCandidate] = []
    rejected: list[RejectedBlob] = []
    wrong = BlobRejection.WRONG_SIZE
    # parts of components of several colours: (mask, stats row, colour, centroid in region)
    pending: list[tuple[Image, NDArray[np.int32], int, NDArray[np.float64]]] = []

    def recut(comp: Image, x: int, y: int, k: int) -> list[tuple[Image, NDArray[np.int32]]]:
        """The parts of a component (or of one colour's part of a component of several
        colours) too wide to be a circle where it is that its rim cut leaves and that could
        be one (`prefilter` on each part's box): a red circle on a reddish wood floor joined
        through the grain to a rug beside its sheet parts from them at its own ink level
        (recall +0.2 to +0.8 points in full to dim light on three seeded accuracy sets, no
        more false positives), and so does a green circle from a green rug on a dark
        checker tile (medium recall +0.25 to +0.27 points on each of three seeds)."""
        if rim is None or prefilter is None:
            return []
        parts = rim.parts(comp, x, y, k, t_min_area_px)
        if not parts:
            return []
        rows = np.array([r for _, r in parts])
        centres = rows[:, :2] + rows[:, 2:4] / 2.0 + offset
        fits = prefilter(rows, centres)
        return [part for part, ok in zip(parts, fits, strict=True) if ok]

    def emit(comp: Image, row: NDArray[np.int32], k: int) -> None:
        parts = None
        if rim is not None:
            parts = rim.parts(comp, int(row[0]), int(row[1]), k, t_min_area_px)
        for mask, r in parts or [(comp, row)]:
            kept.append(measure_component(mask, r, names[k], offset_px, size))

    for i in big.tolist():
        x, y, w, h = stats[i, :4].tolist()
        comp = component_crop(cc, i, x, y, w, h)
        own = labels[y : y + h, x : x + w][comp.view(bool)]  # its pixels' labels
        bits = int(np.bitwise_or.reduce(own, initial=0))
        colours = bits & ~extra_bits
        if not plausible[i] and colours & (colours - 1) == 0:
            # one colour and not a circle's width: only its rim cut may still part a circle
            # from the floor's own colour that joins it
            k = colours.bit_length() - 1
            cut = recut(comp, x, y, k) if colours else []
            kept += [measure_component(m, r, names[k], offset_px, size) for m, r in cut]
            if cut:
                continue
            if colours and dropped < _MAX_REPORTED:
                rejected += _near_misses(stats, np.array([i]), names[k], offset_px, 1, wrong)
            dropped += 1
            continue
        strong = bits & ~weak_bits & ~extra_bits
        if plausible[i] and bits & weak_bits and strong:
            name = _dominant(own, strong, names)
            if name is not None:
                kept.append(measure_component(comp, stats[i], name, offset_px, size))
                continue
        for k in range(len(names)):
            if not bits & (1 << k):
                continue
            if bits == 1 << k:  # one colour: the component as closed
                emit(comp, stats[i], k)
                continue
            # several colours touch (ink beside a dark floor, clutter): each colour's own parts,
            # each judged by its own width
            sub: Image = ((labels[y : y + h, x : x + w] & (1 << k)) > 0).astype(np.uint8) & comp
            if s_se_px > 0:
                sub = cv2.morphologyEx(sub, cv2.MORPH_CLOSE, np.ones((k_se, k_se), np.uint8))
            for part, row, centroid in _pieces(sub, x, y, t_min_area_px):
                pending.append((part, row, k, centroid))
    if pending and prefilter is not None:  # every split part judged at once on its width
        rows = np.array([p[1] for p in pending])
        fits = prefilter(rows, np.array([p[3] for p in pending]) + offset)
        for (part, row, k, _), ok in zip(pending, fits, strict=True):
            if not ok:
                cut = recut(part, int(row[0]), int(row[1]), k)
                kept += [measure_component(m, r, names[k], offset_px, size) for m, r in cut]
                if cut:
                    continue
                if dropped < _MAX_REPORTED:
                    rejected += _near_misses(
                        row[None, :], np.array([0]), names[k], offset_px, 1, wrong
                    )
                dropped += 1
        pending = [p for p, ok in zip(pending, fits, strict=True) if ok]
    for part, row, k, _ in pending:
        emit(part, row, k)
    return kept, rejected, dropped


def reclose(cand: BlobCandidate, image_size_px: tuple[int, int]) -> BlobCandidate | None:
    """The blob closed with an elliptical element a fifth of its minor axis wide, its largest
    part re-measured; None when it is too thin to gain from it. For a noisy (high-gain) frame,
    whose ink has speckle holes and a ragged rim: closing leaves a true ellipse as it is (a
    convex shape is closed already) and fills the noise."""
    radius = int(cand.blob.axes_px[1] / 10)
    if radius < 1:
        return None
    k = 2 * radius + 1
    padded = cv2.copyMakeBorder(cand.mask, radius, radius, radius, radius, cv2.BORDER_CONSTANT)
    element = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (k, k))
    closed = cv2.morphologyEx(padded, cv2.MORPH_CLOSE, element)
    closed = cv2.morphologyEx(closed, cv2.MORPH_OPEN, element)[radius:-radius, radius:-radius]
    return _largest_part(closed, cand, image_size_px)


_CROSS = cv2.getStructuringElement(cv2.MORPH_ELLIPSE, (3, 3))
_REOPEN_MINOR_PX = 6.0  # `reopen`: blobs at least this thick ...
_REOPEN_KEEP = (0.7, 0.95)  # ... keeping this share of their pixels


def reopen(cand: BlobCandidate, image_size_px: tuple[int, int]) -> BlobCandidate | None:
    """The blob less what an opening with a 3 × 3 element parts from it, its largest part
    re-measured: a circle at its sheet's edge that the floor's own colour joins through a
    bridge a pixel or two wide (a reddish wood, S 130-170 beside the ink's 210, which no rim
    cut parts). An element a tenth of the blob's minor axis wide found the same patterns
    on three seeded accuracy sets, and cost 0.45 ms a call on a near blob. None for a blob
    under `_REOPEN_MINOR_PX` thick, and unless the part keeps `_REOPEN_KEEP` of its pixels:
    an opening that takes less only smooths the outline, which the shape test judges as it
    is (a near blob that failed it by a little then passed and made a misplaced path), and
    one that takes more leaves no circle with a protrusion."""
    if cand.blob.axes_px[1] < _REOPEN_MINOR_PX:
        return None
    padded = cv2.copyMakeBorder(cand.mask, 1, 1, 1, 1, cv2.BORDER_CONSTANT)
    opened = cv2.morphologyEx(padded, cv2.MORPH_OPEN, _CROSS)[1:-1, 1:-1]
    part = _largest_part(opened, cand, image_size_px)
    lo, hi = _REOPEN_KEEP
    if part is None or not lo <= part.blob.area_px / cand.blob.area_px <= hi:
        return None
    return part


def _largest_part(
    mask: Image, cand: BlobCandidate, image_size_px: tuple[int, int]
) -> BlobCandidate | None:
    """The largest component of `mask` (over `cand`'s bounding box) measured as a blob of
    `cand`'s colour; None when it is empty."""
    n, labels, stats, _ = components(np.ascontiguousarray(mask))
    if n < 2:
        return None
    i = 1 + int(np.argmax(stats[1:n, 4]))
    x, y, w, h = (int(v) for v in stats[i, :4])
    part = np.ascontiguousarray((labels[y : y + h, x : x + w] == i).astype(np.uint8))
    u0, v0 = cand.blob.bbox_px[:2]
    return measure_component(part, stats[i], cand.blob.colour, (u0, v0), image_size_px)
