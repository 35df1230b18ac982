"""The PC side of the link: the command queue and its reliable delivery, as a sans-IO machine.

`Sender` only sees bytes and the time, so the same object runs in a deterministic
simulation (`floorpilot.link.simulation`) and on real serial ports (`floorpilot.link.client`).
It numbers commands (tickets; 16-bit sequence numbers on the wire), keeps at most `window`
of them outstanding, retransmits on timeout with exponential backoff, declares the link DOWN
after `max_retries`, pauses while DOWN and resumes on the board's WELCOME without repeating
or skipping a command, sends emergency stops ahead of the queue, and reports events in
ticket order (`take_events`). See docs/protocol.md for the rules it follows.
"""

from __future__ import annotations

import numpy as np

from floorpilot.config import RobotConfig
from floorpilot.link import protocol as wire
from floorpilot.link.book import CommandBook, Counts, Entry, EstopPending, Handshake, Stage
from floorpilot.link.frame import Frame, FrameDecoder, FrameFault
from floorpilot.link.rtt import RttEstimator
from floorpilot.link.values import (
    Accepted,
    AllDone,
    BoardRestarted,
    CommandResult,
    EstopAcknowledged,
    Finished,
    LinkEvent,
    LinkHealth,
    LinkReason,
    LinkState,
    RefusalReason,
    SenderConfig,
    StateChanged,
    SubmitRefused,
    Ticket,
)
from floorpilot.navigation.commands import Command, CommandError, check_command

__all__ = ["Sender"]


_FROM_BOARD = (wire.Welcome, wire.Accept, wire.Done, wire.Failed, wire.Status, wire.EstopAck)


class Sender:
    """The PC's end of the link; see the module docstring."""

    def __init__(
        self,
        rng: np.random.Generator,
        *,
        config: SenderConfig | None = None,
        robot: RobotConfig | None = None,
        start_s: float = 0.0,
    ) -> None:
        self.config = cfg = config or SenderConfig()
        self.robot = robot
        self.pc_session = int(rng.integers(1, 2**32))
        self.board_session = 0
        self.state = LinkState.CONNECTING
        self._now = start_s
        self._decoder = FrameDecoder()
        self._out = bytearray()
        self._events: list[LinkEvent] = [StateChanged(self.state, LinkReason.STARTED, start_s)]
        self._book = CommandBook(cfg.first_ticket, cfg.queue_capacity)
        self._capacity = cfg.window
        self._hello = Handshake(next_s=start_s)
        self._estop_id = 0
        self._estop: EstopPending | None = None
        self._last_heard: float | None = None
        self._last_tx = -float("inf")
        self._rtt = RttEstimator(cfg.rto_initial_s, cfg.rto_min_s, cfg.rto_max_s)
        self._board: wire.Status | None = None
        self._busy = False  # something was submitted since the last AllDone
        self._n = Counts()
        self._hello.restart(start_s)

    # ---- the user's side ---------------------------------------------------------------------
    def submit(self, command: Command, now_s: float) -> Ticket | SubmitRefused:
        """Queue `command`; it is transmitted when the link is UP and the window has room."""
        if self.state is LinkState.CLOSED:
            return SubmitRefused(RefusalReason.CLOSED, "the link is closed")
        if self.robot is not None:
            try:
                check_command(command, self.robot)
            except CommandError as exc:
                return SubmitRefused(RefusalReason.OUT_OF_LIMITS, str(exc))
        try:
            opcode, value = wire.command_to_wire(command)
        except ValueError as exc:
            return SubmitRefused(RefusalReason.NOT_ENCODABLE, str(exc))
        if self._book.full:
            return SubmitRefused(
                RefusalReason.QUEUE_FULL, f"{len(self._book.queued)} commands already wait"
            )
        entry = self._book.add(command, opcode, value)
        self._n.submitted += 1
        self._busy = True
        return Ticket(entry.ticket, entry.seq, command)

    def emergency_stop(self, now_s: float) -> int:
        """Stop the robot ahead of everything queued; return the stop's id.

        Commands not yet transmitted end at once as CANCELLED; those on the board end with
        the board's report (ABORTED_ESTOP, or DONE if they finished first). New commands wait
        until the board acknowledges the stop, which is repeated until it does, in any state.
        """
        self._estop_id = self._estop_id % 0xFFFF + 1
        self._release(self._book.finish_queued(wire.ResultCode.CANCELLED, now_s), now_s)
        self._estop = EstopPending(self._estop_id, now_s, self._rtt.rto_s)
        return self._estop_id

    def close(self, now_s: float) -> None:
        """Close the link: every unfinished command ends as CLOSED."""
        if self.state is LinkState.CLOSED:
            return
        self._estop = None
        self._release(self._book.finish_transmitted(wire.ResultCode.CLOSED, now_s), now_s)
        self._release(self._book.finish_queued(wire.ResultCode.CLOSED, now_s), now_s)
        self._set_state(LinkState.CLOSED, LinkReason.CLOSED, now_s)

    def take_events(self) -> list[LinkEvent]:
        """The events since the last call, oldest first."""
        events, self._events = self._events, []
        return events

    @property
    def idle(self) -> bool:
        """Nothing queued, nothing outstanding, no emergency stop waiting."""
        return self._book.empty and self._estop is None

    # ---- I/O ---------------------------------------------------------------------------------
    def receive(self, data: bytes, now_s: float) -> None:
        """Take bytes from the wire."""
        self._now = now_s
        for item in self._decoder.feed(data):
            msg = wire.decode_message(item) if isinstance(item, Frame) else item
            if isinstance(msg, wire.MessageFault | FrameFault):
                self._n.frames_bad += 1
            elif not isinstance(msg, _FROM_BOARD):
                self._n.frames_foreign += 1  # a PC→board message: an echo or another PC
            else:
                self._handle(msg, now_s)

    def poll(self, now_s: float) -> bytes:
        """Run the timers; return the bytes to send now."""
        self._now = now_s
        cfg = self.config
        if self.state is LinkState.CLOSED:
            return b""
        if self._estop is not None and now_s >= self._estop.next_tx_s:
            self._send_estop(now_s)
        if self.state is LinkState.UP and now_s >= (self._last_heard or 0.0) + cfg.silence_down_s:
            self._go_down(LinkReason.SILENCE, now_s)
        if self.state is not LinkState.UP:
            if now_s >= self._hello.next_s:
                self._send_hello(now_s)
        else:
            for entry in list(self._book.transmitted.values()):
                if entry.timed and now_s >= entry.next_tx_s:
                    self._retransmit(entry, now_s)
                    if self.state is not LinkState.UP:
                        break
            while self._can_send_new():
                self._transmit_new(self._book.transmit_next(), now_s)
            if now_s >= self._last_tx + cfg.heartbeat_period_s:  # same sum as the deadline
                self._send(wire.Heartbeat(self.pc_session, self.board_session), now_s)
        out, self._out = bytes(self._out), bytearray()
        return out

    def next_deadline_s(self) -> float:
        """When `poll` must next run."""
        cfg = self.config
        if self.state is LinkState.CLOSED:
            return float("inf")
        times = [self._estop.next_tx_s] if self._estop is not None else []
        if self.state is not LinkState.UP:
            times.append(self._hello.next_s)
        else:
            times.append(self._last_tx + cfg.heartbeat_period_s)
            times.append((self._last_heard or 0.0) + cfg.silence_down_s)
            times.extend(e.next_tx_s for e in self._book.transmitted.values() if e.timed)
            if self._can_send_new():
                times.append(self._now)
        return min(times)

    def health(self, now_s: float) -> LinkHealth:
        """Link-health figures now."""
        board = self._board
        return LinkHealth(
            state=self.state,
            pc_session=self.pc_session,
            board_session=self.board_session,
            rtt_last_s=self._rtt.last_s,
            rtt_smoothed_s=self._rtt.smoothed_s,
            rto_s=self._rtt.rto_s,
            last_heard_age_s=None if self._last_heard is None else now_s - self._last_heard,
            queued=len(self._book.queued),
            outstanding=len(self._book.transmitted),
            board_state=board.state if board else None,
            board_rx_bad=board.rx_bad if board else 0,
            board_rx_dup=board.rx_dup if board else 0,
            **vars(self._n),
        )

    # ---- incoming ----------------------------------------------------------------------------
    def _handle(self, msg: wire.Message, now_s: float) -> None:
        if isinstance(msg, wire.Welcome):
            self._on_welcome(msg, now_s)
            return
        if msg.pc_session != self.pc_session:
            self._n.frames_foreign += 1
            if isinstance(msg, wire.Status) and self.state is LinkState.UP:
                self._resync(LinkReason.BOARD_UNSYNCED, now_s)  # e.g. the board restarted
            return
        if msg.board_session != self.board_session or self.board_session == 0:
            self._n.frames_foreign += 1  # a stale frame of an earlier board session
            return
        self._n.frames_received += 1
        self._last_heard = now_s
        if isinstance(msg, wire.Accept):
            entry = self._book.transmitted.get(self._book.ticket_of(msg.seq))
            if entry is not None and entry.stage is Stage.SENT and not entry.retransmitted:
                self._rtt.sample(now_s - entry.first_sent_s)
            elif entry is None or entry.stage is not Stage.SENT:
                self._n.duplicates_seen += 1
            self._progress(msg.expected_seq, None, now_s)
        elif isinstance(msg, wire.Done | wire.Failed):
            code = msg.reason if isinstance(msg, wire.Failed) else wire.ResultCode.DONE
            self._on_result(msg.seq, code, msg.duration_s, now_s)
        elif isinstance(msg, wire.Status):
            self._board = msg
            self._progress(msg.expected_seq, msg.unfinished_seq, now_s)
        elif (
            isinstance(msg, wire.EstopAck) and self._estop and msg.estop_id == self._estop.estop_id
        ):
            self._estop = None
            self._events.append(EstopAcknowledged(msg.estop_id, now_s))
            self._progress(msg.expected_seq, None, now_s)
            self._check_all_done(now_s)

    def _on_welcome(self, msg: wire.Welcome, now_s: float) -> None:
        awaiting = self.state in (LinkState.CONNECTING, LinkState.DOWN)
        if (
            not awaiting
            or msg.pc_session != self.pc_session
            or msg.hello_id != self._hello.hello_id
        ):
            self._n.frames_foreign += 1  # stale or not ours
            return
        self._n.frames_received += 1
        if (rtt_s := self._hello.round_trip_s(now_s)) is not None:
            self._rtt.sample(rtt_s)
        if self.board_session and msg.board_session != self.board_session:
            self._n.board_restarts += 1
            self._events.append(BoardRestarted(self.board_session, msg.board_session, now_s))
            self._release(
                self._book.finish_transmitted(wire.ResultCode.LOST_IN_RESET, now_s), now_s
            )
        elif self.board_session:
            self._n.reconnects += 1
        self.board_session = msg.board_session
        self._capacity = msg.capacity
        self._last_heard = now_s
        for entry in self._book.transmitted.values():
            entry.next_tx_s, entry.retries, entry.rto_s = now_s, 0, self._rtt.rto_s
        if self._estop is not None:
            self._estop.next_tx_s, self._estop.retries = now_s, 0
        self._set_state(LinkState.UP, LinkReason.WELCOMED, now_s)
        self._progress(msg.expected_seq, msg.unfinished_seq, now_s)
        self._check_all_done(now_s)

    def _progress(self, expected_seq: int, unfinished_seq: int | None, now_s: float) -> None:
        """The board accepted every seq before `expected_seq`, finished all before `unfinished`."""
        book = self._book
        accepted_below = book.ticket_of(expected_seq)
        finished_below = None if unfinished_seq is None else book.ticket_of(unfinished_seq)
        for entry in book.transmitted.values():
            if entry.ticket < accepted_below and entry.stage is Stage.SENT:
                self._accept(entry, now_s)
            if finished_below is not None and entry.ticket < finished_below:
                self._ask(entry, now_s)

    def _on_result(self, seq: int, code: wire.ResultCode, duration_s: float, now_s: float) -> None:
        ticket = self._book.ticket_of(seq)
        entry = self._book.transmitted.get(ticket)
        if entry is None:
            self._n.duplicates_seen += 1
            return
        for earlier in self._book.transmitted.values():  # the board works in order
            if earlier.ticket <= ticket and earlier.stage is Stage.SENT:
                self._accept(earlier, now_s)
            if earlier.ticket < ticket:
                self._ask(earlier, now_s)
        self._release(self._book.finish(entry, code, duration_s, now_s), now_s)

    def _accept(self, entry: Entry, now_s: float) -> None:
        entry.stage = Stage.ACCEPTED
        entry.retries = 0
        self._n.accepted += 1
        self._events.append(Accepted(entry.ticket, entry.command, now_s))

    def _ask(self, entry: Entry, now_s: float) -> None:
        if entry.stage is Stage.ACCEPTED and not entry.query:
            entry.query, entry.next_tx_s, entry.rto_s = True, now_s, self._rtt.rto_s

    def _release(self, results: list[CommandResult], now_s: float) -> None:
        for result in results:
            if result.ok:
                self._n.done += 1
            else:
                self._n.failed += 1
            self._events.append(Finished(result))
        self._check_all_done(now_s)

    def _check_all_done(self, now_s: float) -> None:
        if self._busy and self.idle and self.state is not LinkState.CLOSED:
            self._busy = False
            self._events.append(AllDone(self._book.last_released, now_s))

    # ---- outgoing ----------------------------------------------------------------------------
    def _can_send_new(self) -> bool:
        if self.state is not LinkState.UP or self._estop is not None:
            return False
        return self._book.window_open(min(self.config.window, self._capacity))

    def _transmit_new(self, entry: Entry, now_s: float) -> None:
        entry.stage, entry.first_sent_s = Stage.SENT, now_s
        entry.rto_s, entry.next_tx_s = self._rtt.rto_s, now_s + self._rtt.rto_s
        self._n.commands_sent += 1
        self._send_command(entry, now_s)

    def _retransmit(self, entry: Entry, now_s: float) -> None:
        entry.retries += 1
        if entry.retries > self.config.max_retries:
            self._go_down(LinkReason.RETRIES_EXHAUSTED, now_s)
            return
        entry.retransmitted = True
        if entry.query:
            self._n.result_queries += 1
        else:
            self._n.retransmissions += 1
        entry.rto_s = min(entry.rto_s * 2, self.config.rto_max_s)
        entry.next_tx_s = now_s + entry.rto_s
        self._send_command(entry, now_s)

    def _send_command(self, entry: Entry, now_s: float) -> None:
        p, b = self.pc_session, self.board_session
        msg = wire.CommandMsg(p, b, entry.seq, entry.opcode, entry.value)
        self._send(msg, now_s)

    def _send_estop(self, now_s: float) -> None:
        estop = self._estop
        assert estop is not None
        if estop.retries >= self.config.max_retries and self.state is LinkState.UP:
            self._go_down(LinkReason.RETRIES_EXHAUSTED, now_s)
        estop.retries += 1
        if estop.retries > 1:
            self._n.retransmissions += 1
        estop.rto_s = min(estop.rto_s * 2, self.config.rto_max_s, self.config.down_probe_s)
        estop.next_tx_s = now_s + estop.rto_s
        resume = self._book.first_new_ticket % wire.SEQ_MOD
        self._send(wire.Estop(self.pc_session, self.board_session, estop.estop_id, resume), now_s)

    def _send_hello(self, now_s: float) -> None:
        cfg, hello = self.config, self._hello
        if self.state is LinkState.CONNECTING and hello.tries >= cfg.max_retries:
            self._go_down(LinkReason.NO_ANSWER, now_s)
        first_new = self._book.first_new_ticket % wire.SEQ_MOD
        self._send(
            wire.Hello(self.pc_session, self.board_session, hello.hello_id, first_new), now_s
        )
        connecting = self.state is LinkState.CONNECTING
        hello.sent(now_s, cfg.hello_period_s if connecting else cfg.down_probe_s)

    def _send(self, msg: wire.Message, now_s: float) -> None:
        self._out += wire.encode_message(msg)
        self._n.frames_sent += 1
        self._last_tx = now_s

    # ---- state -------------------------------------------------------------------------------
    def _set_state(self, state: LinkState, reason: LinkReason, now_s: float) -> None:
        if state is not self.state:
            self.state = state
            self._events.append(StateChanged(state, reason, now_s))

    def _resync(self, reason: LinkReason, now_s: float) -> None:
        self._hello.restart(now_s)
        self._set_state(LinkState.CONNECTING, reason, now_s)

    def _go_down(self, reason: LinkReason, now_s: float) -> None:
        if self.state is LinkState.DOWN:
            return
        self._n.link_downs += 1
        self._hello.restart(now_s)
        self._set_state(LinkState.DOWN, reason, now_s)
