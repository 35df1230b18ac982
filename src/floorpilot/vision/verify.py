"""Step 3 (iv) checked against the image: is a path pair the visible two thirds of a home or
destination whose third circle segmentation missed?

Far away, a home's or destination's end circle is a sliver a few pixels high; it can fall
under the minimum size T or below the saturation threshold while its two neighbours are
found, and the pair then reads as a path pattern. Where the line of such a pair continues
inside the image, the third circle's place is known exactly: one spacing beyond the large
circle (home: small, large, small) or beyond the small one (destination: large, small,
large). `complete_triples` looks there, in the colour's own lenient mask (far away, also
among the pixels that blend the pair's ink with its paper: `mixture`), for ink filling the
projected circle and not its surroundings, and turns the pair into the whole pattern.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import PatternsConfig
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import floor_rim_m
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.blobs import moment_ellipse, touches_border
from floorpilot.vision.ellipses import floor_circles
from floorpilot.vision.group import Grouping, Ring, least_score_of
from floorpilot.vision.mixture import InkLine, core_bgr, ink_line, mixture_mask
from floorpilot.vision.result import Blob
from floorpilot.vision.segment import Thresholds, label_image, pixels_to_hsv, to_hsv

__all__ = [
    "blob_paper_shares",
    "colour_ink",
    "complete_triples",
    "cut_circles_fill",
    "looks_like_paper",
    "on_paper",
    "paper_share",
    "plainly_inked",
    "ring_paper_shares",
    "third_circle",
]

Image = NDArray[Any]
_RIM_POINTS = 24
_FILLED = 0.35  # least share of the projected circle that must be ink
_CLEAR = 0.12  # most share of its surroundings that may be ink
_RING = 1.6  # the surroundings: out to this many radii
_SCORE = 0.9  # a completed pattern's score, relative to its pair's
_REACH = 0.4  # a third circle's inkiest pixels: at least this far from paper to its pair's ink


def ink_reach(crop: Image, pixels: NDArray[np.bool_], line: InkLine) -> float:
    """How far from the paper towards the ink of `line` the inkiest of `pixels` (a mask of
    the BGR `crop`) reach: the 90th percentile of their blend fraction α (0 paper, 1 ink).
    Even a far sliver's core is more ink than paper; a floor's faint tint of the ink's hue
    that passes a lenient colour mask is not (five false completions reached 0.12–0.36,
    the 59 true ones 0.62 and more, in three seeded accuracy sets)."""
    bgr = crop[pixels].astype(np.float32)
    if len(bgr) == 0:
        return 0.0
    alpha = bgr @ line.affine[0, :3] + line.affine[0, 3]
    return float(np.percentile(alpha, 90))


def colour_ink(thr: Thresholds, colour: str) -> Callable[[Image], NDArray[np.bool_]]:
    """Which pixels of a BGR crop `thr` labels as `colour`."""

    def ink(crop: Image) -> NDArray[np.bool_]:
        return np.asarray((label_image(to_hsv(crop), thr) & thr.bit(colour)) > 0)

    return ink


def third_circle(
    frame: Image,
    thr: Thresholds,
    colour: str,
    centre_m: tuple[float, float],
    radius_m: float,
    size: CircleSize,
    camera: CameraModel,
    ink_of: Callable[[Image], NDArray[np.bool_]] | None = None,
    like: Callable[[], InkLine | None] | None = None,
    least_reach: float = _REACH,
) -> Ring | None:
    """The circle of `colour` expected at `centre_m` (robot frame) if the frame shows one.
    `ink_of(crop)`: which pixels of a BGR crop are ink, each judged on its own (default:
    `thr`'s mask of `colour`). `like()`: the ink line (paper to ink) of a circle of the same
    pattern, asked for once the circle is found; the inkiest of its pixels must then reach
    `least_reach` of the way along it (`ink_reach`). None (or a line too faint to measure): not
    judged. The disc's own box is judged first: most places checked hold no circle, and
    the ring round it is looked at only where the disc is filled."""
    px = camera.ground_to_pixel(floor_rim_m(*centre_m, radius_m, _RIM_POINTS))
    if not np.all(px.valid):
        return None  # not wholly in view: nothing to check
    uv = px.uv_px
    h, w = frame.shape[:2]
    u0, v0 = np.floor(uv.min(axis=0)).astype(int)
    u1, v1 = np.ceil(uv.max(axis=0)).astype(int)
    ink_in = ink_of or colour_ink(thr, colour)
    if not _disc_filled(
        frame, ink_in, uv, (max(0, u0), max(0, v0), min(w - 1, u1), min(h - 1, v1))
    ):
        return None
    pad_u, pad_v = max(3, (u1 - u0) // 3), max(3, v1 - v0)
    wu0, wv0 = max(0, u0 - pad_u), max(0, v0 - pad_v)
    wu1, wv1 = min(w - 1, u1 + pad_u), min(h - 1, v1 + pad_v)
    crop = np.ascontiguousarray(frame[wv0 : wv1 + 1, wu0 : wu1 + 1])
    ink = ink_in(crop)
    disc = np.zeros(ink.shape, np.uint8)
    rim = uv - (wu0, wv0)
    cv2.fillPoly(disc, [np.round(rim).astype(np.int32)], 1)
    ring = np.zeros_like(disc)  # out to 1.6 radii: clear of the pattern's other circles
    middle = rim.mean(axis=0)
    cv2.fillPoly(ring, [np.round(middle + _RING * (rim - middle)).astype(np.int32)], 1)
    near = cv2.dilate(disc, np.ones((3, 3), np.uint8)) > 0
    inside, around = disc > 0, (ring > 0) & ~near
    filled = int(np.count_nonzero(ink & inside))
    area = max(1, int(np.count_nonzero(inside)))
    surround = max(1, int(np.count_nonzero(around)))
    if (
        filled < 4
        or filled < _FILLED * area
        or int(np.count_nonzero(ink & around)) > _CLEAR * surround
    ):
        return None
    part = (ink & near).astype(np.uint8)
    line = like() if like is not None else None
    if line is not None and ink_reach(crop, part > 0, line) < least_reach:
        return None  # a tint of the floor, not ink like its pattern's
    m = cv2.moments(part, binaryImage=False)  # 0/1: as binaryImage, and faster
    (cu, cv), axes, angle = moment_ellipse(m)
    ys, xs = np.nonzero(part)
    centroid = (cu + wu0, cv + wv0)
    ground = camera.pixel_to_ground([centroid])
    if not ground.valid[0]:
        return None
    bbox = (int(xs.min() + wu0), int(ys.min() + wv0), int(xs.max() + wu0), int(ys.max() + wv0))
    blob = Blob(colour, float(m["m00"]), centroid, bbox, axes, angle, touches_border(bbox, (w, h)))
    gx, gy = (float(v) for v in ground.xy_m[0])
    centres, _, _ = floor_circles([blob], camera)  # perspective-correct, as every ring's
    if np.all(np.isfinite(centres[0])):
        gx, gy = float(centres[0, 0]), float(centres[0, 1])
    return Ring(blob, (gx, gy), radius_m, size, filled / area)


def _disc_filled(
    frame: Image,
    ink_of: Callable[[Image], NDArray[np.bool_]],
    rim_px: NDArray[np.float64],
    box: tuple[int, int, int, int],
) -> bool:
    """Whether the disc of outline `rim_px` (image pixels; `box` its bounding box, u0, v0,
    u1, v1) is filled with ink as `third_circle` requires (`_FILLED` of it, and 4 pixels)."""
    u0, v0, u1, v1 = box
    crop = np.ascontiguousarray(frame[v0 : v1 + 1, u0 : u1 + 1])
    disc = np.zeros(crop.shape[:2], np.uint8)
    cv2.fillPoly(disc, [np.round(rim_px - (u0, v0)).astype(np.int32)], 1)
    inside = disc > 0
    filled = int(np.count_nonzero(ink_of(crop) & inside))
    return filled >= 4 and filled >= _FILLED * max(1, int(np.count_nonzero(inside)))


def complete_triples(
    groupings: list[Grouping],
    frame: Image,
    thr: Thresholds,
    patterns: PatternsConfig,
    camera: CameraModel,
    min_score: float = 0.0,
    paper: tuple[float, float] | None = None,
    mixture_from_m: float = math.inf,
    edge_min_score: float = 0.0,
) -> list[Grouping]:
    """Each whole (not `partial`) path pair whose third circle of a home or destination shows
    in the frame, as that home or destination; every other grouping as it is. A completion
    scoring under `min_score` (`detector.min_score`), or under `edge_min_score`
    (`detector.edge_min_score`) where one of its circles is cut by the image border
    (`group.least_score_of`, as grouping judges it), is not taken: the pair stays a path.
    With `paper` = (the frame's median V, `detector.paper_min`), the third circle must have
    paper round it too (`on_paper`): a floor's own motif disc one spacing beyond a path
    pattern's sheet is not its third circle. A third circle `mixture_from_m` or further
    away that `thr`'s mask misses is looked for again among the pixels that mix the pair's
    large circle's ink with its paper (`mixture.mixture_mask`): a far sliver's colour
    washes out. Either way the third circle's inkiest pixels must reach `_REACH` (0.4) of
    the way from the paper to the pair's own ink (`ink_reach`), where that line can be
    measured."""
    out = []
    r_small, r_large = patterns.small_diameter_m / 2, patterns.large_diameter_m / 2
    for g in groupings:
        if g.kind is not PatternKind.PATH or g.partial:
            out.append(g)
            continue
        small, large = g.rings
        sx, sy = small.ground_m
        lx, ly = large.ground_m
        # the pair's ink line (paper to ink), measured once for both places
        line = functools.cache(lambda large=large: ink_line(frame, large.blob))
        for kind, centre, radius, size in (
            (PatternKind.HOME, (2 * lx - sx, 2 * ly - sy), r_small, CircleSize.SMALL),
            (PatternKind.DESTINATION, (2 * sx - lx, 2 * sy - ly), r_large, CircleSize.LARGE),
        ):
            third = third_circle(frame, thr, g.colour, centre, radius, size, camera, like=line)
            far = math.hypot(*centre) >= mixture_from_m
            if third is None and far and (pair_line := line()) is not None:
                mixed = functools.partial(mixture_mask, line=pair_line)
                third = third_circle(
                    frame, thr, g.colour, centre, radius, size, camera, mixed, like=line
                )
            if third is None:
                continue
            alone = Grouping(PatternKind.PATH, g.colour, (third,), None, 1.0)
            if paper is not None and not on_paper(alone, frame, camera, *paper):
                continue
            middle, end = (large, small) if kind is PatternKind.HOME else (small, large)
            tail, head = sorted((end, third), key=lambda r: math.hypot(*r.ground_m))
            score = float(g.score * _SCORE * min(1.0, third.fit))
            if score < least_score_of((tail, middle, head), min_score, edge_min_score):
                continue
            out.append(
                replace(g, kind=kind, rings=(tail, middle, head), direction=None, score=score)
            )
            break
        else:
            out.append(g)
    return out


_PAPER_S_MAX = 45  # paper: saturation at most this (OpenCV 0–255) ...
_PAPER_RING = (1.15, 1.4)  # ... in a ring this many radii round a circle (inside an A3 sheet)
_PAPER_T = np.linspace(0.0, math.tau, 48, endpoint=False)
# the sample points round a circle of radius 1, (144, 2): 48 angles at 3 radii in that ring
_PAPER_SAMPLES = np.vstack(
    [
        k * np.column_stack([np.cos(_PAPER_T), np.sin(_PAPER_T)])
        for k in np.linspace(*_PAPER_RING, 3)
    ]
)
_PAPER_SAMPLES.setflags(write=False)
# the unit vector of each sample's angle, (144, 2)
_PAPER_UNIT = np.tile(np.column_stack([np.cos(_PAPER_T), np.sin(_PAPER_T)]), (3, 1))
_PAPER_UNIT.setflags(write=False)


def _colours_hsv(bgr: Sequence[NDArray[np.float32]] | NDArray[np.float32]) -> NDArray[np.uint8]:
    """HSV (N, 3) of measured colours (N BGR triples, e.g. medians), each rounded to the
    nearest 8-bit colour first."""
    pixels = np.clip(np.round(np.asarray(bgr, np.float32).reshape(-1, 3)), 0, 255)
    return np.asarray(pixels_to_hsv(pixels.astype(np.uint8)), np.uint8)


def looks_like_paper(bgr: NDArray[np.float32], median_v: float) -> bool:
    """Whether a colour (BGR) is the paper's as `ring_paper_shares` judges its samples: pale
    (S ≤ 45) and at least as bright as the frame's median (any brightness when the median
    is not measured, 255)."""
    _, s, v = (int(x) for x in _colours_hsv(bgr)[0])
    return s <= _PAPER_S_MAX and (median_v >= 255 or v >= median_v)


def ring_paper_shares(
    rings: Sequence[Ring], frame: Image, median_v: float, camera: CameraModel
) -> list[float | None]:
    """For each ring, how much of the ring round it looks like the paper the patterns are
    printed on: pale (S ≤ 45) and at least as bright as the frame's median; None where
    fewer than 10 of its samples are in view (nothing to judge by)."""
    ring_pts = _PAPER_SAMPLES
    pts = np.vstack([np.asarray(r.ground_m) + r.radius_m * ring_pts for r in rings])
    px = camera.ground_to_pixel(pts)  # every ring in one projection
    h, w = frame.shape[:2]
    uv = np.where(np.isfinite(px.uv_px), px.uv_px, -1.0)
    ok = px.valid & (uv[:, 0] >= 0) & (uv[:, 1] >= 0) & (uv[:, 0] <= w - 1) & (uv[:, 1] <= h - 1)
    u, v = np.round(uv).astype(np.intp).T
    hsv = pixels_to_hsv(frame[v * ok, u * ok])
    pale = (hsv[:, 1] <= _PAPER_S_MAX) & (hsv[:, 2] >= median_v)
    shares: list[float | None] = []
    n = len(ring_pts)
    for k in range(len(rings)):
        seen = ok[k * n : (k + 1) * n]
        count = np.count_nonzero(seen)
        pale_count = np.count_nonzero(pale[k * n : (k + 1) * n] & seen)
        shares.append(float(pale_count) / count if count >= 10 else None)
    return shares


_BLOB_RING_PX = 1.0  # a blob's image ring lies this much further out, clear of its blurred rim


def blob_paper_shares(blobs: Sequence[Blob], frame: Image, median_v: float) -> list[float | None]:
    """For each blob, how much of the image ring round its moment ellipse looks like paper
    (pale and at least as bright as the frame's median, as `ring_paper_shares` judges it):
    1.15-1.4 of its semi-axes out, plus `_BLOB_RING_PX`, the image of the floor ring that
    `ring_paper_shares` samples round a circle, so that a blob is judged before it is
    measured on the floor. None where fewer than 10 of its samples are in view."""
    if not blobs:
        return []
    h, w = frame.shape[:2]
    per_blob = np.array(
        [(b.axes_px[0] / 2, b.axes_px[1] / 2, b.angle_rad, *b.centroid_px) for b in blobs]
    ).reshape(-1, 5, 1)
    a, b, angle, cu, cv = (per_blob[:, j] for j in range(5))
    x = (a * _PAPER_SAMPLES[:, 0] + _BLOB_RING_PX * _PAPER_UNIT[:, 0]).reshape(len(blobs), -1)
    y = (b * _PAPER_SAMPLES[:, 1] + _BLOB_RING_PX * _PAPER_UNIT[:, 1]).reshape(len(blobs), -1)
    ca, sa = np.cos(angle), np.sin(angle)
    u = np.round(cu + ca * x - sa * y).astype(np.intp).ravel()
    v = np.round(cv + sa * x + ca * y).astype(np.intp).ravel()
    ok = (u >= 0) & (v >= 0) & (u <= w - 1) & (v <= h - 1)
    if frame.flags.c_contiguous:  # one flat gather
        pixels = frame.reshape(-1, 3)[(v * w + u) * ok]
    else:  # a view into a larger image: not copied whole for a few samples
        pixels = frame[v * ok, u * ok]
    hsv = pixels_to_hsv(pixels)
    pale = (hsv[:, 1] <= _PAPER_S_MAX) & (hsv[:, 2] >= median_v) & ok
    n = len(_PAPER_SAMPLES)
    seen = ok.reshape(-1, n).sum(axis=1).tolist()
    counts = pale.reshape(-1, n).sum(axis=1).tolist()
    return [c / k if k >= 10 else None for c, k in zip(counts, seen, strict=True)]


def paper_share(g: Grouping, frame: Image, median_v: float, camera: CameraModel) -> float:
    """The paper round the best of the grouping's circles (`ring_paper_shares`). A floor's
    own motif discs that line up like a pattern (tiles, checker) have none; 1.0 when no ring
    is in view."""
    shares = [s for s in ring_paper_shares(g.rings, frame, median_v, camera) if s is not None]
    return max(shares) if shares else 1.0


def on_paper(
    g: Grouping, frame: Image, camera: CameraModel, median_v: float, paper_min: float
) -> bool:
    """Whether the grouping shows paper round a circle (`paper_share` ≥ `paper_min`);
    always true with `paper_min` 0 or a frame whose median brightness is not measured."""
    if paper_min <= 0 or median_v >= 255:
        return True
    return paper_share(g, frame, median_v, camera) >= paper_min


_INK_CHROMA = 0.15  # a hue ink's large circle: core chroma at least this share of the median V
_INK_S = 0.8  # ... and core saturation at least this share of the colour's own S (`s_min`),
_INK_S_GRAINY = 0.65  # ... or this share in a frame of `_CLEAN_GRAIN_V` or more grain
_CLEAN_GRAIN_V = 2.0  # `segment.image_noise` under this: a well-lit exposure (about 1)


def plainly_inked(
    g: Grouping, frame: Image, median_v: float, colour_s: float = 0.0, grain_v: float = 0.0
) -> bool:
    """Whether a grouping of a hue colour shows its colour plainly in a large circle: the
    circle's core (`mixture.core_bgr`) of chroma (max − min of B, G, R) at least
    `_INK_CHROMA` of the frame's median brightness, and of saturation at least `_INK_S` of
    `colour_s`, the colour's configured S (the paper's S_colour for its ink; 0: not judged),
    or `_INK_S_GRAINY` of it in a frame whose grain (`grain_v`) is `_CLEAN_GRAIN_V` or more.

    Chroma: a near-black floor square next to a coloured mat, tinted by JPEG's shared
    chroma, reads saturated (S = chroma / V, and V is small) and passes the hue mask; its
    chroma is a tenth of the median. In good light (frames not `segment.is_noisy`), in
    three seeded accuracy sets, the large circles of 3,557 counted true detections measured
    0.25 and more and those of far (5 m) green patterns the benchmark does not count 0.17
    and more; three phantom paths on checker floors measured 0.10–0.15 (two more, 0.19, are
    not told apart by this).

    Saturation: the frame's threshold lies well under an ink's own S (at most
    `detector.adaptive_s_max`, 50, so that a far circle's rim blurred into its paper is
    found), and so do slivers that only just pass it: a wood floor's colour that JPEG's
    shared chroma bleeds onto the edge of a white sheet beside it, a red cable's pieces
    on a checker floor. In ten seeded accuracy sets in full to medium light, true
    detections 3–9 m away had large-circle cores of S 85 and more (99.9 %; 103 at the
    1st percentile, nearer ones 164); of the 43 false ones as far away, the 11 such
    slivers measured 50–70. Dim light desaturates a far thin circle's core: true green ones
    at 3.7–4.2 m measured 62–71 in frames of grain 2–4.

    True when no large circle's core is in view."""
    if median_v <= 0 or median_v >= 255:
        return True
    cores = [core_bgr(frame, r.blob) for r in g.rings if r.size is CircleSize.LARGE]
    seen = [c for c in cores if c is not None]
    if not seen:
        return True
    least_s = (_INK_S if grain_v < _CLEAN_GRAIN_V else _INK_S_GRAINY) * colour_s
    saturations = _colours_hsv(seen)[:, 1].tolist()
    return any(
        float(core.max() - core.min()) >= _INK_CHROMA * median_v and s >= least_s
        for core, s in zip(seen, saturations, strict=True)
    )


_CUT_FILL = 0.25  # a cut large circle's blob fills at least this share of its visible part


def _visible_area_px(
    ring: Ring, radius_m: float, camera: CameraModel, size: tuple[int, int]
) -> float:
    """Pixels inside the image where a floor circle of `radius_m` at the ring's centre
    images (0 when its rim does not project)."""
    px = camera.ground_to_pixel(floor_rim_m(*ring.ground_m, radius_m, 64))
    if not np.all(np.isfinite(px.uv_px)):
        return 0.0
    w, h = size
    rim = np.round(px.uv_px).astype(np.int32)
    u0, v0 = np.maximum(rim.min(axis=0), 0)
    u1, v1 = np.minimum(rim.max(axis=0), (w - 1, h - 1))
    if u1 < u0 or v1 < v0:
        return 0.0
    mask = np.zeros((int(v1 - v0 + 1), int(u1 - u0 + 1)), np.uint8)
    cv2.fillPoly(mask, [rim - (u0, v0)], 1)
    return float(np.count_nonzero(mask))


def cut_circles_fill(
    g: Grouping, camera: CameraModel, large_radius_m: float, size: tuple[int, int]
) -> bool:
    """Whether each large circle of the grouping that the image edge cuts fills the part of
    it in view as a circle's blob does: its area at least a quarter of the pixels in the
    image where a large circle at its floor centre images. Such a ring is sized from its arc
    alone (`circles.fit_floor_circle`), so a motif's sliver at the edge can fit a large
    circle it hardly fills (a whole blob's axes tie its area to its circle). In three seeded
    accuracy sets the cut large circles of true patterns filled 0.48 and more of their place
    (over 500 detections), two phantom paths of tile motifs 0.06. (Overfilling is no sign:
    true cut circles that merged with the floor at the edge filled up to 5.9 times.)"""
    for r in g.rings:
        if r.size is not CircleSize.LARGE or not r.blob.touches_edge:
            continue
        area = _visible_area_px(r, large_radius_m, camera, size)
        if area > 0 and r.blob.area_px < _CUT_FILL * area:
            return False
    return True
