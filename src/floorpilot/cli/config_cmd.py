"""`floorpilot config ...`: show and check configurations."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from floorpilot.cli.common import ConfigOpt, SetOpt, console, load_cli_config
from floorpilot.config import Config, dump_config

app = typer.Typer(help="Show and check configuration files.", no_args_is_help=True)


@app.command("show")
def show(
    config: ConfigOpt = None,
    sets: SetOpt = None,
    defaults: Annotated[
        bool, typer.Option("--defaults", help="Show the defaults (the paper's robot).")
    ] = False,
    plain: Annotated[bool, typer.Option("--plain", help="Without comments.")] = False,
) -> None:
    """Print the effective configuration as commented YAML."""
    cfg = Config() if defaults else load_cli_config(config, sets)
    typer.echo(dump_config(cfg, comments=not plain), nl=False)  # no wrapping: valid YAML


@app.command("check")
def check(
    path: Annotated[Path, typer.Argument(help="YAML configuration file.", dir_okay=False)],
    sets: SetOpt = None,
) -> None:
    """Validate a configuration file; exit 2 with a one-line reason when it is refused."""
    load_cli_config(path, sets)
    console.print(f"{path}: ok", markup=False)
