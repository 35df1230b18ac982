"""The simulated robot: exact kinematics without error, the error model's statistics, time,
site bounds, limits, reproducibility, and odometry as the exact integration of the commands."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import RobotConfig
from floorpilot.geometry.measures import wrap_angle_rad
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop
from floorpilot.sim.robot import (
    CameraPose,
    CommandStatus,
    RobotStatus,
    SimRobot,
    arc_pose,
)
from floorpilot.sim.site import Pose

EXACT = RobotConfig(
    odometry_distance_error=0.0,
    odometry_rotation_error=0.0,
    odometry_bias_deg_per_m=0.0,
    pan_error_deg=0.0,
)
Z_999 = 3.2905  # two-sided 99.9 % normal quantile
N = 2000


ORIGIN = Pose(0.0, 0.0)


def robot(config: RobotConfig = EXACT, start: Pose = ORIGIN, seed: int = 0, **kw):
    return SimRobot(config, start, np.random.default_rng(seed), **kw)


def angle_close(a: float, b: float, tol: float = 1e-9) -> bool:
    return abs(wrap_angle_rad(a - b)) <= tol


def pose_close(p: Pose, q: Pose, tol: float = 1e-9) -> bool:
    return (
        abs(p.x_m - q.x_m) <= tol
        and abs(p.y_m - q.y_m) <= tol
        and angle_close(p.heading_rad, q.heading_rad, tol)
    )


def check_mean_std(samples: np.ndarray, mean: float, std: float) -> None:
    """Sample mean within the 99.9 % bound of the model; sample std within ±10 % and within
    the 99.9 % normal-approximation bound of its relative error, 1/√(2(n−1))."""
    n = samples.size
    assert abs(samples.mean() - mean) <= Z_999 * std / math.sqrt(n)
    ratio = samples.std(ddof=1) / std
    assert abs(ratio - 1.0) <= min(0.10, Z_999 / math.sqrt(2 * (n - 1)))


# ---- exact kinematics ------------------------------------------------------------------------


def test_zero_error_move_and_rotate_are_exact():
    r = robot(start=Pose(1.0, 2.0, math.radians(30)))
    out = r.execute(Move(1.5))
    assert out.status is CommandStatus.DONE
    expected = Pose(1.0 + 1.5 * math.cos(math.radians(30)), 2.0 + 1.5 * math.sin(math.radians(30)))
    assert out.true_pose == out.believed_pose
    assert pose_close(out.true_pose, dataclasses.replace(expected, heading_rad=math.radians(30)))
    out = r.execute(Rotate(-math.radians(100)))
    assert out.true_pose == out.believed_pose
    assert angle_close(out.true_pose.heading_rad, math.radians(-70))
    assert (out.true_pose.x_m, out.true_pose.y_m) == (expected.x_m, expected.y_m)


@pytest.mark.parametrize(("side_m", "turn_rad"), [(1.0, math.pi / 2), (-0.7, -math.pi / 2)])
def test_square_path_returns_to_start(side_m, turn_rad):
    start = Pose(3.0, 4.0, 0.3)
    r = robot(start=start)
    for _ in range(4):
        r.execute(Move(side_m))
        r.execute(Rotate(turn_rad))
    assert pose_close(r.true_pose, start)
    assert r.true_pose == r.believed_pose


def test_arc_model_is_a_constant_curvature_arc():
    bias_deg = 10.0
    cfg = RobotConfig(**{**EXACT.model_dump(), "odometry_bias_deg_per_m": bias_deg})
    out = robot(cfg).execute(Move(1.0))
    psi = math.radians(bias_deg)
    radius = 1.0 / psi
    assert pose_close(
        out.true_pose, Pose(radius * math.sin(psi), radius * (1 - math.cos(psi)), psi)
    )
    assert pose_close(out.believed_pose, Pose(1.0, 0.0, 0.0))
    # backwards: the same drift (bias × |d|, + = left) while reversing swings the rear right
    back = robot(cfg).execute(Move(-1.0))
    assert pose_close(
        back.true_pose, Pose(-radius * math.sin(psi), -radius * (1 - math.cos(psi)), psi)
    )


def test_arc_pose_halves_compose_and_straight_limit():
    p = Pose(0.5, -0.2, 1.0)
    whole = arc_pose(p, 2.0, 0.8)
    assert pose_close(arc_pose(arc_pose(p, 1.0, 0.4), 1.0, 0.4), whole, 1e-12)
    assert pose_close(arc_pose(p, 2.0, 1e-9), arc_pose(p, 2.0, 0.0), 1e-8)


# ---- time model ------------------------------------------------------------------------------


def test_durations_follow_the_time_model():
    cfg = EXACT  # 0.25 m/s, 60 °/s, pan 120 °/s
    r = robot(cfg)
    assert r.execute(Move(1.0)).duration_s == pytest.approx(1.0 / cfg.max_speed_m_s)
    assert r.execute(Move(-0.5)).duration_s == pytest.approx(0.5 / cfg.max_speed_m_s)
    assert r.execute(Rotate(-math.pi / 2)).duration_s == pytest.approx(1.5)
    assert r.execute(Pan(math.radians(30))).duration_s == pytest.approx(0.25)
    assert r.execute(Pan(math.radians(-30))).duration_s == pytest.approx(0.5)
    stop = r.execute(Stop())
    assert (stop.status, stop.duration_s, r.status) == (
        CommandStatus.DONE,
        0.0,
        RobotStatus.STOPPED,
    )
    assert r.time_s == pytest.approx(4.0 + 2.0 + 1.5 + 0.25 + 0.5)
    s = r.snapshot()
    assert s.odometer_distance_m == pytest.approx(1.5)
    assert s.odometer_rotation_rad == pytest.approx(math.pi / 2)


# ---- reproducibility -------------------------------------------------------------------------

PLAN = [Move(1.0), Rotate(0.5), Pan(0.3), Move(-0.4), Stop(), Rotate(-1.0), Move(2.0), Pan(-1.0)]


def run_plan(seed: int):
    r = robot(RobotConfig(), Pose(5.0, 5.0), seed, heading_noise_rad_per_m=0.01)
    return [r.execute(c) for c in PLAN], r.snapshot()


def test_seeded_runs_are_bit_for_bit_reproducible():
    assert run_plan(7) == run_plan(7)
    assert run_plan(7) != run_plan(8)


# ---- error statistics ------------------------------------------------------------------------


def test_distance_error_statistics():
    sigma_d = 0.02
    r = robot(RobotConfig(odometry_distance_error=sigma_d, odometry_bias_deg_per_m=0.0), seed=1)
    errors = np.empty(N)
    for i in range(N):
        r.reset(Pose(0.0, 0.0))
        out = r.execute(Move(1.0))
        assert out.true_pose.y_m == 0.0  # no bias: straight
        assert out.believed_pose == Pose(1.0, 0.0)
        errors[i] = out.true_pose.x_m - 1.0
    check_mean_std(errors, 0.0, sigma_d * 1.0)


def test_heading_drift_statistics():
    bias_deg, sigma_r, sigma_h, d = 2.0, 0.05, math.radians(0.5), 1.5
    cfg = RobotConfig(odometry_bias_deg_per_m=bias_deg, odometry_rotation_error=sigma_r)
    r = robot(cfg, seed=2, heading_noise_rad_per_m=sigma_h)
    drift = np.empty(N)
    for i in range(N):
        r.reset(Pose(0.0, 0.0))
        drift[i] = r.execute(Move(d)).true_pose.heading_rad
    beta = math.radians(bias_deg)
    check_mean_std(drift, beta * d, math.hypot(sigma_r * beta, sigma_h) * d)


def test_rotation_error_statistics():
    sigma_r, a = 0.03, math.radians(-120)
    r = robot(RobotConfig(odometry_rotation_error=sigma_r), seed=3)
    errors = np.empty(N)
    for i in range(N):
        r.reset(Pose(0.0, 0.0))
        out = r.execute(Rotate(a))
        assert out.believed_pose.heading_rad == a
        errors[i] = wrap_angle_rad(out.true_pose.heading_rad - a)
    check_mean_std(errors, 0.0, sigma_r * abs(a))


def test_pan_error_statistics_and_clipping():
    sigma_deg, a = 1.0, math.radians(30)
    r = robot(RobotConfig(pan_error_deg=sigma_deg), seed=4)
    errors = np.empty(N)
    for i in range(N):
        r.execute(Pan(a))
        errors[i] = r.camera_pose().pan_rad - a
        assert r.snapshot().commanded_pan_rad == a
    check_mean_std(errors, 0.0, math.radians(sigma_deg))
    wide = robot(RobotConfig(pan_error_deg=20.0, pan_limit_deg=90.0), seed=5)
    limit = math.radians(90.0)
    pans = [wide.execute(Pan(limit)) and wide.camera_pose().pan_rad for _ in range(200)]
    assert max(pans) == limit
    assert min(pans) < limit


# ---- site bounds -----------------------------------------------------------------------------


def test_straight_move_stops_at_the_boundary():
    r = robot(start=Pose(1.0, 1.0, 0.0), bounds_m=(2.0, 3.0), margin_m=0.1)
    out = r.execute(Move(3.0))
    assert out.status is CommandStatus.STOPPED_AT_BOUNDARY
    assert r.status is RobotStatus.AT_BOUNDARY
    assert "boundary" in out.reason
    assert out.true_pose.x_m == pytest.approx(1.9, abs=1e-12)
    assert out.true_pose.x_m <= 1.9
    assert pose_close(out.believed_pose, out.true_pose, 1e-12)
    assert out.duration_s == pytest.approx(0.9 / EXACT.max_speed_m_s)
    assert r.snapshot().odometer_distance_m == pytest.approx(0.9)
    again = r.execute(Move(0.5))  # facing the edge: nothing left to drive
    assert again.status is CommandStatus.STOPPED_AT_BOUNDARY
    assert again.duration_s < 1e-12
    assert pose_close(again.true_pose, out.true_pose, 1e-12)
    assert r.execute(Move(-0.5)).status is CommandStatus.DONE  # backing away is fine


def test_arc_move_stops_on_the_boundary_with_believed_fraction():
    cfg = RobotConfig(odometry_bias_deg_per_m=20.0, odometry_distance_error=0.05)
    r = robot(cfg, start=Pose(1.0, 1.0, math.radians(80)), seed=9, bounds_m=(2.0, 2.0))
    out = r.execute(Move(-3.0))  # backwards, towards y = 0
    assert out.status is CommandStatus.STOPPED_AT_BOUNDARY
    t = out.true_pose
    assert 0.0 <= t.x_m <= 2.0
    assert 0.0 <= t.y_m <= 2.0
    assert min(t.x_m, t.y_m, 2.0 - t.x_m, 2.0 - t.y_m) < 1e-9  # on the edge
    driven_m = r.snapshot().odometer_distance_m
    assert 0.0 < driven_m < 3.0
    start = Pose(1.0, 1.0, math.radians(80))
    assert pose_close(out.believed_pose, arc_pose(start, -driven_m, 0.0))
    assert out.duration_s == pytest.approx(driven_m / cfg.max_speed_m_s)


def test_arc_that_leaves_and_comes_back_is_stopped_where_it_leaves():
    # 300° of drift over 1 m: a tight loop whose top (y ≈ 1.38) pokes out past y = 1.3 while
    # its end is back inside; the robot must stop at the first contact, not finish the loop.
    cfg = RobotConfig(**{**EXACT.model_dump(), "odometry_bias_deg_per_m": 300.0})
    r = robot(cfg, start=Pose(1.5, 1.0, 0.0), bounds_m=(3.0, 1.3))
    out = r.execute(Move(1.0))
    assert out.status is CommandStatus.STOPPED_AT_BOUNDARY
    assert out.true_pose.y_m == pytest.approx(1.3, abs=1e-9)
    assert out.true_pose.y_m <= 1.3
    assert math.pi / 2 < out.true_pose.heading_rad < math.pi  # still climbing to the apex


def test_start_outside_bounds_is_refused():
    with pytest.raises(ValueError, match="outside"):
        robot(start=Pose(-0.1, 1.0), bounds_m=(2.0, 2.0))
    with pytest.raises(ValueError, match="bounds_m"):
        robot(bounds_m=(0.1, 2.0), margin_m=0.1)


# ---- limits ----------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "command",
    [
        Move(RobotConfig().max_move_m + 0.1),
        Move(float("nan")),
        Rotate(4.0),
        Pan(math.radians(RobotConfig().pan_limit_deg + 1)),
    ],
)
def test_limits_are_refused_without_state_change(command):
    r = robot(RobotConfig(), Pose(1.0, 1.0, 0.2), seed=11)
    r.execute(Pan(0.4))
    before = r.snapshot()
    out = r.execute(command)
    assert out.status is CommandStatus.REFUSED_LIMIT
    assert "allowed" in out.reason
    assert out.duration_s == 0.0
    assert r.snapshot() == before
    twin = robot(RobotConfig(), Pose(1.0, 1.0, 0.2), seed=11)
    twin.execute(Pan(0.4))
    assert r.execute(Move(1.0)) == twin.execute(Move(1.0))  # no random draw was spent


def test_unknown_command_is_refused():
    r = robot()
    before = r.snapshot()
    out = r.execute("fly")  # type: ignore[arg-type]
    assert out.status is CommandStatus.REFUSED_UNKNOWN
    assert r.snapshot() == before


# ---- state -----------------------------------------------------------------------------------


def test_snapshot_camera_pose_and_reset():
    r = robot(RobotConfig(), Pose(2.0, 3.0, 0.5), seed=12)
    snap = r.snapshot()
    with pytest.raises(dataclasses.FrozenInstanceError):
        snap.time_s = 1.0  # type: ignore[misc]
    r.execute(Move(1.0))
    r.execute(Pan(0.2))
    assert r.snapshot() != snap  # the old snapshot did not change under us
    cam = r.camera_pose()
    assert isinstance(cam, CameraPose)
    t = r.true_pose
    assert (cam.x_m, cam.y_m, cam.heading_rad) == (t.x_m, t.y_m, t.heading_rad)
    assert cam.pan_rad == r.snapshot().true_pan_rad
    r.reset(Pose(1.0, 1.0, 4.0))
    s = r.snapshot()
    assert s.true_pose == s.believed_pose == Pose(1.0, 1.0, wrap_angle_rad(4.0))
    assert (s.time_s, s.odometer_distance_m, s.true_pan_rad) == (0.0, 0.0, 0.0)
    assert s.status is RobotStatus.READY


# ---- properties ------------------------------------------------------------------------------

commands = st.one_of(
    st.builds(Move, st.floats(-4.0, 4.0)),
    st.builds(Rotate, st.floats(-4.0, 4.0)),
    st.builds(Pan, st.floats(-2.5, 2.5)),
    st.just(Stop()),
)


@settings(max_examples=100, deadline=None)
@given(st.lists(commands, max_size=30), st.integers(0, 2**32 - 1))
def test_believed_pose_is_the_exact_integration_of_the_commands(plan, seed):
    cfg = RobotConfig(odometry_bias_deg_per_m=3.0)
    r = robot(cfg, Pose(0.0, 0.0, 0.0), seed, heading_noise_rad_per_m=0.02)
    x = y = heading = pan = 0.0
    for command in plan:
        r.execute(command)
        if isinstance(command, Move) and abs(command.distance_m) <= cfg.max_move_m:
            x += command.distance_m * math.cos(heading)
            y += command.distance_m * math.sin(heading)
        elif isinstance(command, Rotate) and abs(command.angle_rad) <= math.pi + 1e-9:
            heading += command.angle_rad
        elif (
            isinstance(command, Pan)
            and abs(command.angle_rad) <= math.radians(cfg.pan_limit_deg) + 1e-9
        ):
            pan = command.angle_rad
    assert pose_close(r.believed_pose, Pose(x, y, heading))
    assert r.snapshot().commanded_pan_rad == pan


@settings(max_examples=100, deadline=None)
@given(st.lists(commands, max_size=30), st.integers(0, 2**32 - 1))
def test_true_pose_never_leaves_the_bounds(plan, seed):
    cfg = RobotConfig(odometry_bias_deg_per_m=30.0, odometry_distance_error=0.1)
    r = robot(cfg, Pose(1.5, 1.0, 0.0), seed, bounds_m=(3.0, 2.0), margin_m=0.2)
    for command in plan:
        out = r.execute(command)
        t = out.true_pose
        assert 0.2 <= t.x_m <= 2.8
        assert 0.2 <= t.y_m <= 1.8
        assert abs(r.camera_pose().pan_rad) <= math.radians(cfg.pan_limit_deg)
