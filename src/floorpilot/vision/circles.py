"""Step 2 (ix) for floorpilot mode, batched: which blobs are images of floor circles, where
their centres are on the floor, and which size they are.

The shape test is the outline's deviation from the blob's moment ellipse, with an allowance
for thin far blobs and for grainy frames; whole blobs are back-projected and fitted with
floor circles in one vectorised pass, circles cut by the image edge from their inner
contour. `expected_width_px` (pixels per metre of floor at a pixel, from a cached map per
camera) lets every stage judge whether a blob is as wide as a circle could be where it is.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize
from floorpilot.vision.blobs import BlobCandidate, reclose
from floorpilot.vision.ellipses import (
    ellipse_deviations_px,
    fit_floor_circle,
    floor_circles,
)
from floorpilot.vision.group import Ring
from floorpilot.vision.result import Blob, BlobRejection

__all__ = [
    "between_classes",
    "deviation_allowed_px",
    "expected_width_px",
    "lateral_radius_m",
    "lateral_size_class",
    "reclosed",
    "retested",
    "ring_from_fit",
    "rings_of",
    "size_class",
    "width_map",
]

_WIDTH_GRID_PX = 8  # spacing of the cached pixels-per-metre map


@functools.lru_cache(maxsize=16)
def width_map(camera: CameraModel) -> NDArray[np.float64]:
    """Pixels per metre of floor seen side-on, on a grid every `_WIDTH_GRID_PX` pixels
    (one back-projection per camera instead of one per call; NaN above the horizon)."""
    us = np.arange(0, camera.width_px + _WIDTH_GRID_PX, _WIDTH_GRID_PX, dtype=np.float64)
    vs = np.arange(0, camera.height_px + _WIDTH_GRID_PX, _WIDTH_GRID_PX, dtype=np.float64)
    uu, vv = np.meshgrid(us, vs)
    ground = camera.pixel_to_ground(np.column_stack([uu.ravel(), vv.ravel()])).xy_m
    rng = np.sqrt(ground[:, 0] ** 2 + ground[:, 1] ** 2 + camera.height_m**2)
    table = np.asarray(camera.fx_px / rng, dtype=np.float64).reshape(uu.shape)
    table.setflags(write=False)
    return table


@functools.lru_cache(maxsize=16)
def _width_rows(camera: CameraModel) -> list[list[float]]:
    """`width_map` as nested lists, for `_expected_widths_few`."""
    rows: list[list[float]] = width_map(camera).tolist()
    return rows


_FEW_POINTS = 16  # up to this many points are interpolated in plain floats


def _expected_widths_few(pts: list[list[float]], camera: CameraModel) -> list[float]:
    """`expected_width_px` of a few finite points in plain floats: the same IEEE operations,
    in the same order, as the array version, without its dozen array calls per batch."""
    table = _width_rows(camera)
    hi_u, hi_v = len(table[0]) - 1.000001, len(table) - 1.000001
    out = []
    for u, v in pts:
        gu = min(max(u / _WIDTH_GRID_PX, 0.0), hi_u)
        gv = min(max(v / _WIDTH_GRID_PX, 0.0), hi_v)
        iu, iv = int(gu), int(gv)
        fu, fv = gu - iu, gv - iv
        row, below = table[iv], table[iv + 1]
        top = row[iu] * (1 - fu) + row[iu + 1] * fu
        bottom = below[iu] * (1 - fu) + below[iu + 1] * fu
        out.append(top * (1 - fv) + bottom * fv)
    return out


def expected_width_px(uv: NDArray[np.float64], camera: CameraModel) -> NDArray[np.float64]:
    """Pixels per metre of floor seen side-on at each pixel (NaN above the horizon),
    interpolated bilinearly in the camera's cached map."""
    flat = np.asarray(uv, np.float64).reshape(-1, 2)
    if len(flat) <= _FEW_POINTS:
        few = flat.tolist()
        if all(math.isfinite(u) and math.isfinite(v) for u, v in few):
            return np.array(_expected_widths_few(few, camera), np.float64)
    table = width_map(camera)
    rows, cols = table.shape
    pts = flat / _WIDTH_GRID_PX
    gu = np.clip(pts[:, 0], 0.0, cols - 1.000001)
    gv = np.clip(pts[:, 1], 0.0, rows - 1.000001)
    iu, iv = gu.astype(np.intp), gv.astype(np.intp)
    fu, fv = gu - iu, gv - iv
    top = table[iv, iu] * (1 - fu) + table[iv, iu + 1] * fu
    bottom = table[iv + 1, iu] * (1 - fu) + table[iv + 1, iu + 1] * fu
    return np.asarray(top * (1 - fv) + bottom * fv, dtype=np.float64)


def deviation_allowed_px(minor_px: float, major_px: float | None = None) -> float:
    """Largest outline deviation from the moment ellipse for a blob of these axes: thin far
    ellipses are jagged by their pixels, and the more so the flatter they are (an outline
    pixel off near the pointed ends of a 66 × 12 px ellipse is far off its rim); a
    rectangle or strip deviates by 3 px or more. The allowance grows by up to 40 % from an
    elongation of 3 to one of 6: real circles 5–8 times as wide as high measured up to 1.4
    times the flat allowance (99th percentile), most clutter well under it anyway."""
    flat = 1.2 + 4.0 / max(minor_px, 1.0)
    if major_px is None:
        return flat
    elongation = major_px / max(minor_px, 1.0)
    return flat * (1.0 + 0.4 * min(max((elongation - 3.0) / 3.0, 0.0), 1.0))


def size_class(radius_m: float, config: Config) -> CircleSize | None:
    p = config.patterns
    r_small, r_large = p.small_diameter_m / 2, p.large_diameter_m / 2
    split = math.sqrt(r_small * r_large)
    if 0.6 * r_small <= radius_m < split:
        return CircleSize.SMALL
    if split <= radius_m <= 1.5 * r_large:
        return CircleSize.LARGE
    return None


_LATERAL_SMALL_MAX = 1.3  # a laterally measured small circle: at most this × its radius
_LATERAL_LARGE_MIN = 0.85  # a laterally measured large circle: at least this × its radius
_FADED_MINOR = 0.75  # a large circle with faded tips: at least this × a large one's height there


def lateral_size_class(radius_m: float, config: Config) -> CircleSize | None:
    """`size_class` for a radius measured across a thin far blob (`lateral_radius_m`),
    within a few per cent: real circles measured 0.044–0.052 m (small, 0.05) and
    0.102–0.111 m (large, 0.10), so sizes between the classes are clutter (the pieces of a
    tape strip measured 0.051 and 0.074 m)."""
    p = config.patterns
    r_small, r_large = p.small_diameter_m / 2, p.large_diameter_m / 2
    if 0.6 * r_small <= radius_m <= _LATERAL_SMALL_MAX * r_small:
        return CircleSize.SMALL
    if _LATERAL_LARGE_MIN * r_large <= radius_m <= 1.5 * r_large:
        return CircleSize.LARGE
    return None


def between_classes(radius_m: float, config: Config) -> bool:
    """Whether a radius measured across a thin blob lies between the small and the large
    class (`lateral_size_class` gives neither, and it is not too small or too large)."""
    p = config.patterns
    r_small, r_large = p.small_diameter_m / 2, p.large_diameter_m / 2
    return _LATERAL_SMALL_MAX * r_small < radius_m < _LATERAL_LARGE_MIN * r_large


def _faded_lateral_m(
    cand: BlobCandidate,
    per_m: float,
    camera: CameraModel,
    config: Config,
    faded_major_px: Callable[[BlobCandidate], float | None],
) -> float | None:
    """A thin blob's lateral radius measured again with its faded tips (`faded_major_px`),
    where the first measure lies between the classes and the blob is about as high as a
    large circle there, and the new one makes it large; else None. Far away a weak ink's
    tips, a pixel or two high, blend with the paper under the frame's threshold: a green
    large circle at 3.5-4 m measured 0.075-0.084 m across, its tips counted 0.096-0.106 m.
    Its middle, fully inked, keeps a large circle's height (0.88-1.14 of it measured); the
    floor's stripes and tile edges that a lenient mask lengthens as much measured 0.3-0.5."""
    lateral = lateral_radius_m(cand.blob, per_m)
    if lateral is None or not between_classes(lateral, config):
        return None
    large_minor_px = config.patterns.large_diameter_m * per_m * camera.height_m * per_m
    if cand.blob.axes_px[1] < _FADED_MINOR * large_minor_px / camera.fx_px:
        return None  # range = fx / per_m: the view's depression is height × per_m / fx
    major_px = faded_major_px(cand)
    if major_px is None:
        return None
    again = major_px / (2.0 * per_m)
    return again if lateral_size_class(again, config) is CircleSize.LARGE else None


def rings_of(
    cands: list[BlobCandidate],
    camera: CameraModel,
    config: Config,
    *,
    noisy: bool = False,
    faded_major_px: Callable[[BlobCandidate], float | None] | None = None,
) -> list[Ring | BlobRejection]:
    """Shape test, perspective-correct floor circle and size class of every blob, batched:
    one back-projection and one vectorised circle fit for all whole blobs. With
    `faded_major_px` (a blob's major axis with the faint tips the threshold cut off), a thin
    blob sized between the classes may be measured again (`_faded_lateral_m`)."""
    out: list[Ring | BlobRejection] = [BlobRejection.NOT_ELLIPSE] * len(cands)
    p = config.patterns
    whole = [i for i, c in enumerate(cands) if not c.blob.touches_edge]
    if whole:
        centroids = np.array([cands[i].blob.centroid_px for i in whole])
        per_m = expected_width_px(centroids, camera)
        majors = np.array([cands[i].blob.axes_px[0] for i in whole])
        plausible = (majors >= 0.45 * p.small_diameter_m * per_m) & (
            majors <= 1.8 * p.large_diameter_m * per_m
        )
        shaped, overlaps = [], []
        sized = [i for i, ok in zip(whole, plausible, strict=True) if ok]
        spread = ellipse_deviations_px([cands[i] for i in sized]).tolist()
        deviations = dict(zip(sized, spread, strict=True))
        scale = dict(zip(whole, per_m.tolist(), strict=True))  # pixels per metre at each
        for i, ok in zip(whole, plausible, strict=True):
            if not ok:  # (a centroid above the horizon has no floor scale: NaN)
                off = not math.isfinite(scale[i])
                out[i] = BlobRejection.OFF_FLOOR if off else BlobRejection.WRONG_SIZE
                continue
            c = cands[i]
            # a dark frame's high gain roughens outlines: allow half as much again
            major, minor = c.blob.axes_px
            allowed = deviation_allowed_px(minor, major) * (1.5 if noisy else 1.0)
            deviation = deviations[i]
            if deviation > allowed:
                out[i] = BlobRejection.NOT_ELLIPSE
                continue
            shaped.append(i)
            overlaps.append(math.exp(-((deviation / allowed) ** 2) / 2))
        if shaped:
            centres, radii, residuals = floor_circles([cands[i].blob for i in shaped], camera)
            for k, i in enumerate(shaped):
                centre = (float(centres[k, 0]), float(centres[k, 1]))
                faded = None
                if faded_major_px is not None:
                    faded = _faded_lateral_m(cands[i], scale[i], camera, config, faded_major_px)
                out[i] = ring_from_fit(
                    cands[i].blob,
                    centre,
                    float(radii[k]),
                    float(residuals[k]),
                    overlaps[k],
                    config,
                    lateral_radius_m=lateral_radius_m(cands[i].blob, scale[i])
                    if faded is None
                    else faded,
                    lateral_only=faded is not None,
                )
    for i, c in enumerate(cands):
        if c.blob.touches_edge:
            circle = fit_floor_circle(c, camera)
            if circle is None or circle.arc_fraction < 0.35:
                out[i] = BlobRejection.CUT_BY_EDGE
            else:
                out[i] = ring_from_fit(
                    c.blob,
                    circle.centre_m,
                    circle.radius_m,
                    circle.residual_m,
                    circle.arc_fraction,  # a cut circle is as sure as the rim it shows
                    config,
                )
    return out


_THIN_PX = 8.0  # a blob under this minor axis is measured across, not along the view


def lateral_radius_m(blob: Blob, per_m: float) -> float | None:
    """Floor radius of a thin far blob from its major axis alone, or None for a blob
    `_THIN_PX` or more across. Blur and the rim cut widen every outline by about a pixel;
    that doubles a far circle's 2-px minor axis, and with it its floor extent along the view,
    so the floor fit makes a far small circle (0.05 m) look large (0.07–0.08 m). The major
    axis, 20 px and more, is widened by a few per cent."""
    if blob.axes_px[1] >= _THIN_PX or not math.isfinite(per_m) or per_m <= 0:
        return None
    return blob.axes_px[0] / (2.0 * per_m)


def ring_from_fit(
    blob: Blob,
    centre: tuple[float, float],
    radius: float,
    residual: float,
    shape_fit: float,
    config: Config,
    *,
    lateral_radius_m: float | None = None,
    lateral_only: bool = False,
) -> Ring | BlobRejection:
    """The ring of a floor-circle fit, or why the blob is none. `lateral_radius_m`
    (thin far blobs) sizes it when smaller than the fit's radius, or always with
    `lateral_only` (measured with its faded tips: the fit along the view is as short)."""
    if not (math.isfinite(radius) and math.isfinite(centre[0]) and math.isfinite(centre[1])):
        return BlobRejection.OFF_FLOOR
    rel = residual / max(radius, 1e-9)
    # a thin far blob's axes are off by a fraction of a pixel: its floor fit is rougher
    allowed = 0.15 + 1.0 / max(blob.axes_px[1], 1.0)
    if rel > allowed:
        return BlobRejection.NOT_ELLIPSE
    if lateral_radius_m is not None and (lateral_only or lateral_radius_m < radius):
        radius, size = lateral_radius_m, lateral_size_class(lateral_radius_m, config)
    else:
        size = size_class(radius, config)
    if size is None:
        return BlobRejection.WRONG_SIZE
    fit = max(0.0, min(1.0, shape_fit)) * math.exp(-((rel / allowed) ** 2))
    return Ring(blob, centre, radius, size, fit)


def reclosed(
    cands: list[BlobCandidate],
    rings: list[Ring | BlobRejection],
    camera: CameraModel,
    config: Config,
    size: tuple[int, int],
) -> list[Ring | BlobRejection]:
    """A noisy frame's non-elliptical blobs tested again after a closing sized to each."""
    return retested(cands, rings, camera, config, lambda c: reclose(c, size))


def retested(
    cands: list[BlobCandidate],
    rings: list[Ring | BlobRejection],
    camera: CameraModel,
    config: Config,
    redo: Callable[[BlobCandidate], BlobCandidate | None],
    most: int | None = None,
) -> list[Ring | BlobRejection]:
    """A noisy frame's whole non-elliptical blobs tested again as `redo` segments each anew
    (None: as they were); with `most`, only that many of them, the largest first."""
    out = list(rings)
    failed = [
        i
        for i, (c, ring) in enumerate(zip(cands, rings, strict=True))
        if ring is BlobRejection.NOT_ELLIPSE and not c.blob.touches_edge
    ]
    if most is not None:
        failed = sorted(failed, key=lambda i: -cands[i].blob.area_px)[:most]
    for i in sorted(failed):
        c = cands[i]
        again_c = redo(c)
        if again_c is not None:
            again = rings_of([again_c], camera, config, noisy=True)[0]
            if isinstance(again, Ring):
                out[i] = again
    return out
