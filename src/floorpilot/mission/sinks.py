"""Where the mission's commands go: the simulated robot or a real one over the robot link.

A sink carries out one command and blocks until the robot reports it finished, as the
paper's loop does ("the last command is done"); `SinkResult` says how it ended.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Protocol

from floorpilot.config import RobotConfig
from floorpilot.geometry.measures import wrap_angle_rad
from floorpilot.link.client import RobotLink
from floorpilot.link.drivers import planned_duration_s
from floorpilot.link.protocol import ResultCode
from floorpilot.link.values import SubmitRefused
from floorpilot.navigation.commands import Command, Move, Pan, Rotate, Stop
from floorpilot.sim.robot import CommandStatus, SimRobot
from floorpilot.sim.site import Pose

__all__ = [
    "CommandSink",
    "LinkSink",
    "SimSink",
    "SinkResult",
    "dead_reckon",
]


@dataclass(frozen=True)
class SinkResult:
    """How one command ended on the robot."""

    ok: bool  # carried out (a move cut short by the site edge counts, with `blocked`)
    code: str  # done, cut_short, refused_limit, link_lost, timeout, …
    detail: str  # one line for people
    duration_s: float  # on the robot
    blocked: bool = False  # a move stopped early by the robot itself
    link_lost: bool = False  # the link to the robot failed: the mission must stop
    odometry: Pose | None = None  # the robot's own odometry afterwards, when it reports one


class CommandSink(Protocol):
    """What the mission loop needs of a robot."""

    @property
    def name(self) -> str: ...

    def execute(self, command: Command) -> SinkResult: ...

    def stop(self) -> None: ...


def dead_reckon(pose: Pose, command: Command) -> Pose:
    """The odometry pose after `command`, integrated exactly as commanded."""
    if isinstance(command, Move):
        d = command.distance_m
        return Pose(
            pose.x_m + d * math.cos(pose.heading_rad),
            pose.y_m + d * math.sin(pose.heading_rad),
            pose.heading_rad,
        )
    if isinstance(command, Rotate):
        return Pose(pose.x_m, pose.y_m, wrap_angle_rad(pose.heading_rad + command.angle_rad))
    return pose


class SimSink:
    """The simulated robot, executed in place (simulated time, no waiting)."""

    def __init__(self, robot: SimRobot) -> None:
        self.robot = robot

    @property
    def name(self) -> str:
        return "simulator"

    def execute(self, command: Command) -> SinkResult:
        out = self.robot.execute(command)
        ok = out.status in (CommandStatus.DONE, CommandStatus.STOPPED_AT_BOUNDARY)
        return SinkResult(
            ok=ok,
            code=out.status.value,
            detail=out.reason,
            duration_s=out.duration_s,
            blocked=out.status is CommandStatus.STOPPED_AT_BOUNDARY,
            odometry=out.believed_pose,
        )

    def stop(self) -> None:
        self.robot.execute(Stop())


class LinkSink:
    """A robot over the reliable link (`RobotLink`): submit, then wait for its result.

    The wait allows the command's duration at top speed plus `pause_s`, the time the link may
    stay down and come back (the link itself resumes without repeating a command). A command
    that does not finish in that time, or a link that closes, is `link_lost`."""

    def __init__(self, link: RobotLink, robot: RobotConfig, *, pause_s: float = 10.0) -> None:
        if not (math.isfinite(pause_s) and pause_s > 0):
            raise ValueError(f"pause_s: {pause_s!r} must be finite and > 0")
        self.link = link
        self.robot = robot
        self.pause_s = pause_s
        self._pan_rad = 0.0

    @property
    def name(self) -> str:
        return "robot link"

    def execute(self, command: Command) -> SinkResult:
        ticket = self.link.submit(command)
        if isinstance(ticket, SubmitRefused):
            return SinkResult(False, ticket.reason.value, ticket.detail, 0.0)
        budget_s = 1.5 * planned_duration_s(command, self.robot, self._pan_rad) + self.pause_s
        result = self.link.wait_result(ticket.ticket, budget_s)
        if result is None:
            return SinkResult(
                False,
                "timeout",
                f"no result within {budget_s:.1f} s (link {self.link.state.value})",
                0.0,
                link_lost=True,
            )
        if isinstance(command, Pan) and result.ok:
            self._pan_rad = command.angle_rad
        code = result.code
        lost = code in (ResultCode.CLOSED, ResultCode.LOST_IN_RESET, ResultCode.ABORTED_SESSION)
        return SinkResult(
            ok=result.ok or code is ResultCode.CUT_SHORT,
            code=code.name.lower(),
            detail=f"{code.name.lower()} after {result.duration_s:.2f} s",
            duration_s=result.duration_s,
            blocked=code is ResultCode.CUT_SHORT,
            link_lost=lost,
        )

    def stop(self) -> None:
        self.link.emergency_stop()
