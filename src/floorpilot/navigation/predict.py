"""Odometry predicts where the last frame's patterns appear in the next one.

`predict_frame` moves every circle of a `FrameResult` by the robot's motion between two
odometry poses, projects it through the camera as it now points, and keeps the patterns whose
circles all stay on the sensor. The result is what `floorpilot.detect(previous=...)` searches
around first (tracking), so after a move or a pan the search still starts in the right place.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.site import Pose, to_robot, to_world
from floorpilot.vision.result import DetectedCircle, DetectedPattern, FrameResult

__all__ = ["predict_frame"]


def _moved_circle(
    c: DetectedCircle, before: Pose, after: Pose, camera: CameraModel
) -> DetectedCircle | None:
    x, y = to_robot(after, to_world(before, c.ground_m))
    r = c.radius_m
    points = np.array([(x, y), (x + r, y), (x - r, y), (x, y + r), (x, y - r)])
    px = camera.ground_to_pixel(points)
    if not bool(np.all(px.valid)):
        return None
    uv = px.uv_px
    bbox = (
        math.floor(float(uv[1:, 0].min())),
        math.floor(float(uv[1:, 1].min())),
        math.ceil(float(uv[1:, 0].max())),
        math.ceil(float(uv[1:, 1].max())),
    )
    centroid = (float(uv[0, 0]), float(uv[0, 1]))
    return replace(c, centroid_px=centroid, bbox_px=bbox, ground_m=(x, y))


def _moved_pattern(
    p: DetectedPattern, before: Pose, after: Pose, camera: CameraModel
) -> DetectedPattern | None:
    circles = [_moved_circle(c, before, after, camera) for c in p.circles]
    kept = [c for c in circles if c is not None]
    if len(kept) != len(circles):
        return None
    position = to_robot(after, to_world(before, p.position_m))
    return replace(
        p,
        circles=tuple(kept),
        position_m=position,
        d_l_m=math.hypot(*position),
        a_l_rad=math.atan2(position[1], position[0]),
    )


def predict_frame(
    previous: FrameResult, before: Pose, after: Pose, camera: CameraModel
) -> FrameResult | None:
    """`previous` as it should look from odometry pose `after` (it was seen from `before`)
    through `camera` (its pan and size as the next frame is taken). None when none of its
    patterns stays wholly in view."""
    if camera.width_px != previous.width_px or camera.height_px != previous.height_px:
        return None
    moved = (_moved_pattern(p, before, after, camera) for p in previous.patterns)
    patterns = tuple(p for p in moved if p is not None)
    if not patterns:
        return None
    return replace(previous, patterns=patterns)
