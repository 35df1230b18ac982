"""The reference robot board: the robot side of the link, as a sans-IO state machine.

`BoardRuntime` only sees bytes and the time: `receive(data, now_s)` with what the transport
delivered, `poll(now_s)` for the bytes to send, `next_deadline_s()` for when to call `poll`
again. It accepts commands strictly in sequence order (buffering a few that arrive early),
executes them one at a time on a `MotorDriver`, deduplicates by sequence number and answers
duplicates again, holds the motors when the PC is silent for `watchdog_s`, carries out
emergency stops ahead of the queue and resynchronises on HELLO. docs/protocol.md is the spec.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from floorpilot.link.drivers import MotorDriver
from floorpilot.link.frame import Frame, FrameDecoder
from floorpilot.link.protocol import (
    Accept,
    BoardState,
    CommandMsg,
    Done,
    Estop,
    EstopAck,
    Failed,
    Heartbeat,
    Hello,
    Message,
    ResultCode,
    Status,
    Welcome,
    command_from_wire,
    decode_message,
    encode_message,
    seq_add,
    seq_diff,
)
from floorpilot.link.values import BoardConfig, BoardSnapshot, ExecutionRecord
from floorpilot.navigation.commands import Command

__all__ = ["BoardRuntime"]


@dataclass
class _Pending:
    seq: int
    opcode: int
    value: float


@dataclass
class _Current:
    pending: _Pending
    command: Command | None
    started_s: float
    held_s: float = 0.0
    hold_since_s: float | None = None


class BoardRuntime:
    """The robot side of the link; see the module docstring and docs/protocol.md."""

    def __init__(
        self,
        driver: MotorDriver,
        rng: np.random.Generator,
        *,
        config: BoardConfig | None = None,
        on_record: Callable[[ExecutionRecord], None] | None = None,
        start_s: float = 0.0,
    ) -> None:
        self.driver = driver
        self.config = config or BoardConfig()
        self.board_session = int(rng.integers(1, 2**32))
        self._on_record = on_record
        self._start_s = start_s
        self._decoder = FrameDecoder()
        self._out = bytearray()
        self._pc_session = 0
        self._retired: deque[int] = deque(maxlen=self.config.retired_sessions)
        self._expected = 0
        self._unfinished = 0
        self._queue: deque[_Pending] = deque()
        self._early: dict[int, _Pending] = {}
        self._history: dict[int, tuple[ResultCode, float]] = {}
        self._history_order: deque[int] = deque()
        self._current: _Current | None = None
        self._last_estop: int | None = None
        self._last_heard: float | None = None
        self._holding = False
        self._hold_started: float | None = None
        self._next_status = start_s
        self._now_s = start_s
        self._counts = dict.fromkeys(
            ("holds", "estops", "sessions", "rx", "bad", "dup", "foreign", "tx", "records"), 0
        )

    # ---- I/O ---------------------------------------------------------------------------------
    def receive(self, data: bytes, now_s: float) -> None:
        """Take bytes from the wire."""
        self._now_s = now_s
        for item in self._decoder.feed(data):
            if not isinstance(item, Frame):
                self._counts["bad"] += 1
                continue
            msg = decode_message(item)
            if not isinstance(msg, Hello | CommandMsg | Estop | Heartbeat):
                self._counts["bad"] += 1  # not a message, or one the board never receives
                continue
            self._counts["rx"] += 1
            self._handle(msg, now_s)

    def poll(self, now_s: float) -> bytes:
        """Run timers and the driver; return the bytes to send now."""
        self._now_s = now_s
        self._step_driver(now_s)
        heard = self._last_heard
        silent = heard is not None and now_s >= heard + self.config.watchdog_s  # as the deadline
        if self._pc_session and silent and not self._holding:
            self._hold(now_s)
        if not self._holding:
            self._start_next(now_s)
            self._drain()
        if now_s >= self._next_status:
            self._send(self._status())
            self._next_status = now_s + self.config.status_period_s
        out, self._out = bytes(self._out), bytearray()
        return out

    def next_deadline_s(self) -> float:
        """When `poll` must next run (status, watchdog, driver)."""
        times = [self._next_status]
        if self._pc_session and not self._holding and self._last_heard is not None:
            times.append(self._last_heard + self.config.watchdog_s)
        if self._current is not None:
            due = self.driver.due_s()
            times.append(due if due is not None else self._now_s + self.config.poll_interval_s)
        elif self._queue and not self._holding:
            times.append(self._now_s)  # a command waits to start: poll at once
        return min(times)

    def snapshot(self) -> BoardSnapshot:
        c = self._counts
        return BoardSnapshot(
            board_session=self.board_session,
            pc_session=self._pc_session,
            state=self._state(),
            expected_seq=self._expected,
            unfinished_seq=self._unfinished,
            queue_len=self._queue_len(),
            running_seq=self._current.pending.seq if self._current is not None else None,
            last_heard_s=self._last_heard,
            hold_started_s=self._hold_started,
            watchdog_holds=c["holds"],
            estops=c["estops"],
            sessions=c["sessions"],
            rx_frames=c["rx"],
            rx_bad=c["bad"],
            rx_dup=c["dup"],
            rx_foreign=c["foreign"],
            tx_frames=c["tx"],
            records=c["records"],
        )

    # ---- messages ----------------------------------------------------------------------------
    def _handle(self, msg: Message, now_s: float) -> None:
        if isinstance(msg, Hello):
            self._on_hello(msg, now_s)
            return
        linked = msg.pc_session == self._pc_session != 0
        if isinstance(msg, Estop):
            self._on_estop(msg, now_s, linked)
            return
        if not (linked and msg.board_session == self.board_session):
            self._counts["foreign"] += 1
            self._send(self._status())  # tell the sender it must HELLO
            return
        self._heard(now_s)
        if isinstance(msg, CommandMsg):
            self._on_command(msg)

    def _heard(self, now_s: float) -> None:
        self._last_heard = now_s
        if self._holding:
            self._holding = False
            if self._current is not None:
                cur = self._current
                if cur.hold_since_s is not None:
                    cur.held_s += now_s - cur.hold_since_s
                    cur.hold_since_s = None
                self.driver.resume(now_s)

    def _on_hello(self, msg: Hello, now_s: float) -> None:
        if msg.pc_session == 0 or msg.pc_session in self._retired:
            self._counts["foreign"] += 1
            return
        if msg.pc_session != self._pc_session:  # a new link: the old one's work is void
            self._abort_all(now_s, ResultCode.ABORTED_SESSION)
            if self._pc_session:
                self._retired.append(self._pc_session)
            self._pc_session = msg.pc_session
            self._expected = self._unfinished = msg.next_seq
            self._history.clear()
            self._history_order.clear()
            self._last_estop = None
            self._counts["sessions"] += 1
            self._last_heard = now_s  # the watchdog starts; a resuming HELLO does not feed it
        self._send(
            Welcome(
                self._pc_session,
                self.board_session,
                msg.hello_id,
                self._expected,
                self._unfinished,
                self.config.capacity,
                self._state(),
            )
        )

    def _on_command(self, msg: CommandMsg) -> None:
        ahead = seq_diff(msg.seq, self._expected)
        if ahead < 0:  # accepted before: answer again, never execute again
            self._counts["dup"] += 1
            self._send(Accept(self._pc_session, self.board_session, msg.seq, self._expected))
            if seq_diff(msg.seq, self._unfinished) < 0 and msg.seq in self._history:
                self._send_result(msg.seq, *self._history[msg.seq])
            return
        if ahead >= self.config.capacity:
            return  # beyond any window the sender may use: ignore
        if msg.seq in self._early:
            self._counts["dup"] += 1
            return
        self._early[msg.seq] = _Pending(msg.seq, msg.opcode, msg.value)
        self._drain()

    def _drain(self) -> None:
        """Accept the commands that arrived early, in order, as far as capacity allows."""
        last: int | None = None
        while self._expected in self._early and self._queue_len() < self.config.capacity:
            self._queue.append(self._early.pop(self._expected))
            last, self._expected = self._expected, seq_add(self._expected, 1)
        if last is not None:
            self._send(Accept(self._pc_session, self.board_session, last, self._expected))

    def _on_estop(self, msg: Estop, now_s: float, linked: bool) -> None:
        same = linked and msg.board_session == self.board_session
        if same:
            self._heard(now_s)
            if self._last_estop is not None and seq_diff(msg.estop_id, self._last_estop) <= 0:
                self._send(self._estop_ack(self._last_estop))  # a duplicate: answer only
                return
        self._counts["estops"] += 1
        self._step_driver(now_s)  # a command that just ended keeps its own result
        self._abort_all(now_s, ResultCode.ABORTED_ESTOP)
        if not same:
            return  # an unknown sender's stop still stops the robot, but changes nothing else
        gap = seq_diff(msg.resume_seq, self._expected)
        for k in range(min(max(gap, 0), self.config.history)):
            self._remember(seq_add(self._expected, k), ResultCode.ABORTED_ESTOP, 0.0)
        if gap > 0:
            self._expected = self._unfinished = msg.resume_seq
        self._last_estop = msg.estop_id
        self._send(self._estop_ack(msg.estop_id))

    def _estop_ack(self, estop_id: int) -> EstopAck:
        return EstopAck(self._pc_session, self.board_session, estop_id, self._expected)

    # ---- execution ---------------------------------------------------------------------------
    def _start_next(self, now_s: float) -> None:
        while self._current is None and self._queue:
            pending = self._queue.popleft()
            command = command_from_wire(pending.opcode, pending.value)
            if isinstance(command, ResultCode):
                self._finish(_Current(pending, None, now_s), command, now_s)
                continue
            self._current = _Current(pending, command, now_s)
            refused = self.driver.start(command, now_s)
            if refused is not None:
                self._finish(self._current, refused, now_s)
            else:
                self._step_driver(now_s)  # zero-length commands end at once

    def _step_driver(self, now_s: float) -> None:
        if self._current is not None:
            result = self.driver.poll(now_s)
            if result is not None:
                self._finish(self._current, result, now_s)

    def _finish(self, cur: _Current, result: ResultCode, now_s: float) -> None:
        self._current = None
        if cur.hold_since_s is not None:
            cur.held_s += now_s - cur.hold_since_s
        seq = cur.pending.seq
        self._unfinished = seq_add(seq, 1)
        self._remember(seq, result, now_s - cur.started_s)
        self._send_result(seq, result, now_s - cur.started_s)
        self._counts["records"] += 1
        if self._on_record is not None:
            p = cur.pending
            self._on_record(
                ExecutionRecord(
                    seq=seq,
                    pc_session=self._pc_session,
                    opcode=p.opcode,
                    value=p.value,
                    command=cur.command,
                    result=result,
                    started_s=cur.started_s,
                    finished_s=now_s,
                    held_s=cur.held_s,
                )
            )

    def _hold(self, now_s: float) -> None:
        self._step_driver(now_s)
        # the driver first carries out the part done so far, so that a snapshot (read from
        # another thread) never shows HOLD with the robot still before that part
        self.driver.hold(now_s)
        self._holding = True
        self._hold_started = now_s
        self._counts["holds"] += 1
        if self._current is not None:
            self._current.hold_since_s = now_s

    def _abort_all(self, now_s: float, reason: ResultCode) -> None:
        """Stop the motors; fail the running command and discard the queue with `reason`."""
        self.driver.stop(now_s)
        self._holding = False
        if self._current is not None:
            self._finish(self._current, reason, now_s)
        for pending in self._queue:  # accepted, never started: not executed, not logged
            self._remember(pending.seq, reason, 0.0)
            self._send_result(pending.seq, reason, 0.0)
        self._queue.clear()
        self._early.clear()  # arrived early, never accepted
        self._unfinished = self._expected

    def _remember(self, seq: int, result: ResultCode, duration_s: float) -> None:
        if seq not in self._history:
            self._history_order.append(seq)
        self._history[seq] = (result, duration_s)
        while len(self._history_order) > self.config.history:
            del self._history[self._history_order.popleft()]

    # ---- outgoing ----------------------------------------------------------------------------
    def _send_result(self, seq: int, result: ResultCode, duration_s: float) -> None:
        p, b = self._pc_session, self.board_session
        if result is ResultCode.DONE:
            self._send(Done(p, b, seq, duration_s))
        else:
            self._send(Failed(p, b, seq, result, duration_s))

    def _send(self, msg: Message) -> None:
        if self._pc_session == 0 and not isinstance(msg, Status):
            return
        self._out += encode_message(msg)
        self._counts["tx"] += 1

    def _queue_len(self) -> int:
        return len(self._queue) + (self._current is not None)

    def _state(self) -> BoardState:
        if not self._pc_session:
            return BoardState.UNSYNCED
        if self._holding:
            return BoardState.HOLD
        return BoardState.EXECUTING if self._queue_len() else BoardState.READY

    def _status(self) -> Status:
        c = self._counts
        return Status(
            self._pc_session,
            self.board_session,
            self._state(),
            self._expected,
            self._unfinished,
            self._queue_len(),
            c["bad"] & 0xFFFF,
            c["dup"] & 0xFFFF,
            int(max(self._now_s - self._start_s, 0.0) * 1000) & 0xFFFFFFFF,
        )
