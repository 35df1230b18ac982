"""Seeded rendered scenes shared by the detection tests: the robot just behind a pattern."""

from __future__ import annotations

import math
from collections.abc import Iterator
from typing import Any

import numpy as np

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose
from floorpilot.sim.world import generate_site_seeded


def scenes_in_front(cfg: Config, lux: float, seed: int = 11) -> Iterator[tuple[Any, Any, str]]:
    """(rendered frame, truth of the pattern ahead, its route colour) for every second inner
    pattern of each route of `cfg`'s site, the robot 0.8–1.3 m behind it along its axis, in
    `lux` (an IP camera: defocus and JPEG)."""
    site = generate_site_seeded(cfg)
    camera = CameraModel.from_config(cfg.camera)
    renderer = Renderer(site, camera, options=RenderOptions.ip_camera())
    rng = np.random.default_rng(seed)
    for route in site.routes:
        for i in range(1, len(route.patterns) - 1, 2):
            p = route.patterns[i]
            x, y = p.reference.centre_m
            ax, ay = p.pose.axis
            back = rng.uniform(0.8, 1.3)
            pose = Pose(x - back * ax, y - back * ay, math.atan2(ay, ax))
            frame = renderer.render(pose, 0.0, lux, rng)
            truth = next(
                t for t in frame.truth.patterns if t.route == route.colour and t.index == i
            )
            yield frame, truth, route.colour


def found(result: Any, truth: Any, colour: str, within_m: float = 0.05) -> bool:
    """Whether `result` holds the pattern `truth` (its kind and colour, within `within_m`)."""
    return any(
        d.colour == colour
        and d.kind is truth.kind
        and math.dist(d.position_m, truth.robot_xy_m) < within_m
        for d in result.patterns
    )
