"""Synthetic chessboard images: a printed board seen through a (distorted) pinhole camera.

Used to test calibration against known truth. Two views are rendered:

* :func:`render_board` — a board held at any pose in front of a camera with intrinsics ``K``
  and OpenCV distortion (for intrinsics calibration);
* :func:`render_floor_board` — a board lying flat on the floor, seen by a mounted
  :class:`~floorpilot.geometry.camera.CameraModel` (for mount calibration).

Each output pixel is supersampled on an ``s × s`` grid of sub-pixel positions. At every pixel
corner the undistorted ray is found exactly (``cv2.undistortPoints`` run to convergence, or
``CameraModel.pixel_to_ground`` on the floor) and intersected with the board plane; the
board coordinates of the samples are interpolated bilinearly between the corners (the map
is smooth: the error is ~1e-4 px). Each sample is shaded with the board box-filtered
analytically over the sample's footprint (so edges carry no 1/s quantisation, whatever
their angle), and the samples are averaged block by block (``cv2.resize(..., INTER_AREA)``).
Pixel centres are at integer coordinates, so sample ``i`` of pixel ``u`` sits at
``u + (i + 0.5)/s − 0.5``. Only the window around the sheet (found by a coarse pass) is
rendered finely; the rest is ``background``. Detected corners land within ~0.08 px of
their true projections.

Board frame: origin at the centre of the inner-corner grid, x along the first entry of
``inner`` (OpenCV's ``patternSize`` columns), y along the second, z = x × y. Inner corner
(row r, column c) lies at ``((c − (cols−1)/2)·s, (r − (rows−1)/2)·s, 0)``, which is the order
:func:`Chessboard.object_points` returns.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorpilot.geometry.camera import CameraModel

__all__ = [
    "Chessboard",
    "look_at_pose",
    "render_board",
    "render_floor_board",
]

FloatArray = NDArray[np.float64]
Image = NDArray[np.uint8]

_UNDISTORT_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9)


@dataclass(frozen=True)
class Chessboard:
    """A printed chessboard: ``inner`` = (cols, rows) inner corners, squares of ``square_m``.

    Black squares have intensity ``black`` and white ones ``white`` (0–255); a white border
    ``margin_squares`` squares wide surrounds the squares (detectors need that quiet zone).
    """

    inner: tuple[int, int] = (9, 6)
    square_m: float = 0.025
    margin_squares: float = 1.0
    black: float = 30.0
    white: float = 225.0

    def __post_init__(self) -> None:
        if min(self.inner) < 2:
            raise ValueError(f"inner: {self.inner} needs at least 2 × 2 inner corners")
        if self.square_m <= 0:
            raise ValueError(f"square_m: {self.square_m} must be > 0")

    @property
    def half_size_m(self) -> tuple[float, float]:
        """Half the printed sheet's size along board x and y, margin included."""
        cols, rows = self.inner
        return (
            ((cols + 1) / 2 + self.margin_squares) * self.square_m,
            ((rows + 1) / 2 + self.margin_squares) * self.square_m,
        )

    def object_points(self) -> FloatArray:
        """(cols·rows, 3) inner corners in the board frame, row by row (OpenCV's order)."""
        cols, rows = self.inner
        c, r = np.meshgrid(np.arange(cols), np.arange(rows))
        x = (c.ravel() - (cols - 1) / 2) * self.square_m
        y = (r.ravel() - (rows - 1) / 2) * self.square_m
        return np.column_stack([x, y, np.zeros_like(x)])

    def shade(
        self,
        x_m: FloatArray,
        y_m: FloatArray,
        footprint_m: tuple[FloatArray, FloatArray] | None = None,
        *,
        background: float = math.nan,
    ) -> FloatArray:
        """Mean intensity over a box footprint at board points (NaN where the inputs are).

        ``footprint_m`` is the extent along board x and y that each sample covers; the
        squares, the white margin and the sheet's edge against ``background`` are
        box-filtered analytically (a square wave integrates to a triangle wave), so edges
        are smooth and unbiased at any angle. Without it: point samples (1/1000 square).
        With a NaN ``background`` samples touching the off-sheet area come out NaN.
        """
        n_x, n_y = self.inner[0] + 1, self.inner[1] + 1  # squares along x and y
        zeros = np.zeros_like(x_m)
        wx, wy = footprint_m if footprint_m is not None else (zeros, zeros)
        tx = x_m / self.square_m + n_x / 2  # square index coordinates
        ty = y_m / self.square_m + n_y / 2
        m = self.margin_squares
        fast = footprint_m is not None  # float32 for rendering, float64 for point samples
        qx, lx, cx = _box_filtered(tx, wx / self.square_m, n_x, m, fast=fast)
        qy, ly, cy = _box_filtered(ty, wy / self.square_m, n_y, m, fast=fast)
        mid, half = (self.black + self.white) / 2, (self.white - self.black) / 2
        in_squares, on_sheet = lx * ly, cx * cy  # fractions of the footprint
        out = mid * in_squares - half * qx * qy + self.white * (on_sheet - in_squares)
        off = 1.0 - on_sheet
        with np.errstate(invalid="ignore"):
            return np.where(off > 0, out + background * off, out)


def _box_filtered(
    t: FloatArray, width: FloatArray, n: int, margin: float, *, fast: bool
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Box means over [t − w/2, t + w/2] of: (−1)^floor(t) on [0, n] (0 elsewhere), the
    indicator of [0, n], and the indicator of the sheet [−margin, n + margin].

    The square wave integrates to F(x) = 1 − |x mod 2 − 1| (a triangle wave of period 2).
    ``fast`` computes in float32 (ample: 1e-6 of a square), which halves the cost.
    """

    def integral(x: NDArray[Any]) -> NDArray[Any]:
        out: NDArray[Any] = x - 2 * np.floor(x * 0.5) - 1
        np.abs(out, out=out)
        np.subtract(1, out, out=out)
        return out

    dtype = np.float32 if fast else np.float64
    t_: NDArray[Any] = t.astype(dtype)
    # a footprint under 1/1000 of a square is a point sample
    w: NDArray[Any] = np.maximum(np.nan_to_num(width, nan=0.0), 1e-3).astype(dtype)
    half = w * dtype(0.5)
    lo, hi = t_ - half, t_ + half
    with np.errstate(invalid="ignore", divide="ignore"):
        span = np.maximum(hi - lo, np.finfo(dtype).tiny)  # the interval as rounded: exact 1s
        a, b = np.clip(lo, 0, n), np.clip(hi, 0, n)
        wave = np.subtract(integral(b), integral(a)) / span
        inside = np.subtract(b, a) / span
        sheet = np.subtract(np.clip(hi, -margin, n + margin), np.clip(lo, -margin, n + margin))
        sheet /= span
    return (
        np.asarray(wave, dtype=np.float64),
        np.asarray(inside, dtype=np.float64),
        np.asarray(sheet, dtype=np.float64),
    )


def _footprint(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Extent of one sample along board x and y: |∂/∂u| + |∂/∂v| of the sampled coordinates."""
    ext = []
    for c in (a, b):
        du = np.abs(np.gradient(c, axis=1))
        dv = np.abs(np.gradient(c, axis=0))
        ext.append(du + dv)
    return ext[0], ext[1]


def look_at_pose(
    distance_m: float,
    *,
    yaw_rad: float = 0.0,
    pitch_rad: float = 0.0,
    roll_rad: float = 0.0,
    offset_m: tuple[float, float] = (0.0, 0.0),
) -> tuple[FloatArray, FloatArray]:
    """(R_cam_from_board, t) of a board facing the camera.

    The board centre sits at ``(offset_x, offset_y, distance)`` in the camera frame; the
    board is turned by ``yaw`` about its y axis, ``pitch`` about its x axis and ``roll``
    about its normal (zero angles: board parallel to the image plane, its x along image u).
    """
    rz, _ = cv2.Rodrigues(np.array([0.0, 0.0, roll_rad]))
    rx, _ = cv2.Rodrigues(np.array([pitch_rad, 0.0, 0.0]))
    ry, _ = cv2.Rodrigues(np.array([0.0, yaw_rad, 0.0]))
    rot = np.asarray(ry @ rx @ rz, dtype=np.float64)
    t = np.array([offset_m[0], offset_m[1], distance_m], dtype=np.float64)
    return rot, t


BoardMap = Callable[[FloatArray], tuple[FloatArray, FloatArray]]


def _nodes(us: ArrayLike, vs: ArrayLike) -> FloatArray:
    """(len(vs)·len(us), 2) points (u, v), row-major."""
    uu, vv = np.meshgrid(us, vs)
    return np.column_stack([uu.ravel(), vv.ravel()])


def _upsample(nodes: FloatArray, supersample: int) -> FloatArray:
    """Bilinear interpolation of a (h+1, w+1) pixel-corner map at the s × s sub-pixel samples.

    The ray map is smooth, so exact values at the pixel corners interpolated to the samples
    are accurate to ~1e-4 px while costing 1/s² of the exact (iterative) undistortion.
    """
    s = supersample
    n_rows, n_cols = nodes.shape
    pos_u = (np.arange((n_cols - 1) * s) + 0.5) / s  # sample position in node units
    pos_v = (np.arange((n_rows - 1) * s) + 0.5) / s
    j0 = np.minimum(np.floor(pos_u).astype(np.intp), n_cols - 2)
    i0 = np.minimum(np.floor(pos_v).astype(np.intp), n_rows - 2)
    fu = pos_u - j0
    fv = (pos_v - i0)[:, None]
    along_u = nodes[:, j0] * (1 - fu) + nodes[:, j0 + 1] * fu  # separable: u, then v
    out: FloatArray = along_u[i0] * (1 - fv) + along_u[i0 + 1] * fv
    return out


def _board_window(
    board: Chessboard, to_board: BoardMap, width_px: int, height_px: int, step: int = 4
) -> tuple[int, int, int, int] | None:
    """Pixel window (u0, v0, u1, v1) holding the sheet, from a coarse pass; None: not seen."""
    us = np.append(np.arange(-0.5, width_px - 0.5, step), width_px - 0.5)
    vs = np.append(np.arange(-0.5, height_px - 0.5, step), height_px - 0.5)
    nodes = _nodes(us, vs)
    bx, by = to_board(nodes)
    hx, hy = board.half_size_m
    with np.errstate(invalid="ignore"):
        seen = (np.abs(bx) <= 1.1 * hx) & (np.abs(by) <= 1.1 * hy)
    if not seen.any():
        return None
    lo = nodes[seen].min(axis=0) - step - 1
    hi = nodes[seen].max(axis=0) + step + 2
    u0, v0 = max(0, int(lo[0])), max(0, int(lo[1]))
    return u0, v0, min(width_px, int(hi[0])), min(height_px, int(hi[1]))


def _render(
    board: Chessboard,
    to_board: BoardMap,
    width_px: int,
    height_px: int,
    *,
    supersample: int,
    background: float,
    noise_sigma: float,
    rng: np.random.Generator | None,
) -> Image:
    """Shade the sheet's window at s × s samples, box-filter down, add noise, quantise."""
    if supersample < 1:
        raise ValueError(f"supersample: {supersample} must be ≥ 1")
    if noise_sigma > 0 and rng is None:
        raise ValueError("noise_sigma > 0 needs an rng (numpy.random.Generator)")
    grey = np.full((height_px, width_px), background, dtype=np.float64)
    window = _board_window(board, to_board, width_px, height_px)
    if window is not None:
        u0, v0, u1, v1 = window
        corners = _nodes(np.arange(u0, u1 + 1) - 0.5, np.arange(v0, v1 + 1) - 0.5)
        bx_c, by_c = to_board(corners)
        shape = (v1 - v0 + 1, u1 - u0 + 1)
        bx = _upsample(bx_c.reshape(shape), supersample)
        by = _upsample(by_c.reshape(shape), supersample)
        fine = board.shade(bx, by, _footprint(bx, by), background=background)
        fine32 = np.where(np.isnan(fine), background, fine).astype(np.float32)
        crop = cv2.resize(fine32, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA)
        grey[v0:v1, u0:u1] = crop
    if noise_sigma > 0 and rng is not None:
        grey = grey + rng.normal(0.0, noise_sigma, grey.shape)
    img = np.clip(np.rint(grey), 0, 255).astype(np.uint8)
    return np.repeat(img[:, :, None], 3, axis=2)


def render_board(
    board: Chessboard,
    camera_matrix: ArrayLike,
    distortion: ArrayLike,
    resolution_px: tuple[int, int],
    rotation: ArrayLike,
    translation_m: ArrayLike,
    *,
    supersample: int = 3,
    background: float = 110.0,
    noise_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Image:
    """A BGR uint8 (H, W, 3) image of `board` at pose (R_cam_from_board, t).

    ``rotation`` is a 3×3 matrix or a Rodrigues vector; ``p_cam = R @ p_board + t``.
    ``distortion`` holds OpenCV coefficients (k1, k2, p1, p2[, k3]). Gaussian noise of
    ``noise_sigma`` grey levels needs ``rng``.
    """
    width_px, height_px = resolution_px
    k = np.asarray(camera_matrix, dtype=np.float64)
    dist = np.asarray(distortion, dtype=np.float64).ravel()
    rot = np.asarray(rotation, dtype=np.float64)
    if rot.shape != (3, 3):
        rot = np.asarray(cv2.Rodrigues(rot.reshape(3))[0], dtype=np.float64)
    t = np.asarray(translation_m, dtype=np.float64).reshape(3)
    normal = rot[:, 2]  # board z axis in the camera frame

    def to_board(uv: FloatArray) -> tuple[FloatArray, FloatArray]:
        xy = cv2.undistortPoints(uv.reshape(-1, 1, 2), k, dist, criteria=_UNDISTORT_CRITERIA)
        rays = np.column_stack([xy.reshape(-1, 2), np.ones(len(uv))])
        denom = rays @ normal
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = np.where(np.abs(denom) > 1e-12, (normal @ t) / denom, np.nan)
        lam = np.where(lam > 0, lam, np.nan)  # the board must lie in front of the camera
        pts = (rays * lam[:, None] - t) @ rot  # = R^T (λ·ray − t), row-wise
        return pts[:, 0], pts[:, 1]

    return _render(
        board,
        to_board,
        width_px,
        height_px,
        supersample=supersample,
        background=background,
        noise_sigma=noise_sigma,
        rng=rng,
    )


def render_floor_board(
    board: Chessboard,
    camera: CameraModel,
    centre_xy_m: tuple[float, float],
    *,
    yaw_rad: float = 0.0,
    supersample: int = 3,
    background: float = 110.0,
    noise_sigma: float = 0.0,
    rng: np.random.Generator | None = None,
) -> Image:
    """A BGR uint8 image of `board` lying on the floor, seen by `camera` (its distortion too).

    Placement (the mount-calibration convention): the board centre at ``centre_xy_m`` in the
    robot frame, board x (its longer side for the usual 9 × 6 board) along robot y, board y
    along robot x; ``yaw_rad`` turns the board about the vertical (0 = aligned).
    """
    c, s = math.cos(yaw_rad), math.sin(yaw_rad)

    def to_board(uv: FloatArray) -> tuple[FloatArray, FloatArray]:
        ground = camera.pixel_to_ground(uv).xy_m  # NaN above the horizon
        dx, dy = ground[:, 0] - centre_xy_m[0], ground[:, 1] - centre_xy_m[1]
        # undo the board yaw, then robot (x, y) → board (y, x)
        return -s * dx + c * dy, c * dx + s * dy

    return _render(
        board,
        to_board,
        camera.width_px,
        camera.height_px,
        supersample=supersample,
        background=background,
        noise_sigma=noise_sigma,
        rng=rng,
    )
