"""`detect(frame, config)`: the whole per-frame pipeline, run stage by stage.

floorpilot mode works coarse to fine so that the full frame is touched only twice (one
2× reduction, one small HSV pass): candidate regions are found on the half-resolution frame
with lenient thresholds, then each region is segmented at full resolution (`coarse`); in a
dark, grainy frame the far circles found as ink between the paper of their sheets join
them (`sheets`, one HSV pass over the far band); and each colour's blobs become rings,
groupings and checked patterns (`per_colour`). With
`previous`, only the regions around the previous frame's circles are searched first
(`tracking`); when that does not find every previous pattern, the full frame is searched.
A frame taller than `detector.work_height_px` is searched reduced to it and its result
mapped back (`scale`). paper mode runs the published pipeline on the full frame as given.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable, Sequence
from dataclasses import replace
from typing import Any

import cv2
from numpy.typing import NDArray

from floorpilot.config import CameraConfig, Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.vision.blobs import find_blobs
from floorpilot.vision.check import check_frame
from floorpilot.vision.coarse import (
    Box,
    coarse_boxes,
    coarse_thresholds,
    refine,
    size_prefilter,
)
from floorpilot.vision.ellipses import eq17_residual
from floorpilot.vision.group import Grouping, Ring, group_paper, ungrouped
from floorpilot.vision.measure import measure_grouping
from floorpilot.vision.per_colour import colour_groupings
from floorpilot.vision.result import (
    BlobRejection,
    FrameIssue,
    FrameResult,
    RejectedBlob,
    RejectedGroup,
)
from floorpilot.vision.scale import working_scale
from floorpilot.vision.segment import (
    Thresholds,
    adaptive_thresholds,
    close_mask,
    colour_mask,
    frame_grain,
    label_image,
    paper_thresholds,
    subsampled,
    to_hsv,
)
from floorpilot.vision.sheets import sheet_candidates, with_sheet_ink
from floorpilot.vision.tracking import KnownPaths, detect_tracked

__all__ = ["detect"]

Image = NDArray[Any]


@functools.lru_cache(maxsize=16)
def _camera(cfg: CameraConfig, model: str, size_px: tuple[int, int]) -> CameraModel:
    """The camera model for frames of `size_px`, scaled from the configured resolution."""
    cam = CameraModel.from_config(cfg.model_copy(update={"model": model}))
    w, h = size_px
    if (w, h) == (cam.width_px, cam.height_px):
        return cam
    sx, sy = w / cam.width_px, h / cam.height_px
    return replace(
        cam,
        width_px=w,
        height_px=h,
        fx_px=cam.fx_px * sx,
        fy_px=cam.fy_px * sy,
        cx_px=(cam.cx_px + 0.5) * sx - 0.5,
        cy_px=(cam.cy_px + 0.5) * sy - 0.5,
    )


def detect(
    frame: Any,
    config: Config,
    *,
    previous: FrameResult | None = None,
    colours: Sequence[str] | None = None,
    image: str | None = None,
) -> FrameResult:
    """Every pattern in `frame` (BGR uint8), measured on the floor. Never raises on a bad
    frame: the result then has no patterns and `issue` says why.

    `previous`: the last frame's result, to search around its patterns first (tracking).
    `colours`: only these configured colours (default all), e.g. the route being followed.
    `image`: a name recorded in the result."""
    t0 = time.perf_counter()
    if colours is not None:
        config = _restrict_colours(config, tuple(colours))
    det = config.detector
    issue = check_frame(frame)
    if issue is not FrameIssue.NONE:
        shape = getattr(frame, "shape", (0, 0))
        h = int(shape[0]) if len(shape) > 0 else 0
        w = int(shape[1]) if len(shape) > 1 else 0
        return FrameResult(
            w, h, det.mode, issue=issue, image=image, time_ms=1e3 * (time.perf_counter() - t0)
        )
    h, w = frame.shape[:2]
    try:
        result = _search(frame, config, previous, (w, h))
    except cv2.error as exc:  # an input OpenCV refuses part-way: a value, not a crash
        message = str(exc).strip().splitlines()[-1] if str(exc).strip() else repr(exc)
        result = FrameResult(w, h, det.mode, issue=FrameIssue.INTERNAL_ERROR, error=message)
    return replace(result, image=image, time_ms=1e3 * (time.perf_counter() - t0))


def _search(
    frame: Image, config: Config, previous: FrameResult | None, size: tuple[int, int]
) -> FrameResult:
    if config.detector.mode == "paper":
        return _detect_paper(frame, config, _camera(config.camera, "paper", size))
    scale = working_scale(size, config.detector.work_height_px)
    if scale is None:
        return _search_floorpilot(frame, config, previous, size)
    if previous is not None and (previous.width_px, previous.height_px) == size:
        previous = scale.to_work(previous)
    work = scale.reduce(frame)
    # the reduced frame averages the sensor's grain away: the gain is read at full size (by
    # a whole-frame search only: tracking keeps the previous frame's thresholds)
    found = _search_floorpilot(work, config, previous, scale.work_px, lambda: frame_grain(frame))
    return scale.to_full(found)


def _search_floorpilot(
    frame: Image,
    config: Config,
    previous: FrameResult | None,
    size: tuple[int, int],
    least_grain_v: Callable[[], float] = lambda: 0.0,
) -> FrameResult:
    """floorpilot mode: tracking first where `previous` allows it, else the whole frame, its
    grain taken as at least `least_grain_v()` (asked for only then)."""
    camera = _camera(config.camera, config.camera.model, size)
    tracked = None
    if (
        previous is not None
        and previous.patterns
        and previous.issue is FrameIssue.NONE
        and previous.since_full + 1 < config.detector.full_search_every
    ):  # a whole-frame search now and then finds patterns that came into view
        tracked = detect_tracked(frame, config, camera, previous, _detect_floorpilot)
    if tracked is not None:
        return tracked
    return _detect_floorpilot(frame, config, camera, None, min_grain_v=least_grain_v())


@functools.lru_cache(maxsize=32)
def _restricted(config: Config, colours: tuple[str, ...]) -> Config:
    unknown = [c for c in colours if c not in config.patterns.colours]
    if unknown:
        allowed = ", ".join(config.patterns.colours)
        raise ValueError(f"colours: {unknown[0]!r} is not configured; allowed: {allowed}")
    kept = {c: config.patterns.colours[c] for c in colours}
    patterns = config.patterns.model_copy(update={"colours": kept})
    return config.model_copy(update={"patterns": patterns})


def _restrict_colours(config: Config, colours: tuple[str, ...]) -> Config:
    try:
        return _restricted(config, colours)
    except TypeError:  # an unhashable config (a mutable colour map): no caching
        return _restricted.__wrapped__(config, colours)


# ---- floorpilot mode ------------------------------------------------------------------------


def _detect_floorpilot(
    frame: Image,
    config: Config,
    camera: CameraModel,
    boxes: dict[str, list[Box]] | None,
    thr: Thresholds | None = None,
    known_paths: KnownPaths = (),
    *,
    min_grain_v: float = 0.0,
) -> FrameResult:
    """`known_paths`: (colour, floor position) of path patterns the previous frame found; a
    pair at one of them is not checked again for a third circle (the whole-frame search,
    every `detector.full_search_every` frames, checks it again). `min_grain_v`: the frame's
    grain is taken as at least this (that of the full-size frame this one was reduced from)."""
    h, w = frame.shape[:2]
    whole_frame = boxes is None
    if boxes is None:
        boxes, thr = coarse_boxes(frame, config, camera, min_grain_v=min_grain_v)
    elif thr is None:
        sample = subsampled(frame, 4)
        thr = adaptive_thresholds(
            to_hsv(sample), config.patterns.colours, s_max=config.detector.adaptive_s_max
        )
    candidates, rejected = refine(frame, boxes, thr, config, camera)
    if whole_frame and thr.noisy and config.detector.sheet_ink:
        sheet, dropped = sheet_candidates(
            frame, thr, config, camera, size_prefilter(camera, config)
        )
        candidates = with_sheet_ink(candidates, sheet)
        rejected += dropped
    groupings: list[Grouping] = []
    rejected_groups: list[RejectedGroup] = []
    frame_thr = thr
    # for the partner search and the third-circle check, built once when needed
    lenient = functools.cache(lambda: coarse_thresholds(frame_thr, config))
    for cands in candidates.values():
        g, rb, rg = colour_groupings(cands, frame, thr, config, camera, lenient, known_paths)
        rejected += rb
        groupings += g
        rejected_groups += rg
    return _result((w, h), "floorpilot", groupings, rejected, rejected_groups, thr)


def _result(
    size: tuple[int, int],
    mode: str,
    groupings: list[Grouping],
    rejected: list[RejectedBlob],
    rejected_groups: list[RejectedGroup],
    thr: Thresholds,
) -> FrameResult:
    """Measure the groupings (Step 5) and assemble the frame's result, nearest first."""
    patterns = tuple(sorted((measure_grouping(g) for g in groupings), key=lambda p: p.d_l_m))
    return FrameResult(
        size[0],
        size[1],
        mode,
        patterns,
        rejected_blobs=tuple(rejected),
        rejected_groups=tuple(rejected_groups),
        thresholds=thr,
    )


# ---- paper mode -----------------------------------------------------------------------------


def _detect_paper(frame: Image, config: Config, camera: CameraModel) -> FrameResult:
    det = config.detector
    h, w = frame.shape[:2]
    thr = paper_thresholds(config.patterns.colours)
    labels = label_image(to_hsv(frame), thr)
    groupings: list[Grouping] = []
    rejected: list[RejectedBlob] = []
    rejected_groups: list[RejectedGroup] = []
    for name in thr.names:
        mask = colour_mask(labels, thr.bit(name))
        mask = close_mask(mask, det.s_se_px)
        kept, rej = find_blobs(mask, name, t_min_area_px=det.t_min_area_px)
        rejected += rej
        rings = []
        for c in kept:
            if eq17_residual(c) > det.ellipse_tolerance:
                rejected.append(RejectedBlob(c.blob, BlobRejection.NOT_ELLIPSE))
                continue
            ground = camera.pixel_to_ground([c.blob.centroid_px])
            if not ground.valid[0]:
                rejected.append(RejectedBlob(c.blob, BlobRejection.OFF_FLOOR))
                continue
            gx, gy = ground.xy_m[0]
            rings.append(Ring(c.blob, (float(gx), float(gy)), 0.0, None, 1.0))
        g, rg = group_paper(rings, det, (w, h))
        groupings += g
        rejected += ungrouped(rings, g)
        rejected_groups += rg
    return _result((w, h), "paper", groupings, rejected, rejected_groups, thr)
