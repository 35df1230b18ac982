"""Pattern layouts: where each circle of a path, home or destination pattern lies on the floor.

A pattern's pose is the position of its reference circle (the large circle of a path pattern,
the middle circle of home and destination) and the heading of its axis. A path pattern's axis
points small → large, the outbound direction. Home and destination are symmetric along the
axis; their heading only orients the line of circles.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import NDArray

from floorpilot.config import PatternsConfig

__all__ = [
    "Circle",
    "CircleSize",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "layout_pattern",
    "pattern_extent_m",
]


class PatternKind(StrEnum):
    PATH = "path"  # small + large; arrow small → large is outbound
    HOME = "home"  # small · LARGE · small
    DESTINATION = "destination"  # large · SMALL · large


class CircleSize(StrEnum):
    LARGE = "large"
    SMALL = "small"


@dataclass(frozen=True)
class PatternPose:
    """Floor pose of a pattern: reference circle centre and axis heading (CCW from +x)."""

    x_m: float
    y_m: float
    heading_rad: float = 0.0

    @property
    def axis(self) -> tuple[float, float]:
        return (math.cos(self.heading_rad), math.sin(self.heading_rad))


@dataclass(frozen=True)
class Circle:
    """One printed circle on the floor."""

    x_m: float
    y_m: float
    diameter_m: float
    size: CircleSize

    @property
    def radius_m(self) -> float:
        return self.diameter_m / 2

    @property
    def centre_m(self) -> tuple[float, float]:
        return (self.x_m, self.y_m)

    def rim_m(self, n: int = 64) -> NDArray[np.float64]:
        """`n` points on the rim, (n, 2), counter-clockwise."""
        t = np.linspace(0.0, math.tau, n, endpoint=False)
        return np.column_stack(
            [self.x_m + self.radius_m * np.cos(t), self.y_m + self.radius_m * np.sin(t)]
        )


@dataclass(frozen=True)
class PatternLayout:
    """A pattern placed on the floor: kind, colour name, pose and its circles.

    Circles are ordered along the axis from its tail to its head (for a path pattern: small,
    then large; for home and destination: the three in line, the middle one second).
    """

    kind: PatternKind
    colour: str
    pose: PatternPose
    circles: tuple[Circle, ...]

    @property
    def reference(self) -> Circle:
        """The circle the robot drives to: large (path) or middle (home, destination)."""
        return self.circles[1] if self.kind is not PatternKind.PATH else self.circles[-1]


def layout_pattern(
    kind: PatternKind, pose: PatternPose, geometry: PatternsConfig, colour: str = "black"
) -> PatternLayout:
    """Lay out a pattern of `kind` at `pose` with the configured sizes and spacing."""
    if colour not in geometry.colours:
        allowed = ", ".join(geometry.colours)
        raise ValueError(f"colour: {colour!r} is not configured; allowed: {allowed}")
    ax, ay = pose.axis
    s = geometry.spacing_m
    large, small = geometry.large_diameter_m, geometry.small_diameter_m

    def at(offset_m: float, diameter_m: float, size: CircleSize) -> Circle:
        return Circle(pose.x_m + offset_m * ax, pose.y_m + offset_m * ay, diameter_m, size)

    circles: tuple[Circle, ...]
    if kind is PatternKind.PATH:
        circles = (at(-s, small, CircleSize.SMALL), at(0.0, large, CircleSize.LARGE))
    elif kind is PatternKind.HOME:
        circles = (
            at(-s, small, CircleSize.SMALL),
            at(0.0, large, CircleSize.LARGE),
            at(s, small, CircleSize.SMALL),
        )
    else:
        circles = (
            at(-s, large, CircleSize.LARGE),
            at(0.0, small, CircleSize.SMALL),
            at(s, large, CircleSize.LARGE),
        )
    return PatternLayout(kind=kind, colour=colour, pose=pose, circles=circles)


def pattern_extent_m(kind: PatternKind, geometry: PatternsConfig) -> tuple[float, float]:
    """(length along the axis, width across it) of the printed circles, m."""
    layout = layout_pattern(
        kind, PatternPose(0.0, 0.0, 0.0), geometry, next(iter(geometry.colours))
    )
    xs = [c.x_m - c.radius_m for c in layout.circles] + [c.x_m + c.radius_m for c in layout.circles]
    width = max(c.diameter_m for c in layout.circles)
    return (max(xs) - min(xs), width)
