"""The VBFPT state machine (the paper's Steps 1–8): observations in, commands out.

The navigator never touches hardware or the simulator. Each `step` takes the detections of
one frame and a `RobotReport` (the robot's odometry pose, camera pan, and whether the last
commands completed) and returns a `Decision`: the commands to carry out, in order, before the
next frame. Its whole state is the attributes of one small class, shown by `status()`.

States (`NavState`)::

    acquire ──sighted──▶ align ──centred──▶ (approach) ──▶ acquire   (path pattern reached)
       │                   ▲  └────────────────────────────▶ at_destination ─180°─▶ acquire
       ▼ nothing forward   │                                  (inbound) ─▶ done (at home)
    sweep (eqs 18–19) ─────┘
       ▼ nothing in the whole sweep
    search_leg (diamond / zig-zag) ─▶ sweep …            any state ─▶ failed (typed reason)

Mode `paper` is the published algorithm: align (Step 6), then one open-loop move of D_L and
the turn θ_R (Step 7); the first frame without a forward pattern starts the search.
Mode `floorpilot` adds: the approach stops `approach_stop_m` short to look again and correct
(closed loop); a target must reappear where odometry puts it (`jump_tolerance_m`), else it is
rejected as a jump; a frame without the target is looked at again (`relook_frames`); a far
target lost after the turn is driven towards once; a search starts back on the route's
heading and looks behind once before its first leg; and a path pattern already reached in
this direction (`revisit_radius_m`) is never a target again. docs/navigation.md has the
details and the measured difference.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from floorpilot.config import Config
from floorpilot.geometry.measures import Travel, wrap_angle_rad
from floorpilot.navigation.commands import Command, Move, Pan, Rotate, Stop
from floorpilot.navigation.observe import Sighting, forward_sightings, goal_kind
from floorpilot.navigation.search import search_leg, sweep_pans_rad
from floorpilot.patterns.layout import PatternKind
from floorpilot.sim.site import Pose, to_robot, to_world
from floorpilot.vision.result import FrameIssue, FrameResult

__all__ = [
    "Decision",
    "FailureReason",
    "NavState",
    "Navigator",
    "NavigatorStatus",
    "RobotReport",
]

_PAN_ZERO_RAD = 1e-6
# a partial target's third circle is looked at only this far to the side (nearer the middle
# it lies above or below the view, where panning does not bring it in)
_THIRD_PAN_MIN_RAD = math.radians(20.0)
_MIN_GAIN_M = 0.5  # floorpilot: stop short only when that leaves at least this much to drive
_GOAL_SEEN_SLACK = 0.03  # a goal seen whole is looked for again within this × its range then


class NavState(StrEnum):
    """Where the navigator is in the paper's steps."""

    ACQUIRE = "acquire"  # camera ahead, looking for the next forward pattern (Steps 1–3)
    ALIGN = "align"  # Step 6: turned towards the target, checking it is centred
    APPROACH = "approach"  # floorpilot mode: stopped short of the target to look again
    SWEEP = "sweep"  # Step 4(ii): hemisphere camera sweep, equations (18)–(19)
    SEARCH_LEG = "search_leg"  # Step 4(i): a diamond (or zig-zag) leg done, looking ahead
    AT_DESTINATION = "at_destination"  # Step 8 A: on the Destination, about to turn 180°
    DONE = "done"  # Step 8 B: stopped on Home
    FAILED = "failed"  # stopped; `FailureReason` says why


class FailureReason(StrEnum):
    """Why a mission stopped short of Home."""

    STEP_BUDGET = "step_budget"  # navigator.max_steps frames looked at
    SEARCH_EXHAUSTED = "search_exhausted"  # sweeps and max_search_legs legs found nothing
    ALIGN_LIMIT = "align_limit"  # the target was not centred after align_attempts turns
    COMMAND_FAILED = "command_failed"  # the robot did not carry out a command
    CAMERA_LOST = "camera_lost"  # no usable frame for several steps in a row
    LINK_LOST = "link_lost"  # the robot link went down and did not come back in time
    ABORTED = "aborted"  # stopped by the operator (Ctrl-C)
    INTERNAL_ERROR = "internal_error"  # a fault in floorpilot itself (see the detail)


@dataclass(frozen=True)
class RobotReport:
    """What the navigator is told about the robot before each step."""

    pose: Pose  # odometry (believed) pose; any fixed frame
    pan_rad: float  # commanded camera pan
    failure: str | None = None  # the last commands did not all complete: why
    blocked: bool = False  # a move was cut short (site edge or obstacle) but completed


@dataclass(frozen=True)
class Decision:
    """The navigator's answer to one frame."""

    commands: tuple[Command, ...]
    state: NavState  # after this decision
    travel: Travel
    note: str  # one line for people: what was seen and why these commands
    target: Sighting | None = None  # the pattern acted on, robot frame at the frame
    arrival: PatternKind | None = None  # the commands end on this goal's middle circle
    failure: FailureReason | None = None


@dataclass(frozen=True)
class NavigatorStatus:
    """The navigator's counters (for the mission summary)."""

    state: NavState
    travel: Travel
    steps: int
    patterns_reached: int  # path patterns driven onto
    sweeps: int  # hemisphere sweeps started
    search_legs: int  # diamond / zig-zag legs driven, in all
    jumps_rejected: int
    revisits_rejected: int
    relooks: int
    failure: FailureReason | None
    detail: str


@dataclass(frozen=True)
class _Expectation:
    """Where the target should be, in the odometry frame, and in how many frames it was seen."""

    kind: PatternKind
    xy_m: tuple[float, float]
    seen: int = 1


class Navigator:
    """One mission's VBFPT state machine; see the module docstring."""

    def __init__(self, config: Config, *, route_colour: str | None = None) -> None:
        colour = config.navigator.route_colour if route_colour is None else route_colour
        if colour not in config.patterns.colours:
            allowed = ", ".join(config.patterns.colours)
            raise ValueError(f"route colour: {colour!r} is not configured; allowed: {allowed}")
        self.config = config
        self.route_colour = colour
        nav, limit = config.navigator, math.radians(config.robot.pan_limit_deg)
        self.closed_loop = nav.mode == "floorpilot"
        pans = sweep_pans_rad(math.radians(nav.theta_search_deg), math.radians(nav.theta_max_deg))
        self.sweep_pans_rad = tuple(min(max(p, -limit), limit) for p in pans)
        self.state = NavState.ACQUIRE
        self.travel = Travel.OUTBOUND
        self.failure: FailureReason | None = None
        self.detail = ""
        self.steps = 0
        self.patterns_reached = 0
        self.sweeps = 0
        self.search_legs = 0
        self.jumps_rejected = 0
        self.relooks = 0
        self._sweep_k = 0
        self._legs_since_sighting = 0
        self._align_turns = 0
        self._misses = 0
        self._jumps_in_row = 0
        self._bad_frames = 0
        self._expect: _Expectation | None = None
        self._lost: _Expectation | None = None  # the last expectation a search gave up
        self._route_heading_rad: float | None = None  # odometry heading of the route here
        self._visited: list[tuple[float, float]] = []  # path patterns reached, this direction
        self.revisits_rejected = 0
        self._drove_blind = False  # floorpilot: drove towards a lost target since its sighting
        self._looked_behind = False  # floorpilot: the sweep behind was done since a sighting
        self._looking_behind = False
        # floorpilot: partial targets whose goal's third circle was looked at (odometry frame),
        # since the last pattern reached; and whether the camera is panned to one now
        self._third_checked: list[tuple[float, float]] = []
        self._third_look = False
        # floorpilot: where this leg's goal (its middle circle, odometry frame) was last seen
        # whole, and from how far (`_as_goal_seen`)
        self._goal_seen: tuple[tuple[float, float], float] | None = None

    # ---- public --------------------------------------------------------------------------
    @property
    def finished(self) -> bool:
        return self.state in (NavState.DONE, NavState.FAILED)

    def status(self) -> NavigatorStatus:
        return NavigatorStatus(
            self.state,
            self.travel,
            self.steps,
            self.patterns_reached,
            self.sweeps,
            self.search_legs,
            self.jumps_rejected,
            self.revisits_rejected,
            self.relooks,
            self.failure,
            self.detail,
        )

    def abort(self, reason: FailureReason, detail: str) -> Decision:
        """End the mission from outside (camera or link lost, Ctrl-C): stop the robot."""
        return self._fail(reason, detail)

    def step(self, frame: FrameResult | None, report: RobotReport) -> Decision:
        """The commands for this frame; see the module docstring."""
        if self.finished:
            return self._decide((), f"mission over ({self.state.value})")
        self.steps += 1
        nav = self.config.navigator
        if report.failure is not None and not (
            report.blocked and self.state is NavState.SEARCH_LEG
        ):
            return self._fail(FailureReason.COMMAND_FAILED, report.failure)
        if self.steps > nav.max_steps:
            return self._fail(FailureReason.STEP_BUDGET, f"{nav.max_steps} steps used")
        if self.state is NavState.AT_DESTINATION:
            self.travel, self.state = Travel.INBOUND, NavState.ACQUIRE
            self._goal_seen = None
            self._reset_search()
            return self._decide((Rotate(math.pi),), "at the destination: turn 180° for home")
        if frame is None or frame.issue is not FrameIssue.NONE:
            self._bad_frames += 1
            why = "no frame" if frame is None else f"frame {frame.issue.value}"
            if self._bad_frames > max(nav.relook_frames, 2):
                return self._fail(FailureReason.CAMERA_LOST, f"{why}, {self._bad_frames} in a row")
            return self._decide((), f"{why}: looking again")
        self._bad_frames = 0
        if self._route_heading_rad is None:
            self._route_heading_rad = report.pose.heading_rad
        sightings = forward_sightings(frame, self.route_colour, self.travel)
        target = self._choose(self._not_visited(sightings, report), report)
        if self.closed_loop and target is not None and target.kind is goal_kind(self.travel):
            self._goal_seen = (to_world(report.pose, target.reference_m), target.distance_m)
        if self.state in (NavState.ACQUIRE, NavState.SEARCH_LEG, NavState.SWEEP):
            if target is not None:
                return self._sighted(target, report)
            if self.state is NavState.SWEEP:
                return self._next_look(report)
            if self._relook():
                return self._decide((), "nothing forward: looking again")
            return self._start_sweep(report)
        # ALIGN or APPROACH: the target should be in view
        if self._third_look:
            self._third_look = False
            if target is None:  # neither the goal there nor the pair: back to the pair
                return self._decide((Pan(0.0),), "no third circle there: camera back ahead")
        if target is None:
            if self._relook():
                return self._decide((), "target not in view: looking again")
            blind = self._towards_expected(report)
            return blind if blind is not None else self._start_sweep(report)
        if self._centred(target, report):
            return self._approach(target, report)
        self._align_turns += 1
        if self._align_turns > nav.align_attempts:
            return self._fail(
                FailureReason.ALIGN_LIMIT,
                f"target at {math.degrees(target.bearing_rad):+.1f}° after "
                f"{nav.align_attempts} turns",
            )
        return self._turn_to(target, report)

    # ---- observation ---------------------------------------------------------------------
    def _choose(self, sightings: tuple[Sighting, ...], report: RobotReport) -> Sighting | None:
        """The nearest forward pattern; in floorpilot mode the one where odometry puts the
        expected target, rejecting a sighting that jumped."""
        if not sightings:
            return None
        if not self.closed_loop or self._expect is None:
            return sightings[0]
        expect = self._expect
        expected = to_robot(report.pose, expect.xy_m)
        best = min(
            sightings,
            key=lambda s: math.dist(s.reference_m, expected) + (s.kind is not expect.kind),
        )
        tolerance_m = self.config.navigator.jump_tolerance_m + 0.1 * math.hypot(*expected)
        if math.dist(best.reference_m, expected) <= tolerance_m:
            self._jumps_in_row = 0
            return best
        self._jumps_in_row += 1
        if self._jumps_in_row > self.config.navigator.relook_frames:
            self._expect, self._jumps_in_row = None, 0  # it really moved: take what is seen
            return sightings[0]
        self.jumps_rejected += 1
        return None

    def _not_visited(
        self, sightings: tuple[Sighting, ...], report: RobotReport
    ) -> tuple[Sighting, ...]:
        """floorpilot mode: drop path patterns already reached in this direction (a route
        that loops back past itself must not send the robot round again)."""
        radius = self.config.navigator.revisit_radius_m
        if not self.closed_loop or not self._visited or radius <= 0:
            return sightings
        kept = []
        for s in sightings:
            xy = to_world(report.pose, s.reference_m)
            if s.kind is PatternKind.PATH and any(math.dist(xy, v) < radius for v in self._visited):
                self.revisits_rejected += 1
                continue
            kept.append(s)
        return tuple(kept)

    def _towards_expected(self, report: RobotReport) -> Decision | None:
        """floorpilot mode: a target seen, turned to and then lost (a far pattern seen end-on
        is harder to see than from the side) is driven towards once — to `approach_stop_m`
        short of where odometry puts it when it was seen in two frames, half-way when in one
        — and looked for again from there."""
        if not self.closed_loop or self._expect is None or self._drove_blind:
            return None
        x, y = to_robot(report.pose, self._expect.xy_m)
        d, bearing = math.hypot(x, y), math.atan2(y, x)
        stop_m = self.config.navigator.approach_stop_m
        if d <= stop_m + _MIN_GAIN_M or abs(bearing) > math.radians(10.0):
            return None
        self._drove_blind, self._misses = True, 0
        self.state = NavState.APPROACH
        turn: tuple[Command, ...] = (Rotate(bearing),) if abs(bearing) > 1e-3 else ()
        # seen in one frame only, it may have been a false sighting: go half-way, not all the way
        drive_m = d - stop_m if self._expect.seen >= 2 else max(d / 2, d - stop_m - 1.0)
        drive_m = min(drive_m, d - stop_m)
        return self._decide(
            (*turn, *self._moves(drive_m)),
            f"target not in view: drive {drive_m:.2f} m towards where it was seen "
            f"({d:.2f} m), look again",
        )

    def _relook(self) -> bool:
        if not self.closed_loop or self._misses >= self.config.navigator.relook_frames:
            return False
        self._misses += 1
        self.relooks += 1
        return True

    def _centred(self, target: Sighting, report: RobotReport) -> bool:
        tolerance = math.radians(self.config.navigator.align_tolerance_deg)
        return abs(target.bearing_rad) <= tolerance and abs(report.pan_rad) < _PAN_ZERO_RAD

    # ---- actions -------------------------------------------------------------------------
    def _sighted(self, target: Sighting, report: RobotReport) -> Decision:
        self._align_turns, self._legs_since_sighting = 0, 0
        self._drove_blind = False
        self._looked_behind = self._looking_behind = False
        if self._centred(target, report):
            return self._approach(target, report)
        return self._turn_to(target, report)

    def _turn_to(self, target: Sighting, report: RobotReport) -> Decision:
        """Step 6: turn the robot (and bring the camera back ahead) to centre the target."""
        self.state, self._misses = NavState.ALIGN, 0
        self._expect = self._expectation(target, report)
        commands: tuple[Command, ...] = (Rotate(wrap_angle_rad(target.bearing_rad)),)
        if abs(report.pan_rad) >= _PAN_ZERO_RAD:
            commands = (Pan(0.0), *commands)
        return self._decide(
            commands,
            f"{self._name(target)} at {target.distance_m:.2f} m, "
            f"{math.degrees(target.bearing_rad):+.1f}°: align",
            target,
        )

    def _expectation(self, target: Sighting, report: RobotReport) -> _Expectation:
        """The target as an expectation; seen once more when it is where the current (or the
        last lost) expectation was."""
        xy = to_world(report.pose, target.reference_m)
        prior = self._expect or self._lost
        seen = 1
        if prior is not None:
            tolerance_m = self.config.navigator.jump_tolerance_m + 0.1 * target.distance_m
            if math.dist(prior.xy_m, xy) <= tolerance_m:
                seen = prior.seen + 1
        return _Expectation(target.kind, xy, seen)

    def _approach(self, target: Sighting, report: RobotReport) -> Decision:
        """Step 7 (and 8): drive to the reference circle; turn on, or arrive."""
        d = target.distance_m
        stop_m = self.config.navigator.approach_stop_m
        name = self._name(target)
        self._misses = self._align_turns = 0
        if self.closed_loop and d > stop_m + _MIN_GAIN_M:
            self.state = NavState.APPROACH
            self._expect = self._expectation(target, report)
            return self._decide(
                self._moves(d - stop_m),
                f"{name} at {d:.2f} m: drive to {stop_m:g} m short and look again",
                target,
            )
        target = self._as_goal_seen(target, report)
        d, name = target.distance_m, self._name(target)
        look = self._look_at_third(target, report)
        if look is not None:
            return look
        self._expect = self._lost = None
        self._reset_search()
        if target.kind is PatternKind.PATH:
            self._third_checked = []
            self.state = NavState.ACQUIRE
            self.patterns_reached += 1
            turn = target.turn_after_rad()
            self._visited.append(to_world(report.pose, target.reference_m))
            self._route_heading_rad = wrap_angle_rad(report.pose.heading_rad + turn)
            return self._decide(
                (*self._moves(d), Rotate(turn)),
                f"{name} at {d:.2f} m: drive onto it, turn {math.degrees(turn):+.1f}°",
                target,
            )
        if target.kind is PatternKind.DESTINATION:
            self.state = NavState.AT_DESTINATION
            self._route_heading_rad = wrap_angle_rad(report.pose.heading_rad + math.pi)
            self._visited = []  # inbound passes the same path patterns again
            self._third_checked = []  # ... and looks for Home's third circle, not this one's
            return self._decide(
                self._moves(d),
                f"destination at {d:.2f} m: drive onto its middle",
                target,
                arrival=PatternKind.DESTINATION,
            )
        self.state = NavState.DONE
        self.detail = "stopped at home"
        return self._decide(
            (*self._moves(d), Stop()),
            f"home at {d:.2f} m: drive onto its middle and stop",
            target,
            arrival=PatternKind.HOME,
        )

    def _as_goal_seen(self, target: Sighting, report: RobotReport) -> Sighting:
        """floorpilot mode: a `partial` path pattern about to be driven onto, two of whose
        circles are where this leg's goal was seen whole (farther away: its third circle out
        of view below now), as that goal, its middle circle the reference; else `target`. A
        Destination seen 4 m ahead was otherwise driven onto as a path and left behind."""
        if (
            not self.closed_loop
            or self._goal_seen is None
            or target.kind is not PatternKind.PATH
            or target.goal_third_m is None
        ):
            return target
        goal = goal_kind(self.travel)
        (rx, ry), (tx, ty) = target.reference_m, target.goal_third_m
        # Home: small, large, small (its middle the pair's large circle, the reference);
        # Destination: large, small, large (its middle the pair's small one, half-way)
        middle = (rx, ry) if goal is PatternKind.HOME else ((rx + tx) / 2, (ry + ty) / 2)
        seen_xy, seen_from_m = self._goal_seen
        # odometry since, and the far sighting's error: well under a pattern spacing
        tolerance_m = 0.5 * self.config.patterns.spacing_m + _GOAL_SEEN_SLACK * seen_from_m
        gap = math.dist(to_world(report.pose, middle), seen_xy)
        if gap > tolerance_m:
            return target
        nearest = min(target.nearest_m, math.hypot(tx, ty))
        return Sighting(target.index, goal, middle, nearest, None)

    def _look_at_third(self, target: Sighting, report: RobotReport) -> Decision | None:
        """floorpilot mode: before driving onto a `partial` path pattern, pan once to where
        this leg's goal would have its third circle: two circles of a Home or Destination
        whose third is out of view look like a path pattern, and driving onto one and
        turning would leave the goal behind. Not when that place is ahead (the camera
        already looks there: out of view below or beyond, panning does not help) or behind."""
        if not self.closed_loop or target.goal_third_m is None:
            return None
        xy = to_world(report.pose, target.reference_m)
        near_m = self.config.navigator.jump_tolerance_m + 0.1 * target.distance_m
        if any(math.dist(xy, c) <= near_m for c in self._third_checked):
            return None  # looked there once already
        x, y = target.goal_third_m
        bearing = math.atan2(y, x)
        limit = math.radians(self.config.robot.pan_limit_deg)
        if x <= 0 or abs(bearing) < _THIRD_PAN_MIN_RAD or abs(bearing) > limit:
            return None
        self._third_checked.append(xy)
        self._third_look = True
        self._expect = self._expectation(target, report)
        self.state = NavState.APPROACH
        return self._decide(
            (Pan(bearing),),
            f"{self._name(target)} at {target.distance_m:.2f} m may be two circles of the "
            f"{goal_kind(self.travel).value}: look at {math.degrees(bearing):+.0f}° where its "
            "third would be",
            target,
        )

    def _start_sweep(self, report: RobotReport) -> Decision:
        """Step 4 from its start; in floorpilot mode first turn back onto the route's heading
        (an alignment on a false sighting must not send the search the wrong way)."""
        self._reset_search()
        # the target is lost: whatever the sweep finds is a new sighting (or the lost one again)
        self._lost, self._expect = self._expect or self._lost, None
        self.sweeps += 1
        self.state = NavState.SWEEP
        return self._look(0, self._back_on_route(report))

    def _back_on_route(self, report: RobotReport) -> tuple[Command, ...]:
        """floorpilot mode: the turn back onto the route's heading, when off it."""
        if not self.closed_loop or self._route_heading_rad is None:
            return ()
        off = wrap_angle_rad(self._route_heading_rad - report.pose.heading_rad)
        if abs(off) <= math.radians(self.config.navigator.align_tolerance_deg):
            return ()
        return (Rotate(off),)

    def _next_look(self, report: RobotReport) -> Decision:
        return self._look(self._sweep_k + 1, (), report)

    def _look(
        self, k: int, before: tuple[Command, ...] = (), report: RobotReport | None = None
    ) -> Decision:
        self._sweep_k = k
        if k < len(self.sweep_pans_rad):
            pan = self.sweep_pans_rad[k]
            where = " behind" if self._looking_behind else ""
            return self._decide(
                (*before, Pan(pan)),
                f"nothing forward: sweep{where} look {k + 1}/{len(self.sweep_pans_rad)} at "
                f"{math.degrees(pan):+.0f}°",
            )
        nav = self.config.navigator
        if self.closed_loop and not self._looked_behind:
            # floorpilot mode: the hemisphere behind, once per loss (a start facing away, or
            # an arrow that points past the next pattern)
            self._looked_behind = self._looking_behind = True
            self._sweep_k = -1
            return self._decide((Pan(0.0), Rotate(math.pi)), "sweep found nothing: look behind")
        if self._legs_since_sighting >= nav.max_search_legs:
            return self._fail(
                FailureReason.SEARCH_EXHAUSTED,
                f"nothing forward after {self._legs_since_sighting} search legs and "
                f"{self.sweeps} sweeps",
            )
        back = () if report is None else self._back_on_route(report)
        self._looking_behind = False
        leg = search_leg(nav.search, self._legs_since_sighting, nav.diamond_step_m)
        self._legs_since_sighting += 1
        self.search_legs += 1
        self.state = NavState.SEARCH_LEG
        return self._decide(
            (*before, *back, *leg),
            f"sweep found nothing: {nav.search} leg {self._legs_since_sighting}",
        )

    # ---- helpers -------------------------------------------------------------------------
    def _reset_search(self) -> None:
        self._sweep_k, self._misses, self._jumps_in_row = 0, 0, 0

    def _moves(self, distance_m: float) -> tuple[Command, ...]:
        """`distance_m` as equal moves within the robot's longest move."""
        n = max(1, math.ceil(abs(distance_m) / self.config.robot.max_move_m - 1e-9))
        return tuple(Move(distance_m / n) for _ in range(n))

    def _name(self, target: Sighting) -> str:
        return f"{self.route_colour} {target.kind.value}"

    def _fail(self, reason: FailureReason, detail: str) -> Decision:
        self.state, self.failure, self.detail = NavState.FAILED, reason, detail
        return self._decide((Stop(),), f"failed: {reason.value}: {detail}", failure=reason)

    def _decide(
        self,
        commands: tuple[Command, ...],
        note: str,
        target: Sighting | None = None,
        *,
        arrival: PatternKind | None = None,
        failure: FailureReason | None = None,
    ) -> Decision:
        return Decision(commands, self.state, self.travel, note, target, arrival, failure)
