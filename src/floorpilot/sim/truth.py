"""Ground truth that comes with every rendered frame.

For each pattern and circle: its true floor position in the world and in the robot frame,
where its centre projects, and whether it is fully in view, partly in view, or out of view.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import numpy as np

from floorpilot.geometry.camera import CameraModel, ProjectionStatus
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.sim.site import Pose, Site

__all__ = ["CircleTruth", "FrameTruth", "PatternTruth", "Visibility", "frame_truth"]

_RIM_POINTS = 72


class Visibility(StrEnum):
    FULL = "full"  # every rim point on the sensor
    PARTIAL = "partial"  # some of it on the sensor
    OUT = "out"  # none of it


@dataclass(frozen=True)
class CircleTruth:
    size: CircleSize
    diameter_m: float
    world_xy_m: tuple[float, float]
    robot_xy_m: tuple[float, float]
    centre_px: tuple[float, float] | None  # projection of the centre; None behind the camera
    visibility: Visibility


@dataclass(frozen=True)
class PatternTruth:
    route: str  # route colour
    index: int  # position along the route, 0 = home
    kind: PatternKind
    world_xy_m: tuple[float, float]  # reference circle (large for path, middle otherwise)
    robot_xy_m: tuple[float, float]
    heading_rad: float  # axis heading in the world frame
    circles: tuple[CircleTruth, ...]
    visibility: Visibility


@dataclass(frozen=True)
class FrameTruth:
    pose: Pose
    pan_rad: float
    lux: float
    patterns: tuple[PatternTruth, ...]

    def visible(self) -> tuple[PatternTruth, ...]:
        return tuple(p for p in self.patterns if p.visibility is not Visibility.OUT)

    def to_dict(self) -> dict[str, Any]:
        def r(x: float) -> float:
            return round(float(x), 6)

        return {
            "pose": {
                "x_m": r(self.pose.x_m),
                "y_m": r(self.pose.y_m),
                "heading_deg": r(math.degrees(self.pose.heading_rad)),
            },
            "pan_deg": r(math.degrees(self.pan_rad)),
            "lux": r(self.lux),
            "patterns": [
                {
                    "route": p.route,
                    "index": p.index,
                    "kind": p.kind.value,
                    "world_xy_m": [r(v) for v in p.world_xy_m],
                    "robot_xy_m": [r(v) for v in p.robot_xy_m],
                    "heading_deg": r(math.degrees(p.heading_rad)),
                    "visibility": p.visibility.value,
                    "circles": [
                        {
                            "size": c.size.value,
                            "diameter_m": r(c.diameter_m),
                            "world_xy_m": [r(v) for v in c.world_xy_m],
                            "robot_xy_m": [r(v) for v in c.robot_xy_m],
                            "centre_px": None
                            if c.centre_px is None
                            else [r(v) for v in c.centre_px],
                            "visibility": c.visibility.value,
                        }
                        for c in p.circles
                    ],
                }
                for p in self.patterns
                if p.visibility is not Visibility.OUT
            ],
        }


def _visibility(n_ok: int, n: int) -> Visibility:
    return Visibility.FULL if n_ok == n else Visibility.PARTIAL if n_ok else Visibility.OUT


def frame_truth(site: Site, camera: CameraModel, pose: Pose, lux: float) -> FrameTruth:
    """Truth for every pattern of `site` seen by `camera` (already panned) from `pose`."""
    layouts = [
        (route.colour, i, lay) for route in site.routes for i, lay in enumerate(route.patterns)
    ]
    circles = [c for _, _, lay in layouts for c in lay.circles]
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    centres_w = np.array([cc.centre_m for cc in circles]).reshape(-1, 2)
    d = centres_w - (pose.x_m, pose.y_m)
    centres_r = np.column_stack([c * d[:, 0] + s * d[:, 1], -s * d[:, 0] + c * d[:, 1]])
    radii = np.array([cc.radius_m for cc in circles])
    t = np.linspace(0, math.tau, _RIM_POINTS, endpoint=False)
    rims = centres_r[:, None, :] + radii[:, None, None] * np.stack([np.cos(t), np.sin(t)], 1)
    rim_ok = camera.ground_to_pixel(rims.reshape(-1, 2)).valid.reshape(len(circles), -1)
    centre_px = camera.ground_to_pixel(centres_r)
    truths = []
    for k, cc in enumerate(circles):
        behind = centre_px.status[k] == ProjectionStatus.BEHIND_CAMERA
        truths.append(
            CircleTruth(
                size=cc.size,
                diameter_m=cc.diameter_m,
                world_xy_m=cc.centre_m,
                robot_xy_m=(float(centres_r[k, 0]), float(centres_r[k, 1])),
                centre_px=None
                if behind
                else (float(centre_px.uv_px[k, 0]), float(centre_px.uv_px[k, 1])),
                visibility=_visibility(int(np.count_nonzero(rim_ok[k])), _RIM_POINTS),
            )
        )
    patterns, k = [], 0
    for colour, index, layout in layouts:
        mine = tuple(truths[k : k + len(layout.circles)])
        k += len(layout.circles)
        ref = layout.reference
        rd = (ref.x_m - pose.x_m, ref.y_m - pose.y_m)
        vis = [ct.visibility for ct in mine]
        overall = (
            Visibility.FULL
            if all(v is Visibility.FULL for v in vis)
            else Visibility.OUT
            if all(v is Visibility.OUT for v in vis)
            else Visibility.PARTIAL
        )
        patterns.append(
            PatternTruth(
                route=colour,
                index=index,
                kind=layout.kind,
                world_xy_m=ref.centre_m,
                robot_xy_m=(c * rd[0] + s * rd[1], -s * rd[0] + c * rd[1]),
                heading_rad=layout.pose.heading_rad,
                circles=mine,
                visibility=overall,
            )
        )
    return FrameTruth(pose=pose, pan_rad=camera.pan_rad, lux=lux, patterns=tuple(patterns))
