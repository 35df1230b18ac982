"""The site's light: large-scale irradiance variation, soft shadows and sun patches.

`light_map` builds two low-resolution float32 maps over the whole site once (an irradiance
factor around 1 and a specular glare term, both linear); `warp_light` shows one of them as
the camera sees it, at the sensor's low resolution, through the floor's homography.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.site import Site

__all__ = ["light_frames", "light_map", "warp_light"]

F64 = NDArray[np.float64]
F32 = NDArray[Any]  # float32 images; OpenCV's stubs type its results loosely


def light_map(
    site: Site, rng: np.random.Generator, *, light_texel_m: float, shadows: int, sun_patches: int
) -> tuple[F32, F32]:
    """Two (H, W) float32 maps over the site: irradiance factor and specular glare (linear),
    with `shadows` soft shadows and `sun_patches` window-shaped patches of direct sun."""
    nx = math.ceil(site.size_m[0] / light_texel_m) + 1
    ny = math.ceil(site.size_m[1] / light_texel_m) + 1
    small = rng.standard_normal((max(ny // 50, 2), max(nx // 50, 2))).astype(np.float32)
    irr = 1 + 0.06 * cv2.resize(small, (nx, ny), interpolation=cv2.INTER_CUBIC)
    spec = np.zeros((ny, nx), np.float32)
    for _ in range(shadows):
        shadow: F32 = np.zeros((ny, nx), np.float32)
        centre = (int(rng.uniform(0, nx)), int(rng.uniform(0, ny)))
        axes = (
            int(rng.uniform(0.3, 1.5) / light_texel_m),
            int(rng.uniform(0.2, 0.8) / light_texel_m),
        )
        cv2.ellipse(shadow, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
        shadow = cv2.GaussianBlur(shadow, (0, 0), 0.15 / light_texel_m)
        irr *= 1 - rng.uniform(0.4, 0.6) * shadow
    for _ in range(sun_patches):
        patch: F32 = np.zeros((ny, nx), np.float32)
        cx, cy = rng.uniform(0, nx), rng.uniform(0, ny)
        half = np.array([rng.uniform(0.4, 1.2), rng.uniform(0.2, 0.6)]) / light_texel_m
        angle = rng.uniform(0, math.pi)
        c, s = math.cos(angle), math.sin(angle)
        corners = np.array([[-1, -1], [1, -1], [1.3, 1], [-0.7, 1]]) * half  # a skewed window
        pts = corners @ np.array([[c, s], [-s, c]]) + (cx, cy)
        cv2.fillPoly(patch, [np.round(pts).astype(np.int32)], 1.0, cv2.LINE_AA)
        patch = cv2.GaussianBlur(patch, (0, 0), 0.05 / light_texel_m)
        irr += rng.uniform(1.5, 3.0) * patch  # direct sun on top of room light
        spec += rng.uniform(0.6, 1.6) * patch  # glare: white light that washes out colour
    return np.ascontiguousarray(irr, np.float32), spec


def light_frames(
    light_texel_m: float, low_size: tuple[int, int], camera: CameraModel
) -> tuple[F64, F64]:
    """(light-map texel from floor, full-resolution pixel from low-resolution pixel)."""
    t = light_texel_m
    lw, lh = low_size
    qx, qy = camera.width_px / lw, camera.height_px / lh
    tex_from_world = np.array([[1 / t, 0, -0.5], [0, 1 / t, -0.5], [0, 0, 1.0]])
    img_from_low = np.array([[qx, 0, (qx - 1) / 2], [0, qy, (qy - 1) / 2], [0, 0, 1.0]])
    return tex_from_world, img_from_low


def warp_light(
    light_map: F32, frames: tuple[F64, F64], world_from_img: F64, low_size: tuple[int, int]
) -> F32:
    """A light map as the camera sees it, at the sensor's low resolution `low_size`
    ((W/4, H/4)); `frames` from `light_frames`. One channel per map: OpenCV warps
    single-channel float images several times faster than two-channel ones."""
    tex_from_world, img_from_low = frames
    m = tex_from_world @ world_from_img @ img_from_low
    return cv2.warpPerspective(
        light_map,
        m,
        low_size,
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )
