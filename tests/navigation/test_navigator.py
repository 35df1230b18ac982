"""The navigator on scripted observations: states, transitions and failure reasons."""

from __future__ import annotations

import math

import pytest

from floorpilot.config import load_config
from floorpilot.geometry.measures import Travel
from floorpilot.mission.sinks import dead_reckon
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop
from floorpilot.navigation.navigator import (
    FailureReason,
    Navigator,
    NavState,
    RobotReport,
)
from floorpilot.patterns.layout import PatternKind
from floorpilot.sim.site import Pose
from floorpilot.vision.result import FrameIssue, FrameResult

from .scripted import EMPTY, frame, goal, path

R = math.radians


def nav(mode: str = "floorpilot", **over):
    cfg = load_config(
        None, {"navigator.mode": mode, **{f"navigator.{k}": v for k, v in over.items()}}
    )
    return Navigator(cfg)


class Robot:
    """Integrates the navigator's commands so scripted steps get consistent reports."""

    def __init__(self) -> None:
        self.pose, self.pan = Pose(0.0, 0.0, 0.0), 0.0

    def report(self, failure=None, blocked=False):
        return RobotReport(self.pose, self.pan, failure, blocked)

    def run(self, decision):
        for c in decision.commands:
            self.pose = dead_reckon(self.pose, c)
            if isinstance(c, Pan):
                self.pan = c.angle_rad
        return decision


def step(n, robot, observed, **report):
    return robot.run(n.step(observed, robot.report(**report)))


def test_centred_path_floorpilot_stops_short_then_drives_on_and_turns():
    n, robot = nav(), Robot()
    d = step(n, robot, frame(path((2.5, 0.0), heading_deg=30)))
    assert d.state is NavState.APPROACH
    assert d.commands == (Move(pytest.approx(1.5)),)
    d = step(n, robot, frame(path((1.0, 0.0), heading_deg=30)))
    assert d.state is NavState.ACQUIRE
    assert d.commands[0] == Move(pytest.approx(1.0))
    assert d.commands[1] == Rotate(pytest.approx(R(30)))
    assert n.status().patterns_reached == 1


def test_centred_path_paper_is_one_open_loop_move_and_the_turn():
    n, robot = nav("paper"), Robot()
    d = step(n, robot, frame(path((2.5, 0.0), heading_deg=-20)))
    assert d.state is NavState.ACQUIRE
    assert d.commands == (Move(pytest.approx(2.5)), Rotate(pytest.approx(R(-20))))


def test_off_centre_target_is_aligned_first_and_the_camera_brought_back():
    n, robot = nav(), Robot()
    robot.pan = R(30)
    d = step(n, robot, frame(path((2.0, 1.0))))
    assert d.state is NavState.ALIGN
    assert d.commands == (Pan(0.0), Rotate(pytest.approx(math.atan2(1.0, 2.0))))
    # after the turn it is dead ahead: the approach starts
    d = step(n, robot, frame(path((math.hypot(2, 1), 0.0))))
    assert d.state is NavState.APPROACH


def test_align_limit():
    n, robot = nav(align_attempts=2), Robot()
    step(n, robot, frame(path((2.0, 0.5))))
    for _ in range(2):
        robot.pose = Pose(0.0, 0.0, 0.0)  # the robot never turns: the target stays off
        d = step(n, robot, frame(path((2.0, 0.5))))
    assert d.state is NavState.ALIGN
    robot.pose = Pose(0.0, 0.0, 0.0)
    d = step(n, robot, frame(path((2.0, 0.5))))
    assert d.failure is FailureReason.ALIGN_LIMIT
    assert d.commands == (Stop(),)


def test_paper_search_sweeps_then_walks_the_diamond():
    n, robot = nav("paper"), Robot()
    pans = []
    d = step(n, robot, EMPTY)
    while d.state is NavState.SWEEP:
        pans.append(round(math.degrees(d.commands[-1].angle_rad)))
        d = step(n, robot, EMPTY)
    assert pans == [30, -30, 60, -60, 90, -90]
    assert d.state is NavState.SEARCH_LEG
    assert d.commands == (Pan(0.0), Rotate(R(-45)), Move(0.5), Rotate(R(45)))
    assert n.status().sweeps == 1
    assert n.status().search_legs == 1


def test_floorpilot_search_looks_again_then_behind_before_the_diamond():
    n, robot = nav(), Robot()
    notes = [step(n, robot, EMPTY) for _ in range(2)]
    assert all(d.commands == () and "looking again" in d.note for d in notes)
    d = step(n, robot, EMPTY)
    assert d.state is NavState.SWEEP
    assert d.commands == (Pan(R(30)),)
    for _ in range(5):
        d = step(n, robot, EMPTY)
    d = step(n, robot, EMPTY)
    assert d.commands == (Pan(0.0), Rotate(math.pi))
    assert "behind" in d.note
    for _ in range(6):
        d = step(n, robot, EMPTY)
        assert "behind" in d.note
    d = step(n, robot, EMPTY)
    assert d.state is NavState.SEARCH_LEG
    # the route heading is 0 and the robot faces π after looking behind: it turns back first
    assert isinstance(d.commands[0], Rotate)
    assert abs(d.commands[0].angle_rad) == pytest.approx(math.pi)
    assert d.commands[1:] == (Pan(0.0), Rotate(R(-45)), Move(0.5), Rotate(R(45)))
    assert math.cos(robot.pose.heading_rad) == pytest.approx(1.0)


def test_search_exhausted_after_the_leg_budget():
    n, robot = nav("paper", max_search_legs=2), Robot()
    d = step(n, robot, EMPTY)
    while not n.finished:
        d = step(n, robot, EMPTY)
    assert d.failure is FailureReason.SEARCH_EXHAUSTED
    assert n.status().search_legs == 2


def test_a_sighting_during_the_sweep_is_aligned_with_the_pan():
    n, robot = nav("paper"), Robot()
    step(n, robot, EMPTY)  # → pan +30
    d = step(n, robot, frame(path((1.5, 1.2))))  # robot-frame position (pan included)
    assert d.state is NavState.ALIGN
    assert d.commands == (Pan(0.0), Rotate(pytest.approx(math.atan2(1.2, 1.5))))


def test_destination_then_home():
    n, robot = nav(), Robot()
    d = step(n, robot, frame(goal(PatternKind.DESTINATION, (0.9, 0.0))))
    assert d.state is NavState.AT_DESTINATION
    assert d.arrival is PatternKind.DESTINATION
    assert d.commands == (Move(pytest.approx(0.9)),)
    d = step(n, robot, EMPTY)
    assert d.commands == (Rotate(math.pi),)
    assert d.travel is Travel.INBOUND
    assert d.state is NavState.ACQUIRE
    # inbound, a destination or an outbound-pointing path is not a target; home is
    d = step(n, robot, frame(path((1.2, 0.0), heading_deg=0)))  # small nearer: outbound
    assert d.commands == ()
    assert "looking again" in d.note
    d = step(n, robot, frame(goal(PatternKind.HOME, (1.1, 0.0))))
    assert d.state is NavState.DONE
    assert d.arrival is PatternKind.HOME
    assert d.commands == (Move(pytest.approx(1.1)), Stop())
    assert n.finished
    assert step(n, robot, EMPTY).commands == ()


def test_outbound_ignores_home_and_inbound_paths():
    n, robot = nav("paper"), Robot()
    d = step(n, robot, frame(goal(PatternKind.HOME, (1.0, 0.0)), path((1.5, 0.0), heading_deg=180)))
    assert d.state is NavState.SWEEP


def test_nearest_forward_pattern_wins():
    n, robot = nav("paper"), Robot()
    d = step(n, robot, frame(path((3.0, 0.0)), path((1.5, 0.0))))
    assert d.commands[0] == Move(pytest.approx(1.5))


def test_a_jumping_target_is_rejected_then_accepted_if_it_stays():
    n, robot = nav(), Robot()
    step(n, robot, frame(path((3.0, 0.0))))  # approach: expects it at 1 m ahead
    d = step(n, robot, frame(path((1.0, 1.0))))  # 1 m off where odometry puts it
    assert d.commands == ()
    assert n.status().jumps_rejected == 1
    step(n, robot, frame(path((1.0, 1.0))))
    d = step(n, robot, frame(path((1.0, 1.0))))  # third time in a row: it really is there
    assert d.state is NavState.ALIGN
    assert n.status().jumps_rejected == 2


def test_a_pattern_already_reached_is_not_a_target_again():
    n, robot = nav(), Robot()
    d = step(n, robot, frame(path((1.0, 0.0), heading_deg=60)))  # reach it, turn left
    assert n.status().patterns_reached == 1
    assert robot.pose.heading_rad == pytest.approx(R(60))
    # at (1, 0) facing 60°: a pattern 0.45 m from the one reached (a loop) is ignored
    d = step(n, robot, frame(path((0.4, -0.2))))
    assert d.commands == ()
    assert n.status().revisits_rejected == 1
    # one farther on is a target
    d = step(n, robot, frame(path((1.5, 0.0))))
    assert d.state is NavState.APPROACH or d.commands[0] == Move(pytest.approx(1.5))


def test_long_moves_are_split_within_the_robot_limit():
    n, robot = nav("paper"), Robot()
    d = step(n, robot, frame(path((7.0, 0.0))))
    moves = [c for c in d.commands if isinstance(c, Move)]
    assert len(moves) == 3
    assert sum(m.distance_m for m in moves) == pytest.approx(7.0)
    assert all(m.distance_m <= 3.0 for m in moves)


def test_command_failure_camera_loss_budget_and_abort():
    n, robot = nav(), Robot()
    d = step(n, robot, EMPTY, failure="move refused")
    assert d.failure is FailureReason.COMMAND_FAILED
    assert "refused" in d.note

    n, robot = nav(), Robot()
    bad = FrameResult(0, 0, "floorpilot", issue=FrameIssue.MISSING)
    ds = [step(n, robot, None), step(n, robot, bad), step(n, robot, None)]
    assert [d.failure for d in ds] == [None, None, FailureReason.CAMERA_LOST]
    assert ds[-1].commands == (Stop(),)

    n, robot = nav(max_steps=3), Robot()
    ds = [step(n, robot, EMPTY) for _ in range(4)]
    assert ds[-1].failure is FailureReason.STEP_BUDGET

    n = nav()
    d = n.abort(FailureReason.ABORTED, "Ctrl-C")
    assert d.commands == (Stop(),)
    assert n.status().failure is FailureReason.ABORTED


def test_a_blocked_search_leg_is_not_a_failure():
    n, robot = nav("paper", max_search_legs=3), Robot()
    d = step(n, robot, EMPTY)
    while d.state is not NavState.SEARCH_LEG:
        d = step(n, robot, EMPTY)
    d = step(n, robot, EMPTY, failure="move cut_short", blocked=True)
    assert d.failure is None


def test_unknown_route_colour_is_refused():
    with pytest.raises(ValueError, match="route colour"):
        Navigator(load_config(None, {}), route_colour="purple")


def test_a_target_lost_on_the_approach_is_searched_for():
    n, robot = nav(), Robot()
    assert step(n, robot, frame(path((3.0, 0.0)))).state is NavState.APPROACH
    notes = [step(n, robot, EMPTY).note for _ in range(2)]
    assert all("target not in view" in x for x in notes)
    d = step(n, robot, EMPTY)
    assert d.state is NavState.SWEEP
    assert n.status().sweeps == 1


def test_a_far_destination_is_approached_in_two_moves():
    n, robot = nav(), Robot()
    d = step(n, robot, frame(goal(PatternKind.DESTINATION, (2.8, 0.0))))
    assert d.state is NavState.APPROACH
    assert d.arrival is None
    assert d.commands == (Move(pytest.approx(1.8)),)
    d = step(n, robot, frame(goal(PatternKind.DESTINATION, (1.0, 0.0))))
    assert d.arrival is PatternKind.DESTINATION
    assert d.commands == (Move(pytest.approx(1.0)),)


def test_zigzag_search_is_selectable():
    cfg = load_config(None, {"navigator.mode": "paper", "navigator.search": "zigzag"})
    n, robot = Navigator(cfg), Robot()
    d = step(n, robot, EMPTY)
    while d.state is NavState.SWEEP:
        d = step(n, robot, EMPTY)
    assert d.commands == (Pan(0.0), Rotate(R(-45)), Move(0.5), Rotate(R(45)))
    d = step(n, robot, EMPTY)
    while d.state is NavState.SWEEP:
        d = step(n, robot, EMPTY)
    assert d.commands == (Pan(0.0), Rotate(R(45)), Move(1.0), Rotate(R(-45)))


def test_a_far_target_lost_after_the_turn_is_driven_towards_once():
    n, robot = nav(), Robot()
    step(n, robot, frame(path((3.2, 0.6))))  # align towards it
    d = math.hypot(3.2, 0.6)
    step(n, robot, frame(path((d * math.cos(0.06), d * math.sin(0.06)))))  # seen again: a bit off
    for _ in range(2):
        assert step(n, robot, EMPTY).commands == ()  # look again
    d = step(n, robot, EMPTY)
    assert d.state is NavState.APPROACH
    assert "where it was seen" in d.note
    moves = [c for c in d.commands if isinstance(c, Move)]
    assert sum(m.distance_m for m in moves) == pytest.approx(math.hypot(3.2, 0.6) - 1.0)
    for _ in range(2):
        step(n, robot, EMPTY)
    assert step(n, robot, EMPTY).state is NavState.SWEEP  # only once


def test_a_target_seen_in_one_frame_only_is_driven_towards_half_way():
    n, robot = nav(), Robot()
    step(n, robot, frame(path((3.2, 0.6))))
    for _ in range(2):
        step(n, robot, EMPTY)
    d = step(n, robot, EMPTY)
    assert d.state is NavState.APPROACH
    moves = [c for c in d.commands if isinstance(c, Move)]
    assert sum(m.distance_m for m in moves) == pytest.approx(math.hypot(3.2, 0.6) / 2)


def test_a_partial_path_is_checked_for_the_goal_before_the_robot_drives_onto_it():
    """Outbound, a pair that may be two circles of the destination (large, small, large):
    its third (large) circle would be one spacing beyond the small one, 30° to the left and
    out of view. The navigator pans there once; when the destination shows, it is the
    target."""
    n, robot = nav(), Robot()
    pair = path((1.0, 0.0), heading_deg=-60, partial=True)  # small at (0.875, 0.217)
    d = step(n, robot, frame(pair))
    assert d.commands == (Pan(pytest.approx(R(30.0), abs=1e-6)),)
    assert d.state is NavState.APPROACH
    assert n.status().patterns_reached == 0
    destination = goal(PatternKind.DESTINATION, (0.875, 0.2165))  # the small is its middle
    d = step(n, robot, frame(destination))
    assert d.commands[0] == Pan(0.0)
    assert isinstance(d.commands[1], Rotate)
    robot.pose = Pose(0.0, 0.0, 0.0)  # scripted frames stay in the robot frame
    d = step(n, robot, frame(goal(PatternKind.DESTINATION, (0.9, 0.0))))
    assert d.arrival is PatternKind.DESTINATION
    assert n.status().patterns_reached == 0


def test_a_partial_path_still_a_path_when_looked_at_is_driven_onto():
    n, robot = nav(), Robot()
    pair = path((1.0, 0.0), heading_deg=-60, partial=True)
    assert step(n, robot, frame(pair)).commands == (Pan(pytest.approx(R(30.0), abs=1e-6)),)
    d = step(n, robot, frame(pair))  # nothing more there: bring the camera back ahead
    assert d.commands[0] == Pan(0.0)
    robot.pose = Pose(0.0, 0.0, 0.0)
    d = step(n, robot, frame(pair))  # looked once: now it is a path pattern
    assert d.commands[0] == Move(pytest.approx(1.0))
    assert d.commands[1] == Rotate(pytest.approx(R(-60)))
    assert n.status().patterns_reached == 1


def test_a_partial_path_whose_third_circle_is_ahead_is_not_looked_at():
    """The third circle straight ahead (out of view below): panning would not show it."""
    n, robot = nav(), Robot()
    d = step(n, robot, frame(path((1.0, 0.0), heading_deg=0, partial=True)))
    assert d.commands[0] == Move(pytest.approx(1.0))
    assert n.status().patterns_reached == 1
    m, robot = nav("paper"), Robot()  # and the paper's open loop never looks
    d = step(m, robot, frame(path((1.0, 0.0), heading_deg=-60, partial=True)))
    assert not any(isinstance(c, Pan) for c in d.commands)


def test_a_partial_path_where_the_goal_was_seen_whole_is_that_goal():
    """The Destination seen whole 4 m ahead; 1 m from it only two of its circles show (its
    near large circle out of view below, where panning cannot help): they are driven onto
    as the Destination, its middle, not as a path pattern to turn on."""
    n, robot = nav(), Robot()
    d = step(n, robot, frame(goal(PatternKind.DESTINATION, (4.0, 0.0))))
    assert d.commands == (Move(pytest.approx(3.0)),)
    # the robot is at (3, 0): the middle (small) circle 1 m ahead, the far large one beyond
    pair = path((1.25, 0.0), heading_deg=0, partial=True)  # small at (1.0, 0)
    d = step(n, robot, frame(pair))
    assert d.arrival is PatternKind.DESTINATION
    assert d.commands == (Move(pytest.approx(1.0)),)
    assert n.status().patterns_reached == 0
    # a pair whose goal middle would lie 0.35 m from where the Destination was seen (more
    # than half a spacing and 3 % of 4 m) is a path pattern as before
    n, robot = nav(), Robot()
    step(n, robot, frame(goal(PatternKind.DESTINATION, (4.0, 0.0))))
    other = path((0.9, 0.0), heading_deg=0, partial=True)  # small at (0.65, 0)
    d = step(n, robot, frame(other))
    assert d.arrival is None
    assert d.commands == (Move(pytest.approx(0.9)), Rotate(pytest.approx(0.0)))
    assert n.status().patterns_reached == 1


def test_the_places_looked_at_outbound_are_looked_at_again_for_home():
    """A place checked for the Destination's third circle is checked again inbound, for
    Home's: the goal, and so where its third circle would be, has changed."""
    n, robot = nav(), Robot()
    outbound = path((0.6, 0.0), heading_deg=-60, partial=True)  # destination's third at 51°
    assert isinstance(step(n, robot, frame(outbound)).commands[0], Pan)
    step(n, robot, frame(goal(PatternKind.DESTINATION, (0.9, 0.0))))  # camera back, align
    robot.pose = Pose(0.0, 0.0, 0.0)  # scripted frames stay in the robot frame
    assert step(n, robot, frame(goal(PatternKind.DESTINATION, (0.9, 0.0)))).arrival is (
        PatternKind.DESTINATION
    )
    assert step(n, robot, EMPTY).travel is Travel.INBOUND
    robot.pose, robot.pan = Pose(0.0, 0.0, 0.0), 0.0
    inbound = path((0.6, 0.0), heading_deg=110, partial=True)  # home's third at 24.5°
    d = step(n, robot, frame(inbound))
    assert d.commands == (Pan(pytest.approx(math.atan2(0.235, 0.6 - 0.0855), abs=1e-3)),)
