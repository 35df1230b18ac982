"""`python -m floorpilot.link --port DEVICE [--sim] [--log FILE] [--watchdog-s S]`: the board.

The same command as `floorpilot board`, for robots (and tests) without the console script.
"""

from __future__ import annotations

from floorpilot.cli.link_cmd import board_app


def main() -> None:
    board_app(prog_name="python -m floorpilot.link")


if __name__ == "__main__":
    main()
