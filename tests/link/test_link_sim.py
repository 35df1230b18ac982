"""Sender and board together in simulated time: order, window, retries, safety, resync."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from floorpilot.config import RobotConfig
from floorpilot.link import (
    Accepted,
    AllDone,
    BoardConfig,
    BoardRestarted,
    BoardRuntime,
    BoardState,
    EstopAcknowledged,
    FaultSpec,
    Frame,
    FrameDecoder,
    LinkReason,
    LinkState,
    RefusalReason,
    ResultCode,
    Sender,
    SenderConfig,
    SimDriver,
    StateChanged,
    SubmitRefused,
    Ticket,
    decode_message,
)
from floorpilot.link import protocol as wire
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose

LOSSY = FaultSpec(drop=0.1, duplicate=0.05, corrupt=0.05, reorder=0.1)


def on_wire(command):
    """The command as the board gets it (values rounded to float32)."""
    return wire.command_from_wire(*wire.command_to_wire(command))


def submit_all(rig, commands):
    tickets = [rig.sender.submit(c, rig.sim.now_s) for c in commands]
    assert all(isinstance(t, Ticket) for t in tickets)
    return tickets


def tap(channel):
    """Record (time, message) of every frame put on `channel`; returns the list."""
    seen, decoder, send = [], FrameDecoder(), channel.send

    def recording_send(data, now_s):
        for item in decoder.feed(data):
            if isinstance(item, Frame):
                seen.append((now_s, decode_message(item), item))
        send(data, now_s)

    channel.send = recording_send
    return seen


def test_commands_run_in_order_with_events_in_order(make_rig):
    rig = make_rig()
    commands = [Move(0.1), Rotate(0.3), Pan(0.2), Stop(), Move(-0.1)] * 4
    submit_all(rig, commands)
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=30)
    assert [r.command for r in rig.records] == [on_wire(c) for c in commands]
    assert [r.seq for r in rig.records] == list(range(len(commands)))
    kinds = [type(e) for e in rig.events if not isinstance(e, StateChanged)]
    accepted = [e.ticket for e in rig.events if isinstance(e, Accepted)]
    finished = [r.ticket for r in rig.results()]
    assert accepted == finished == list(range(len(commands)))
    assert kinds[-1] is AllDone
    assert all(r.ok for r in rig.results())
    assert rig.robot.snapshot().odometer_distance_m == pytest.approx(0.8)


def test_window_bounds_commands_ahead_of_the_oldest_unfinished(make_rig):
    rig = make_rig(LOSSY, LOSSY, seed=3, sender=SenderConfig(window=2))
    worst = []
    rig.sim.after_step = lambda sim: (rig.collect(sim), worst.append(rig.board.snapshot()))
    submit_all(rig, [Move(0.01)] * 60)
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=120)
    assert max(s.queue_len for s in worst) <= 2
    assert [r.seq for r in rig.records] == list(range(60))


def test_retransmission_backs_off_then_declares_down_then_resumes(make_rig):
    cfg = SenderConfig(max_retries=6, rto_max_s=0.8)
    rig = make_rig(sender=cfg)
    rig.connect()
    frames = tap(rig.sim.up)
    rig.sim.up.blocked = True  # PC → board lost; the board still talks
    (_ticket,) = submit_all(rig, [Move(0.1)])
    assert rig.sim.run_until(lambda: rig.sender.state is LinkState.DOWN, timeout_s=30)
    sent = [t for t, m, _ in frames if isinstance(m, wire.CommandMsg)]
    gaps = np.diff(sent)
    rto = rig.sender.health(rig.sim.now_s).rto_s
    assert len(sent) == 7  # first transmission + max_retries
    assert list(gaps) == pytest.approx([min(rto * 2**k, 0.8) for k in range(6)], rel=1e-6)
    down = [e for e in rig.events if isinstance(e, StateChanged) and e.state is LinkState.DOWN]
    assert down[-1].reason is LinkReason.RETRIES_EXHAUSTED
    rig.sim.up.blocked = False
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=10)
    assert [r.code for r in rig.results()] == [ResultCode.DONE]
    assert len(rig.records) == 1
    assert rig.sender.health(rig.sim.now_s).reconnects == 1


def test_link_loss_holds_the_robot_and_resumes_without_repeat_or_skip(make_rig):
    rig = make_rig(LOSSY, LOSSY, seed=5)
    commands = [Move(0.05 + 0.01 * (i % 3)) for i in range(30)]
    submit_all(rig, commands)
    rig.sim.run_for(2.0)
    executed_before = len(rig.records)
    rig.sim.up.blocked = rig.sim.down.blocked = True
    rig.sim.run_for(3.0)  # longer than the watchdog and than silence_down_s
    assert rig.board.snapshot().state is BoardState.HOLD
    assert rig.sender.state is LinkState.DOWN
    assert len(rig.records) <= executed_before + 1  # at most the one that was running ends
    rig.sim.up.blocked = rig.sim.down.blocked = False
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=60)
    assert [r.seq for r in rig.records] == list(range(30))
    assert [r.code for r in rig.results()] == [ResultCode.DONE] * 30
    assert any(r.held_s > 2.0 for r in rig.records)  # the held command finished afterwards
    total = sum(c.distance_m for c in commands)
    assert rig.robot.snapshot().believed_pose.x_m == pytest.approx(total, rel=1e-6)


def test_watchdog_holds_the_motors_within_watchdog_s_of_silence(make_rig):
    rig = make_rig(board=BoardConfig(watchdog_s=0.5))
    submit_all(rig, [Move(2.0)])  # 8 s at 0.25 m/s
    rig.sim.run_for(1.0)
    rig.sim.pc_silent = True
    rig.sim.run_for(1.0)
    snap = rig.board.snapshot()
    assert snap.state is BoardState.HOLD
    assert snap.hold_started_s is not None
    delay_s = snap.hold_started_s - snap.last_heard_s
    assert 0.5 - 1e-9 <= delay_s <= 0.5 + 1e-9
    pose = rig.robot.snapshot().true_pose
    moved = rig.robot.snapshot().believed_pose.x_m
    assert 0.25 * 1.0 < moved < 0.25 * 1.6  # stopped about 1.1–1.5 s into the move
    rig.sim.run_for(3.0)
    assert rig.robot.snapshot().true_pose == pose  # nothing moves while held


def test_estop_overtakes_a_full_queue(make_rig):
    rig = make_rig(LOSSY, LOSSY, seed=11, sender=SenderConfig(window=4, queue_capacity=5))
    rig.connect()
    taken = []
    while isinstance(t := rig.sender.submit(Move(2.0), rig.sim.now_s), Ticket):
        taken.append(t)
        rig.sim.run_for(0.02)
    assert isinstance(t, SubmitRefused)
    assert t.reason is RefusalReason.QUEUE_FULL
    rig.sim.run_for(1.0)
    assert rig.board.snapshot().queue_len == 4  # the board's queue is full too
    t_stop = rig.sim.now_s
    rig.sender.emergency_stop(t_stop)
    assert rig.sim.run_until(
        lambda: any(isinstance(e, EstopAcknowledged) for e in rig.events), timeout_s=5
    )
    (aborted,) = rig.records
    assert aborted.result is ResultCode.ABORTED_ESTOP
    assert aborted.finished_s - t_stop < 0.5  # stopped at the first ESTOP that got through
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=10)
    codes = [r.code for r in rig.results()]
    assert codes == [ResultCode.ABORTED_ESTOP] * 4 + [ResultCode.CANCELLED] * (len(taken) - 4)
    after = rig.sender.submit(Move(0.1), rig.sim.now_s)
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=10)
    assert rig.results()[-1].ticket == after.ticket
    assert rig.results()[-1].ok
    assert len(rig.records) == 2


def test_a_stale_duplicate_estop_does_nothing(make_rig):
    rig = make_rig()
    frames = tap(rig.sim.up)
    rig.connect()
    rig.sender.emergency_stop(rig.sim.now_s)
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=5)
    submit_all(rig, [Move(0.5)])
    rig.sim.run_for(0.5)
    stale = next(item for _, m, item in frames if isinstance(m, wire.Estop))
    from floorpilot.link.frame import encode_frame

    rig.sim.up.send(encode_frame(stale.type, stale.body), rig.sim.now_s)
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=10)
    assert [r.result for r in rig.records] == [ResultCode.DONE]


def _assert_each_ticket_once(rig, n):
    results = rig.results()
    assert [r.ticket for r in results] == list(range(n))
    return {r.ticket: r.code for r in results}


def test_board_restart_resyncs_without_repeat_or_skip(make_rig):
    rig = make_rig(LOSSY, LOSSY, seed=21)
    commands = [Move(0.02 + 0.001 * i) for i in range(40)]
    submit_all(rig, commands)
    rig.sim.run_for(1.5)
    old_records = list(rig.records)
    rig.new_board(seed=99)  # power cycle: a new session, nothing remembered
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=60)
    codes = _assert_each_ticket_once(rig, 40)
    assert any(isinstance(e, BoardRestarted) for e in rig.events)
    lost = [t for t, c in codes.items() if c is ResultCode.LOST_IN_RESET]
    done = [t for t, c in codes.items() if c is ResultCode.DONE]
    assert 0 < len(lost) <= 4
    assert len(lost) + len(done) == 40
    new_records = rig.records[len(old_records) :]
    executed = [r.seq for r in rig.records]
    assert len(executed) == len(set(executed))  # never twice, across both boards
    assert set(done) <= set(executed)  # DONE means executed (once)
    assert [r.seq for r in new_records] == sorted(t for t in done if t > max(lost))
    assert all(t < min(lost) for t in (r.seq for r in old_records))


def test_pc_restart_resyncs_and_stale_frames_of_the_old_pc_do_nothing(make_rig):
    rig = make_rig(LOSSY, LOSSY, seed=31)
    frames = tap(rig.sim.up)
    old_session = rig.sender.pc_session
    submit_all(rig, [Move(0.05)] * 20)
    rig.sim.run_for(1.0)
    rig.new_sender(seed=77)
    new = submit_all(rig, [Rotate(0.01 * (i + 1)) for i in range(10)])
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=60)
    results = [e.result for e in rig.sender.take_events() if hasattr(e, "result")]
    assert results == []  # all were collected by the rig
    new_results = [r for r in rig.results() if r.command in {t.command for t in new}]
    assert [r.code for r in new_results] == [ResultCode.DONE] * 10
    new_records = [r for r in rig.records if r.pc_session == rig.sender.pc_session]
    assert [r.command for r in new_records] == [on_wire(t.command) for t in new]
    first_new = rig.records.index(new_records[0])
    assert all(r.pc_session != old_session for r in rig.records[first_new:])
    # replay the old PC's HELLO and commands: the retired session is ignored
    for _, m, _item in list(frames):
        if isinstance(m, wire.Hello | wire.CommandMsg) and m.pc_session == old_session:
            rig.sim.up.send(wire.encode_message(m), rig.sim.now_s)
    rig.sim.run_for(2.0)
    assert rig.board.snapshot().pc_session == rig.sender.pc_session
    assert len(rig.records) == first_new + 10


def test_board_deduplicates_and_answers_duplicates_again():
    robot = SimRobot(RobotConfig(), Pose(0, 0), np.random.default_rng(0))
    board = BoardRuntime(SimDriver(robot), np.random.default_rng(1))
    out = FrameDecoder()

    def send(msg, now):
        board.receive(wire.encode_message(msg), now)
        return [decode_message(f) for f in out.feed(board.poll(now)) if isinstance(f, Frame)]

    p, b = 5, board.board_session
    welcome = send(wire.Hello(p, 0, 1, 100), 0.0)
    assert any(isinstance(m, wire.Welcome) and m.expected_seq == 100 for m in welcome)
    cmd = wire.CommandMsg(p, b, 100, wire.Opcode.ROTATE, 0.5)
    assert any(isinstance(m, wire.Accept) and m.expected_seq == 101 for m in send(cmd, 0.01))
    again = send(cmd, 0.02)
    assert [type(m) for m in again if not isinstance(m, wire.Status)] == [wire.Accept]
    later = send(cmd, 2.0)
    assert {type(m) for m in later} >= {wire.Accept, wire.Done}
    assert robot.snapshot().odometer_rotation_rad == pytest.approx(0.5)  # once
    assert board.snapshot().rx_dup == 2


def test_board_fails_unknown_and_out_of_limit_commands_in_order():
    robot = SimRobot(RobotConfig(), Pose(0, 0), np.random.default_rng(0))
    records = []
    board = BoardRuntime(SimDriver(robot), np.random.default_rng(1), on_record=records.append)
    board.receive(wire.encode_message(wire.Hello(5, 0, 1, 0)), 0.0)
    b = board.board_session
    for seq, (op, value) in enumerate([(9, 1.0), (wire.Opcode.MOVE, 99.0), (4, 0.0)]):
        board.receive(wire.encode_message(wire.CommandMsg(5, b, seq, op, value)), 0.01)
    board.poll(0.02)
    assert [r.result for r in records] == [
        ResultCode.REFUSED_UNKNOWN,
        ResultCode.REFUSED_LIMIT,
        ResultCode.DONE,
    ]


def test_submit_refusals_and_close():
    config = SenderConfig(queue_capacity=1)
    sender = Sender(np.random.default_rng(0), robot=RobotConfig(), config=config)
    assert sender.submit(Rotate(4.0), 0).reason is RefusalReason.OUT_OF_LIMITS
    assert sender.submit(Move(math.nan), 0).reason is RefusalReason.OUT_OF_LIMITS
    assert Sender(np.random.default_rng(0)).submit(Move(1e39), 0).reason is (
        RefusalReason.NOT_ENCODABLE
    )
    assert isinstance(sender.submit(Move(1.0), 0), Ticket)
    assert sender.submit(Move(1.0), 0).reason is RefusalReason.QUEUE_FULL
    sender.close(1.0)
    assert sender.submit(Move(1.0), 0).reason is RefusalReason.CLOSED
    finished = [e.result.code for e in sender.take_events() if hasattr(e, "result")]
    assert finished == [ResultCode.CLOSED]
    health = sender.health(1.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        health.state = LinkState.UP  # type: ignore[misc]


def test_connect_gives_up_after_max_retries_when_nobody_answers(make_rig):
    rig = make_rig(sender=SenderConfig(max_retries=4, hello_period_s=0.1))
    rig.sim.up.blocked = True
    assert rig.sim.run_until(lambda: rig.sender.state is LinkState.DOWN, timeout_s=5)
    assert rig.events[-1].reason is LinkReason.NO_ANSWER
    rig.sim.up.blocked = False
    rig.connect(timeout_s=2)


def test_a_pc_that_cannot_hear_the_board_does_not_keep_it_running(make_rig):
    rig = make_rig()
    submit_all(rig, [Move(2.0)])  # 8 s
    rig.sim.run_for(0.5)
    rig.sim.down.blocked = True  # board → PC lost: the PC goes DOWN and only probes
    rig.sim.run_for(4.0)
    assert rig.sender.state is LinkState.DOWN
    assert rig.board.snapshot().state is BoardState.HOLD  # HELLO probes do not feed it
    rig.sim.down.blocked = False
    assert rig.sim.run_until(lambda: rig.sender.idle, timeout_s=20)
    assert [r.result for r in rig.records] == [ResultCode.DONE]
    assert rig.records[0].held_s > 2.0
