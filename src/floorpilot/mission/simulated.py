"""A whole mission in the built-in simulator: site, renderer, robot, camera and verdict.

`run_sim_mission(config)` is what `floorpilot run` does with no arguments: generate the seeded
site of ``config.simulator`` (the same as `floorpilot sim site --seed N`), put the robot on the
route's Home facing the first leg, and run Home → Destination → Home through the one mission
loop, judged from ground truth.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from rich.console import Console

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.io.simulated import SimSource
from floorpilot.mission.judge import judge_mission
from floorpilot.mission.loop import MissionResult, TruthProbe, run_mission
from floorpilot.mission.plot import plot_trajectory
from floorpilot.mission.record import Track, pose_dict
from floorpilot.mission.sinks import SimSink
from floorpilot.navigation.navigator import Navigator
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose, Route, Site
from floorpilot.sim.world import generate_site_seeded

__all__ = ["ROBOT_MARGIN_M", "SimMission", "home_start_pose", "run_sim_mission", "sim_mission"]

#: How close the robot's centre may come to the site's edge (its half-width, about).
ROBOT_MARGIN_M = 0.15


def home_start_pose(route: Route, heading_offset_rad: float = 0.0) -> Pose:
    """On Home's middle circle, facing along Home's axis (the first leg) plus an offset."""
    home = route.home
    x, y = home.reference.centre_m
    return Pose(x, y, math.atan2(home.pose.axis[1], home.pose.axis[0]) + heading_offset_rad)


@dataclass
class SimMission:
    """The simulated parts of one mission, ready for `run_mission`."""

    config: Config
    site: Site
    route: Route
    start: Pose
    lux: float
    robot: SimRobot
    renderer: Renderer
    source: SimSource
    sink: SimSink
    navigator: Navigator

    @property
    def truth(self) -> TruthProbe:
        return TruthProbe(lambda: self.robot.true_pose, lambda: self.robot.time_s)


def sim_mission(
    config: Config,
    *,
    site: Site | None = None,
    route_colour: str | None = None,
    lux: float | None = None,
    heading_offset_rad: float = 0.0,
    options: RenderOptions | None = None,
) -> SimMission:
    """Build the simulated mission of `config` (seeded by ``simulator.seed``)."""
    site = generate_site_seeded(config) if site is None else site
    colour = route_colour or (
        config.navigator.route_colour
        if config.navigator.route_colour in [r.colour for r in site.routes]
        else site.routes[0].colour
    )
    route = site.route(colour)
    start = home_start_pose(route, heading_offset_rad)
    robot_seq, render_seq = np.random.SeedSequence([config.simulator.seed, 1]).spawn(2)
    robot = SimRobot(
        config.robot,
        start,
        np.random.default_rng(robot_seq),
        bounds_m=site.size_m,
        margin_m=ROBOT_MARGIN_M,
    )
    renderer = Renderer(
        site, CameraModel.from_config(config.camera), options=options or RenderOptions.ip_camera()
    )
    lux = config.simulator.lux if lux is None else lux
    source = SimSource(renderer, robot.camera_pose, lux=lux, rng=np.random.default_rng(render_seq))
    return SimMission(
        config,
        site,
        route,
        start,
        lux,
        robot,
        renderer,
        source,
        SimSink(robot),
        Navigator(config, route_colour=colour),
    )


def run_sim_mission(
    mission: SimMission,
    out_dir: Path,
    *,
    progress: bool = False,
    video: bool = True,
    plot: bool = True,
    console: Console | None = None,
    extra: dict[str, Any] | None = None,
) -> MissionResult:
    """Run `mission` and judge it from ground truth; the folder is written to `out_dir`."""
    cfg = mission.config
    tolerance = cfg.navigator.arrival_tolerance_m

    def judge(result: MissionResult) -> dict[str, Any]:
        verdict = judge_mission(
            mission.route,
            mission.navigator.status(),
            at_destination=result.at_destination_true,
            final=result.final_true or mission.robot.true_pose,
            met_edge=result.met_edge,
            tolerance_m=tolerance,
        )
        return {"outcome": "success" if verdict.success else "failed", "verdict": verdict.to_dict()}

    title = (
        f"{mission.route.colour} route, {mission.site.floor.value} floor, "
        f"{mission.lux:.0f} lx, {cfg.navigator.mode} mode, seed {cfg.simulator.seed}"
    )

    def draw(track: Track, path: Path, summary: dict[str, Any]) -> None:
        plot_trajectory(track, path, site=mission.site, title=title, summary=summary)

    summary_extra = {
        "simulator": {
            "seed": cfg.simulator.seed,
            "floor": mission.site.floor.value,
            "lux": round(mission.lux, 1),
            "routes": [r.colour for r in mission.site.routes],
            "path_patterns": len(mission.route.patterns) - 2,
            "start_pose": pose_dict(mission.start),
        },
        **(extra or {}),
    }
    return run_mission(
        config=cfg,
        source=mission.source,
        sink=mission.sink,
        navigator=mission.navigator,
        out_dir=out_dir,
        start=mission.start,
        truth=mission.truth,
        judge=judge,
        plot=draw if plot else None,
        summary_extra=summary_extra,
        progress=progress,
        video=video,
        console=console,
    )
