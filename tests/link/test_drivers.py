"""Motor drivers: timing, hold and resume, refusals, printed set-points."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floorpilot.config import RobotConfig
from floorpilot.link import MotorDriver, PrintDriver, ResultCode, SimDriver
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose


def sim_driver(**kw) -> SimDriver:
    robot = SimRobot(RobotConfig(), Pose(1.0, 1.0), np.random.default_rng(0), **kw)
    return SimDriver(robot)


def test_drivers_implement_the_protocol():
    assert isinstance(sim_driver(), MotorDriver)
    assert isinstance(PrintDriver(RobotConfig(), out=lambda s: None), MotorDriver)


def test_sim_driver_takes_the_command_time():
    d = sim_driver()
    assert d.start(Move(1.0), 10.0) is None
    assert d.due_s() == pytest.approx(14.0)
    assert d.poll(13.99) is None
    assert d.robot.snapshot().odometer_distance_m == 0.0
    assert d.poll(14.0) is ResultCode.DONE
    assert d.robot.snapshot().believed_pose.x_m == pytest.approx(2.0)
    assert d.poll(15.0) is None


def test_sim_driver_hold_keeps_the_rest_and_resume_finishes_it():
    d = sim_driver()
    d.start(Move(1.0), 0.0)
    d.hold(1.0)  # a quarter done
    assert d.robot.snapshot().believed_pose.x_m == pytest.approx(1.25)
    assert d.due_s() is None
    assert d.poll(100.0) is None
    d.resume(100.0)
    assert d.due_s() == pytest.approx(103.0)
    assert d.poll(103.0) is ResultCode.DONE
    assert d.robot.snapshot().believed_pose.x_m == pytest.approx(2.0)


def test_sim_driver_hold_and_resume_an_absolute_pan():
    d = sim_driver()
    rate = math.radians(RobotConfig().pan_rate_deg_s)
    d.start(Pan(1.0), 0.0)
    d.hold(0.5 / rate)
    assert d.robot.snapshot().commanded_pan_rad == pytest.approx(0.5)
    d.resume(10.0)
    assert d.due_s() == pytest.approx(10.0 + 0.5 / rate)
    assert d.poll(20.0) is ResultCode.DONE
    assert d.robot.snapshot().commanded_pan_rad == pytest.approx(1.0)


def test_sim_driver_stop_drops_the_rest():
    d = sim_driver()
    d.start(Rotate(1.0), 0.0)
    d.stop(0.5)
    turned = d.robot.snapshot().odometer_rotation_rad
    assert turned == pytest.approx(0.5 * math.radians(RobotConfig().max_turn_rate_deg_s))
    assert d.poll(10.0) is None
    assert d.due_s() is None


def test_sim_driver_refuses_out_of_limits_and_reports_the_boundary():
    d = sim_driver()
    assert d.start(Move(10.0), 0.0) is ResultCode.REFUSED_LIMIT
    assert d.robot.snapshot().odometer_distance_m == 0.0
    walled = sim_driver(bounds_m=(1.5, 3.0))
    walled.start(Move(2.0), 0.0)
    assert walled.poll(8.0) is ResultCode.CUT_SHORT
    assert walled.start(Stop(), 8.0) is None
    assert walled.poll(8.0) is ResultCode.DONE


def test_print_driver_prints_wheel_set_points():
    lines: list[str] = []
    d = PrintDriver(RobotConfig(), out=lines.append, speedup=2.0)
    assert d.start(Rotate(math.radians(60)), 0.0) is None  # 1 s at 60°/s, halved
    assert d.due_s() == pytest.approx(0.5)
    d.hold(0.25)
    d.resume(1.0)
    assert d.poll(1.25) is ResultCode.DONE
    assert d.start(Move(9.0), 2.0) is ResultCode.REFUSED_LIMIT
    w = math.radians(60) * 0.15
    assert lines[0] == f"motors: left {-w:+.3f} m/s right {w:+.3f} m/s for 0.500 s"
    assert lines[1] == "motors: hold (0.250 s left)"
    assert lines[2].startswith("motors: resume left")
    assert lines[3] == "motors: stop (done)"
    assert lines[4].startswith("motors: refused (move 9 m")
