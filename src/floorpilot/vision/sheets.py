"""floorpilot mode, high-gain frames: far circles found as ink on their paper sheet.

In the dark at full camera gain a far circle's chroma is mostly noise, and blur blends it
with its paper's: 8–22 % of a small circle's pixels at 2–4 m pass the strict colour
thresholds, while a lenient mask lights up the speckle round it as much. Its paper does not
wash out: it stays the brightest pale surface in view. So, in a grainy frame's far band
(the rows where a large circle images at most `FAR_WIDTH_PX` wide), ink is found as what
lies between paper:

1. paper: pale pixels (S at most `PAPER_S_MAX`) at least `PAPER_V_RATIO` × the frame's
   median V or, where hardly any pale pixel is so bright (a light floor), as bright as the
   brightest 2 % of them (`paper_level`), opened along rows (the floor's lone bright
   speckles are not paper);
2. between paper: pixels with paper on both sides within a large circle's image width along
   their row, or within its image height along their column (`between_paper`);
3. ink: those of them that are not paper and are darker than the paper level by a fifth, or
   plainly coloured (`_INK_S_MARGIN` above the paper's S);
4. colour: each ink component's mean colour divided by the mean of the paper round it (the
   sheet is the white reference: the illuminant's cast and the camera's white balance
   cancel), named by hue — within `HUE_REACH_DEG` of a route colour's, with a chroma of at
   least `CHROMA_MIN` and its lightest channel at least `_INK_LIGHT_MIN` of the paper's (a
   coloured ink reflects its own colour; a dark tile or a shadow is dark in every channel)
   — and a smaller component whose colour washed out (but not a dark one) takes the colour
   of a larger coloured one about one spacing away (a far small circle beside its large
   one).

Colours segmented by value (black) are left to the thresholds: a checker floor's dark tiles
between its light ones are ink on paper by this measure, and black ink is found by its
darkness in the dark anyway. The components become blobs (`blobs.find_colour_blobs`, with no
closing: the paper between two far circles a pixel apart is what parts them) and join the
frame's candidates, each replacing the smaller pieces of itself the thresholds found
(`with_sheet_ink`).
"""

from __future__ import annotations

import itertools
import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.vision.blobs import BlobCandidate, Prefilter, components, find_colour_blobs
from floorpilot.vision.circles import expected_width_px
from floorpilot.vision.result import RejectedBlob
from floorpilot.vision.segment import Thresholds, histogram_quantile, to_hsv

__all__ = [
    "CHROMA_MIN",
    "FAR_WIDTH_PX",
    "HUE_REACH_DEG",
    "PAPER_QUANTILE",
    "PAPER_S_MAX",
    "PAPER_V_RATIO",
    "between_paper",
    "far_band",
    "named_bits",
    "paper_level",
    "paper_mask",
    "relative_colours",
    "sheet_candidates",
    "with_sheet_ink",
]

Image = NDArray[Any]
F64 = NDArray[np.float64]

FAR_WIDTH_PX = 90.0  # the far band: rows where a large circle images at most this wide
PAPER_V_RATIO = 1.5  # paper: V at least this × the frame's median ...
PAPER_S_MAX = 55  # ... and S at most this (chroma noise of white paper at full gain)
PAPER_QUANTILE = 0.98  # ... or V at least this quantile of the pale pixels' where lower
_PALE_MIN_PX = 100  # pale pixels needed to take their quantile
_PAPER_MIN_PX = 200  # pale pixels at PAPER_V_RATIO × the median that are paper enough
HUE_REACH_DEG = 35.0  # an ink's paper-relative hue: at most this far from its colour's
CHROMA_MIN = 20 / 255  # ... its chroma, (max − min) / max of the relative BGR, at least
_INK_LIGHT_MIN = 0.4  # ... and its lightest channel at least this of the paper's
_INK_V_RATIO = 0.8  # ink: V under this × the paper level, or ...
_INK_S_MARGIN = 25  # ... S this far above the paper's most
_STRIPS = 4  # the far band is searched in this many strips, each with its own reach
_REACH_WIDTHS = 1.15  # reach along a row: this × a large circle's image width, + 2 px
_PAPER_REF_MIN_PX = 8  # paper pixels round a component needed to judge its colour
_WIDEST = 1.3  # a component wider than this × a large circle (+ 6 px) is not a circle
_SPACINGS = 1.3  # a washed-out component takes a colour from at most this × a spacing
_SIZE_RATIO = 1.5  # ... of a component at least this × its area
_WASHED_HUE_DEG = 70.0  # ... if its chroma is under CHROMA_MIN or its hue this near


def far_band(camera: CameraModel, large_diameter_m: float, size_px: tuple[int, int]) -> F64:
    """Per image row, a large circle's image width there in pixels (seen side-on at the
    image's middle column), NaN at and above the horizon; the far band is the rows
    [0, v_end) where it is at most `FAR_WIDTH_PX` (v_end = 1 + the last such row)."""
    w, h = size_px
    rows = np.column_stack([np.full(h, (w - 1) / 2), np.arange(h, dtype=np.float64)])
    return np.asarray(expected_width_px(rows, camera) * large_diameter_m, np.float64)


def paper_level(hsv: Image, median_v: float) -> float:
    """The least V of paper in `hsv` (the far band): `PAPER_V_RATIO` × the frame's median
    where at least `_PAPER_MIN_PX` pale pixels (S ≤ `PAPER_S_MAX`) are so bright; else (a
    light floor nearly as bright as the paper on it: V 75 against a median of 68) the
    `PAPER_QUANTILE` of the pale pixels' V, the brightest pale surface in view."""
    level = PAPER_V_RATIO * median_v
    pale = cv2.compare(hsv[..., 1], PAPER_S_MAX, cv2.CMP_LE)  # type: ignore[call-overload]
    hist = cv2.calcHist([hsv], [2], pale, [256], [0, 256]).ravel()
    if float(hist.sum()) < _PALE_MIN_PX or float(hist[math.ceil(level) :].sum()) >= _PAPER_MIN_PX:
        return level
    return min(level, histogram_quantile(hist, PAPER_QUANTILE))


def paper_mask(hsv: Image, level_v: float) -> Image:
    """0/1 mask of paper: bright (V ≥ `level_v`, `paper_level`) and pale (S ≤
    `PAPER_S_MAX`), opened by 3 px along rows."""
    s, v = hsv[..., 1], hsv[..., 2]
    paper = ((v >= level_v) & (s <= PAPER_S_MAX)).astype(np.uint8)
    return np.asarray(cv2.morphologyEx(paper, cv2.MORPH_OPEN, np.ones((1, 3), np.uint8)))


def _reach(mask: Image, kernel: tuple[int, int], anchor: tuple[int, int]) -> Image:
    """Whether `mask` is set within a one-sided run of pixels (cv2.dilate with an anchor at
    one end of a line kernel of (width, height))."""
    w, h = kernel
    return np.asarray(cv2.dilate(mask, np.ones((h, w), np.uint8), anchor=anchor))


def between_paper(paper: Image, reach_h_px: int, reach_v_px: int) -> Image:
    """0/1: pixels with paper both left and right of them within `reach_h_px` (themselves
    included), or both above and below within `reach_v_px`."""
    rh, rv = max(1, reach_h_px), max(1, reach_v_px)
    rows = _reach(paper, (rh, 1), (rh - 1, 0)) & _reach(paper, (rh, 1), (0, 0))
    cols = _reach(paper, (1, rv), (0, rv - 1)) & _reach(paper, (1, rv), (0, 0))
    return np.asarray(rows | cols)


def _sheets(paper: Image, widths_px: F64, camera: CameraModel, large_diameter_m: float) -> Image:
    """`between_paper` over the far band in `_STRIPS` strips, each reaching a large circle's
    image width (along rows) and height (along columns) at the strip's nearest row."""
    v_end = paper.shape[0]
    out = np.zeros_like(paper)
    edges = np.linspace(0, v_end, _STRIPS + 1).astype(int).tolist()
    for a, b in itertools.pairwise(edges):
        strip = widths_px[a:b]
        strip = strip[np.isfinite(strip)]
        if len(strip) == 0 or strip.max() < 2:
            continue  # above the horizon
        width = float(strip.max())
        height = width * camera.height_m * (width / large_diameter_m) / camera.fx_px
        rh = math.ceil(_REACH_WIDTHS * width) + 2
        rv = max(3, math.ceil(height)) + 2
        a0, b0 = max(0, a - rv), min(v_end, b + rv)  # reach past the strip's own rows
        out[a:b] = between_paper(paper[a0:b0], rh, rv)[a - a0 : b - a0]
    return out


def relative_colours(ink_bgr: F64, paper_bgr: F64) -> tuple[F64, F64, F64]:
    """(hue in degrees 0–360, chroma 0–1, lightness) of each ink colour (N, 3 BGR) relative
    to its paper's (N, 3): the ratio ink / paper per channel, so that the light's cast and
    the camera's white balance cancel; chroma is (max − min) / max of that ratio, lightness
    its max (1: as light as the paper in its lightest channel)."""
    ratio = np.asarray(ink_bgr, np.float64) / np.maximum(np.asarray(paper_bgr, np.float64), 1.0)
    hsv = cv2.cvtColor(ratio.astype(np.float32).reshape(-1, 1, 3), cv2.COLOR_BGR2HSV)[:, 0, :]
    hue, chroma, light = (np.asarray(hsv[:, k], np.float64) for k in range(3))
    return hue, chroma, light


def _hue_distance_deg(hue_deg: F64, target_deg: float) -> F64:
    return np.asarray(np.abs((hue_deg - target_deg + 180.0) % 360.0 - 180.0), np.float64)


def _colour_bits(hue_deg: F64, chroma: F64, config: Config, thr: Thresholds) -> NDArray[np.int64]:
    """Per component, the label bit of the hue colour its relative colour names (0: none)."""
    bits = np.zeros(len(hue_deg), np.int64)
    for name, spec in config.patterns.colours.items():
        if spec.segment_by == "value":
            continue
        ok = (bits == 0) & (chroma >= CHROMA_MIN)
        ok &= _hue_distance_deg(hue_deg, spec.hue_deg) <= HUE_REACH_DEG
        bits[ok] = thr.bit(name)
    return bits


def named_bits(
    colours: tuple[F64, F64, F64],
    centroids_px: F64,
    areas_px: NDArray[np.int64],
    widths_px: F64,
    config: Config,
    thr: Thresholds,
) -> NDArray[np.int64]:
    """Per ink component, the label bit of the route colour it is (0: none), from its
    paper-relative (hue, chroma, lightness) (`relative_colours`), its centroid and area, and
    a large circle's image width where it is: named by hue (`HUE_REACH_DEG`, `CHROMA_MIN`),
    or washed out beside a larger named one (`_washed_out_bits`); never one whose lightest
    channel is under `_INK_LIGHT_MIN` of the paper's (dark in every channel: a tile, a
    shadow), named or not."""
    hue, chroma, light = colours
    bits = _colour_bits(hue, chroma, config, thr)
    dark = light < _INK_LIGHT_MIN
    bits[dark] = 0
    bits = _washed_out_bits(bits, hue, chroma, centroids_px, areas_px, widths_px, config, thr)
    bits[dark] = 0
    return bits


def _washed_out_bits(
    bits: NDArray[np.int64],
    hue_deg: F64,
    chroma: F64,
    centroids: F64,
    areas: NDArray[np.int64],
    widths_px: F64,
    config: Config,
    thr: Thresholds,
) -> NDArray[np.int64]:
    """`bits`, where a component without a colour takes that of the nearest coloured one
    at least `_SIZE_RATIO` × its area whose centroid is within `_SPACINGS` pattern spacings
    (in the larger one's image width per metre there), if its own chroma is under
    `CHROMA_MIN` or its hue within `_WASHED_HUE_DEG` of that colour."""
    p = config.patterns
    hue_of = {thr.bit(n): s.hue_deg for n, s in p.colours.items() if s.segment_by != "value"}
    out = bits.copy()
    coloured = np.flatnonzero(bits)
    for i in np.flatnonzero(bits == 0).tolist():
        best, best_d = 0, math.inf
        for j in coloured.tolist():
            if areas[j] < _SIZE_RATIO * areas[i]:
                continue
            d = math.dist(centroids[i], centroids[j])
            reach = _SPACINGS * p.spacing_m * widths_px[j] / p.large_diameter_m
            if d > reach or d >= best_d:
                continue
            near_hue = _hue_distance_deg(hue_deg[i : i + 1], hue_of[int(bits[j])])[0]
            if chroma[i] < CHROMA_MIN or near_hue <= _WASHED_HUE_DEG:
                best, best_d = int(bits[j]), d
        out[i] = best
    return out


def _mean_bgr(image: Image, cc: Image, stats_row: NDArray[np.int32], label: int) -> list[float]:
    """The mean BGR of component `label`'s pixels (of the labels `cc`) in `image`."""
    x, y, w, h = stats_row[:4].tolist()
    inside = cv2.compare(cc[y : y + h, x : x + w], label, cv2.CMP_EQ)  # type: ignore[call-overload]
    return list(cv2.mean(image[y : y + h, x : x + w], inside)[:3])


def _sheet_labels(
    band: Image, thr: Thresholds, config: Config, camera: CameraModel, widths_px: F64
) -> Image | None:
    """The label image (colour bits, `thr.names`) of the sheet ink in `band` (BGR, the far
    band's rows), or None where there is none."""
    p = config.patterns
    hsv = to_hsv(band)
    level = paper_level(hsv, thr.median_v)
    paper = paper_mask(hsv, level)
    ink = _sheets(paper, widths_px, camera, p.large_diameter_m) & (1 - paper)
    s, v = hsv[..., 1], hsv[..., 2]
    ink &= ((v < _INK_V_RATIO * level) | (s > PAPER_S_MAX + _INK_S_MARGIN)).astype(np.uint8)
    n, cc, stats, centroids = components(ink)
    if n <= 1:
        return None
    h_band, w_band = band.shape[:2]
    x, y, w, h, area = (stats[:, k].astype(np.int64) for k in range(5))
    # a large circle's widest image over a component's rows (at most: over every row above
    # its last, 0 above the horizon)
    widest = np.fmax.accumulate(np.nan_to_num(widths_px, nan=0.0))[y + h - 1]
    judged = (area >= config.detector.t_min_area_px) & (w <= _WIDEST * widest + 6)
    judged[0] = False
    if not judged.any():
        return None
    # the paper's mean colour round each component (its box padded by its height or 3 px),
    # from running sums of the paper's pixels
    paper_sum = cv2.integral(cv2.bitwise_and(band, band, mask=paper), sdepth=cv2.CV_64F)
    paper_count = cv2.integral(paper, sdepth=cv2.CV_64F)
    pad = np.maximum(3, h)
    x0, y0 = np.maximum(0, x - pad), np.maximum(0, y - pad)
    x1, y1 = np.minimum(w_band, x + w + pad), np.minimum(h_band, y + h + pad)

    def boxed(t: Image) -> Image:
        return np.asarray(t[y1, x1] - t[y0, x1] - t[y1, x0] + t[y0, x0], np.float64)

    count = boxed(paper_count)
    paper_bgr = boxed(paper_sum) / np.maximum(count, 1.0)[:, None]
    judged &= count >= _PAPER_REF_MIN_PX
    keep = np.flatnonzero(judged)
    if len(keep) == 0:
        return None
    ink_bgr = np.array([_mean_bgr(band, cc, stats[i], i) for i in keep.tolist()], np.float64)
    hue, chroma, light = relative_colours(ink_bgr, paper_bgr[keep])
    bits = named_bits((hue, chroma, light), centroids[keep], area[keep], widest[keep], config, thr)
    table = np.zeros(n, np.uint8)
    table[keep] = bits.astype(np.uint8)
    if not table.any():
        return None
    return table[cc]


def sheet_candidates(
    frame: Image, thr: Thresholds, config: Config, camera: CameraModel, prefilter: Prefilter
) -> tuple[list[BlobCandidate], list[RejectedBlob]]:
    """The blobs of the sheet ink in `frame`'s far band (see the module's docstring), and
    those of its components rejected on the way (size, for debugging); none in a frame
    whose median brightness is not measured. `prefilter`: the frame's size prefilter of
    components (`coarse.size_prefilter`)."""
    if thr.median_v >= 255:
        return [], []
    h, w = frame.shape[:2]
    widths = far_band(camera, config.patterns.large_diameter_m, (w, h))
    far = np.flatnonzero(np.isfinite(widths) & (widths <= FAR_WIDTH_PX))
    if len(far) == 0:
        return [], []
    v_end = int(far.max()) + 1
    labels = _sheet_labels(frame[:v_end], thr, config, camera, widths[:v_end])
    if labels is None:
        return [], []
    kept, rejected, _ = find_colour_blobs(
        labels,
        thr.names,
        s_se_px=0,
        t_min_area_px=config.detector.t_min_area_px,
        image_size_px=(w, h),
        prefilter=prefilter,
    )
    return kept, rejected


def with_sheet_ink(
    found: dict[str, list[BlobCandidate]], sheet: list[BlobCandidate]
) -> dict[str, list[BlobCandidate]]:
    """The candidates `found` per colour with the sheet ink's blobs `sheet` added: each
    replaces the candidates of its colour whose centroids lie in its box when it is larger
    than every one of them, and is dropped when one of them is at least as large."""
    out = {colour: list(cands) for colour, cands in found.items()}
    for c in sheet:
        old = out.setdefault(c.blob.colour, [])
        u0, v0, u1, v1 = c.blob.bbox_px
        inside = [
            o
            for o in old
            if u0 <= o.blob.centroid_px[0] <= u1 and v0 <= o.blob.centroid_px[1] <= v1
        ]
        if any(o.blob.area_px >= c.blob.area_px for o in inside):
            continue
        out[c.blob.colour] = [o for o in old if not any(o is i for i in inside)] + [c]
    return out
