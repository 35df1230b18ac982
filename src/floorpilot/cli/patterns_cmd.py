"""`floorpilot patterns ...`: print pattern sheets at 1:1 scale and show pattern layouts."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import typer
from rich.table import Table

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.patterns.layout import PatternKind, PatternPose, layout_pattern
from floorpilot.patterns.sheets import (
    Paper,
    SheetFormat,
    parse_paper,
    plan_sheets,
    render_sheets,
)

app = typer.Typer(
    help="Printable floor patterns: sheets to print (PDF/SVG) and circle layouts.",
    no_args_is_help=True,
)

_KINDS = ", ".join(k.value for k in PatternKind)
_PAPERS = ", ".join(p.value for p in Paper)

KindOpt = Annotated[str, typer.Option("--kind", "-k", help=f"Pattern kind: {_KINDS}.")]


def _kind(value: str) -> PatternKind:
    try:
        return PatternKind(value.strip().lower())
    except ValueError:
        fail(f"--kind: {value!r} is not a pattern kind; allowed: {_KINDS}")


def _format(output: Path, fmt: str | None) -> tuple[Path, SheetFormat]:
    """The output format: --format, else the suffix of -o; a suffix is added when missing."""
    suffix = output.suffix.lower().lstrip(".")
    chosen = (fmt or suffix).lower()
    if chosen == "pdf":
        result: SheetFormat = "pdf"
    elif chosen == "svg":
        result = "svg"
    elif fmt is not None:
        fail(f"--format: {fmt!r} is not supported; allowed: pdf, svg")
    else:
        fail(f"-o {output}: cannot tell the format from the suffix; use .pdf or .svg or --format")
    if suffix and suffix != result:
        fail(f"-o {output}: suffix .{suffix} does not match --format {result}")
    return (output if suffix else output.with_suffix(f".{result}")), result


@app.command("print")
def print_sheets(
    output: Annotated[
        Path, typer.Option("--output", "-o", help="File to write (.pdf or .svg).", dir_okay=False)
    ],
    kind: KindOpt = "path",
    colour: Annotated[
        str, typer.Option("--colour", "--color", help="A configured colour (patterns.colours).")
    ] = "black",
    paper: Annotated[str, typer.Option("--paper", help=f"Paper size: {_PAPERS}.")] = "A3",
    fmt: Annotated[
        str | None, typer.Option("--format", help="pdf or svg (default: from the -o suffix).")
    ] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Write the sheets of one pattern at exact 1:1 scale, ready to print at 100 %."""
    pattern_kind = _kind(kind)
    path, sheet_format = _format(output, fmt)
    geometry = load_cli_config(config, sets).patterns
    if colour not in geometry.colours:
        fail(f"--colour: {colour!r} is not configured; allowed: {', '.join(geometry.colours)}")
    try:
        paper_size = parse_paper(paper)
        plan = plan_sheets(pattern_kind, geometry, paper_size)
        path.parent.mkdir(parents=True, exist_ok=True)
        written = render_sheets(pattern_kind, colour, geometry, paper_size, path, fmt=sheet_format)
    except ValueError as exc:
        fail(str(exc))
    except OSError as exc:
        fail(f"-o {path}: cannot write ({exc.strerror})")
    n = plan.n_sheets
    console.print(
        f"{pattern_kind.value} pattern, {colour}: {n} sheet{'s' * (n != 1)} of {paper_size} "
        f"({plan.orientation}), {len(written)} file{'s' * (len(written) != 1)}:",
        markup=False,
        soft_wrap=True,
    )
    for p in written:
        console.print(f"  wrote {p}", markup=False, soft_wrap=True)
    console.print(
        "Print at 100 % / actual size (no fit-to-page) and check the 100 mm scale bar."
        + (" Join the sheets on their dashed lines, matching the ⊕ marks." if n > 1 else ""),
        markup=False,
        soft_wrap=True,
    )


def _pose(text: str) -> PatternPose:
    parts = [p.strip() for p in text.split(",")]
    try:
        if len(parts) != 3:
            raise ValueError
        x_m, y_m, heading_deg = (float(p) for p in parts)
    except ValueError:
        fail(f"--pose: {text!r} is not X,Y,HEADING_DEG (metres, metres, degrees), e.g. 1.5,0,90")
    if not all(math.isfinite(v) for v in (x_m, y_m, heading_deg)):
        fail(f"--pose: {text!r} must be finite numbers")
    return PatternPose(x_m, y_m, math.radians(heading_deg))


@app.command("layout")
def layout(
    kind: KindOpt = "path",
    pose: Annotated[
        str,
        typer.Option(
            "--pose", help="X,Y,HEADING_DEG of the reference circle (m, m, degrees CCW from +x)."
        ),
    ] = "0,0,0",
    colour: Annotated[
        str | None, typer.Option("--colour", "--color", help="A configured colour.")
    ] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Print the floor position and diameter of every circle of a pattern at a pose."""
    pattern_kind = _kind(kind)
    at = _pose(pose)
    geometry = load_cli_config(config, sets).patterns
    name = colour if colour is not None else next(iter(geometry.colours))
    try:
        placed = layout_pattern(pattern_kind, at, geometry, name)
    except ValueError as exc:
        fail(str(exc))
    table = Table(
        title=f"{pattern_kind.value} pattern ({name}) at x {at.x_m:g} m, y {at.y_m:g} m, "
        f"heading {math.degrees(at.heading_rad):g}°"
    )
    for col in ("#", "circle", "x m", "y m", "diameter m", ""):
        table.add_column(col, justify="right" if col not in ("circle", "") else "left")
    for i, c in enumerate(placed.circles, start=1):
        ref = "reference" if c is placed.reference else ""
        table.add_row(
            str(i), c.size.value, f"{c.x_m:.4f}", f"{c.y_m:.4f}", f"{c.diameter_m:.4f}", ref
        )
    console.print(table)
