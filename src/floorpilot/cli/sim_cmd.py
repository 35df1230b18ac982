"""`floorpilot sim ...`: make sites, render camera views, plot maps, study the light."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Annotated

import cv2
import numpy as np
import typer

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.config import ConfigError
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.optics import LightClass, lux_for_class
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose, Site, SiteError, load_site, save_site
from floorpilot.sim.world import SiteGenerationError, generate_site

app = typer.Typer(help="The built-in simulator: sites, camera views, maps.", no_args_is_help=True)

SiteArg = Annotated[Path, typer.Argument(help="Site YAML file (from `floorpilot sim site`).")]


def _load(path: Path) -> Site:
    try:
        return load_site(path)
    except SiteError as exc:
        fail(str(exc))


def _floats(text: str, n: int, option: str) -> tuple[float, ...]:
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        values = ()
    if len(values) != n or not all(math.isfinite(v) for v in values):
        fail(f"{option}: {text!r} must be {n} comma-separated numbers")
    return values


@app.command("site")
def site(
    output: Annotated[Path, typer.Option("-o", "--output", help="Site YAML to write.")],
    routes: Annotated[int | None, typer.Option(help="Routes, one colour each.")] = None,
    floor: Annotated[
        str | None, typer.Option(help="clean, harsh, wood, carpet, tiles or checker.")
    ] = None,
    seed: Annotated[int | None, typer.Option(help="Seed of the site.")] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Generate a seeded site with routes of patterns (and clutter on harsh floors)."""
    extra = [
        f"simulator.{k}={v}"
        for k, v in (("routes", routes), ("floor", floor), ("seed", seed))
        if v is not None
    ]
    cfg = load_cli_config(config, [*(sets or []), *extra])
    try:
        result = generate_site(cfg, np.random.default_rng(cfg.simulator.seed))
    except (SiteGenerationError, ConfigError) as exc:
        fail(str(exc))
    save_site(result, output)
    n = sum(len(r.patterns) for r in result.routes)
    console.print(
        f"wrote {output}: {result.size_m[0]:g} × {result.size_m[1]:g} m "
        f"{result.floor.value} floor, "
        f"{len(result.routes)} route(s) ({', '.join(r.colour for r in result.routes)}), "
        f"{n} patterns, {len(result.clutter)} clutter items",
        markup=False,
    )


@app.command("view")
def view(
    site_file: SiteArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="Image to write (PNG/JPEG).")],
    pose: Annotated[str, typer.Option(help="Robot pose X,Y,HEADING_DEG in the site frame.")],
    pan_deg: Annotated[
        float, typer.Option("--pan-deg", help="Camera pan, degrees (+ left).")
    ] = 0.0,
    lux: Annotated[float | None, typer.Option(help="Light level, lux.")] = None,
    light: Annotated[LightClass | None, typer.Option(help="Or a light class.")] = None,
    frame_seed: Annotated[int, typer.Option("--frame-seed", help="Noise seed.")] = 0,
    sun: Annotated[int, typer.Option(help="Sun patches with glare.")] = 0,
    shadows: Annotated[int, typer.Option(help="Soft shadows.")] = 0,
    jpeg: Annotated[int | None, typer.Option(help="JPEG quality, e.g. 70.")] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Render the camera's view from a pose; ground truth goes to OUTPUT with .json."""
    cfg = load_cli_config(config, sets)
    where = _load(site_file)
    x, y, heading_deg = _floats(pose, 3, "--pose")
    rng = np.random.default_rng(frame_seed)
    level = (
        lux
        if lux is not None
        else (lux_for_class(light, rng) if light is not None else cfg.simulator.lux)
    )
    if not level > 0:
        fail(f"--lux: {level:g} must be > 0")
    options = RenderOptions(sun_patches=sun, shadows=shadows, jpeg_quality=jpeg)
    renderer = Renderer(where, CameraModel.from_config(cfg.camera), options=options)
    frame = renderer.render(
        Pose(x, y, math.radians(heading_deg)), math.radians(pan_deg), level, rng
    )
    if not cv2.imwrite(str(output), frame.image):
        fail(f"{output}: cannot write an image there (use .png or .jpg)")
    truth_path = output.with_suffix(".json")
    truth = frame.truth.to_dict() | {
        "exposure": {"gain": frame.exposure.gain, "exposure": frame.exposure.exposure}
    }
    truth_path.write_text(json.dumps(truth, indent=1))
    seen = frame.truth.visible()
    console.print(
        f"wrote {output} and {truth_path}: {len(seen)} pattern(s) in view at "
        f"{level:.0f} lux (gain {frame.exposure.gain:.1f})",
        markup=False,
    )


@app.command("map")
def map_(
    site_file: SiteArg,
    output: Annotated[Path, typer.Option("-o", "--output", help="PNG to write.")],
) -> None:
    """Plot the site: floor, routes, patterns and clutter."""
    from floorpilot.sim.mapplot import plot_site

    plot_site(_load(site_file), output)
    console.print(f"wrote {output}", markup=False)


@app.command("study")
def study(
    output: Annotated[Path, typer.Option("-o", "--output", help="Folder for the results.")],
    frames: Annotated[int, typer.Option(help="Frames per light class.")] = 8,
    seed: Annotated[int, typer.Option(help="Noise seed.")] = 0,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Ink saturation and noise against light, a plot, and a floors × light contact sheet."""
    from floorpilot.sim.lightstudy import (
        contact_sheet,
        light_study,
        light_table_markdown,
        plot_light_study,
    )

    cfg = load_cli_config(config, sets)
    if frames < 1:
        fail(f"--frames: {frames} must be ≥ 1")
    output.mkdir(parents=True, exist_ok=True)
    options = RenderOptions.ip_camera()
    rows = light_study(cfg, frames=frames, seed=seed, options=options)
    table = light_table_markdown(rows)
    (output / "light.md").write_text(table)
    plot_light_study(rows, output / "light.png")
    contact_sheet(cfg, output / "contact.jpg", seed=seed, options=options)
    typer.echo(table, nl=False)
    console.print(f"wrote {output}/light.md, light.png and contact.jpg", markup=False)
