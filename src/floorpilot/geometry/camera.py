"""Camera models: image pixels ↔ floor points in the robot frame.

Frames (see docs/conventions.md):

* robot/ground frame (REP-103): origin on the floor under the camera's pan axis, x forward,
  y left, z up; the lens sits at (0, 0, h);
* camera frame (OpenCV): x right, y down, z along the optical axis;
* image: u right, v down, pixel centres at integers, the sensor spans [-0.5, W-0.5].

Two models share one interface:

* ``pinhole`` — the exact ray of a pixel (with OpenCV Brown–Conrady distortion when
  calibrated), rotated by tilt and pan and intersected with the floor;
* ``paper`` — equations (6)–(12) of Wong et al. verbatim, with α and Ψ read as half angles
  (β = r₁·α, φ = r₂·Ψ). It is exact only on the image centre lines' centre and edges.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from enum import IntEnum
from functools import cached_property
from typing import Literal

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

from floorpilot.config import CameraConfig

__all__ = ["CameraModel", "GroundPoints", "PixelPoints", "ProjectionStatus", "as_points"]

FloatArray = NDArray[np.float64]

_UNDISTORT_ITERATIONS = 30
_UNDISTORT_TOLERANCE = 1e-12
_CV_CRITERIA = (3, 20, 1e-10)  # cv2.TERM_CRITERIA_COUNT | EPS: OpenCV's first guess
_EDGE_EPS_PX = 1e-9  # rounding slack at the sensor edge


class ProjectionStatus(IntEnum):
    """Why a projected point is (or is not) usable."""

    OK = 0  # inside the image and on the floor in front of the camera
    OUTSIDE_IMAGE = 1  # geometry is valid but the pixel lies off the sensor
    ABOVE_HORIZON = 2  # the pixel's ray never meets the floor (pixel → ground)
    BEHIND_CAMERA = 3  # the floor point lies behind the image plane (ground → pixel)
    UNDISTORT_FAILED = 4  # the lens model cannot be inverted at this pixel


@dataclass(frozen=True)
class GroundPoints:
    """Floor points ``xy_m`` (N, 2) in the robot frame; NaN rows where status says so."""

    xy_m: FloatArray
    status: NDArray[np.int8]

    @property
    def valid(self) -> NDArray[np.bool_]:
        return np.asarray(self.status == ProjectionStatus.OK, dtype=np.bool_)


@dataclass(frozen=True)
class PixelPoints:
    """Pixels ``uv_px`` (N, 2). OUTSIDE_IMAGE rows keep their (off-sensor) coordinates;
    BEHIND_CAMERA rows are NaN."""

    uv_px: FloatArray
    status: NDArray[np.int8]

    @property
    def valid(self) -> NDArray[np.bool_]:
        return np.asarray(self.status == ProjectionStatus.OK, dtype=np.bool_)


_Row3 = tuple[float, float, float]
_OK = np.int8(ProjectionStatus.OK)
_OUTSIDE = np.int8(ProjectionStatus.OUTSIDE_IMAGE)


def as_points(points: ArrayLike, name: str = "points") -> FloatArray:
    """Coerce to a float (N, 2) array; a single (2,) point becomes (1, 2)."""
    arr = np.asarray(points, dtype=np.float64)
    if arr.ndim == 1 and arr.shape[0] == 2:
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 2:
        raise ValueError(f"{name}: expected shape (N, 2), got {arr.shape}")
    return arr


@dataclass(frozen=True)
class CameraModel:
    """A mounted camera. Angles in radians; pan +CCW (looks left), tilt + below horizontal."""

    width_px: int
    height_px: int
    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    height_m: float
    tilt_rad: float
    pan_rad: float = 0.0
    distortion: tuple[float, float, float, float, float] = (0.0, 0.0, 0.0, 0.0, 0.0)
    model: Literal["pinhole", "paper"] = "pinhole"

    def __post_init__(self) -> None:
        if self.height_m <= 0:
            raise ValueError(f"height_m: {self.height_m} must be > 0")
        if not 0 < self.tilt_rad <= math.pi / 2:
            raise ValueError(f"tilt_rad: {self.tilt_rad} must be in (0, π/2]")

    # ---- construction ---------------------------------------------------------------------
    @classmethod
    def from_config(cls, cfg: CameraConfig) -> CameraModel:
        w, h = cfg.resolution_px
        if cfg.intrinsics is not None:
            fx, fy = cfg.intrinsics.fx, cfg.intrinsics.fy
            cx, cy = cfg.intrinsics.cx, cfg.intrinsics.cy
        else:
            fx = (w / 2) / math.tan(cfg.horizontal_half_fov_rad)
            fy = (h / 2) / math.tan(cfg.vertical_half_fov_rad)
            cx, cy = (w - 1) / 2, (h - 1) / 2
        dist = cfg.distortion.as_tuple() if cfg.distortion is not None else (0.0,) * 5
        return cls(
            width_px=w,
            height_px=h,
            fx_px=fx,
            fy_px=fy,
            cx_px=cx,
            cy_px=cy,
            height_m=cfg.mount_height_m,
            tilt_rad=cfg.tilt_rad,
            pan_rad=cfg.pan_rad,
            distortion=(dist[0], dist[1], dist[2], dist[3], dist[4]),
            model=cfg.model,
        )

    def with_pan(self, pan_rad: float) -> CameraModel:
        """The same camera panned to `pan_rad` (absolute)."""
        return replace(self, pan_rad=pan_rad)

    # ---- derived quantities ---------------------------------------------------------------
    @property
    def alpha_rad(self) -> float:
        """Vertical half field of view α."""
        return math.atan((self.height_px / 2) / self.fy_px)

    @property
    def psi_rad(self) -> float:
        """Horizontal half field of view Ψ."""
        return math.atan((self.width_px / 2) / self.fx_px)

    @property
    def camera_matrix(self) -> FloatArray:
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )

    @property
    def centre_m(self) -> FloatArray:
        """Lens centre in the robot frame."""
        return np.array([0.0, 0.0, self.height_m])

    @cached_property
    def rotation_world_from_camera(self) -> FloatArray:
        """3×3 matrix whose columns are the camera's x (right), y (down), z (optical axis)."""
        ct, st = math.cos(self.tilt_rad), math.sin(self.tilt_rad)
        cp, sp = math.cos(self.pan_rad), math.sin(self.pan_rad)
        forward = np.array([ct * cp, ct * sp, -st])
        right = np.array([sp, -cp, 0.0])
        down = np.cross(forward, right)
        return np.stack([right, down, forward], axis=1)

    def opencv_pose(self) -> tuple[FloatArray, FloatArray]:
        """(R_cam_from_robot, t) such that p_cam = R @ p_robot + t, as cv2 expects."""
        r_cw, t = self._pose
        return r_cw.copy(), t.copy()

    @cached_property
    def _pose(self) -> tuple[FloatArray, FloatArray]:
        """`opencv_pose`, computed once (read-only: every projection uses it)."""
        r_cw = self.rotation_world_from_camera.T
        t = -r_cw @ self.centre_m
        t.setflags(write=False)
        return r_cw, t

    @cached_property
    def has_distortion(self) -> bool:
        return any(c != 0.0 for c in self.distortion)

    @cached_property
    def floor_homography(self) -> tuple[_Row3, _Row3, _Row3] | None:
        """The 3×3 map of floor points (x, y, 1) to (w·u, w·v, w), w the depth along the
        optical axis, as plain floats; None where the image is no homography of the floor
        (lens distortion, or the paper's equations). For quick checks: `ground_to_pixel`
        gives the pixels themselves."""
        if self.model != "pinhole" or self.has_distortion:
            return None
        r_cw, t = self._pose
        k = ((self.fx_px, self.cx_px), (self.fy_px, self.cy_px), (0.0, 1.0))
        rows = [
            (
                float(f * r_cw[i, 0] + c * r_cw[2, 0]),
                float(f * r_cw[i, 1] + c * r_cw[2, 1]),
                float(f * t[i] + c * t[2]),
            )
            for i, (f, c) in enumerate(k)
        ]
        return rows[0], rows[1], rows[2]

    # ---- public projections ---------------------------------------------------------------
    def ground_to_pixel(self, xy_m: ArrayLike) -> PixelPoints:
        """Project floor points (N, 2) in the robot frame to pixels."""
        xy = as_points(xy_m, "xy_m")
        if self.model == "paper":
            return self._paper_ground_to_pixel(xy)
        return self._pinhole_ground_to_pixel(xy)

    def pixel_to_ground(self, uv_px: ArrayLike) -> GroundPoints:
        """Back-project pixels (N, 2) to floor points in the robot frame."""
        uv = as_points(uv_px, "uv_px")
        if self.model == "paper":
            return self._paper_pixel_to_ground(uv)
        return self._pinhole_pixel_to_ground(uv)

    def in_image(self, uv_px: FloatArray) -> NDArray[np.bool_]:
        """True for pixels on the sensor, edges included ([-0.5, W-0.5] × [-0.5, H-0.5])."""
        lo = -0.5 - _EDGE_EPS_PX
        inside = (uv_px >= lo) & (uv_px <= self._far_edge_px)
        return np.asarray(inside[:, 0] & inside[:, 1])

    @cached_property
    def _far_edge_px(self) -> FloatArray:
        """The sensor's right and bottom edges with their rounding slack, for `in_image`."""
        eps = _EDGE_EPS_PX
        return np.array([self.width_px - 0.5 + eps, self.height_px - 0.5 + eps])

    # ---- pinhole ----------------------------------------------------------------------------
    def _pinhole_ground_to_pixel(self, xy: FloatArray) -> PixelPoints:
        r_cw, t = self._pose
        world = np.zeros((len(xy), 3))
        world[:, :2] = xy
        cam = world @ r_cw.T + t
        z = cam[:, 2]
        behind = ~(z > 1e-12)
        any_behind = bool(behind.any())
        all_finite = bool(np.isfinite(z).all())
        distorted = self.has_distortion
        if not distorted and not any_behind and all_finite:
            # the usual case, with both columns at once: the same divisions, products
            # (f·x is x·f) and sums, and the same tests of the sensor's edges
            uv = cam[:, :2] / z[:, None]
            uv *= self._focal_px
            uv += self._centre_px
            status = np.where(self.in_image(uv), _OK, _OUTSIDE)
            return PixelPoints(uv_px=uv, status=status)
        if any_behind or not all_finite:
            with np.errstate(divide="ignore", invalid="ignore"):
                x, y = cam[:, 0] / z, cam[:, 1] / z
        else:  # every point in front, nothing to silence
            x, y = cam[:, 0] / z, cam[:, 1] / z
        xd, yd = _distort(x, y, self.distortion) if distorted else (x, y)
        uv = np.empty((len(xy), 2))
        uv[:, 0] = self.fx_px * xd + self.cx_px
        uv[:, 1] = self.fy_px * yd + self.cy_px
        outside = ~self.in_image(uv)
        if distorted:  # beyond the lens model's reach distortion folds back
            outside |= (x * x + y * y) > self._max_valid_radius2
        status = np.where(outside, _OUTSIDE, _OK)
        if any_behind:
            status[behind] = ProjectionStatus.BEHIND_CAMERA
            uv[behind] = np.nan
        return PixelPoints(uv_px=uv, status=status)

    def _pinhole_pixel_to_ground(self, uv: FloatArray) -> GroundPoints:
        if not self.has_distortion:
            return self._plain_pixel_to_ground(uv)
        xd = (uv[:, 0] - self.cx_px) / self.fx_px
        yd = (uv[:, 1] - self.cy_px) / self.fy_px
        x, y, converged = _undistort(xd, yd, self.distortion)
        # a solution beyond the lens model's reach is a wrong branch
        converged &= (x * x + y * y) <= self._max_valid_radius2
        rays = np.column_stack([x, y, np.ones_like(x)]) @ self.rotation_world_from_camera.T
        return self._floor_hits(uv, rays, converged)

    def _plain_pixel_to_ground(self, uv: FloatArray) -> GroundPoints:
        """`_pinhole_pixel_to_ground` without distortion, both columns at once: the same
        differences and quotients, and the same ray matrix (n, 3) to rotate."""
        n = len(uv)
        normalised = np.empty((n, 3))
        np.subtract(uv, self._centre_px, out=normalised[:, :2])
        np.divide(normalised[:, :2], self._focal_px, out=normalised[:, :2])
        normalised[:, 2] = 1.0
        rays = normalised @ self.rotation_world_from_camera.T
        finite = np.isfinite(normalised)
        return self._floor_hits(uv, rays, finite[:, 0] & finite[:, 1])

    def _floor_hits(
        self, uv: FloatArray, rays: FloatArray, converged: NDArray[np.bool_]
    ) -> GroundPoints:
        """Where the world-frame rays (n, 3) through the pixels `uv` meet the floor, and each
        point's status (`converged`: the pixel's ray was found)."""
        down = -rays[:, 2]
        hits = down > 1e-12
        all_hit, all_converged = bool(hits.all()), bool(converged.all())
        if all_hit:  # the usual case: every ray meets the floor
            scale = self.height_m / down
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                scale = np.where(hits, self.height_m / down, np.nan)
        xy = rays[:, :2] * scale[:, None]
        status = np.where(self.in_image(uv), _OK, _OUTSIDE)
        if not all_converged:
            status[~converged] = ProjectionStatus.UNDISTORT_FAILED
        if not all_hit:
            status[~hits] = ProjectionStatus.ABOVE_HORIZON
        if not (all_hit and all_converged):
            xy[~hits | ~converged] = np.nan
        return GroundPoints(xy_m=xy, status=status)

    @cached_property
    def _focal_px(self) -> FloatArray:
        """(fx, fy), to scale both pixel columns at once."""
        return np.array([self.fx_px, self.fy_px])

    @cached_property
    def _centre_px(self) -> FloatArray:
        """(cx, cy), to shift both pixel columns at once."""
        return np.array([self.cx_px, self.cy_px])

    @cached_property
    def _max_valid_radius2(self) -> float:
        """Squared normalised radius up to which distortion is trusted: 1.5× the corners'."""
        corners = np.array(
            [
                [-0.5, -0.5],
                [self.width_px - 0.5, -0.5],
                [-0.5, self.height_px - 0.5],
                [self.width_px - 0.5, self.height_px - 0.5],
            ]
        )
        xd = (corners[:, 0] - self.cx_px) / self.fx_px
        yd = (corners[:, 1] - self.cy_px) / self.fy_px
        x, y, ok = _undistort(xd, yd, self.distortion)
        r2 = np.where(ok, x * x + y * y, xd * xd + yd * yd)
        return float(2.25 * r2.max())

    # ---- paper equations (6)–(12) -----------------------------------------------------------
    def _paper_pixel_to_ground(self, uv: FloatArray) -> GroundPoints:
        r1 = (uv[:, 1] - self.cy_px) / (self.height_px / 2)  # + below the centre line
        r2 = (uv[:, 0] - self.cx_px) / (self.width_px / 2)  # + right of the centre line
        beta = r1 * self.alpha_rad  # eq. (8)
        phi = r2 * self.psi_rad  # φ = r₂·Ψ
        depression = self.tilt_rad + beta
        hits = (depression > 1e-12) & (np.abs(phi) < math.pi / 2)
        with np.errstate(divide="ignore", invalid="ignore"):
            d = np.where(hits, self.height_m / np.tan(depression), np.nan)  # eq. (7)/(11)
        r = np.hypot(d, self.height_m)  # lens to subject
        w = r * np.tan(phi)  # eq. (9), + to the right
        xy = _rotate(np.column_stack([d, -w]), self.pan_rad)
        status = np.full(len(uv), ProjectionStatus.OK, dtype=np.int8)
        status[~self.in_image(uv)] = ProjectionStatus.OUTSIDE_IMAGE
        status[~hits] = ProjectionStatus.ABOVE_HORIZON
        return GroundPoints(xy_m=xy, status=status)

    def _paper_ground_to_pixel(self, xy: FloatArray) -> PixelPoints:
        local = _rotate(xy, -self.pan_rad)
        d, w = local[:, 0], -local[:, 1]
        behind = ~(d > 1e-12)
        r = np.hypot(d, self.height_m)
        beta = np.arctan2(self.height_m, d) - self.tilt_rad
        phi = np.arctan2(w, r)
        uv = np.column_stack(
            [
                self.cx_px + (phi / self.psi_rad) * (self.width_px / 2),
                self.cy_px + (beta / self.alpha_rad) * (self.height_px / 2),
            ]
        )
        status = np.full(len(xy), ProjectionStatus.OK, dtype=np.int8)
        status[~self.in_image(uv)] = ProjectionStatus.OUTSIDE_IMAGE
        status[behind] = ProjectionStatus.BEHIND_CAMERA
        uv[behind] = np.nan
        return PixelPoints(uv_px=uv, status=status)


def _rotate(xy: FloatArray, angle_rad: float) -> FloatArray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    return np.column_stack([c * xy[:, 0] - s * xy[:, 1], s * xy[:, 0] + c * xy[:, 1]])


def _distort(
    x: FloatArray, y: FloatArray, k: tuple[float, float, float, float, float]
) -> tuple[FloatArray, FloatArray]:
    """OpenCV's Brown–Conrady model on normalised coordinates."""
    k1, k2, p1, p2, k3 = k
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return xd, yd


def _undistort(
    xd: FloatArray, yd: FloatArray, k: tuple[float, float, float, float, float]
) -> tuple[FloatArray, FloatArray, NDArray[np.bool_]]:
    """Invert `_distort`: OpenCV's fixed-point solve, polished by Newton's method to machine
    precision. Returns (x, y, converged)."""
    finite = np.isfinite(xd) & np.isfinite(yd)
    if not any(c != 0.0 for c in k) or len(xd) == 0:
        return xd.copy(), yd.copy(), finite
    k1, k2, p1, p2, k3 = k
    start = np.column_stack([np.where(finite, xd, 0.0), np.where(finite, yd, 0.0)])
    guess = cv2.undistortPoints(
        start.reshape(-1, 1, 2), np.eye(3), np.array(k), criteria=_CV_CRITERIA
    ).reshape(-1, 2)
    x, y = guess[:, 0].astype(np.float64), guess[:, 1].astype(np.float64)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        for _ in range(_UNDISTORT_ITERATIONS):
            fx, fy = _distort(x, y, k)
            ex, ey = fx - xd, fy - yd
            if not np.any(np.hypot(ex, ey) > _UNDISTORT_TOLERANCE):
                break
            r2 = x * x + y * y
            radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
            g = k1 + r2 * (2 * k2 + 3 * k3 * r2)  # d radial / d r²
            a = radial + 2 * x * x * g + 2 * p1 * y + 6 * p2 * x
            b = 2 * x * y * g + 2 * p1 * x + 2 * p2 * y
            d = radial + 2 * y * y * g + 6 * p1 * y + 2 * p2 * x
            det = a * d - b * b
            x = x - (d * ex - b * ey) / det
            y = y - (a * ey - b * ex) / det
        fx, fy = _distort(x, y, k)
        residual = np.hypot(fx - xd, fy - yd)
    converged = finite & np.isfinite(residual) & (residual < 1e3 * _UNDISTORT_TOLERANCE)
    return x, y, converged
