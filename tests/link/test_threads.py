"""Transports by URL and the link on real threads and real time (in-process)."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

from floorpilot.config import RobotConfig
from floorpilot.link import (
    BoardConfig,
    BoardRuntime,
    BoardState,
    EstopAcknowledged,
    LinkState,
    LinkThread,
    ResultCode,
    RobotLink,
    SerialTransport,
    SimDriver,
    SimTransport,
    Ticket,
    TransportError,
    byte_pipe,
    open_transport,
)
from floorpilot.link.transport import parse_sim_url
from floorpilot.navigation.commands import Move, Rotate
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose


def test_loop_url_is_a_serial_loopback():
    t = open_transport("loop://")
    assert isinstance(t, SerialTransport)
    t.write(b"\x01\x02\x00")
    assert t.read(0.1) == b"\x01\x02\x00"
    assert t.read(0.01) == b""
    t.close()


def test_bad_urls_fail_with_one_line():
    with pytest.raises(TransportError, match="cannot open"):
        open_transport("/dev/floorpilot-no-such-port")
    with pytest.raises(TransportError, match="unknown option 'bogus'"):
        open_transport("sim://?bogus=1")
    with pytest.raises(TransportError, match="must be > 0"):
        parse_sim_url("sim://?speedup=0")
    assert parse_sim_url("sim://?speedup=5&seed=3").seed == 3


def test_byte_pipe_and_close():
    a, b = byte_pipe()
    a.write(b"ab")
    a.write(b"c")
    assert b.read(0.1) == b"abc"
    started = time.monotonic()
    assert b.read(0.05) == b""
    assert time.monotonic() - started >= 0.04
    b.close()
    with pytest.raises(TransportError):
        a.write(b"x")
    with pytest.raises(TransportError):
        a.read(0.01)


def test_robot_link_over_sim_url():
    with RobotLink.open("sim://?speedup=50&seed=1") as link:
        assert link.wait_connected(5.0)
        tickets = [link.submit(c) for c in (Move(0.5), Rotate(-1.0), Move(0.25))]
        assert all(isinstance(t, Ticket) for t in tickets)
        assert link.wait_idle(10.0)
        codes = [link.wait_result(t.ticket, 1.0).code for t in tickets]
        assert codes == [ResultCode.DONE] * 3
        transport = link.transport
        assert isinstance(transport, SimTransport)
        assert [r.seq for r in transport.records] == [0, 1, 2]
        assert transport.robot.snapshot().odometer_distance_m == pytest.approx(0.75)
        h = link.health()
        assert h.state is LinkState.UP
        assert h.done == 3
        assert h.rtt_smoothed_s < 0.5


class MutedPipe:
    """A pipe end whose writes can be silenced; remembers when it last really wrote."""

    def __init__(self, end) -> None:
        self.end, self.url = end, "pipe://muted"
        self.muted = False
        self.last_write_s = 0.0

    def read(self, max_wait_s):
        return self.end.read(max_wait_s)

    def write(self, data):
        if not self.muted:
            self.end.write(data)
            self.last_write_s = time.monotonic()

    def reopen(self):
        self.end.reopen()

    def close(self):
        self.end.close()


def test_watchdog_holds_the_robot_within_watchdog_s_on_real_time():
    watchdog_s = RobotConfig().watchdog_s  # 0.5 s
    pc_end, board_end = byte_pipe()
    robot = SimRobot(RobotConfig(), Pose(0.0, 0.0), np.random.default_rng(0))
    board = BoardRuntime(
        SimDriver(robot),
        np.random.default_rng(1),
        config=BoardConfig.from_robot(RobotConfig()),
        start_s=time.monotonic(),
    )
    board_thread = LinkThread(board, board_end, name="test-board").start()
    muted = MutedPipe(pc_end)
    link = RobotLink(muted, rng=np.random.default_rng(2))
    try:
        assert link.wait_connected(5.0)
        ticket = link.submit(Move(1.5))  # 6 s
        time.sleep(0.5)
        muted.muted = True  # the PC goes silent (radio out of range)
        silent_from = muted.last_write_s
        deadline = time.monotonic() + 3.0
        while board.snapshot().state is not BoardState.HOLD and time.monotonic() < deadline:
            time.sleep(0.005)
        snap = board.snapshot()
        assert snap.state is BoardState.HOLD
        assert snap.hold_started_s is not None
        delay_s = snap.hold_started_s - silent_from
        print(f"\nwatchdog ({watchdog_s} s): motors held {delay_s * 1000:.1f} ms after silence")
        assert watchdog_s - 0.01 <= delay_s <= watchdog_s + 0.1
        held_at = robot.snapshot().believed_pose
        time.sleep(0.3)
        assert robot.snapshot().believed_pose == held_at  # nothing moves while held
        muted.muted = False  # back in range: the command carries on and completes once
        result = link.wait_result(ticket.ticket, 10.0)
        assert result is not None
        assert result.code is ResultCode.DONE
        assert robot.snapshot().believed_pose.x_m == pytest.approx(1.5, rel=1e-6)
    finally:
        link.close()
        board_thread.close()


def test_estop_on_real_time_stops_the_robot_at_once():
    with RobotLink.open("sim://") as link:
        assert link.wait_connected(5.0)
        for _ in range(6):
            link.submit(Move(2.0))
        time.sleep(0.3)
        started = time.monotonic()
        estop_id = link.emergency_stop()
        acked = threading.Event()
        while not acked.is_set() and time.monotonic() - started < 2.0:
            event = link.next_event(0.1)
            if isinstance(event, EstopAcknowledged) and event.estop_id == estop_id:
                acked.set()
        assert acked.is_set()
        print(f"\nestop acknowledged {1000 * (time.monotonic() - started):.1f} ms after sending")
        assert link.wait_idle(2.0)
        transport = link.transport
        assert isinstance(transport, SimTransport)
        assert [r.result for r in transport.records] == [ResultCode.ABORTED_ESTOP]
        assert transport.robot.snapshot().odometer_distance_m < 0.25 * 0.5
