"""The floor as the camera sees it: the image↔floor homography and the mip-banded texture warp.

`homography_img_from_world` maps floor points (x_w, y_w, 1) to undistorted pinhole pixels;
`warp_floor` samples a `FloorTexture` through its inverse into a reused uint8 frame, one band
of image rows per mip level (chosen from the floor footprint of a pixel), so far floor does
not shimmer. Bands that stay inside the texture's tiled copy are warped without wrap-around.

The 3×3 arithmetic is written out in scalars: numpy's per-call cost on 3×3 arrays is larger
than the arithmetic itself.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.floors import FloorTexture
from floorpilot.sim.site import Pose

__all__ = ["homography_img_from_world", "inverse3", "warp_floor"]

F64 = NDArray[np.float64]
U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely

Rows = list[list[float]]  # a 3×3 matrix as nested lists, for scalar arithmetic


def homography_img_from_world(cam: CameraModel, pose: Pose) -> F64:
    """3×3 H with pixel ~ H · (x_w, y_w, 1) for floor points (undistorted pinhole).

    Written out in scalars (`CameraModel.opencv_pose` and the camera matrix, then the pose):
    numpy's small-array calls cost more than this arithmetic."""
    ct, st = math.cos(cam.tilt_rad), math.sin(cam.tilt_rad)
    cp, sp = math.cos(cam.pan_rad), math.sin(cam.pan_rad)
    # rows of R_cam_from_robot: the camera's right, down and forward axes in the robot frame
    right = (sp, -cp, 0.0)
    forward = (ct * cp, ct * sp, -st)
    down = (
        forward[1] * right[2] - forward[2] * right[1],
        forward[2] * right[0] - forward[0] * right[2],
        forward[0] * right[1] - forward[1] * right[0],
    )
    h_m = cam.height_m
    # robot floor (x, y, 1) → camera: columns R[:, 0], R[:, 1] and t = −R · (0, 0, h)
    cam_rows = [(a[0], a[1], -a[2] * h_m) for a in (right, down, forward)]
    z = cam_rows[2]
    img = (
        [cam.fx_px * x + cam.cx_px * w for x, w in zip(cam_rows[0], z, strict=True)],
        [cam.fy_px * y + cam.cy_px * w for y, w in zip(cam_rows[1], z, strict=True)],
        list(z),
    )
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    tx, ty = -(c * pose.x_m + s * pose.y_m), s * pose.x_m - c * pose.y_m
    return np.array(
        [[r[0] * c - r[1] * s, r[0] * s + r[1] * c, r[0] * tx + r[1] * ty + r[2]] for r in img]
    )


def inverse3(m: F64) -> F64:
    """The inverse of a 3×3 matrix by its adjugate (numpy's LAPACK call costs more)."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    cof = (e * i - f * h, f * g - d * i, d * h - e * g)
    det = a * cof[0] + b * cof[1] + c * cof[2]
    adjugate = [
        [cof[0], c * h - b * i, b * f - c * e],
        [cof[1], a * i - c * g, c * d - a * f],
        [cof[2], b * g - a * h, a * e - b * d],
    ]
    inverse: F64 = np.array(adjugate, dtype=np.float64) / det
    return inverse


def warp_floor(texture: FloorTexture, world_from_img: F64, cam: CameraModel, out: U8) -> U8:
    """The floor texture under every pixel of the undistorted `cam`, written into `out`
    ((H, W, 3) uint8, reused every frame) and returned."""
    w, h = cam.width_px, cam.height_px
    tex = texture
    levels = _row_levels(world_from_img, cam, tex.texel_m, len(tex.levels))
    # One band of rows per mip level, its matrix built in scalars (a handful of bands)
    starts = [0, *(np.flatnonzero(np.diff(levels)) + 1).tolist()]
    ends = [*starts[1:], h]
    rows = world_from_img.tolist()
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    for level, start, end in zip(levels[starts].tolist(), starts, ends, strict=True):
        scale = 1.0 / (tex.texel_m * 2.0**level)
        tex_from_band = _band_matrix(rows, scale, start)
        n = tex.levels[level].shape[0]
        lo, hi = _texture_box(tex_from_band, w, end - start)
        offset = [math.floor(value / n) * n for value in lo]
        if all(b - o < tex.tiles[level] * n - 2 for b, o in zip(hi, offset, strict=True)):
            # inside the tiled copy: no wrap-around sampling
            cv2.warpPerspective(
                tex.tiled[level],
                np.array(_moved(tex_from_band, offset)),
                (w, end - start),
                dst=out[start:end],
                flags=flags,
                borderMode=cv2.BORDER_REPLICATE,
            )
        else:
            cv2.warpPerspective(
                tex.levels[level],
                np.array(tex_from_band),
                (w, end - start),
                dst=out[start:end],
                flags=flags,
                borderMode=cv2.BORDER_WRAP,
            )
    return out


def _band_matrix(world_from_img: Rows, texels_per_m: float, start_row: int) -> Rows:
    """Texture pixel (x, y, 1) from (u, v − start_row, 1) of a band of image rows:
    texture-from-floor (scale, pixel centres at half texels) · `world_from_img` · row shift."""
    w0, w1, w2 = world_from_img
    tex = [
        [texels_per_m * a - 0.5 * b for a, b in zip(w0, w2, strict=True)],
        [texels_per_m * a - 0.5 * b for a, b in zip(w1, w2, strict=True)],
        list(w2),
    ]
    return [[r[0], r[1], r[2] + start_row * r[1]] for r in tex]


def _texture_box(m: Rows, width_px: int, rows: int) -> tuple[list[float], list[float]]:
    """Bounds (x, y minima and maxima) in the texture of the corners of a `rows` × `width_px`
    band warped by `m` (the band's outer pixel edges)."""
    xs, ys = [], []
    for u in (-0.5, width_px - 0.5):
        for v in (-0.5, rows - 0.5):
            z = m[2][0] * u + m[2][1] * v + m[2][2]
            xs.append((m[0][0] * u + m[0][1] * v + m[0][2]) / z)
            ys.append((m[1][0] * u + m[1][1] * v + m[1][2]) / z)
    return [min(xs), min(ys)], [max(xs), max(ys)]


def _moved(m: Rows, offset: list[float]) -> Rows:
    """`m` followed by a move of the texture origin to `offset` (x, y)."""
    return [
        [a - offset[0] * c for a, c in zip(m[0], m[2], strict=True)],
        [b - offset[1] * c for b, c in zip(m[1], m[2], strict=True)],
        list(m[2]),
    ]


def _row_levels(
    world_from_img: F64, cam: CameraModel, texel_m: float, n_levels: int
) -> NDArray[np.int64]:
    """Mip level per image row from the floor footprint of one pixel (geometric mean of the
    floor steps to the next column and the next row, at the centre column)."""
    m = world_from_img
    v = np.arange(cam.height_px + 1, dtype=np.float64)
    hom = np.outer(m[:, 1], v) + (m[:, 0] * cam.cx_px + m[:, 2])[:, None]  # (u, v, 1) → floor
    xy = hom[:2] / hom[2]  # the floor under (u, v) for v = 0 … H
    right = (hom[:2, :-1] + m[:2, :1]) / (hom[2, :-1] + m[2, 0])  # … and under (u + 1, v)
    du, dv = right - xy[:, :-1], xy[:, 1:] - xy[:, :-1]
    area = np.sqrt((du * du).sum(axis=0) * (dv * dv).sum(axis=0)) / (texel_m * texel_m)
    with np.errstate(divide="ignore", invalid="ignore"):  # beyond the horizon: nan
        level = np.floor(0.5 * np.log2(np.maximum(area, 1e-18)) + 0.5)
    level[~(level < n_levels - 1)] = n_levels - 1  # nan and too far: the coarsest level
    return np.asarray(np.maximum(level, 0), dtype=np.int64)
