"""The working resolution: a frame taller than `detector.work_height_px` is searched reduced.

The floorpilot detector's pixel sizes (the minimum blob T, closings, shape allowances, the
grain measure, search pads) are tuned at 480 rows. A 1280 × 720 or 1920 × 1080 frame of the
same view images every blob larger and every outline rougher in pixels, and its grain
spreads over several pixels when the camera interpolates: searched as it is, far circles
failed the shape test and dark frames no longer read as grainy. So such a frame is
reduced to the working height first (which also makes it cheaper to search), and the
result is mapped back into the frame's own pixels. `previous` results (tracking) are mapped
the other way.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import cv2
from numpy.typing import NDArray

from floorpilot.vision.result import (
    Blob,
    DetectedCircle,
    FrameResult,
    RejectedBlob,
    RejectedGroup,
)

__all__ = ["Scale", "working_scale"]

Image = NDArray[Any]


def working_scale(size_px: tuple[int, int], work_height_px: int) -> Scale | None:
    """The reduction of a frame of `size_px` (width, height) to `work_height_px` rows, or
    None where it is not taller (or `work_height_px` is 0)."""
    w, h = size_px
    if work_height_px <= 0 or h <= work_height_px:
        return None
    small = (max(1, round(w * work_height_px / h)), work_height_px)
    return Scale((w, h), small)


class Scale:
    """A frame of `full_px` (width, height) searched at `work_px`."""

    def __init__(self, full_px: tuple[int, int], work_px: tuple[int, int]) -> None:
        self.full_px = full_px
        self.work_px = work_px
        self.su = full_px[0] / work_px[0]  # full pixels per working pixel, across
        self.sv = full_px[1] / work_px[1]  # ... and down

    def reduce(self, frame: Image) -> Image:
        """The frame at the working resolution: halved by 2 × 2 means while it is at least
        twice as large, then resampled bilinearly the rest of the way. (OpenCV's area
        resampling by a factor that is not a whole number took 7.5 ms for 1920 × 1080 to
        853 × 480 here, its halving 0.5 ms.)"""
        out: Image = frame
        w, h = self.work_px
        while out.shape[0] >= 2 * h and out.shape[1] >= 2 * w:
            half = (out.shape[1] // 2, out.shape[0] // 2)
            out = cv2.resize(out, half, interpolation=cv2.INTER_AREA)
        if (out.shape[1], out.shape[0]) != (w, h):
            out = cv2.resize(out, (w, h), interpolation=cv2.INTER_LINEAR)
        return out

    def to_full(self, result: FrameResult) -> FrameResult:
        """A result found at the working resolution, in the frame's own pixels."""
        return _mapped(result, self.su, self.sv, self.full_px)

    def to_work(self, result: FrameResult) -> FrameResult:
        """A result in the frame's own pixels (the previous frame's) at the working one."""
        return _mapped(result, 1 / self.su, 1 / self.sv, self.work_px)


def _point(p: tuple[float, float], su: float, sv: float) -> tuple[float, float]:
    # pixel centres at integers: the edge of the image (-0.5) maps onto the edge
    return ((p[0] + 0.5) * su - 0.5, (p[1] + 0.5) * sv - 0.5)


def _box(b: tuple[int, int, int, int], su: float, sv: float) -> tuple[int, int, int, int]:
    """The box (inclusive pixels) covering the pixels of box `b` scaled."""
    u0, v0, u1, v1 = b
    return (
        int(u0 * su),
        int(v0 * sv),
        max(int(u0 * su), int((u1 + 1) * su + 0.999999) - 1),
        max(int(v0 * sv), int((v1 + 1) * sv + 0.999999) - 1),
    )


def _axes(a: tuple[float, float], angle_rad: float, su: float, sv: float) -> tuple[float, float]:
    """Full axes of an ellipse scaled by (su, sv): exact where su = sv (aspect kept)."""
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    major = a[0] * math.hypot(su * c, sv * s)
    minor = a[1] * math.hypot(su * s, sv * c)
    return (major, minor)


def _blob(b: Blob, su: float, sv: float, size: tuple[int, int]) -> Blob:
    return replace(
        b,
        area_px=b.area_px * su * sv,
        centroid_px=_point(b.centroid_px, su, sv),
        bbox_px=_clip(_box(b.bbox_px, su, sv), size),
        axes_px=_axes(b.axes_px, b.angle_rad, su, sv),
    )


def _clip(b: tuple[int, int, int, int], size: tuple[int, int]) -> tuple[int, int, int, int]:
    w, h = size
    return (min(b[0], w - 1), min(b[1], h - 1), min(b[2], w - 1), min(b[3], h - 1))


def _circle(c: DetectedCircle, su: float, sv: float, size: tuple[int, int]) -> DetectedCircle:
    # the circle's moment angle is not kept: its axes lie near the image axes (floor circles
    # seen from a level camera), and su = sv wherever the aspect is kept
    return replace(
        c,
        centroid_px=_point(c.centroid_px, su, sv),
        bbox_px=_clip(_box(c.bbox_px, su, sv), size),
        axes_px=(c.axes_px[0] * su, c.axes_px[1] * sv),
    )


def _mapped(r: FrameResult, su: float, sv: float, size: tuple[int, int]) -> FrameResult:
    patterns = tuple(
        replace(p, circles=tuple(_circle(c, su, sv, size) for c in p.circles)) for p in r.patterns
    )
    blobs = tuple(RejectedBlob(_blob(b.blob, su, sv, size), b.reason) for b in r.rejected_blobs)
    groups = tuple(
        RejectedGroup(g.colour, tuple(_point(c, su, sv) for c in g.centroids_px), g.reason)
        for g in r.rejected_groups
    )
    return replace(
        r,
        width_px=size[0],
        height_px=size[1],
        patterns=patterns,
        rejected_blobs=blobs,
        rejected_groups=groups,
    )
