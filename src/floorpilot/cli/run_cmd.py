"""`floorpilot run`: the main job — a Home → Destination → Home mission.

With no arguments it runs in the built-in simulator on a seeded site; with `--camera` and
`--robot` it drives a real robot through the same mission loop.
"""

from __future__ import annotations

import math
import time
from datetime import datetime
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer
from rich.table import Table

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.config import Config
from floorpilot.link.client import RobotLink
from floorpilot.mission.loop import MissionResult, run_mission
from floorpilot.mission.plot import plot_trajectory
from floorpilot.mission.record import Track
from floorpilot.mission.simulated import run_sim_mission, sim_mission
from floorpilot.mission.sinks import LinkSink
from floorpilot.navigation.navigator import Navigator
from floorpilot.sim.optics import LightClass, lux_for_class
from floorpilot.sim.site import Site, SiteError, load_site
from floorpilot.sim.world import SiteGenerationError

__all__ = ["run_command"]


def _out_dir(out: Path | None) -> Path:
    if out is not None:
        return out
    base = Path("runs") / datetime.now().strftime("%Y%m%d-%H%M%S")
    path, k = base, 1
    while path.exists():
        k += 1
        path = base.with_name(f"{base.name}-{k}")
    return path


def _overrides(**values: Any) -> list[str]:
    return [f"{key}={value}" for key, value in values.items() if value is not None]


def _print_summary(summary: dict[str, Any], out_dir: Path) -> None:
    table = Table(show_header=False, box=None, pad_edge=False)
    table.add_column(style="bold")
    table.add_column()
    verdict = summary.get("verdict") or {}
    rows: list[tuple[str, Any]] = [
        ("outcome", summary.get("outcome")),
        ("reason", summary.get("failure") or verdict.get("reason") or "none"),
        ("detail", summary.get("detail") or ""),
        ("route", f"{summary.get('route')} ({summary.get('mode')} mode)"),
        ("destination error", verdict.get("destination_error_m")),
        ("home error", verdict.get("home_error_m")),
        ("mission time", f"{summary.get('mission_time_s')} s (robot clock)"),
        ("wall time", f"{summary.get('wall_time_s')} s"),
        ("distance", f"{summary.get('distance_m')} m"),
        ("patterns reached", summary.get("patterns_reached")),
        ("sweeps / search legs", f"{summary.get('sweeps')} / {summary.get('search_legs')}"),
        ("frames", summary.get("frames")),
        ("detect (median)", f"{summary.get('detect_ms_median')} ms"),
    ]
    for key, value in rows:
        if value is None or value == "":
            continue
        if key.endswith("error") and isinstance(value, float):
            value = f"{value * 100:.1f} cm"
        table.add_row(key, str(value))
    console.print(table)
    arts = summary.get("artifacts", {})
    names = ", ".join(v for v in (arts.get(k) for k in ("log", "trajectory", "video")) if v)
    console.print(f"artifacts in {out_dir}/: {names}, summary.json", markup=False)
    for part, err in (summary.get("artifact_errors") or {}).items():
        console.print(f"note: {part}: {err}", markup=False)


def _hardware(
    cfg: Config,
    camera: str,
    robot_url: str,
    out_dir: Path,
    *,
    video: bool,
    progress: bool,
    settle_s: float,
    connect_s: float,
) -> MissionResult:
    from floorpilot.io import SourceSpecError, open_source
    from floorpilot.link.transport import TransportError

    try:
        source = open_source(camera, max_reconnects=5)
    except SourceSpecError as exc:
        fail(str(exc))
    try:
        link = RobotLink.open(robot_url, robot=cfg.robot)
    except TransportError as exc:
        source.close()
        fail(str(exc))
    try:
        if not link.wait_connected(connect_s):
            fail(f"--robot {robot_url}: no answer from the robot board within {connect_s:g} s")
        title = f"{cfg.navigator.route_colour} route, {cfg.navigator.mode} mode, {robot_url}"

        def draw(track: Track, path: Path, summary: dict[str, Any]) -> None:
            plot_trajectory(track, path, site=None, title=title, summary=summary)

        return run_mission(
            config=cfg,
            source=source,
            sink=LinkSink(link, cfg.robot),
            navigator=Navigator(cfg),
            out_dir=out_dir,
            plot=draw,
            summary_extra=lambda: {"camera": camera, "robot": robot_url, "link": _health(link)},
            progress=progress,
            video=video,
            settle_s=settle_s,
        )
    finally:
        link.close()
        source.close()


def _health(link: RobotLink) -> dict[str, Any]:
    """The link's figures at the end of a mission."""
    h = link.health()
    return {
        "state": h.state.value,
        "rtt_smoothed_ms": None if h.rtt_smoothed_s is None else round(1e3 * h.rtt_smoothed_s, 2),
        "commands": h.submitted,
        "done": h.done,
        "failed": h.failed,
        "retransmissions": h.retransmissions,
        "link_downs": h.link_downs,
        "reconnects": h.reconnects,
        "frames_bad": h.frames_bad,
    }


def run_command(
    site_file: Annotated[
        Path | None, typer.Option("--site", help="Site YAML (default: generate one by --seed).")
    ] = None,
    route: Annotated[str | None, typer.Option(help="Route colour to follow.")] = None,
    floor: Annotated[
        str | None, typer.Option(help="clean, harsh, wood, carpet, tiles or checker.")
    ] = None,
    routes: Annotated[int | None, typer.Option(help="Routes in a generated site.")] = None,
    lux: Annotated[float | None, typer.Option(help="Light level, lux.")] = None,
    light: Annotated[LightClass | None, typer.Option(help="Or one of the paper's classes.")] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the site and the mission.")] = None,
    mode: Annotated[
        str | None, typer.Option(help="floorpilot (closed loop) or paper (as published).")
    ] = None,
    search: Annotated[
        str | None, typer.Option(help="hemisphere_diamond or zigzag (the paper's earlier one).")
    ] = None,
    start_heading_deg: Annotated[
        float, typer.Option("--start-heading-deg", help="Start turned from Home's axis, degrees.")
    ] = 0.0,
    out: Annotated[
        Path | None, typer.Option("--out", help="Folder for the artifacts (default runs/<time>).")
    ] = None,
    camera: Annotated[
        str | None, typer.Option(help="Hardware: camera index, URL, video or folder.")
    ] = None,
    robot_url: Annotated[
        str | None, typer.Option("--robot", help="Hardware: robot link URL (/dev/ttyUSB0, …).")
    ] = None,
    settle_s: Annotated[
        float, typer.Option("--settle-s", help="Hardware: use frames this long after a stop, s.")
    ] = 0.3,
    video: Annotated[bool, typer.Option("--video/--no-video", help="Write the video.")] = True,
    progress: Annotated[
        bool, typer.Option("--progress/--no-progress", help="Show the live progress line.")
    ] = True,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Run a Home → Destination → Home mission (simulator unless --camera/--robot are given);
    exit 0 on success, 1 with the reason on failure."""
    extra = _overrides(
        **{
            "simulator.floor": floor,
            "simulator.routes": routes,
            "simulator.seed": seed,
            "simulator.lux": lux,
            "navigator.mode": mode,
            "detector.mode": mode,
            "navigator.search": search,
            "navigator.route_colour": route,
        }
    )
    cfg = load_cli_config(config, [*(sets or []), *extra])
    if not math.isfinite(start_heading_deg):
        fail(f"--start-heading-deg: {start_heading_deg!r} must be a number")
    if (camera is None) != (robot_url is None):
        fail("--camera and --robot go together (a real robot needs both); give both or neither")
    out_dir = _out_dir(out)
    t0 = time.monotonic()
    if camera is not None and robot_url is not None:
        simulated_only = {
            "--site": site_file,
            "--floor": floor,
            "--routes": routes,
            "--lux": lux,
            "--light": light,
            "--seed": seed,
            "--start-heading-deg": start_heading_deg or None,
        }
        given = [name for name, value in simulated_only.items() if value is not None]
        if given:
            fail(f"{', '.join(given)}: simulator options; a hardware mission sees the real floor")
        if not (math.isfinite(settle_s) and settle_s >= 0):
            fail(f"--settle-s: {settle_s!r} must be ≥ 0")
        result = _hardware(
            cfg,
            camera,
            robot_url,
            out_dir,
            video=video,
            progress=progress,
            settle_s=settle_s,
            connect_s=5.0,
        )
    else:
        site: Site | None = None
        if site_file is not None:
            try:
                site = load_site(site_file)
            except SiteError as exc:
                fail(str(exc))
        level = lux
        if level is None and light is not None:
            level = lux_for_class(light, np.random.default_rng(cfg.simulator.seed))
        try:
            mission = sim_mission(
                cfg,
                site=site,
                route_colour=route,
                lux=level,
                heading_offset_rad=math.radians(start_heading_deg),
            )
        except (SiteGenerationError, SiteError, ValueError) as exc:
            fail(str(exc))
        console.print(
            f"mission: {mission.route.colour} route, {len(mission.route.patterns) - 2} path "
            f"patterns, {mission.site.floor.value} floor, {mission.lux:.0f} lx, "
            f"{cfg.navigator.mode} mode, seed {cfg.simulator.seed}",
            markup=False,
        )
        result = run_sim_mission(mission, out_dir, progress=progress, video=video)
    _print_summary(result.summary, out_dir)
    console.print(f"done in {time.monotonic() - t0:.1f} s", markup=False)
    if result.summary.get("outcome") not in ("success", "done"):
        verdict = result.summary.get("verdict") or {}
        reason = result.summary.get("failure") or verdict.get("reason") or "unknown"
        fail(f"mission failed: {reason}: {result.summary.get('detail', '')}".rstrip(": "), 1)
