"""Typed results of the detection pipeline and their versioned JSON (`floorpilot.detections/1`).

Image coordinates: u right, v down, pixel centres at integers. Floor coordinates: the robot
frame of DESIGN.md (x forward, y left), metres. Angles radians inside, degrees in the JSON.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from floorpilot.geometry.measures import Travel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.segment import Thresholds

__all__ = [
    "SCHEMA",
    "Blob",
    "BlobRejection",
    "DetectedCircle",
    "DetectedPattern",
    "FrameIssue",
    "FrameResult",
    "GroupRejection",
    "RejectedBlob",
    "RejectedGroup",
]

SCHEMA = "floorpilot.detections/1"


class FrameIssue(StrEnum):
    """Why a frame could not be searched at all."""

    NONE = "none"  # the frame was searched (it may still hold no patterns)
    MISSING = "missing"  # None instead of an image
    EMPTY = "empty"  # zero width or height
    BAD_DTYPE = "bad_dtype"  # not uint8
    BAD_SHAPE = "bad_shape"  # not (H, W, 3) BGR (or (H, W) grey, which has no colour)
    TOO_DARK = "too_dark"  # nearly all black: nothing can be seen
    TOO_BRIGHT = "too_bright"  # nearly all white: washed out
    TOO_SMALL = "too_small"  # under 32 × 32 pixels: no pattern can be resolved
    INTERNAL_ERROR = "internal_error"  # OpenCV refused the frame part-way (see `error`)


class BlobRejection(StrEnum):
    """Why a segmented blob did not become a circle of a pattern found."""

    TOO_SMALL = "too_small"  # under the paper's T pixels
    NOT_ELLIPSE = "not_ellipse"  # fails the shape test (eq. 17 in paper mode)
    OFF_FLOOR = "off_floor"  # its rim does not back-project onto the floor
    WRONG_SIZE = "wrong_size"  # its floor radius matches neither circle size
    CUT_BY_EDGE = "cut_by_edge"  # too little of it inside the image to measure
    NO_PAPER = "no_paper"  # no pixel round it looks like the paper patterns are printed on
    UNGROUPED = "ungrouped"  # a circle, but of no pattern found (no partner, turned down)


class GroupRejection(StrEnum):
    """Why a candidate grouping of circles did not become a pattern."""

    SPACING = "spacing"  # centres not one pattern spacing apart (Dp_max / LD_max in paper mode)
    SIZES = "sizes"  # sizes do not differ as large vs small (the paper's R test)
    NOT_IN_LINE = "not_in_line"  # three circles not on one line
    CONFLICT = "conflict"  # shares a circle with a better grouping
    LOW_SCORE = "low_score"  # fits too loosely (below min_score, or edge_min_score: border-cut)
    TOO_FAR = "too_far"  # its small circle would image under half of T there: not a circle
    NO_PAPER = "no_paper"  # no paper round any of its circles (detector.paper_min)
    OFF_SHEET = "off_sheet"  # a triple's circle shows none of the paper round another
    GREY_INK = "grey_ink"  # a hue colour's large circle shows hardly any of its colour
    CUT_UNFILLED = "cut_unfilled"  # a large circle cut by the edge does not fill its place


@dataclass(frozen=True)
class Blob:
    """A connected region of one colour, full-resolution pixel measures."""

    colour: str
    area_px: float
    centroid_px: tuple[float, float]
    bbox_px: tuple[int, int, int, int]  # u0, v0, u1, v1 inclusive
    axes_px: tuple[float, float]  # full major, minor of the moment ellipse
    angle_rad: float  # major axis angle from +u towards +v
    touches_edge: bool


@dataclass(frozen=True)
class RejectedBlob:
    blob: Blob
    reason: BlobRejection


@dataclass(frozen=True)
class RejectedGroup:
    colour: str
    centroids_px: tuple[tuple[float, float], ...]
    reason: GroupRejection


def _rounded(values: Sequence[float], digits: int) -> list[float]:
    """Plain Python floats (JSON-ready even when the measures are NumPy scalars)."""
    return [round(float(v), digits) for v in values]


@dataclass(frozen=True)
class DetectedCircle:
    size: CircleSize
    colour: str
    centroid_px: tuple[float, float]
    bbox_px: tuple[int, int, int, int]
    axes_px: tuple[float, float]
    ground_m: tuple[float, float]  # perspective-correct floor position of the centre
    radius_m: float  # floor radius measured from the rim
    fit: float  # 0–1 quality of the shape and circle fit

    def to_dict(self) -> dict[str, Any]:
        return {
            "size": self.size.value,
            "centroid_px": _rounded(self.centroid_px, 2),
            "bbox_px": [int(v) for v in self.bbox_px],
            "axes_px": _rounded(self.axes_px, 2),
            "ground_m": _rounded(self.ground_m, 4),
        }


@dataclass(frozen=True)
class DetectedPattern:
    kind: PatternKind
    colour: str
    direction: Travel | None  # outbound: small circle nearer than the large; None otherwise
    circles: tuple[DetectedCircle, ...]  # tail to head: small, large for a path pattern
    position_m: tuple[float, float]  # the reference circle (large, or middle)
    d_l_m: float
    a_l_rad: float
    theta_r_rad: float | None  # eq. (5), path patterns only
    turn_rad: float | None  # signed turn to the travel arrow, path patterns only
    score: float
    # a path pattern whose line runs out of the image on one side: it may be two circles
    # of a home or destination whose third is out of view
    partial: bool = False

    def to_dict(self) -> dict[str, Any]:
        def deg(a: float | None) -> float | None:
            return None if a is None else round(math.degrees(float(a)), 2)

        return {
            "kind": self.kind.value,
            "colour": self.colour,
            "direction": None if self.direction is None else self.direction.value,
            "position_m": _rounded(self.position_m, 4),
            "D_L_m": round(float(self.d_l_m), 4),
            "A_L_deg": deg(self.a_l_rad),
            "theta_R_deg": deg(self.theta_r_rad),
            "turn_deg": deg(self.turn_rad),
            "score": round(float(self.score), 3),
            "partial": self.partial,
            "circles": [c.to_dict() for c in self.circles],
        }


@dataclass(frozen=True)
class FrameResult:
    """Everything one frame gave: patterns, what was rejected and why, and timing."""

    width_px: int
    height_px: int
    mode: str
    patterns: tuple[DetectedPattern, ...] = ()
    issue: FrameIssue = FrameIssue.NONE
    time_ms: float = 0.0
    image: str | None = None
    tracked: bool = False  # found by searching only around the previous frame's patterns
    since_full: int = 0  # frames since the last whole-frame search (0: this one was)
    error: str | None = None  # with INTERNAL_ERROR: what OpenCV said
    rejected_blobs: tuple[RejectedBlob, ...] = field(default=(), repr=False)
    rejected_groups: tuple[RejectedGroup, ...] = field(default=(), repr=False)
    thresholds: Thresholds | None = field(default=None, repr=False, compare=False)

    def target(self, route_colour: str, travel: Travel) -> int | None:
        """Index of the nearest forward pattern of `route_colour`, or None (Step 3 (vi)).

        Home and destination always count; a path pattern counts when its direction is the
        travel direction. Nearest by the distance of the circle the robot meets first."""
        best, best_d = None, math.inf
        for i, p in enumerate(self.patterns):
            if p.colour != route_colour:
                continue
            if p.kind is PatternKind.PATH and p.direction is not travel:
                continue
            first = min(math.hypot(*c.ground_m) for c in p.circles)
            if first < best_d:
                best, best_d = i, first
        return best

    def to_dict(
        self, route_colour: str | None = None, travel: Travel = Travel.OUTBOUND
    ) -> dict[str, Any]:
        """The versioned JSON of this frame; `target` for `route_colour` when given, else for
        the most common colour in view."""
        colour = route_colour
        if colour is None and self.patterns:
            colours = [p.colour for p in self.patterns]
            colour = max(dict.fromkeys(colours), key=colours.count)
        return {
            "schema": SCHEMA,
            "image": self.image,
            "width": self.width_px,
            "height": self.height_px,
            "time_ms": round(float(self.time_ms), 3),
            "mode": self.mode,
            "patterns": [p.to_dict() for p in self.patterns],
            "target": None if colour is None else self.target(colour, travel),
            # why the frame was not searched (`FrameIssue`), else null
            "issue": None if self.issue is FrameIssue.NONE else self.issue.value,
        }
