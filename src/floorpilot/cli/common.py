"""Shared CLI pieces: --config/--set options and one-line failures."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, NoReturn

import typer
from rich.console import Console

from floorpilot.config import Config, ConfigError, load_config, parse_override

__all__ = ["ConfigOpt", "SetOpt", "console", "err_console", "fail", "load_cli_config"]

console = Console(highlight=False)
err_console = Console(stderr=True, highlight=False)

ConfigOpt = Annotated[
    Path | None, typer.Option("--config", "-c", help="YAML configuration file.", dir_okay=False)
]
SetOpt = Annotated[
    list[str] | None,
    typer.Option("--set", help="Override one key, e.g. --set camera.tilt_deg=25 (repeatable)."),
]


def fail(message: str, code: int = 2) -> NoReturn:
    """Print one line to stderr and exit with `code`."""
    err_console.print(f"error: {message}", markup=False, soft_wrap=True)
    raise typer.Exit(code)


def load_cli_config(path: Path | None, sets: list[str] | None) -> Config:
    """Load the configuration named on the command line, or fail with one line."""
    try:
        overrides = dict(parse_override(s) for s in sets or [])
        return load_config(path, overrides)
    except ConfigError as exc:
        fail(str(exc))
