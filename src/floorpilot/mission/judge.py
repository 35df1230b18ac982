"""Success judged from the simulator's ground truth, not from what the robot believes.

A mission succeeds when the robot reached the Destination (within the tolerance of its middle
circle, at the moment it recognised it), turned, came back, and stopped within the tolerance
of Home's middle circle; within its step budget; and never met the site's edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

from floorpilot.navigation.navigator import NavigatorStatus, NavState
from floorpilot.sim.site import Pose, Route

__all__ = ["Verdict", "VerdictReason", "judge_mission"]


class VerdictReason(StrEnum):
    """Why the ground truth says a mission failed (or NONE)."""

    NONE = "none"  # success
    NOT_FINISHED = "not_finished"  # the navigator stopped short of Home (its reason applies)
    MISSED_DESTINATION = "missed_destination"  # declared arrival, but too far from its middle
    NO_DESTINATION = "no_destination"  # came home without having reached the Destination
    MISSED_HOME = "missed_home"  # stopped, but too far from Home's middle circle
    LEFT_SITE = "left_site"  # a move met the site's edge


@dataclass(frozen=True)
class Verdict:
    success: bool
    reason: VerdictReason
    destination_error_m: float | None  # true distance to its middle at the declared arrival
    home_error_m: float | None  # true distance to Home's middle at the end
    tolerance_m: float

    def to_dict(self) -> dict[str, Any]:
        def r(x: float | None) -> float | None:
            return None if x is None else round(x, 4)

        return {
            "success": self.success,
            "reason": self.reason.value,
            "destination_error_m": r(self.destination_error_m),
            "home_error_m": r(self.home_error_m),
            "tolerance_m": self.tolerance_m,
        }


def _error_m(pose: Pose, xy: tuple[float, float]) -> float:
    return math.hypot(pose.x_m - xy[0], pose.y_m - xy[1])


def judge_mission(
    route: Route,
    navigator: NavigatorStatus,
    *,
    at_destination: Pose | None,
    final: Pose,
    met_edge: bool,
    tolerance_m: float,
) -> Verdict:
    """The verdict for a mission on `route`: `at_destination` is the true pose when the
    navigator declared arrival there (None if it never did), `final` the true pose at the end."""
    dest_xy = route.destination.reference.centre_m
    dest_err = None if at_destination is None else _error_m(at_destination, dest_xy)
    home_err = _error_m(final, route.home.reference.centre_m)
    reason = VerdictReason.NONE
    if met_edge:
        reason = VerdictReason.LEFT_SITE
    elif navigator.state is not NavState.DONE:
        reason = VerdictReason.NOT_FINISHED
    elif dest_err is None:
        reason = VerdictReason.NO_DESTINATION
    elif dest_err > tolerance_m:
        reason = VerdictReason.MISSED_DESTINATION
    elif home_err > tolerance_m:
        reason = VerdictReason.MISSED_HOME
    home = home_err if navigator.state is NavState.DONE else None
    return Verdict(reason is VerdictReason.NONE, reason, dest_err, home, tolerance_m)
