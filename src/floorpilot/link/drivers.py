"""Motor drivers: what the board's runtime executes commands on.

`MotorDriver` is the interface a user implements for their motors. The board calls it from
one thread, always with its own clock's `now_s`, and never starts a command while another
runs. `SimDriver` carries commands out on a `floorpilot.sim.robot.SimRobot` over time;
`PrintDriver` prints the wheel and servo set-points a real driver would apply.

Time model of both (as the simulator's robot): a move takes |d| / max_speed, a rotation
|a| / max_turn_rate and a pan |a − previous pan| / pan_rate, divided by `speedup`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol, runtime_checkable

from floorpilot.config import RobotConfig
from floorpilot.link.protocol import ResultCode
from floorpilot.navigation.commands import Command, CommandError, Move, Pan, Rotate, check_command
from floorpilot.sim.robot import CommandStatus, SimRobot

__all__ = ["MotorDriver", "PrintDriver", "SimDriver", "planned_duration_s"]


@runtime_checkable
class MotorDriver(Protocol):
    """The motors of a robot board, as the board runtime drives them.

    A command runs from `start` until `poll` returns its result. `hold` stops the motors but
    keeps the rest of the command (the watchdog uses it when the PC goes silent); `resume`
    carries on with that rest. `stop` stops the motors and forgets the command (emergency
    stop, new session). `hold`, `resume` and `stop` must be safe to call with nothing running.
    """

    def start(self, command: Command, now_s: float) -> ResultCode | None:
        """Begin `command`; None when it started, else why it was refused (nothing moved)."""
        ...

    def poll(self, now_s: float) -> ResultCode | None:
        """None while the command runs (or is held); its result once it has ended."""
        ...

    def due_s(self) -> float | None:
        """When `poll` should next be called; None: the board polls every poll_interval_s."""
        ...

    def hold(self, now_s: float) -> None:
        """Stop the motors now, keeping the unfinished part of the command."""
        ...

    def resume(self, now_s: float) -> None:
        """Carry on with the part of the command that `hold` kept."""
        ...

    def stop(self, now_s: float) -> None:
        """Stop the motors now and drop the running command."""
        ...


def planned_duration_s(command: Command, robot: RobotConfig, pan_rad: float) -> float:
    """Time the command takes at full speed (the simulator's time model)."""
    if isinstance(command, Move):
        return abs(command.distance_m) / robot.max_speed_m_s
    if isinstance(command, Rotate):
        return abs(command.angle_rad) / math.radians(robot.max_turn_rate_deg_s)
    if isinstance(command, Pan):
        return abs(command.angle_rad - pan_rad) / math.radians(robot.pan_rate_deg_s)
    return 0.0


def _part(command: Command, fraction: float, pan_rad: float) -> Command:
    """The first `fraction` of `command` (a pan moves that fraction of the way)."""
    if isinstance(command, Move):
        return Move(command.distance_m * fraction)
    if isinstance(command, Rotate):
        return Rotate(command.angle_rad * fraction)
    if isinstance(command, Pan):
        return Pan(pan_rad + (command.angle_rad - pan_rad) * fraction)
    return command


@dataclass
class _Running:
    command: Command  # what is still to do
    end_s: float | None  # when it finishes; None while held
    remaining_s: float  # time still to run at full speed


class SimDriver:
    """Carries commands out on a `SimRobot` in real (or sped-up) time.

    The robot's state changes when a command, or the part done before a `hold` or `stop`,
    completes: a move held at 40 % moves the robot 40 % and the rest after `resume`.
    """

    def __init__(self, robot: SimRobot, *, speedup: float = 1.0) -> None:
        if not (math.isfinite(speedup) and speedup > 0):
            raise ValueError(f"speedup: {speedup!r} must be finite and > 0")
        self.robot = robot
        self.speedup = speedup
        self._run: _Running | None = None
        self._result: ResultCode | None = None  # an ending not yet reported by poll

    def start(self, command: Command, now_s: float) -> ResultCode | None:
        try:
            check_command(command, self.robot.config)
        except CommandError:
            return ResultCode.REFUSED_LIMIT
        pan = self.robot.snapshot().commanded_pan_rad
        duration_s = planned_duration_s(command, self.robot.config, pan) / self.speedup
        self._run = _Running(command, now_s + duration_s, duration_s)
        self._result = None
        return None

    def due_s(self) -> float | None:
        return self._run.end_s if self._run is not None else None

    def poll(self, now_s: float) -> ResultCode | None:
        run = self._run
        if run is not None and run.end_s is not None and now_s >= run.end_s:
            self._run = None
            self._finish(self.robot.execute(run.command).status)
        result, self._result = self._result, None
        return result

    def _finish(self, status: CommandStatus) -> None:
        cut = status is CommandStatus.STOPPED_AT_BOUNDARY
        self._result = ResultCode.CUT_SHORT if cut else ResultCode.DONE

    def _execute_part(self, now_s: float) -> None:
        """Carry out the part of the running command done by `now_s`; keep the rest."""
        run = self._run
        if run is None or run.end_s is None:
            return
        left_s = run.end_s - now_s
        if left_s <= 0 or run.remaining_s <= 0:
            self._run = None
            self._finish(self.robot.execute(run.command).status)
            return
        fraction = 1.0 - left_s / run.remaining_s
        pan = self.robot.snapshot().commanded_pan_rad
        outcome = self.robot.execute(_part(run.command, fraction, pan))
        if outcome.status is CommandStatus.STOPPED_AT_BOUNDARY:
            self._run = None
            self._result = ResultCode.CUT_SHORT
            return
        rest = (
            _part(run.command, 1.0 - fraction, pan)
            if not isinstance(run.command, Pan)
            else (
                run.command  # an absolute pan: the rest is the same target from where it is now
            )
        )
        self._run = _Running(rest, None, left_s)

    def hold(self, now_s: float) -> None:
        self._execute_part(now_s)

    def resume(self, now_s: float) -> None:
        run = self._run
        if run is not None and run.end_s is None:
            run.end_s = now_s + run.remaining_s

    def stop(self, now_s: float) -> None:
        self._execute_part(now_s)
        self._run = None
        self._result = None


class PrintDriver:
    """Prints the set-points a differential-drive board would apply, and times them.

    A template for a real driver: replace each `self._say(...)` with PWM, servo and encoder
    code. Wheel speeds follow from `RobotConfig` (v = max speed; turning ω·wheel_base/2).
    """

    def __init__(
        self,
        robot: RobotConfig,
        *,
        out: Callable[[str], None] = print,
        speedup: float = 1.0,
    ) -> None:
        if not (math.isfinite(speedup) and speedup > 0):
            raise ValueError(f"speedup: {speedup!r} must be finite and > 0")
        self.robot = robot
        self.speedup = speedup
        self._say = out
        self._pan_rad = 0.0
        self._run: _Running | None = None

    def _wheels(self, command: Command) -> str:
        v, half = self.robot.max_speed_m_s, self.robot.wheel_base_m / 2
        if isinstance(command, Move):
            s = math.copysign(v, command.distance_m)
            return f"left {s:+.3f} m/s right {s:+.3f} m/s"
        if isinstance(command, Rotate):
            w = math.copysign(math.radians(self.robot.max_turn_rate_deg_s), command.angle_rad)
            return f"left {-w * half:+.3f} m/s right {w * half:+.3f} m/s"
        if isinstance(command, Pan):
            return f"pan servo to {math.degrees(command.angle_rad):+.1f}°"
        return "stop"

    def start(self, command: Command, now_s: float) -> ResultCode | None:
        try:
            check_command(command, self.robot)
        except CommandError as exc:
            self._say(f"motors: refused ({exc})")
            return ResultCode.REFUSED_LIMIT
        duration_s = planned_duration_s(command, self.robot, self._pan_rad) / self.speedup
        if isinstance(command, Pan):
            self._pan_rad = command.angle_rad
        self._say(f"motors: {self._wheels(command)} for {duration_s:.3f} s")
        self._run = _Running(command, now_s + duration_s, duration_s)
        return None

    def due_s(self) -> float | None:
        return self._run.end_s if self._run is not None else None

    def poll(self, now_s: float) -> ResultCode | None:
        run = self._run
        if run is None or run.end_s is None or now_s < run.end_s:
            return None
        self._run = None
        if not isinstance(run.command, Pan):
            self._say("motors: stop (done)")
        return ResultCode.DONE

    def hold(self, now_s: float) -> None:
        run = self._run
        if run is not None and run.end_s is not None:
            run.remaining_s = max(run.end_s - now_s, 0.0)
            run.end_s = None
            self._say(f"motors: hold ({run.remaining_s:.3f} s left)")

    def resume(self, now_s: float) -> None:
        run = self._run
        if run is not None and run.end_s is None:
            run.end_s = now_s + run.remaining_s
            self._say(f"motors: resume {self._wheels(run.command)} for {run.remaining_s:.3f} s")

    def stop(self, now_s: float) -> None:
        if self._run is not None:
            self._run = None
            self._say("motors: stop (aborted)")
