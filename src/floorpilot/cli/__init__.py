"""The `floorpilot` command: a thin layer over the library."""

from __future__ import annotations

import typer

from floorpilot.cli import (
    calibrate_cmd,
    camera_cmd,
    config_cmd,
    detect_cmd,
    link_cmd,
    patterns_cmd,
    run_cmd,
    sim_cmd,
)

app = typer.Typer(
    name="floorpilot",
    help="Follow printed coloured circles on the floor with one camera.",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)
app.command("run")(run_cmd.run_command)
app.add_typer(config_cmd.app, name="config")
app.add_typer(camera_cmd.app, name="camera")
app.add_typer(patterns_cmd.app, name="patterns")
app.add_typer(calibrate_cmd.app, name="calibrate")
app.add_typer(sim_cmd.app, name="sim")
app.command("detect")(detect_cmd.detect_command)
app.add_typer(link_cmd.board_app, name="board")
app.add_typer(link_cmd.drive_app, name="drive")


def main() -> None:
    """Console-script entry point."""
    app()


__all__ = ["app", "main"]
