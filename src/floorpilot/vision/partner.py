"""Step 3 (ii) checked against the image: the small circle of a large one found alone.

Far away, a path pattern's small circle images as a sliver about 20 × 2 px whose colour the
camera's blur and chroma noise wash out: it can fall under the saturation threshold or the
minimum size T while its large circle, four times the area, is found. The small circle then
lies one pattern spacing from the large one, in an unknown direction. `find_partners` looks
for it in the colour's lenient mask round each lone large circle, and where that finds none,
among the pixels that blend the large circle's own ink with its paper (`mixture`): each
piece of ink whose floor position is one spacing away is checked like a missing third
circle (`verify.third_circle`: ink filling the projected circle, clear surroundings, and
ink like the large circle's own: its inkiest pixels reach `_LEAST_REACH` of the way from
the large circle's paper to its ink).
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import PatternsConfig
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import floor_rim_m
from floorpilot.patterns.layout import CircleSize
from floorpilot.vision.blobs import components
from floorpilot.vision.group import Ring
from floorpilot.vision.mixture import InkLine, ink_line, mixture_mask
from floorpilot.vision.segment import Thresholds
from floorpilot.vision.verify import colour_ink, third_circle

__all__ = ["find_partners"]

Image = NDArray[Any]
_MAX_SEARCHES = 6  # lone large circles searched per colour and frame, nearest first
_MIN_PIECE_PX = 4  # least ink of a piece worth checking
_MAX_CHECKS = 3  # pieces checked per lone circle, nearest one spacing away first
_LEAST_REACH = 0.15  # a partner's inkiest pixels: this far from paper to its large one's ink


def _window(
    centre_m: tuple[float, float], reach_m: float, camera: CameraModel, size: tuple[int, int]
) -> tuple[int, int, int, int] | None:
    """Pixel box round the floor circle of `reach_m` about `centre_m` (None: not in view)."""
    px = camera.ground_to_pixel(floor_rim_m(*centre_m, reach_m, 24))
    uv = px.uv_px[px.valid]
    if len(uv) < 3:
        return None
    w, h = size
    u0, v0 = np.floor(uv.min(axis=0)).astype(int)
    u1, v1 = np.ceil(uv.max(axis=0)).astype(int)
    u0, v0, u1, v1 = max(0, u0), max(0, v0), min(w - 1, u1), min(h - 1, v1)
    if u1 <= u0 or v1 <= v0:
        return None
    return int(u0), int(v0), int(u1), int(v1)


def _erase(ink: Image, ring: Ring, offset: tuple[int, int]) -> None:
    """Clear the ring's own ellipse, a pixel wider all round, from the crop's ink."""
    b = ring.blob
    cu, cv = b.centroid_px[0] - offset[0], b.centroid_px[1] - offset[1]
    axes = (round(b.axes_px[0] / 2 + 1), round(b.axes_px[1] / 2 + 1))
    centre = (round(cu), round(cv))
    cv2.ellipse(ink, centre, axes, math.degrees(b.angle_rad), 0, 360, 0, -1)


def find_partners(
    lone: list[Ring],
    frame: Image,
    thr: Thresholds,
    patterns: PatternsConfig,
    camera: CameraModel,
    spacing_tolerance: float,
    *,
    by_colour: bool = True,
    within_m: float = math.inf,
    grainy: bool = False,
) -> list[tuple[Ring, Ring]]:
    """(small, large) for each lone large ring (one colour, nearest first, at most
    `_MAX_SEARCHES`) whose small circle shows one spacing away: in `thr`'s (lenient) mask
    (unless not `by_colour`), else among the pixels that mix the large ring's own ink with
    its paper (`mixture.mixture_mask`), where a far sliver's washed-out colour shows. The
    mix is sought only within `within_m` (below). In a `grainy` frame (high gain) the
    colour mask too is searched only within `within_m` (where a small circle images to
    T pixels or more): beyond it, its chroma speckle made "small circles" for lone floor
    motifs; within it, a true small circle whose colour the noise washed out under the
    full-resolution threshold still shows in the lenient mask, where chroma noise pushes
    its pixels off the mix's line (dark recall on three seeded accuracy sets +1.0 to +1.4
    points, dim +0.3 on one, for two more false positives in all). *Within* is said of
    the pair, not of its large ring alone: a large ring up to one spacing (and its
    tolerance) beyond `within_m` is searched round, at places within it only, for a small
    circle that lies within it. An outbound path's small circle is the nearer: at full
    gain, paths whose large circle lay up to 0.4 m beyond that range and whose small one
    imaged to 30-37 px (T = 30) went unsearched. Dark recall +0.5 to +1.5 points on seeds
    2024, 7 and 11, +1.2 and +1.3 on held-out seeds 13 and 17, +0.6 on 19 (dim +0.5 and
    +0.3 on seeds 7 and 17); false positives on the six sets 82 -> 80.

    Either way a partner must be ink like its large circle's (`_LEAST_REACH`, where the
    large circle's paper-to-ink line can be measured). A lenient mask also passes a dark
    tile's faint tint of the hue, and a chroma fringe: on three seeded 640×480 accuracy
    sets (1000 frames each) the six false paths it made reached -0.02 to 0.12; the true
    partners reached 0.4 or more but three, at 0.17, 0.27 and 0.38 (a far sliver blends
    with its paper more than a nearer third circle, which must reach `verify`'s 0.4).
    False positives 28 -> 25 (seed 2024 bright 2 -> 1, seed 7 dim 3 -> 2, seed 11 dark
    7 -> 6, whose recall went 91.3 -> 91.5 %), recall unchanged everywhere else."""
    h, w = frame.shape[:2]
    sp, r_small = patterns.spacing_m, patterns.small_diameter_m / 2
    found: list[tuple[Ring, Ring]] = []
    for large in sorted(lone, key=lambda r: math.hypot(*r.ground_m))[:_MAX_SEARCHES]:
        box = _window(large.ground_m, sp * (1 + spacing_tolerance) + r_small, camera, (w, h))
        if box is None:
            continue
        u0, v0, u1, v1 = box
        crop = np.ascontiguousarray(frame[v0 : v1 + 1, u0 : u1 + 1])
        args = (crop, (u0, v0), large, frame, thr, camera, sp, spacing_tolerance, r_small)
        line = functools.cache(lambda large=large: ink_line(frame, large.blob))
        range_m = math.hypot(*large.ground_m)
        within = range_m - sp * (1 + spacing_tolerance) <= within_m  # its partner may be
        reach_m = math.inf if range_m <= within_m else within_m  # ... where the partner is
        small = None
        if by_colour and (within or not grainy):
            ink = colour_ink(thr, large.blob.colour)
            small = _partner(ink, *args, line, scan=grainy, within_m=reach_m)
        if small is None and within and (pair_line := line()) is not None:
            mixed = functools.partial(mixture_mask, line=pair_line)
            small = _partner(mixed, *args, line, scan=grainy, within_m=reach_m)
        if small is not None:
            found.append((small, large))
    return found


def _partner(
    ink_of: Callable[[Image], NDArray[np.bool_]],
    crop: Image,
    offset: tuple[int, int],
    large: Ring,
    frame: Image,
    thr: Thresholds,
    camera: CameraModel,
    spacing_m: float,
    spacing_tolerance: float,
    r_small: float,
    like: Callable[[], InkLine | None] | None = None,
    scan: bool = False,
    within_m: float = math.inf,
) -> Ring | None:
    """The small circle of `large` among the ink (`ink_of`) of the window `crop` at
    `offset`: a piece one spacing away that `verify.third_circle` confirms, whole, and as
    inky as `like()` (the large circle's paper-to-ink line) asks, where given. With
    `scan`, where no piece's centre does, the places one spacing away that fall on ink
    (`_on_spacing_circle`). Only places within `within_m` of the robot are checked, and
    only a circle found within it is taken."""
    ink = ink_of(crop).astype(np.uint8)
    _erase(ink, large, offset)  # a small circle along the view touches it there
    n, _, stats, centroids = components(ink)
    pieces = [i for i in range(1, n) if stats[i, 4] >= _MIN_PIECE_PX]
    if not pieces:
        return None
    ground = camera.pixel_to_ground(centroids[pieces] + offset)
    d = np.hypot(*(ground.xy_m - np.asarray(large.ground_m)).T)
    near = ground.valid & (np.abs(d - spacing_m) <= spacing_tolerance * spacing_m)
    places = [
        (float(ground.xy_m[k, 0]), float(ground.xy_m[k, 1]))
        for k in np.argsort(np.abs(d - spacing_m))
        if near[k] and math.hypot(*ground.xy_m[k]) <= within_m
    ][:_MAX_CHECKS]
    if scan:
        on_circle = _on_spacing_circle(ink, offset, large, camera, spacing_m)
        places += [p for p in on_circle if math.hypot(*p) <= within_m]
    for centre in places:
        small = third_circle(
            frame,
            thr,
            large.blob.colour,
            centre,
            r_small,
            CircleSize.SMALL,
            camera,
            ink_of,
            like,
            least_reach=_LEAST_REACH,
        )
        if small is None or small.blob.touches_edge:  # found by place: whole
            continue
        if math.hypot(*small.ground_m) <= within_m:
            return small
    return None


_SCAN_ANGLES = 60  # `_on_spacing_circle`: places every 6° round the large circle ...
_MAX_SCANS = 8  # ... at most this many of them checked, no two neighbours


def _on_spacing_circle(
    ink: Image, offset: tuple[int, int], large: Ring, camera: CameraModel, spacing_m: float
) -> list[tuple[float, float]]:
    """Floor places one spacing from `large` whose pixel is ink in `ink` (the window at
    `offset`), every `_SCAN_ANGLES`-th of a turn, no two neighbours, at most `_MAX_SCANS`.
    In a grainy frame the ink mask joins a far small circle with the noise and the large
    circle's halo into one wide piece whose centre is not its place; its place is still
    one spacing from the large circle (dark recall +0.3 to +0.9 points, dim +0.25 on one
    of three seeded accuracy sets, no more false positives)."""
    places = floor_rim_m(*large.ground_m, spacing_m, _SCAN_ANGLES)
    px = camera.ground_to_pixel(places)
    uv = np.round(px.uv_px - offset)
    h, w = ink.shape
    out: list[tuple[float, float]] = []
    last = -2
    for j in np.flatnonzero(px.valid):
        u, v = int(uv[j, 0]), int(uv[j, 1])
        if 0 <= u < w and 0 <= v < h and ink[v, u] and j - last >= 2:
            out.append((float(places[j, 0]), float(places[j, 1])))
            last = int(j)
            if len(out) == _MAX_SCANS:
                break
    return out
