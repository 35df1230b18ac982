"""`floorpilot camera ...`: what the configured camera sees, and the paper model's error."""

from __future__ import annotations

import math
from typing import Annotated

import typer
from rich.table import Table

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.geometry.camera import CameraModel, ProjectionStatus
from floorpilot.geometry.coverage import (
    camera_info,
    paper_model_error,
    paper_model_error_markdown,
)

app = typer.Typer(
    help="Camera geometry: visible floor, pattern sizes, model errors.", no_args_is_help=True
)


def _fmt(x: float, digits: int = 2) -> str:
    return "—" if not math.isfinite(x) else f"{x:.{digits}f}"


@app.command("info")
def info(config: ConfigOpt = None, sets: SetOpt = None) -> None:
    """Visible floor band, circle sizes against distance and recommended pattern spacing."""
    cfg = load_cli_config(config, sets)
    cam = cfg.camera
    try:
        result = camera_info(cfg)
    except ValueError as exc:
        fail(str(exc))
    console.print(
        f"[bold]Camera[/] {cam.resolution_px[0]}×{cam.resolution_px[1]} px, "
        f"FOV {math.degrees(2 * cam.horizontal_half_fov_rad):.1f}° × "
        f"{math.degrees(2 * cam.vertical_half_fov_rad):.1f}°, height {cam.mount_height_m:.3f} m, "
        f"tilt {cam.tilt_deg:.1f}°, model {cam.model}"
    )
    console.print(
        f"Visible floor on the centre line: [bold]{result.near_m:.3f} m[/] to "
        f"[bold]{result.far_m:.3f} m[/] ahead of the pan axis"
    )
    p = cfg.patterns
    table = Table(
        title=f"Circle sizes on the centre line (small Ø"
        f"{p.small_diameter_m * 100:.0f} cm, large Ø{p.large_diameter_m * 100:.0f} cm)"
    )
    for col in ("range m", "width m", "small w×h px", "small px", "large w×h px", "large px"):
        table.add_column(col, justify="right", no_wrap=True)
    for (d, width), (small, large) in zip(result.widths_m, result.circles, strict=True):
        table.add_row(
            f"{d:.2f}",
            f"{width:.2f}",
            f"{small.width_px:.0f}×{small.height_px:.1f}",
            f"{small.area_px:.0f}",
            f"{large.width_px:.0f}×{large.height_px:.1f}",
            f"{large.area_px:.0f}",
        )
    console.print(table)
    console.print(
        f"A small circle still covers T = {result.min_area_px} px out to "
        f"[bold]{_fmt(result.far_detectable_m)} m[/]."
    )
    legs = result.legs
    if legs.feasible:
        console.print(
            f"Place consecutive patterns (reference circle to reference circle) "
            f"[bold]{legs.min_m:.2f}–{legs.max_m:.2f} m[/] apart; "
            f"recommended [bold]{legs.recommended_m:.2f} m[/]."
        )
    else:
        console.print(
            "[red]No spacing works: the view is too short for the pattern size. Lower the "
            "tilt, raise the camera or print larger circles.[/]"
        )


@app.command("compare")
def compare(
    config: ConfigOpt = None,
    sets: SetOpt = None,
    ranges_m: Annotated[str, typer.Option("--ranges-m", help="Comma-separated ranges, m.")] = "1,2",
    markdown: Annotated[bool, typer.Option("--markdown", help="Print a Markdown table.")] = False,
) -> None:
    """Floor error of the paper's equations (6)–(12) against the exact pinhole model."""
    cfg = load_cli_config(config, sets)
    try:
        ranges = tuple(float(r) for r in ranges_m.split(","))
    except ValueError:
        fail(f"--ranges-m: {ranges_m!r} is not a comma-separated list of numbers")
    rows = paper_model_error(cfg, ranges)
    if markdown:
        typer.echo(paper_model_error_markdown(rows, ranges), nl=False)
        return
    table = Table(title="Paper model error against pinhole, cm")
    table.add_column("bearing °", justify="right")
    for r in ranges:
        table.add_column(f"at {r:g} m", justify="right")
    for row in rows:
        table.add_row(
            f"{row.bearing_deg:g}",
            *("out of view" if e is None else f"{e:.2f}" for e in row.errors_cm),
        )
    console.print(table)


@app.command("pixel")
def pixel(
    u: Annotated[float, typer.Argument(help="Pixel column (u, right).")],
    v: Annotated[float, typer.Argument(help="Pixel row (v, down).")],
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Back-project one pixel to the floor (robot frame: x forward, y left)."""
    cam = CameraModel.from_config(load_cli_config(config, sets).camera)
    ground = cam.pixel_to_ground([u, v])
    status = ProjectionStatus(int(ground.status[0]))
    x, y = ground.xy_m[0]
    if not math.isfinite(x):
        fail(f"pixel ({u:g}, {v:g}): {status.name.lower()}", code=1)
    note = "" if status is ProjectionStatus.OK else f" ({status.name.lower()})"
    console.print(
        f"x = {x:.4f} m, y = {y:.4f} m, range {math.hypot(x, y):.4f} m, "
        f"bearing {math.degrees(math.atan2(y, x)):.2f}°{note}"
    )
