"""Step 2 (ix): is a blob the image of a floor circle? And where is that circle's centre?

* `eq17_residual` — the paper's test: for two boundary points P1, P2 and the foci M, N of the
  blob's ellipse, m1 + n1 = m2 + n2 (equation 17), as a fraction of the major axis.
* `ellipse_deviation_px` — floorpilot's shape test: how far the blob's outline strays from
  its ellipse of equal moments, in pixels; robust to noise and JPEG, and it rejects tape,
  boxes and blotches that eq. (17) lets through.
* `fit_floor_circle` — perspective-correct centre: the blob's rim (its moment ellipse, or
  for a circle cut by the image edge the contour points inside the image) back-projected to
  the floor and fitted with a circle. The centroid of an imaged circle is not the image of
  its centre; the fitted centre is, and the fitted radius tells small from large.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import unit_rim
from floorpilot.vision.blobs import BlobCandidate
from floorpilot.vision.result import Blob

__all__ = [
    "FloorCircle",
    "ellipse_deviation_px",
    "ellipse_deviations_px",
    "ellipse_points_px",
    "ellipse_rims_px",
    "eq17_residual",
    "fit_circle",
    "fit_circles",
    "fit_floor_circle",
    "floor_circles",
]

F64 = NDArray[np.float64]


def ellipse_points_px(blob: Blob, n: int = 24) -> F64:
    """`n` points on the blob's moment ellipse, (n, 2) pixels."""
    rim: F64 = ellipse_rims_px([blob], n)[0]
    return rim


def ellipse_rims_px(blobs: Sequence[Blob], n: int = 24) -> F64:
    """`ellipse_points_px` of many blobs at once, (M, n, 2) pixels: each element is the same
    arithmetic, in the same order, as one blob's."""
    cos_t, sin_t = unit_rim(n)
    per_blob = np.array(
        [
            (
                b.axes_px[0] / 2,
                b.axes_px[1] / 2,
                math.cos(b.angle_rad),
                math.sin(b.angle_rad),
                b.centroid_px[0],
                b.centroid_px[1],
            )
            for b in blobs
        ]
    ).reshape(-1, 6, 1)
    a, b, ca, sa, cu, cv = (per_blob[:, j] for j in range(6))
    x, y = a * cos_t, b * sin_t
    rims = np.empty((len(per_blob), n, 2))
    rims[..., 0] = cu + ca * x - sa * y
    rims[..., 1] = cv + sa * x + ca * y
    return rims


def eq17_residual(candidate: BlobCandidate) -> float:
    """|(m1 + n1) − (m2 + n2)| / major axis for the topmost and rightmost contour points."""
    blob = candidate.blob
    a, b = blob.axes_px[0] / 2, blob.axes_px[1] / 2
    c = math.sqrt(max(a * a - b * b, 0.0))
    cu, cv = blob.centroid_px
    du, dv = c * math.cos(blob.angle_rad), c * math.sin(blob.angle_rad)
    foci = np.array([[cu - du, cv - dv], [cu + du, cv + dv]])
    pts = candidate.contour_px
    p1 = pts[np.argmin(pts[:, 1])]
    p2 = pts[np.argmax(pts[:, 0])]

    def total(p: F64) -> float:
        return float(np.hypot(*(p - foci[0])) + np.hypot(*(p - foci[1])))

    return abs(total(p1) - total(p2)) / max(2 * a, 1e-9)


def ellipse_deviation_px(candidate: BlobCandidate) -> float:
    """How far the blob's outline strays from its moment ellipse, in pixels: the rms of each
    contour point's radial distance to the ellipse, about its mean (the contour runs through
    boundary pixel centres, half a pixel inside the true edge). About 0.3–0.6 px for an imaged
    circle, several pixels for a rectangle, strip or blotch of the same moments."""
    return float(ellipse_deviations_px([candidate])[0])


def ellipse_deviations_px(candidates: Sequence[BlobCandidate]) -> F64:
    """`ellipse_deviation_px` of many blobs at once: all outlines in one vectorised pass."""
    if not candidates:
        return np.zeros(0)
    counts = np.array([len(c.contour_px) for c in candidates])
    owner = np.repeat(np.arange(len(candidates)), counts)
    pts = np.concatenate([c.contour_px for c in candidates])
    cu, cv, a, b, angle = np.array(
        [
            (*c.blob.centroid_px, c.blob.axes_px[0] / 2, c.blob.axes_px[1] / 2, c.blob.angle_rad)
            for c in candidates
        ]
    ).T
    # each blob's numbers spread to its points in one indexing
    ca, sa, cu_at, cv_at, a_at, b_at = np.stack([np.cos(angle), np.sin(angle), cu, cv, a, b])[
        :, owner
    ]
    du, dv = pts[:, 0] - cu_at, pts[:, 1] - cv_at
    x, y = du * ca + dv * sa, -du * sa + dv * ca
    dist = np.hypot(x, y)
    norm = np.sqrt((x / a_at) ** 2 + (y / b_at) ** 2)
    with np.errstate(divide="ignore", invalid="ignore"):
        radial = np.where(norm > 0, dist * (1 - 1 / norm), 0.0)
    n = len(candidates)
    mean = np.bincount(owner, radial, n) / counts
    spread = radial - mean[owner]
    return np.asarray(np.sqrt(np.bincount(owner, spread * spread, n) / counts), np.float64)


def fit_circle(points: F64) -> tuple[tuple[float, float], float, float]:
    """Least-squares (Kåsa) circle through (N ≥ 3, 2) points: centre, radius, rms residual."""
    x, y = points[:, 0], points[:, 1]
    mx, my = float(x.mean()), float(y.mean())
    u, v = x - mx, y - my
    a = np.column_stack([u, v, np.ones_like(u)])
    rhs = u * u + v * v
    sol, *_ = np.linalg.lstsq(a, rhs, rcond=None)
    cx, cy = sol[0] / 2, sol[1] / 2
    r = math.sqrt(max(sol[2] + cx * cx + cy * cy, 0.0))
    residual = float(np.sqrt(np.mean((np.hypot(u - cx, v - cy) - r) ** 2)))
    return (float(cx + mx), float(cy + my)), r, residual


def floor_circles(blobs: Sequence[Blob], camera: CameraModel) -> tuple[F64, F64, F64]:
    """The floor circles of whole blobs, perspective-correct: each blob's moment-ellipse rim
    back-projected onto the floor and fitted with a circle (`fit_circles`): centres (N, 2),
    radii and residuals, metres."""
    rims = ellipse_rims_px(blobs)
    ground = camera.pixel_to_ground(rims.reshape(-1, 2)).xy_m.reshape(rims.shape)
    return fit_circles(ground)


def fit_circles(points: F64) -> tuple[F64, F64, F64]:
    """Kåsa fits of many circles at once: `points` (M, N, 2) → centres (M, 2), radii (M,),
    rms residuals (M,). Rows with non-finite points give NaN."""
    n = points.shape[1]
    # np.mean is the sum divided by the count: the same numbers, fewer calls
    mean = np.add.reduce(points, axis=1, keepdims=True) / n
    centred = points - mean
    u, v = centred[..., 0], centred[..., 1]
    uv = u * v  # u·v·v is (u·v)·v, and v·u·u is (u·v)·u: the same products
    # every sum at once, each row summed as it would be alone
    sums = np.add.reduce(np.stack([u * u, v * v, uv, u**3, uv * v, v**3, uv * u]), axis=2) / n
    solved = _kasa_centres(sums) if len(points) <= _FEW_FITS else None
    if solved is None:
        suu, svv, suv, su3, suvv, sv3, svuu = sums
        b1 = 0.5 * (su3 + suvv)
        b2 = 0.5 * (sv3 + svuu)
        det = suu * svv - suv * suv
        with np.errstate(divide="ignore", invalid="ignore"):
            uc = (b1 * svv - b2 * suv) / det
            vc = (b2 * suu - b1 * suv) / det
        r = np.sqrt(uc * uc + vc * vc + suu + svv)
    else:
        uc, vc, r = solved
    dist = np.hypot(u - uc[:, None], v - vc[:, None])
    residual = np.sqrt(np.add.reduce((dist - r[:, None]) ** 2, axis=1) / n)
    centres = np.column_stack([uc, vc]) + mean[:, 0, :]
    return centres, r, residual


_FEW_FITS = 8  # up to this many circles solve their 2 × 2 systems in plain floats


def _kasa_centres(sums: F64) -> tuple[F64, F64, F64] | None:
    """The Kåsa solve of `fit_circles` for a few circles, row by row in plain floats (the
    same IEEE operations in the same order as the array version, without its twenty array
    calls): centres (u, v) about the mean and radii; None where a system is singular."""
    ucs, vcs, rs = [], [], []
    for suu, svv, suv, su3, suvv, sv3, svuu in sums.T.tolist():
        b1 = 0.5 * (su3 + suvv)
        b2 = 0.5 * (sv3 + svuu)
        det = suu * svv - suv * suv
        if det == 0.0:
            return None  # the arrays give inf or NaN there, without an error
        uc = (b1 * svv - b2 * suv) / det
        vc = (b2 * suu - b1 * suv) / det
        ucs.append(uc)
        vcs.append(vc)
        rs.append(math.sqrt(uc * uc + vc * vc + suu + svv))
    return np.array(ucs), np.array(vcs), np.array(rs)


@dataclass(frozen=True)
class FloorCircle:
    centre_m: tuple[float, float]
    radius_m: float
    residual_m: float
    arc_fraction: float  # how much of the rim was used (1 for a whole ellipse)


def fit_floor_circle(candidate: BlobCandidate, camera: CameraModel) -> FloorCircle | None:
    """The floor circle whose image the blob is; None when its rim does not reach the floor."""
    blob = candidate.blob
    if not blob.touches_edge:
        rim = ellipse_points_px(blob)
        arc = 1.0
    else:  # cut by the image edge: the contour points that are real rim, not image border
        pts = candidate.contour_px
        w, h = camera.width_px, camera.height_px
        inside = (pts[:, 0] > 0) & (pts[:, 1] > 0) & (pts[:, 0] < w - 1) & (pts[:, 1] < h - 1)
        rim = pts[inside]
        if len(rim) < 8:
            return None
        step = max(1, len(rim) // 48)
        rim = rim[::step]
        arc = float(np.count_nonzero(inside)) / max(len(pts), 1)
    ground = camera.pixel_to_ground(rim)
    if not np.all(np.isfinite(ground.xy_m)):
        return None
    centre, r, residual = fit_circle(ground.xy_m)
    return FloorCircle(centre, r, residual, arc)
