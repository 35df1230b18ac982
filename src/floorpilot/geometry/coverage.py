"""What the camera sees of the floor, and where to put patterns (the paper's section IV-C).

Everything is computed through `CameraModel`, so it holds for the pinhole and the paper model
alike, with or without calibrated distortion.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config, PatternsConfig
from floorpilot.geometry.camera import CameraModel

__all__ = [
    "CameraInfo",
    "CircleImage",
    "CircleImageBounds",
    "LegRange",
    "ModelErrorRow",
    "camera_info",
    "circle_image",
    "circle_image_bounds",
    "floor_footprint_m",
    "floor_rim_m",
    "paper_model_error",
    "paper_model_error_markdown",
    "recommended_legs",
    "unit_rim",
    "view_width_m",
]

_BORDER_SAMPLES = 256


def floor_footprint_m(camera: CameraModel) -> NDArray[np.float64]:
    """The image border back-projected to the floor: a closed polygon (N, 2), robot frame."""
    w, h = camera.width_px - 0.5, camera.height_px - 0.5
    t = np.linspace(0.0, 1.0, _BORDER_SAMPLES, endpoint=False)
    top = np.column_stack([-0.5 + t * (w + 0.5), np.full_like(t, -0.5)])
    right = np.column_stack([np.full_like(t, w), -0.5 + t * (h + 0.5)])
    bottom = np.column_stack([w - t * (w + 0.5), np.full_like(t, h)])
    left = np.column_stack([np.full_like(t, -0.5), h - t * (h + 0.5)])
    ground = camera.pixel_to_ground(np.vstack([top, right, bottom, left]))
    if not np.all(np.isfinite(ground.xy_m)):
        raise ValueError("floor_footprint_m: part of the image border does not meet the floor")
    return ground.xy_m


def view_width_m(footprint_m: NDArray[np.float64], forward_m: float) -> float:
    """Width of the visible floor across the line x = `forward_m` (0 where it is not seen)."""
    xs, ys = footprint_m[:, 0], footprint_m[:, 1]
    x2, y2 = np.roll(xs, -1), np.roll(ys, -1)
    crosses = (xs - forward_m) * (x2 - forward_m) <= 0
    crosses &= xs != x2
    if not np.any(crosses):
        return 0.0
    f = (forward_m - xs[crosses]) / (x2[crosses] - xs[crosses])
    y_at = ys[crosses] + f * (y2[crosses] - ys[crosses])
    return float(y_at.max() - y_at.min())


@dataclass(frozen=True)
class CircleImage:
    """How a floor circle appears: extent and area in pixels."""

    forward_m: float
    diameter_m: float
    width_px: float
    height_px: float
    area_px: float
    fully_in_view: bool


@functools.lru_cache(maxsize=8)
def unit_rim(rim_points: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """cos t and sin t at `rim_points` even steps round a circle from t = 0 (read-only,
    computed once per size: the tables cost more than the points)."""
    t = np.linspace(0.0, math.tau, rim_points, endpoint=False)
    cos_t, sin_t = np.cos(t), np.sin(t)
    cos_t.setflags(write=False)
    sin_t.setflags(write=False)
    return cos_t, sin_t


def floor_rim_m(x_m: float, y_m: float, radius_m: float, n: int) -> NDArray[np.float64]:
    """`n` points, (n, 2), evenly round the floor circle of `radius_m` about (x_m, y_m),
    counter-clockwise from +x."""
    cos_t, sin_t = unit_rim(n)
    return np.column_stack([x_m + radius_m * cos_t, y_m + radius_m * sin_t])


def circle_image(
    camera: CameraModel,
    forward_m: float,
    diameter_m: float,
    lateral_m: float = 0.0,
    *,
    rim_points: int = 180,
) -> CircleImage:
    """Image of a circle of `diameter_m` centred at (forward_m, lateral_m) on the floor,
    from `rim_points` projected rim points (32 give the area within 1 %)."""
    # the same arithmetic, in the same order, as ever: sites generated from these ranges
    # (route legs) stay bit for bit what they were
    px = camera.ground_to_pixel(floor_rim_m(forward_m, lateral_m, diameter_m / 2, rim_points))
    uv = px.uv_px
    if not np.all(np.isfinite(uv)):
        return CircleImage(forward_m, diameter_m, 0.0, 0.0, 0.0, False)
    u, v = uv[:, 0], uv[:, 1]
    next_u, next_v = np.concatenate((u[1:], u[:1])), np.concatenate((v[1:], v[:1]))
    twice = float(np.dot(u, next_v) - np.dot(v, next_u))  # shoelace
    return CircleImage(
        forward_m=forward_m,
        diameter_m=diameter_m,
        width_px=float(u.max() - u.min()),
        height_px=float(v.max() - v.min()),
        area_px=0.5 * abs(twice),
        fully_in_view=bool(np.all(px.valid)),
    )


@dataclass(frozen=True)
class CircleImageBounds:
    """What `circle_image` of a circle must give (rim points a multiple of 4), known from
    nine projected points: with the camera a homography of the floor, convex shapes in
    front of it image to convex shapes, one inside another as on the floor. So the rim
    polygon's image contains the centre's, contains that of its inscribed square (four of
    its own points), and lies inside that of the square circumscribed round the circle.
    The margins (`_BOUND_SLACK`) are far beyond rounding: a bound decides only what the
    projection itself would."""

    off_view: bool  # the centre's image is off the sensor or behind: so is a rim point
    in_view: bool  # the circumscribed square's image is on the sensor: so is every rim point
    area_px_min: float  # the inscribed square's image (0 unless the rim is surely in front)
    area_px_max: float  # the circumscribed square's image (inf unless it is in front)


_BOUND_SLACK = 1e-6  # px, px² per px² and m of depth: margins round every bound


def circle_image_bounds(
    camera: CameraModel, forward_m: float, diameter_m: float, lateral_m: float = 0.0
) -> CircleImageBounds | None:
    """`CircleImageBounds` of the circle `circle_image` would project, in plain floats (a
    few microseconds instead of the projection's array calls); None where the camera is no
    homography of the floor (`CameraModel.floor_homography`). The nine points are written
    out (the centre, the circumscribed square's corners, the rim points at t = k·π/2, each
    offset as ±r or 0.0·r multiplied out): loops and generators over them cost more than
    their arithmetic."""
    hom = camera.floor_homography
    if hom is None:
        return None
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = hom
    eps = _BOUND_SLACK
    r = diameter_m / 2
    cw = h20 * forward_m + h21 * lateral_m + h22
    if cw <= eps:  # behind, or too near the lens plane to tell
        off_view = cw < -eps
    else:
        cu = (h00 * forward_m + h01 * lateral_m + h02) / cw
        cv = (h10 * forward_m + h11 * lateral_m + h12) / cw
        off_view = not (
            -0.5 - 2 * eps <= cu <= camera.width_px - 0.5 + 2 * eps
            and -0.5 - 2 * eps <= cv <= camera.height_px - 0.5 + 2 * eps
        )
    # the circumscribed square, its corners in order round it: (+, +), (−, +), (−, −), (+, −)
    xp, xm, yp, ym = forward_m + r, forward_m + -r, lateral_m + r, lateral_m + -r
    w0 = h20 * xp + h21 * yp + h22
    w1 = h20 * xm + h21 * yp + h22
    w2 = h20 * xm + h21 * ym + h22
    w3 = h20 * xp + h21 * ym + h22
    if not (w0 > eps and w1 > eps and w2 > eps and w3 > eps):  # part of it behind
        return CircleImageBounds(off_view, False, 0.0, math.inf)
    u0, v0 = (h00 * xp + h01 * yp + h02) / w0, (h10 * xp + h11 * yp + h12) / w0
    u1, v1 = (h00 * xm + h01 * yp + h02) / w1, (h10 * xm + h11 * yp + h12) / w1
    u2, v2 = (h00 * xm + h01 * ym + h02) / w2, (h10 * xm + h11 * ym + h12) / w2
    u3, v3 = (h00 * xp + h01 * ym + h02) / w3, (h10 * xp + h11 * ym + h12) / w3
    lo_u, lo_v = -0.5 + eps, -0.5 + eps
    hi_u, hi_v = camera.width_px - 0.5 - eps, camera.height_px - 0.5 - eps
    in_view = (
        lo_u <= u0 <= hi_u
        and lo_v <= v0 <= hi_v
        and lo_u <= u1 <= hi_u
        and lo_v <= v1 <= hi_v
        and lo_u <= u2 <= hi_u
        and lo_v <= v2 <= hi_v
        and lo_u <= u3 <= hi_u
        and lo_v <= v3 <= hi_v
    )
    # the inscribed square: the rim points at t = k·π/2, (+, 0), (0, +), (−, 0), (0, −)
    zero = 0.0 * r
    x0, y0 = forward_m + zero, lateral_m + zero
    d0 = _pixel(hom, eps, xp, y0)
    d1 = _pixel(hom, eps, x0, yp)
    d2 = _pixel(hom, eps, xm, y0)
    d3 = _pixel(hom, eps, x0, ym)
    outer_px = _quad_area_px((u0, v0), (u1, v1), (u2, v2), (u3, v3))
    inner_px = _quad_area_px(d0, d1, d2, d3)
    return CircleImageBounds(
        off_view, in_view, inner_px * (1 - eps) - eps, outer_px * (1 + eps) + eps
    )


def _pixel(
    hom: tuple[tuple[float, float, float], ...], eps: float, x: float, y: float
) -> tuple[float, float]:
    """The pixel of floor point (x, y) through `hom`; NaN where it is behind the lens."""
    (h00, h01, h02), (h10, h11, h12), (h20, h21, h22) = hom
    w = h20 * x + h21 * y + h22
    if w <= eps:
        return math.nan, math.nan
    return (h00 * x + h01 * y + h02) / w, (h10 * x + h11 * y + h12) / w


def _quad_area_px(
    p0: tuple[float, float],
    p1: tuple[float, float],
    p2: tuple[float, float],
    p3: tuple[float, float],
) -> float:
    """Shoelace area of the quadrilateral p0 p1 p2 p3, its terms summed in that order."""
    twice = 0.0
    twice += p0[0] * p1[1] - p0[1] * p1[0]
    twice += p1[0] * p2[1] - p1[1] * p2[0]
    twice += p2[0] * p3[1] - p2[1] * p3[0]
    twice += p3[0] * p0[1] - p3[1] * p0[0]
    return 0.5 * abs(twice)


@dataclass(frozen=True)
class LegRange:
    """Allowed distance between consecutive pattern reference circles along a route, m."""

    min_m: float
    max_m: float
    recommended_m: float

    @property
    def feasible(self) -> bool:
        return self.min_m <= self.max_m


def recommended_legs(
    near_m: float,
    far_visible_m: float,
    far_detectable_m: float,
    patterns: PatternsConfig,
    *,
    margin: float = 0.1,
) -> LegRange:
    """Leg lengths for which the next pattern is seen whole, in both travel directions.

    The robot stands on a pattern's reference circle facing along the route. Outbound the
    next path pattern shows its small circle first (at leg − spacing) and its large circle at
    leg; inbound the large circle comes first (at leg) and the small one at leg + spacing.
    Near rims must clear the bottom of the view, far rims the top, and the small circle must
    stay above the detector's minimum size T. `margin` shrinks the range on both sides.
    """
    s, r_l, r_s = patterns.spacing_m, patterns.large_diameter_m / 2, patterns.small_diameter_m / 2
    lo = near_m + max(s + r_s, r_l)
    hi = min(far_visible_m - (s + r_s), far_detectable_m - s)
    span = hi - lo
    lo_m, hi_m = lo + margin * span / 2, hi - margin * span / 2
    return LegRange(min_m=lo_m, max_m=hi_m, recommended_m=lo_m + 0.4 * (hi_m - lo_m))


@dataclass(frozen=True)
class CameraInfo:
    """The placement helper's figures for one camera and pattern geometry."""

    near_m: float  # nearest visible floor on the centre line
    far_m: float  # farthest visible floor on the centre line
    widths_m: tuple[tuple[float, float], ...]  # (forward distance, visible width)
    circles: tuple[tuple[CircleImage, CircleImage], ...]  # (small, large) per distance
    far_detectable_m: float  # farthest centre-line distance where a small circle covers T px
    min_area_px: int  # the detector's T
    legs: LegRange


def _far_detectable_m(
    camera: CameraModel, near_m: float, far_m: float, diameter_m: float, min_area_px: int
) -> float:
    def big_enough(x: float) -> bool:
        img = circle_image(camera, x, diameter_m)
        return img.fully_in_view and img.area_px >= min_area_px

    lo, hi = near_m + diameter_m, far_m - diameter_m / 2
    if not big_enough(lo):
        return float("nan")
    if big_enough(hi):
        return hi
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if big_enough(mid) else (lo, mid)
    return lo


def camera_info(config: Config, *, distances_m: tuple[float, ...] | None = None) -> CameraInfo:
    """Work through section IV-C for the configured camera (at pan 0) and patterns."""
    camera = CameraModel.from_config(config.camera).with_pan(0.0)
    centre_u = camera.cx_px
    ends = camera.pixel_to_ground(
        np.array([[centre_u, camera.height_px - 0.5], [centre_u, -0.5]])
    ).xy_m
    near_m, far_m = float(ends[0, 0]), float(ends[1, 0])
    footprint = floor_footprint_m(camera)
    if distances_m is None:
        step = 0.25 if far_m < 4 else 0.5
        distances_m = tuple(
            float(d) for d in np.arange(math.ceil(near_m / step) * step, far_m, step)
        )
    p = config.patterns
    t_px = config.detector.t_min_area_px
    far_t = _far_detectable_m(camera, near_m, far_m, p.small_diameter_m, t_px)
    legs = recommended_legs(near_m, far_m, far_t if math.isfinite(far_t) else near_m, p)
    return CameraInfo(
        near_m=near_m,
        far_m=far_m,
        widths_m=tuple((d, view_width_m(footprint, d)) for d in distances_m),
        circles=tuple(
            (
                circle_image(camera, d, p.small_diameter_m),
                circle_image(camera, d, p.large_diameter_m),
            )
            for d in distances_m
        ),
        far_detectable_m=far_t,
        min_area_px=t_px,
        legs=legs,
    )


@dataclass(frozen=True)
class ModelErrorRow:
    """Error of the paper model against the pinhole model at one bearing, cm per range."""

    bearing_deg: float
    errors_cm: tuple[float | None, ...]  # None where the point is out of view


def paper_model_error(
    config: Config,
    ranges_m: tuple[float, ...] = (1.0, 2.0),
    bearings_deg: tuple[float, ...] = (0.0, 5.0, 10.0, 15.0, 20.0),
) -> tuple[ModelErrorRow, ...]:
    """Floor error of equations (6)–(12) where the pinhole model is the truth.

    A floor point at ground range R and bearing b (CCW +) is imaged by the pinhole camera;
    that pixel is back-projected by the paper's equations; the distance between the two floor
    points is the error.
    """
    pin = CameraModel.from_config(config.camera.model_copy(update={"model": "pinhole"}))
    paper = CameraModel.from_config(config.camera.model_copy(update={"model": "paper"}))
    rows = []
    for b in bearings_deg:
        b_rad = math.radians(b)
        pts = np.array([[r * math.cos(b_rad), r * math.sin(b_rad)] for r in ranges_m])
        px = pin.ground_to_pixel(pts)
        back = paper.pixel_to_ground(px.uv_px)
        errs: list[float | None] = []
        for i in range(len(ranges_m)):
            if not px.valid[i] or not back.valid[i]:
                errs.append(None)
            else:
                errs.append(100 * float(np.hypot(*(back.xy_m[i] - pts[i]))))
        rows.append(ModelErrorRow(bearing_deg=b, errors_cm=tuple(errs)))
    return tuple(rows)


def paper_model_error_markdown(rows: tuple[ModelErrorRow, ...], ranges_m: tuple[float, ...]) -> str:
    """The error table as a Markdown table (used by docs/camera-models.md)."""
    head = "| bearing | " + " | ".join(f"error at {r:g} m (cm)" for r in ranges_m) + " |"
    rule = "|---:|" + "---:|" * len(ranges_m)
    body = [
        f"| {row.bearing_deg:g}° | "
        + " | ".join("out of view" if e is None else f"{e:.2f}" for e in row.errors_cm)
        + " |"
        for row in rows
    ]
    return "\n".join([head, rule, *body]) + "\n"
