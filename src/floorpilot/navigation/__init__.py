"""Navigation: the command vocabulary, the VBFPT state machine and its search strategies."""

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
from floorpilot.navigation.navigator import (
    Decision,
    FailureReason,
    Navigator,
    NavigatorStatus,
    NavState,
    RobotReport,
)
from floorpilot.navigation.observe import Sighting, forward_sightings
from floorpilot.navigation.predict import predict_frame
from floorpilot.navigation.search import search_leg, sweep_pans_rad

__all__ = [
    "Command",
    "CommandError",
    "Decision",
    "FailureReason",
    "Move",
    "NavState",
    "Navigator",
    "NavigatorStatus",
    "Pan",
    "RobotReport",
    "Rotate",
    "Sighting",
    "Stop",
    "check_command",
    "forward_sightings",
    "parse_command",
    "predict_frame",
    "search_leg",
    "sweep_pans_rad",
]
