"""Navigation: the command vocabulary (the VBFPT state machine builds on it)."""

from floorpilot.navigation.commands import (
    Command,
    CommandError,
    Move,
    Pan,
    Rotate,
    Stop,
    check_command,
    parse_command,
)

__all__ = [
    "Command",
    "CommandError",
    "Move",
    "Pan",
    "Rotate",
    "Stop",
    "check_command",
    "parse_command",
]
