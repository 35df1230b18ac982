"""Step 2 (i)–(vi): HSV, per-colour thresholds, background to 0, closing with S_SE.

All colours are segmented in one pass: three 256-entry tables map H, S and V to a bit per
configured colour (bit k set where channel value passes colour k's test), and the AND of the
three looked-up channels is a label image whose bit k marks colour k. Colours segmented by
hue need the hue band, S above their threshold and V above a gate; black (by value) needs V
below its threshold. At most eight colours are segmented at once.

Thresholds come from the configuration as published (`paper_thresholds`) or adapt to the
frame's own floor statistics (`adaptive_thresholds`): the saturation threshold of each
colour sits above what the floor shows inside that colour's hue band, and the darkness
threshold of black follows the frame's median brightness, so one configuration works from
full light to dark.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import ColourSpec

__all__ = [
    "MAX_COLOURS",
    "Thresholds",
    "adaptive_thresholds",
    "close_mask",
    "colour_in_ranges",
    "colour_mask",
    "colour_ranges",
    "frame_grain",
    "histogram_quantile",
    "image_noise",
    "is_noisy",
    "label_image",
    "paper_thresholds",
    "pixels_to_hsv",
    "subsampled",
    "thresholds_from",
    "to_hsv",
]

MAX_COLOURS = 8
Image = NDArray[Any]
HsvRange = tuple[tuple[int, int, int], tuple[int, int, int]]  # inclusive (lo, hi) per channel


@dataclass(frozen=True)
class Thresholds:
    """Resolved per-colour thresholds for one frame. Bit k of a label is colour `names[k]`."""

    names: tuple[str, ...]
    s_min: tuple[int, ...]  # per colour; 0 for value-segmented colours
    v_gate: tuple[int, ...]  # hue colours: least V; value colours: greatest V
    lut: Image  # (256, 1, 3) uint8 tables for H, S, V
    median_v: float = 255.0  # the frame's median brightness (255: not measured)
    noise_v: float = 0.0  # the frame's grain (`image_noise`; 0: not measured)
    dark_bits: int = 0  # the bits of the colours segmented by value
    extra_bits: int = 0  # bits beyond the colours: pixels that may be ink of any colour
    # `colour_ranges` per colour, filled on first use (tracking asks for them every frame
    # with the same thresholds); not an init field, so `replace` starts a fresh one
    _ranges: dict[str, list[HsvRange] | None] = field(
        init=False, default_factory=dict, compare=False, repr=False
    )

    @property
    def noisy(self) -> bool:
        """A dark, grainy frame (high camera gain): hue and outlines are rougher."""
        return is_noisy(self.median_v, self.noise_v)

    def bit(self, colour: str) -> int:
        return 1 << self.names.index(colour)

    @property
    def strengths(self) -> tuple[float, ...]:
        """Per colour, its threshold in strength units: S for a hue colour, 255 − V (its
        darkness) for one segmented by value (`blobs.RimCut`)."""
        return tuple(
            255.0 - g if self.dark_bits & (1 << k) else float(s)
            for k, (s, g) in enumerate(zip(self.s_min, self.v_gate, strict=True))
        )


# Hue colours need V of at least this fraction of the frame's median: darker pixels' hue and
# saturation are noise. Far black paths in the accuracy benchmark imaged at 0.15–0.2 of the
# median with a reddish cast and read as red paths at 0.2; coloured inks print far lighter.
HUE_V_GATE = 0.3
NOISY_MEDIAN_V = 100  # a frame darker than this (median V) ...
NOISY_GRAIN_V = 3.0  # ... and at least this grainy is segmented as a high-gain frame
NOISY_BAND_SCALE = 1.5  # hue bands widen by this in such a frame: its colour casts drift
NOISY_CHROMA_MARGIN = 10  # such a frame's ink of any hue: S this far above the strictest colour's
NOISY_DIM_FRACTION = 0.7  # ... and its ink of any colour: V below this fraction of the median
_SECOND_DIFF = np.array([[1.0, -2.0, 1.0]], np.float32)


def is_noisy(median_v: float, noise_v: float) -> bool:
    """High camera gain: a dark frame whose grain is well above JPEG and texture levels."""
    return median_v < NOISY_MEDIAN_V and noise_v >= NOISY_GRAIN_V


def image_noise(v: Image) -> float:
    """The grain of a brightness channel: the median absolute horizontal second difference
    over every 4th row (about 1 for a well-lit webcam frame at half resolution, 4–7 for one in
    the dark at full gain; floor texture adds less than gain does)."""
    return _grain(np.ascontiguousarray(v[::4]))


def frame_grain(bgr: Image) -> float:
    """`image_noise` of a BGR frame's half-resolution (2 × 2 mean) brightness, computed from
    the pairs of rows that its every 4th row averages only: the same figure for a frame of
    even size, at a sixteenth of the cost. (A frame searched reduced to the working height is
    smoother than the sensor: its gain is read here, at the frame's own resolution.)"""
    h, w = bgr.shape[:2]
    if h < 2 or w < 2:
        return 0.0
    top = np.arange(0, h - 1, 8)
    rows = bgr[np.stack([top, top + 1], axis=1).ravel(), : w - w % 2]
    half = cv2.resize(rows, (rows.shape[1] // 2, len(top)), interpolation=cv2.INTER_AREA)
    if half.ndim == 3:  # V = max(B, G, R); numpy's max over the channel axis is 20× slower
        b, g, r = cv2.split(half)[:3]
        half = cv2.max(cv2.max(b, g), r)
    return _grain(np.ascontiguousarray(half))


def _grain(rows: Image) -> float:
    second = cv2.convertScaleAbs(cv2.filter2D(rows, cv2.CV_16S, _SECOND_DIFF))
    return histogram_quantile(cv2.calcHist([second], [0], None, [256], [0, 256]), 0.5)


# OpenCV converts rows narrower than this many pixels without its vector code, about six
# times slower per pixel (measured on a 40 × 50 crop: 24 µs against 6 µs laid out as one row)
_VECTOR_ROW_PX = 64


def to_hsv(bgr: Image) -> Image:
    """Step 2 (i): OpenCV HSV (H 0–179, S and V 0–255). A crop narrower than OpenCV's
    vector rows is converted laid out as one long row: the same pixels, the same values."""
    h, w = bgr.shape[:2]
    if w >= _VECTOR_ROW_PX or h * w < _VECTOR_ROW_PX:
        return cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    return pixels_to_hsv(bgr.reshape(-1, 3)).reshape(h, w, 3)


def pixels_to_hsv(bgr: Image) -> Image:
    """HSV (N, 3) of N BGR pixels (N, 3) uint8, converted as one row (see `to_hsv`)."""
    if len(bgr) == 0:
        return np.zeros((0, 3), np.uint8)
    hsv: Image = cv2.cvtColor(np.ascontiguousarray(bgr).reshape(1, -1, 3), cv2.COLOR_BGR2HSV)
    return hsv.reshape(-1, 3)


@functools.lru_cache(maxsize=64)
def _hue_table(hue_deg: float, band_deg: float) -> NDArray[np.bool_]:
    h = np.arange(256) * 2.0  # OpenCV hue units are 2°
    diff = np.abs((h - hue_deg + 180.0) % 360.0 - 180.0)
    table: NDArray[np.bool_] = (diff <= band_deg) & (np.arange(256) < 180)
    table.setflags(write=False)
    return table


def _hue_mask(spec: ColourSpec, band_scale: float = 1.0) -> NDArray[np.bool_]:
    return _hue_table(spec.hue_deg, spec.hue_band_deg * band_scale)


def thresholds_from(
    colours: Mapping[str, ColourSpec],
    s_min: Sequence[int],
    v_gate: Sequence[int],
    band_scale: float = 1.0,
    chroma: bool = False,
    dim_v: int | None = None,
) -> Thresholds:
    """Thresholds from explicit numbers: per colour the least S (hue colours) and the V gate
    (least V for hue colours, greatest V for value colours); hue bands `band_scale` times the
    configured half-width. Where bits are free beyond the colours, `Thresholds.extra_bits`
    mark pixels that may be ink of any colour: with `chroma`, pixels more saturated than the
    strictest hue colour asks (plus `NOISY_CHROMA_MARGIN`), whatever their hue; with `dim_v`,
    pixels no brighter than it."""
    key = tuple(colours.items())
    args = (tuple(int(v) for v in s_min), tuple(int(v) for v in v_gate))
    try:
        return _thresholds_cached(key, *args, float(band_scale), chroma, dim_v)
    except TypeError:  # an unhashable colour spec: build the tables afresh
        return _build_thresholds(key, *args, float(band_scale), chroma, dim_v)


def _build_thresholds(
    items: tuple[tuple[str, ColourSpec], ...],
    s_min: tuple[int, ...],
    v_gate: tuple[int, ...],
    band_scale: float,
    chroma: bool,
    dim_v: int | None,
) -> Thresholds:
    colours = dict(items)
    names = tuple(colours)
    if len(names) > MAX_COLOURS:
        raise ValueError(f"detector: {len(names)} colours configured; at most {MAX_COLOURS}")
    tables = np.zeros((256, 3), np.uint8)
    levels = np.arange(256)
    for k, spec in enumerate(colours.values()):
        bit = np.uint8(1 << k)
        if spec.segment_by == "value":
            tables[:, 0] |= bit
            tables[:, 1] |= bit
            tables[levels <= v_gate[k], 2] |= bit
        else:
            tables[_hue_mask(spec, band_scale), 0] |= bit
            tables[levels >= s_min[k], 1] |= bit
            tables[levels >= v_gate[k], 2] |= bit
    dark = [k for k, c in enumerate(colours.values()) if c.segment_by == "value"]
    hue_colours = [k for k in range(len(names)) if k not in dark]
    extra, free = 0, len(names)
    if chroma and hue_colours and free < MAX_COLOURS:  # saturated, of any hue
        bit = np.uint8(1 << free)
        tables[:, 0] |= bit
        tables[levels >= max(s_min[k] for k in hue_colours) + NOISY_CHROMA_MARGIN, 1] |= bit
        tables[levels >= min(v_gate[k] for k in hue_colours), 2] |= bit
        extra, free = extra | (1 << free), free + 1
    if dim_v is not None and free < MAX_COLOURS:  # darker than the floor, of any colour
        bit = np.uint8(1 << free)
        tables[:, 0] |= bit
        tables[:, 1] |= bit
        tables[levels <= dim_v, 2] |= bit
        extra |= 1 << free
    lut = tables.reshape(256, 1, 3)
    lut.setflags(write=False)  # shared by every frame with these thresholds
    return Thresholds(
        names,
        s_min,
        v_gate,
        lut,
        dark_bits=sum(1 << k for k in dark),
        extra_bits=extra,
    )


_thresholds_cached = functools.lru_cache(maxsize=256)(_build_thresholds)


def paper_thresholds(colours: Mapping[str, ColourSpec]) -> Thresholds:
    """The configured thresholds as fixed numbers (the paper's S per colour; black by V)."""
    s_min = [0 if c.segment_by == "value" else c.s_min for c in colours.values()]
    v_gate = [c.v_max if c.segment_by == "value" else 0 for c in colours.values()]
    return thresholds_from(colours, s_min, v_gate)


def subsampled(image: Image, step: int) -> Image:
    """Every `step`-th pixel of every `step`-th row, as a contiguous copy. Where the size
    divides by `step` this is a nearest-neighbour resize, the same pixels about 4× faster
    than numpy's copy of a strided view."""
    h, w = image.shape[:2]
    if h % step == 0 and w % step == 0 and h and w:
        out: Image = cv2.resize(image, (w // step, h // step), interpolation=cv2.INTER_NEAREST)
        return out
    return np.ascontiguousarray(image[::step, ::step])


def histogram_quantile(hist: NDArray[Any], q: float) -> float:
    """The q-quantile (0–1) of a 256-bin histogram."""
    cum = np.cumsum(hist.ravel())
    total = float(cum[-1])
    return float(np.searchsorted(cum, q * total)) if total > 0 else 0.0


def _floor_level(hist: NDArray[Any], robust: bool) -> float:
    """The top of the floor's saturation in a hue band: the 75th percentile, unless ink fills
    much of the band (a pattern close in front), when the lower half's spread says where the
    floor ends (median + 2 × (median − 25th percentile))."""
    p25, p50, p75 = (histogram_quantile(hist, q) for q in (0.25, 0.5, 0.75))
    if not robust:
        return p75
    return min(p75, p50 + 2.0 * (p50 - p25))


def adaptive_thresholds(
    hsv: Image,
    colours: Mapping[str, ColourSpec],
    *,
    noise_v: float | None = None,
    s_max: int | None = None,
) -> Thresholds:
    """Thresholds adapted to this frame (`hsv` may be a reduced copy; `noise_v` its grain
    measured on a finer copy, else measured on `hsv`; `s_max` a ceiling for the saturation
    thresholds of frames that are not grainy).

    Hue colours: S threshold = the top of the floor's saturation inside the colour's hue band
    (`_floor_level`), plus a margin, never above the configured S (so a view filled with ink
    keeps the configured threshold) and never below 25; V gate = `HUE_V_GATE` of the median V,
    so dark pixels, whose hue is meaningless, are not read as colour. Black: V threshold = 45 % of
    the median V, never above the configured one. A dark, grainy frame (`is_noisy`) widens
    the hue bands by `NOISY_BAND_SCALE` (its casts and chroma noise move ink hues) and reads
    the floor's level robustly to ink filling the band."""
    hsv = np.ascontiguousarray(hsv)
    median_v = histogram_quantile(cv2.calcHist([hsv], [2], None, [256], [0, 256]), 0.5)
    v_gate = max(12, int(HUE_V_GATE * median_v))
    bright = cv2.compare(hsv[..., 2], v_gate, cv2.CMP_GE)  # type: ignore[call-overload]
    grain = image_noise(hsv[..., 2]) if noise_v is None else noise_v
    noisy = is_noisy(median_v, grain)
    band_scale = NOISY_BAND_SCALE if noisy else 1.0
    # one (H, S) histogram of the lit pixels; each colour's S histogram is its hue band's rows
    hue_sat = cv2.calcHist([hsv], [0, 1], bright, [180, 256], [0, 180, 0, 256])
    s_mins, gates = [], []
    for spec in colours.values():
        if spec.segment_by == "value":
            s_mins.append(0)
            gates.append(int(min(spec.v_max, max(8.0, 0.45 * median_v))))
            continue
        hist = hue_sat[_hue_mask(spec, band_scale)[:180]].sum(axis=0)
        floor_s = _floor_level(hist, noisy) if float(hist.sum()) > 16 else 0.0
        cap = spec.s_min if noisy or s_max is None else min(spec.s_min, s_max)
        s_mins.append(int(min(cap, max(25.0, floor_s + 25.0))))
        gates.append(v_gate)
    dim_v = int(NOISY_DIM_FRACTION * median_v) if noisy else None
    thr = thresholds_from(colours, s_mins, gates, band_scale, chroma=noisy, dim_v=dim_v)
    return replace(thr, median_v=median_v, noise_v=grain)


def label_image(hsv: Image, thresholds: Thresholds) -> Image:
    """Step 2 (ii)–(v): uint8 label image, bit k set where colour k passes, 0 elsewhere.
    (One three-channel table lookup, split into its planes in one pass, then the AND of
    the planes in place: a strided channel view handed to OpenCV is copied for each AND,
    a fifth slower in all at 640 × 480.)"""
    h_bits, s_bits, v_bits = cv2.split(cv2.LUT(hsv, thresholds.lut))
    cv2.bitwise_and(h_bits, s_bits, dst=h_bits)
    return cv2.bitwise_and(h_bits, v_bits, dst=h_bits)


def colour_ranges(thresholds: Thresholds, colour: str) -> list[HsvRange] | None:
    """The HSV boxes whose union is where `colour` passes `label_image`: one per run of its
    hue band (two where it wraps round 0, as red's does) with its S and V ranges; [] where
    nothing can pass, None where its S or V set is not one range (then `label_image`).
    Worked out once per thresholds and colour (the caller must not change the list)."""
    cache = thresholds._ranges
    if colour not in cache:
        cache[colour] = _colour_ranges(thresholds, colour)
    return cache[colour]


def _colour_ranges(thresholds: Thresholds, colour: str) -> list[HsvRange] | None:
    bit = thresholds.bit(colour)
    table = (thresholds.lut.reshape(256, 3) & bit) > 0
    runs = [_runs(table[:, c]) for c in range(3)]
    if not all(runs):
        return []
    if len(runs[1]) > 1 or len(runs[2]) > 1:
        return None
    (s0, s1), (v0, v1) = runs[1][0], runs[2][0]
    return [((h0, s0, v0), (h1, s1, v1)) for h0, h1 in runs[0]]


def _runs(on: NDArray[np.bool_]) -> list[tuple[int, int]]:
    """The inclusive (first, last) index of each run of True in `on`."""
    edges = np.flatnonzero(np.diff(np.concatenate(([0], on.astype(np.int8), [0]))))
    return [(int(a), int(b) - 1) for a, b in zip(edges[::2], edges[1::2], strict=True)]


def colour_in_ranges(hsv: Image, ranges: list[HsvRange]) -> Image:
    """uint8 mask, 255 where a pixel of `hsv` is in any of the boxes of `colour_ranges`: one
    colour's `label_image` bit, in one or two range tests instead of three table lookups."""
    if not ranges:
        return np.zeros(hsv.shape[:2], np.uint8)
    mask: Image = cv2.inRange(hsv, *ranges[0])
    for lo, hi in ranges[1:]:
        mask = cv2.bitwise_or(mask, cv2.inRange(hsv, lo, hi))
    return mask


@functools.lru_cache(maxsize=64)
def _bit_table(bit: int) -> Image:
    table = np.where(np.arange(256) & bit, 255, 0).astype(np.uint8)
    table.setflags(write=False)
    return table


def colour_mask(labels: Image, bit: int) -> Image:
    """uint8 mask (255 where any of the bits `bit` of the label image is set, 0 elsewhere)."""
    mask: Image = cv2.LUT(labels, _bit_table(bit))
    return mask


def close_mask(mask: Image, s_se_px: int) -> Image:
    """Step 2 (vi): morphological closing with a (2·S_SE + 1)² square element."""
    if s_se_px <= 0:
        return mask
    k = 2 * s_se_px + 1
    return cv2.morphologyEx(mask, cv2.MORPH_CLOSE, np.ones((k, k), np.uint8))
