"""Filling projected floor polygons into the albedo frame, anti-aliased.

Circles are filled with their area coverage: each is rasterised in its own box, supersampled
up to 8× (more for small boxes), its vertices moved half a pixel inwards to undo OpenCV's
scanline rounding, averaged back down and blended into the frame. Sheets and clutter take
OpenCV's anti-aliased fill directly. Vertices go to OpenCV in 1/16-pixel fixed point
(`SHIFT` bits). All functions work on many polygons at once where they can: numpy's
per-call cost dominates these small arrays.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "SHIFT",
    "aa_points",
    "blend_coverage",
    "coverage_boxes",
    "coverage_points",
    "half_pixel_inwards",
]

F64 = NDArray[np.float64]
U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely

SHIFT = 4  # OpenCV's fixed-point bits for polygon vertices


def coverage_boxes(
    lo: tuple[F64, F64], hi: tuple[F64, F64], w: int, h: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """Per polygon (pixel bounds `lo` = (u, v) minima and `hi` = maxima): its box
    (u0, v0, u1, v1) clipped to the image, the supersampling factor of its coverage fill,
    and whether the box is a drawable one."""
    finite = np.isfinite(lo[0]) & np.isfinite(lo[1])
    boxes = np.empty((len(finite), 4), np.intp)
    for axis, limit in ((0, w), (1, h)):
        boxes[:, axis] = np.maximum(np.floor(np.where(finite, lo[axis], 0.0)), 0)
        stop = np.ceil(np.where(finite, np.minimum(hi[axis], 2.0**20), 0.0)) + 1
        boxes[:, axis + 2] = np.minimum(stop, limit)
    extent_u, extent_v = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
    boxed = finite & (extent_u > 0) & (extent_v > 0)
    size = np.maximum(extent_u, extent_v)
    factors = np.where(size < 24, 8, np.where(size < 96, 4, np.where(size < 320, 2, 1)))
    return boxes, factors.astype(np.intp), np.asarray(boxed, dtype=np.bool_)


def coverage_points(
    uv: F64, inset: F64, origin: NDArray[np.intp], factor: NDArray[np.intp]
) -> NDArray[np.int32]:
    """Vertices in the supersampled canvases of their boxes (`origin` = (u0, v0) and the
    supersampling `factor` per vertex), moved `inset` inwards, in 1/16 canvas pixels."""
    local = ((uv - (origin - 0.5)) * factor[:, None] - 0.5 + inset) * (1 << SHIFT)
    return np.round(local).astype(np.int32)


def aa_points(uv: F64) -> NDArray[np.int32]:
    """Image vertices in 1/16 pixels for OpenCV's anti-aliased fill."""
    return np.round(np.clip(uv, -(2.0**20), 2.0**20) * (1 << SHIFT)).astype(np.int32)


def blend_coverage(
    albedo: U8, pts: NDArray[np.int32], box: list[int], f: int, bgr: tuple[int, int, int]
) -> None:
    """Blend a filled polygon into `albedo` with its exact-ish area coverage: `pts` from
    `coverage_points`, filled in box (u0, v0, u1, v1) supersampled `f` times and averaged."""
    u0, v0, u1, v1 = box
    canvas = np.zeros(((v1 - v0) * f, (u1 - u0) * f), np.uint8)
    cv2.fillPoly(canvas, [pts.reshape(-1, 1, 2)], 255, cv2.LINE_8, SHIFT)
    alpha = (
        canvas if f == 1 else cv2.resize(canvas, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA)
    )
    # region·(255 − α)/255 + ink·α/255 in 8-bit arithmetic (each term rounded: ±1 DN at most)
    region = albedo[v0:v1, u0:u1]
    alpha3 = cv2.cvtColor(alpha, cv2.COLOR_GRAY2BGR)
    kept = cv2.multiply(region, cv2.bitwise_not(alpha3), scale=1 / 255)
    ink = cv2.multiply(alpha3, (*bgr, 0), scale=1 / 255)
    cv2.add(kept, ink, dst=region)


def half_pixel_inwards(
    uv: F64, to_prev: NDArray[np.intp], to_next: NDArray[np.intp], sizes: NDArray[np.intp]
) -> F64:
    """For polygons concatenated in `uv` (`sizes`; index steps `to_prev`, `to_next` to each
    vertex's neighbours), each vertex's move half a pixel inwards along the normal of its
    neighbours' chord. OpenCV fills every pixel from round(x_left) to round(x_right) on a
    scanline, half a pixel more on each side than pixel centres inside; the move does not
    change under the supersampling's scaling."""
    index = np.arange(len(uv))
    prev, nxt = index + to_prev, index + to_next
    x, y = uv[:, 0], uv[:, 1]
    tx, ty = x[nxt] - x[prev], y[nxt] - y[prev]
    length = np.sqrt(tx * tx + ty * ty)
    length[~(length > 0)] = 1.0
    starts = np.cumsum(sizes) - sizes
    area2 = np.add.reduceat(x * y[nxt] - y * x[nxt], starts) if len(uv) else np.zeros(0)
    outwards = np.repeat(np.where(area2 > 0, -0.5, 0.5), sizes)  # (ty, -tx) if area > 0
    k = outwards / length
    move = np.empty_like(uv)
    move[:, 0], move[:, 1] = k * ty, -k * tx
    return move
