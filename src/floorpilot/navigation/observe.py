"""From a `FrameResult` to what the navigator needs: forward patterns of the route, nearest first.

Floor positions in a `FrameResult` are in the robot frame (the detector is given the camera's
pan). A pattern is *forward* (Step 3 (v)) when it leads on in the travel direction: outbound a
path pattern whose small circle is the nearer, or the Destination; inbound a path pattern whose
large circle is the nearer, or Home. Poses are in the odometry (believed) frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floorpilot.geometry.measures import Travel, wrap_angle_rad
from floorpilot.patterns.layout import PatternKind
from floorpilot.vision.result import FrameResult

__all__ = ["Sighting", "forward_sightings", "goal_kind"]


def goal_kind(travel: Travel) -> PatternKind:
    """The pattern that ends a leg of the mission: Destination outbound, Home inbound."""
    return PatternKind.DESTINATION if travel is Travel.OUTBOUND else PatternKind.HOME


@dataclass(frozen=True)
class Sighting:
    """One forward pattern of the route, in the robot frame at the time of the frame."""

    index: int  # in FrameResult.patterns
    kind: PatternKind
    reference_m: tuple[float, float]  # the circle to drive to: large (path) or middle
    nearest_m: float  # distance of the circle met first (the paper's D_s ordering)
    arrow_rad: float | None  # path patterns: direction of travel on, robot frame
    # a `partial` path pattern: where the third circle of this leg's goal (Home inbound,
    # the Destination outbound) would be if the pair were two of its circles, robot frame
    goal_third_m: tuple[float, float] | None = None

    @property
    def distance_m(self) -> float:
        """D_L: distance to the reference circle."""
        return math.hypot(*self.reference_m)

    @property
    def bearing_rad(self) -> float:
        """A_L: bearing of the reference circle (CCW +)."""
        return math.atan2(self.reference_m[1], self.reference_m[0])

    def turn_after_rad(self) -> float:
        """The turn at the reference circle onto the arrow, after driving straight to it."""
        if self.arrow_rad is None:
            return 0.0
        return wrap_angle_rad(self.arrow_rad - self.bearing_rad)


def forward_sightings(frame: FrameResult, colour: str, travel: Travel) -> tuple[Sighting, ...]:
    """The forward patterns of `colour` in `frame`, nearest first."""
    out: list[Sighting] = []
    goal = goal_kind(travel)
    for i, p in enumerate(frame.patterns):
        if p.colour != colour:
            continue
        arrow: float | None = None
        third: tuple[float, float] | None = None
        if p.kind is PatternKind.PATH:
            if p.direction is not travel or len(p.circles) != 2:
                continue
            (sx, sy), (lx, ly) = p.circles[0].ground_m, p.circles[1].ground_m
            dx, dy = (lx - sx, ly - sy) if travel is Travel.OUTBOUND else (sx - lx, sy - ly)
            arrow = math.atan2(dy, dx)
            if p.partial:  # Home: small, large, small; Destination: large, small, large
                middle, end = (
                    ((lx, ly), (sx, sy)) if goal is PatternKind.HOME else ((sx, sy), (lx, ly))
                )
                third = (2 * middle[0] - end[0], 2 * middle[1] - end[1])  # beyond the middle
        elif p.kind is not goal:
            continue
        nearest = min(math.hypot(*c.ground_m) for c in p.circles)
        out.append(Sighting(i, p.kind, p.position_m, nearest, arrow, third))
    return tuple(sorted(out, key=lambda s: s.nearest_m))
