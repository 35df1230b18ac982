"""The robot's command vocabulary: typed, frozen values, checked against the robot's limits.

These are exactly what the navigator emits, the simulator's robot executes and the robot link
carries. Units are SI; angles are radians, positive counter-clockwise (left).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floorpilot.config import RobotConfig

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


#: Angles travel the robot link as float32: π there is 3.1415927 > π. Limits allow that much.
_FLOAT32_SLACK_RAD = 1e-6


class CommandError(ValueError):
    """A command was refused: outside the robot's limits or not understood."""


@dataclass(frozen=True)
class Move:
    """Drive straight by `distance_m` (negative: backwards)."""

    distance_m: float


@dataclass(frozen=True)
class Rotate:
    """Turn on the spot by `angle_rad` (CCW positive)."""

    angle_rad: float


@dataclass(frozen=True)
class Pan:
    """Point the camera at the absolute pan `angle_rad` (0 = straight ahead, + left)."""

    angle_rad: float


@dataclass(frozen=True)
class Stop:
    """Stop the motors now."""


Command = Move | Rotate | Pan | Stop


def check_command(command: Command, robot: RobotConfig) -> Command:
    """Return `command` if it is within the robot's limits, else raise `CommandError`."""
    if isinstance(command, Move):
        d = command.distance_m
        if not math.isfinite(d) or abs(d) > robot.max_move_m:
            raise CommandError(f"move {d:g} m: allowed |distance| ≤ {robot.max_move_m:g} m")
    elif isinstance(command, Rotate):
        a = command.angle_rad
        if not math.isfinite(a) or abs(a) > math.pi + _FLOAT32_SLACK_RAD:
            raise CommandError(f"rotate {math.degrees(a):g}°: allowed |angle| ≤ 180°")
    elif isinstance(command, Pan):
        a, limit = command.angle_rad, math.radians(robot.pan_limit_deg)
        if not math.isfinite(a) or abs(a) > limit + _FLOAT32_SLACK_RAD:
            raise CommandError(
                f"pan {math.degrees(a):g}°: allowed |pan| ≤ {robot.pan_limit_deg:g}°"
            )
    elif not isinstance(command, Stop):
        raise CommandError(f"unknown command {command!r}")
    return command


def parse_command(text: str) -> Command:
    """Parse the operator's words: `move 0.5`, `rotate -90`, `pan 30`, `stop` (degrees)."""
    words = text.split()
    if not words:
        raise CommandError("empty command; expected move M | rotate DEG | pan DEG | stop")
    verb, args = words[0].lower(), words[1:]
    if verb == "stop" and not args:
        return Stop()
    if verb in ("move", "rotate", "pan") and len(args) == 1:
        try:
            value = float(args[0])
        except ValueError:
            raise CommandError(f"{verb}: {args[0]!r} is not a number") from None
        if not math.isfinite(value):
            raise CommandError(f"{verb}: {args[0]!r} is not a finite number")
        if verb == "move":
            return Move(value)
        return Rotate(math.radians(value)) if verb == "rotate" else Pan(math.radians(value))
    raise CommandError(f"{text!r}: expected move M | rotate DEG | pan DEG | stop")
