"""Image-plane stages around the sensor: sun glare, lens distortion, the meter and JPEG.

The frame before the sensor is √(linear albedo) in sRGB DN (γ = 2, so the uint8 albedo
itself) at full resolution, with the irradiance at the sensor's low resolution. Sun glare
adds white light in the squared domain; lens distortion remaps both from the undistorted
render; the auto-exposure meters their product on a nearest-neighbour sample; after the
sensor, an IP camera's JPEG round trip.
"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel

__all__ = [
    "Maps",
    "add_glare",
    "as_float32",
    "distort",
    "distortion_maps",
    "jpeg_roundtrip",
    "metered_mean",
]

U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely
F32 = NDArray[Any]  # float32 images

Maps = tuple[F32, F32]  # cv2.remap's x and y tables


def as_float32(sqrt_albedo: U8 | F32, buffer: F32) -> F32:
    """`sqrt_albedo` as float32: itself if it is, else copied into `buffer` (reused)."""
    if sqrt_albedo.dtype == np.float32:
        return sqrt_albedo
    np.copyto(buffer, sqrt_albedo, casting="unsafe")
    return buffer


def add_glare(sqrt_albedo: F32, spec_low: F32, irr_low: F32) -> F32:
    """√(albedo² + glare) per channel, the glare (white light, in (sRGB DN)² like the square
    of the albedo) upsampled from the low-resolution specular and irradiance maps."""
    h, w = sqrt_albedo.shape[:2]
    glare = cv2.resize(
        spec_low / irr_low * np.float32(255.0**2), (w, h), interpolation=cv2.INTER_LINEAR
    )
    amplitude = cv2.sqrt(glare)
    return cv2.magnitude(sqrt_albedo, cv2.merge([amplitude, amplitude, amplitude]))


def distortion_maps(camera: CameraModel, low_size: tuple[int, int]) -> tuple[Maps, Maps]:
    """Remap tables sending each distorted pixel to where the undistorted render has it,
    at full and at the sensor's low resolution."""
    w, h = camera.width_px, camera.height_px
    uu, vv = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    undist = cv2.undistortPoints(
        np.column_stack([uu.ravel(), vv.ravel()]).reshape(-1, 1, 2),
        camera.camera_matrix,
        np.array(camera.distortion),
        P=camera.camera_matrix,
        criteria=(3, 20, 1e-10),
    ).reshape(h, w, 2)
    lw, lh = low_size
    qx, qy = w / lw, h / lh
    low = cv2.resize(undist.astype(np.float32), (lw, lh), interpolation=cv2.INTER_LINEAR)
    low_x = (low[..., 0] - (qx - 1) / 2) / qx
    low_y = (low[..., 1] - (qy - 1) / 2) / qy
    full = (undist[..., 0].astype(np.float32), undist[..., 1].astype(np.float32))
    return full, (low_x.astype(np.float32), low_y.astype(np.float32))


def distort(sqrt_albedo: F32, irr_low: F32, maps: tuple[Maps, Maps]) -> tuple[F32, F32]:
    """The albedo and the low-resolution irradiance through the lens (`distortion_maps`)."""
    full, low = maps
    return (
        cv2.remap(sqrt_albedo, *full, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
        cv2.remap(irr_low, *low, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE),
    )


def metered_mean(sqrt_albedo: U8 | F32, irr_low: F32, low_size: tuple[int, int]) -> float:
    """The scene mean the auto-exposure meters: Σ albedo · irradiance over the pixels at the
    sensor's low resolution `low_size`, relative to white under irradiance 1."""
    squares = np.square(_metered(sqrt_albedo, low_size), dtype=np.float32).reshape(-1, 3)
    weighted = float((irr_low.reshape(1, -1) @ squares).sum())  # Σ albedo · irradiance
    return weighted / (squares.size * 255**2)


def _metered(sqrt_albedo: U8 | F32, low_size: tuple[int, int]) -> U8 | F32:
    """The pixels the exposure meters: nearest neighbours at the sensor's low resolution
    (every 4th row and column where the sizes divide exactly), as a contiguous copy: numpy
    squares a strided view several times slower than OpenCV copies it."""
    return cv2.resize(sqrt_albedo, low_size, interpolation=cv2.INTER_NEAREST)


def jpeg_roundtrip(image: U8, quality: int) -> U8:
    """`image` encoded as JPEG at `quality` and decoded again (itself if OpenCV fails)."""
    ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, quality])
    decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else None
    return image if decoded is None else decoded
