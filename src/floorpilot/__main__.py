"""`python -m floorpilot`: the same as the `floorpilot` command."""

from floorpilot.cli import main

main()
