"""The simulated robot: a differential drive that executes the navigation command vocabulary.

World frame as in `floorpilot.sim.site`: origin at a floor corner, heading CCW from +x. The
robot keeps two poses: the **true** pose (where it really is, which the renderer draws) and
the **believed** pose (odometry: what it thinks it did). Odometry believes every command was
carried out exactly; the truth differs by the error model below. All randomness comes from
the `numpy.random.Generator` given at construction, so a seed reproduces a run bit for bit.

Error model (σ_d = ``odometry_distance_error``, σ_r = ``odometry_rotation_error``,
β = radians(``odometry_bias_deg_per_m``), σ_p = radians(``pan_error_deg``), σ_h =
``heading_noise_rad_per_m``; each ε is an independent standard normal draw):

- ``Move(d)``: true arc length s = d + σ_d·|d|·ε₁ and heading drift
  Δψ = (β + σ_ψ·ε₂)·|d| with σ_ψ = √((σ_r·β)² + σ_h²), i.e. the drift is a rotation of
  β·|d| carrying the same fractional error σ_r as a commanded rotation, plus an optional
  extra heading noise σ_h per metre (0 by default, so the config alone describes the robot).
  The robot follows one constant-curvature arc of signed length s whose total heading change
  is Δψ: with pose (x, y, θ), x' = x + s·sinc(Δψ/2)·cos(θ + Δψ/2), y' likewise with sin,
  θ' = θ + Δψ (see `arc_pose`). The believed pose moves straight by d along its heading.
- ``Rotate(a)``: true rotation a·(1 + σ_r·ε); believed a. The camera sits on the rotation
  axis, so the position does not change.
- ``Pan(a)``: absolute pan; true pan = clip(a + σ_p·ε, ±pan_limit); believed (commanded) a.
- ``Stop``: no motion, no time.

Every accepted Move draws two normals and every Rotate and Pan one, whatever the σ, so the
random stream does not depend on the error sizes. Refused commands draw nothing.

Time model (kept simple: no acceleration ramp, speed steps straight to its maximum): a move
takes |d|/max_speed, a rotation |a|/max_turn_rate and a pan |a − previous commanded
pan|/pan_rate, all from the commanded values.

Site bounds: when ``bounds_m`` is given the true pose must stay within
[margin, size − margin] on both axes. A move whose arc would leave them stops where it first
meets the boundary (status STOPPED_AT_BOUNDARY); the believed pose, the odometer and the
clock then advance by the fraction f of the command actually driven (f·d, f·|d|/max_speed).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from floorpilot.config import RobotConfig
from floorpilot.geometry.measures import wrap_angle_rad
from floorpilot.navigation.commands import (
    Command,
    CommandError,
    Move,
    Pan,
    Rotate,
    Stop,
    check_command,
)
from floorpilot.sim.site import Pose

__all__ = [
    "CameraPose",
    "CommandOutcome",
    "CommandStatus",
    "RobotState",
    "RobotStatus",
    "SimRobot",
    "arc_pose",
]

_BISECTION_STEPS = 60  # halvings of the boundary search: 2**-60 of the arc, below float eps


class CommandStatus(StrEnum):
    """How one command ended."""

    DONE = "done"  # carried out in full (with the modelled errors)
    REFUSED_LIMIT = "refused_limit"  # outside the robot's limits (check_command); no change
    REFUSED_UNKNOWN = "refused_unknown"  # not a command of the vocabulary; no change
    STOPPED_AT_BOUNDARY = "stopped_at_boundary"  # a move cut short where it met the site edge


class RobotStatus(StrEnum):
    """What the robot is doing between commands."""

    READY = "ready"  # idle after a completed command (or after construction/reset)
    STOPPED = "stopped"  # a Stop command was the last accepted command
    AT_BOUNDARY = "at_boundary"  # the last move was stopped by the site boundary


@dataclass(frozen=True)
class RobotState:
    """Everything the simulated robot knows and is, at one instant (for logs and tests)."""

    true_pose: Pose  # where the robot really is
    believed_pose: Pose  # odometry: the exact integration of the commands carried out
    true_pan_rad: float  # where the camera really points, relative to the heading
    commanded_pan_rad: float  # the last accepted pan command (the believed pan)
    time_s: float  # simulated clock: sum of the command durations
    odometer_distance_m: float  # Σ |commanded distance actually driven|
    odometer_rotation_rad: float  # Σ |commanded rotation|
    status: RobotStatus


@dataclass(frozen=True)
class CommandOutcome:
    """The result of `SimRobot.execute` for one command."""

    command: Command
    status: CommandStatus
    duration_s: float
    true_pose: Pose  # after the command
    believed_pose: Pose  # after the command
    reason: str  # one line for people: what happened and why


class CameraPose(NamedTuple):
    """The true camera placement for the renderer: floor position, robot heading and pan."""

    x_m: float
    y_m: float
    heading_rad: float
    pan_rad: float


def _sinc(x: float) -> float:
    """sin(x)/x, with its Taylor series near 0 (not numpy's normalised sinc)."""
    if abs(x) < 1e-4:
        return 1.0 - x * x / 6.0
    return math.sin(x) / x


def arc_pose(pose: Pose, arc_length_m: float, heading_change_rad: float) -> Pose:
    """Pose after driving a constant-curvature arc of signed length with a total heading change.

    Exact for any curvature κ = Δψ/s (a straight line when Δψ = 0); negative lengths drive
    backwards. The chord has length s·sinc(Δψ/2) and points along θ + Δψ/2.
    """
    half = heading_change_rad / 2.0
    chord_m = arc_length_m * _sinc(half)
    direction = pose.heading_rad + half
    return Pose(
        pose.x_m + chord_m * math.cos(direction),
        pose.y_m + chord_m * math.sin(direction),
        wrap_angle_rad(pose.heading_rad + heading_change_rad),
    )


class SimRobot:
    """A simulated differential-drive robot with a pan-able camera; see the module docstring.

    The whole state is one frozen `RobotState` (`snapshot()`), replaced by each accepted
    command, so a refused command leaves it untouched by construction.
    """

    def __init__(
        self,
        config: RobotConfig,
        start: Pose,
        rng: np.random.Generator,
        *,
        bounds_m: tuple[float, float] | None = None,
        margin_m: float = 0.0,
        heading_noise_rad_per_m: float = 0.0,
    ) -> None:
        if not (math.isfinite(margin_m) and margin_m >= 0):
            raise ValueError(f"margin_m: {margin_m!r} must be finite and ≥ 0")
        if bounds_m is not None and not all(
            math.isfinite(v) and v > 2 * margin_m for v in bounds_m
        ):
            raise ValueError(f"bounds_m: {bounds_m!r} must both exceed 2 × margin {margin_m:g} m")
        if not (math.isfinite(heading_noise_rad_per_m) and heading_noise_rad_per_m >= 0):
            raise ValueError(f"heading_noise_rad_per_m: {heading_noise_rad_per_m!r} must be ≥ 0")
        self.config = config
        self.bounds_m = bounds_m
        self.margin_m = margin_m
        self.heading_noise_rad_per_m = heading_noise_rad_per_m
        self._rng = rng
        self._state = self._initial_state(start)

    # ---- state -------------------------------------------------------------------------------
    def _initial_state(self, pose: Pose) -> RobotState:
        if not self._inside(pose):
            raise ValueError(
                f"start pose ({pose.x_m:g}, {pose.y_m:g}) m is outside the bounds "
                f"{self.bounds_m} with margin {self.margin_m:g} m"
            )
        pose = Pose(pose.x_m, pose.y_m, wrap_angle_rad(pose.heading_rad))
        return RobotState(pose, pose, 0.0, 0.0, 0.0, 0.0, 0.0, RobotStatus.READY)

    def reset(self, pose: Pose) -> None:
        """Put the robot at `pose` (true = believed), pan 0, clock and odometer 0, READY.

        The random generator is not reset: it carries on where it was.
        """
        self._state = self._initial_state(pose)

    def snapshot(self) -> RobotState:
        """The current state (immutable; later commands do not change it)."""
        return self._state

    @property
    def true_pose(self) -> Pose:
        return self._state.true_pose

    @property
    def believed_pose(self) -> Pose:
        return self._state.believed_pose

    @property
    def time_s(self) -> float:
        return self._state.time_s

    @property
    def status(self) -> RobotStatus:
        return self._state.status

    def camera_pose(self) -> CameraPose:
        """The true (x, y, heading, pan) of the camera, for the renderer."""
        s = self._state  # one read: another thread (a camera server) may call this
        p = s.true_pose
        return CameraPose(p.x_m, p.y_m, p.heading_rad, s.true_pan_rad)

    # ---- commands ----------------------------------------------------------------------------
    def execute(self, command: Command) -> CommandOutcome:
        """Carry out one command, advance the clock and return what happened."""
        before = self._state
        try:
            check_command(command, self.config)
        except CommandError as exc:
            known = isinstance(command, Move | Rotate | Pan | Stop)
            refused = CommandStatus.REFUSED_LIMIT if known else CommandStatus.REFUSED_UNKNOWN
            return self._outcome(command, refused, 0.0, f"refused: {exc}")
        if isinstance(command, Move):
            status, reason = self._move(command.distance_m)
        elif isinstance(command, Rotate):
            status, reason = self._rotate(command.angle_rad)
        elif isinstance(command, Pan):
            status, reason = self._pan(command.angle_rad)
        else:
            self._state = dataclasses.replace(before, status=RobotStatus.STOPPED)
            status, reason = CommandStatus.DONE, "stopped"
        return self._outcome(command, status, self._state.time_s - before.time_s, reason)

    def _outcome(
        self, command: Command, status: CommandStatus, duration_s: float, reason: str
    ) -> CommandOutcome:
        s = self._state
        return CommandOutcome(command, status, duration_s, s.true_pose, s.believed_pose, reason)

    def _move(self, distance_m: float) -> tuple[CommandStatus, str]:
        cfg, s = self.config, self._state
        eps_d, eps_h = (float(v) for v in self._rng.standard_normal(2))
        beta = math.radians(cfg.odometry_bias_deg_per_m)
        sigma_psi = math.hypot(cfg.odometry_rotation_error * beta, self.heading_noise_rad_per_m)
        length_m = distance_m + cfg.odometry_distance_error * abs(distance_m) * eps_d
        drift_rad = (beta + sigma_psi * eps_h) * abs(distance_m)
        f = self._free_fraction(s.true_pose, length_m, drift_rad)
        driven_m = f * abs(distance_m)
        at_edge = f < 1.0
        self._state = dataclasses.replace(
            s,
            true_pose=arc_pose(s.true_pose, f * length_m, f * drift_rad),
            believed_pose=arc_pose(s.believed_pose, f * distance_m, 0.0),
            time_s=s.time_s + driven_m / cfg.max_speed_m_s,
            odometer_distance_m=s.odometer_distance_m + driven_m,
            status=RobotStatus.AT_BOUNDARY if at_edge else RobotStatus.READY,
        )
        if at_edge:
            return CommandStatus.STOPPED_AT_BOUNDARY, (
                f"stopped at the site boundary after {driven_m:.3f} of {abs(distance_m):.3f} m"
            )
        return CommandStatus.DONE, f"moved {distance_m:g} m"

    def _rotate(self, angle_rad: float) -> tuple[CommandStatus, str]:
        cfg, s = self.config, self._state
        eps = float(self._rng.standard_normal())
        true_rad = angle_rad * (1.0 + cfg.odometry_rotation_error * eps)
        t, b = s.true_pose, s.believed_pose
        self._state = dataclasses.replace(
            s,
            true_pose=Pose(t.x_m, t.y_m, wrap_angle_rad(t.heading_rad + true_rad)),
            believed_pose=Pose(b.x_m, b.y_m, wrap_angle_rad(b.heading_rad + angle_rad)),
            time_s=s.time_s + abs(angle_rad) / math.radians(cfg.max_turn_rate_deg_s),
            odometer_rotation_rad=s.odometer_rotation_rad + abs(angle_rad),
            status=RobotStatus.READY,
        )
        return CommandStatus.DONE, f"rotated {math.degrees(angle_rad):g}°"

    def _pan(self, angle_rad: float) -> tuple[CommandStatus, str]:
        cfg, s = self.config, self._state
        eps = float(self._rng.standard_normal())
        limit_rad = math.radians(cfg.pan_limit_deg)
        true_rad = angle_rad + math.radians(cfg.pan_error_deg) * eps
        self._state = dataclasses.replace(
            s,
            true_pan_rad=min(max(true_rad, -limit_rad), limit_rad),
            commanded_pan_rad=angle_rad,
            time_s=s.time_s
            + abs(angle_rad - s.commanded_pan_rad) / math.radians(cfg.pan_rate_deg_s),
            status=RobotStatus.READY,
        )
        return CommandStatus.DONE, f"panned to {math.degrees(angle_rad):g}°"

    # ---- site bounds -------------------------------------------------------------------------
    def _inside(self, pose: Pose) -> bool:
        if self.bounds_m is None:
            return True
        m = self.margin_m
        return m <= pose.x_m <= self.bounds_m[0] - m and m <= pose.y_m <= self.bounds_m[1] - m

    def _free_fraction(self, pose: Pose, length_m: float, drift_rad: float) -> float:
        """Largest f ∈ [0, 1] such that the arc stays inside the bounds up to fraction f.

        Between the fractions where the heading crosses a multiple of π/2 both coordinates
        are monotonic in f, so on each such piece "inside" holds on a prefix: walk the
        pieces and bisect the first one whose end is outside.
        """
        if self.bounds_m is None:
            return 1.0

        def inside(f: float) -> bool:
            return self._inside(arc_pose(pose, f * length_m, f * drift_rad))

        breaks: list[float] = []
        if drift_rad != 0.0:
            quarter = math.pi / 2
            h0, h1 = sorted((pose.heading_rad, pose.heading_rad + drift_rad))
            for k in range(math.ceil(h0 / quarter), math.floor(h1 / quarter) + 1):
                f = (k * quarter - pose.heading_rad) / drift_rad
                if 0.0 < f < 1.0:
                    breaks.append(f)
        lo = 0.0
        for hi in [*sorted(breaks), 1.0]:
            if inside(hi):
                lo = hi
                continue
            for _ in range(_BISECTION_STEPS):
                mid = (lo + hi) / 2
                if inside(mid):
                    lo = mid
                else:
                    hi = mid
            return lo
        return 1.0
