"""Commands: parsing the operator's words and the robot's limits."""

from __future__ import annotations

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from floorpilot.config import RobotConfig
from floorpilot.navigation.commands import (
    CommandError,
    Move,
    Pan,
    Rotate,
    Stop,
    check_command,
    parse_command,
)

ROBOT = RobotConfig()


def test_parse_known_words():
    assert parse_command("move 0.5") == Move(0.5)
    assert parse_command("ROTATE -90") == Rotate(math.radians(-90))
    assert parse_command("pan 30") == Pan(math.radians(30))
    assert parse_command("stop") == Stop()


@pytest.mark.parametrize("text", ["", "fly 2", "move", "move x", "move nan", "stop now", "pan 1 2"])
def test_parse_refuses_garbage(text):
    with pytest.raises(CommandError):
        parse_command(text)


def test_limits():
    assert check_command(Move(ROBOT.max_move_m), ROBOT) == Move(ROBOT.max_move_m)
    with pytest.raises(CommandError, match="allowed"):
        check_command(Move(ROBOT.max_move_m + 0.1), ROBOT)
    with pytest.raises(CommandError, match="180"):
        check_command(Rotate(4.0), ROBOT)
    with pytest.raises(CommandError, match="pan"):
        check_command(Pan(math.radians(ROBOT.pan_limit_deg + 1)), ROBOT)
    with pytest.raises(CommandError):
        check_command(Move(float("inf")), ROBOT)
    assert check_command(Stop(), ROBOT) == Stop()


@given(st.floats(-3, 3))
def test_move_round_trip_through_words(d):
    assert parse_command(f"move {d!r}") == Move(d)
