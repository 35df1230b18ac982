"""The link's values: configuration, tickets, results, events, link health; the board's too.

All frozen; failures are values with a reason enum (`SubmitRefused`, `CommandResult.code`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum

from floorpilot.config import RobotConfig
from floorpilot.link.protocol import BoardState, ResultCode
from floorpilot.navigation.commands import Command

__all__ = [
    "Accepted",
    "AllDone",
    "BoardConfig",
    "BoardRestarted",
    "BoardSnapshot",
    "CommandResult",
    "EstopAcknowledged",
    "ExecutionRecord",
    "Finished",
    "LinkEvent",
    "LinkHealth",
    "LinkReason",
    "LinkState",
    "RefusalReason",
    "SenderConfig",
    "StateChanged",
    "SubmitRefused",
    "Ticket",
]


@dataclass(frozen=True)
class SenderConfig:
    """Timers and sizes of the PC side (defaults as in docs/protocol.md)."""

    window: int = 4  # commands transmitted and unfinished at most (also ≤ board capacity)
    queue_capacity: int = 256  # commands waiting to be transmitted at most
    heartbeat_period_s: float = 0.1  # a HEARTBEAT when nothing else was sent for this long
    rto_initial_s: float = 0.25  # retransmission timeout before any round trip is measured
    rto_min_s: float = 0.05
    rto_max_s: float = 2.0  # exponential backoff stops doubling here
    max_retries: int = 10  # retransmissions of one frame before the link is declared DOWN
    silence_down_s: float = 1.5  # DOWN when no frame of the board arrives for this long
    hello_period_s: float = 0.25  # HELLO repeat while connecting
    down_probe_s: float = 0.5  # HELLO repeat while DOWN
    first_ticket: int = 0  # first ticket (its low 16 bits are the first sequence number)

    def __post_init__(self) -> None:
        if not 1 <= self.window <= 255:
            raise ValueError(f"window: {self.window!r} must be in 1..255")
        if self.queue_capacity < 1 or self.max_retries < 1 or self.first_ticket < 0:
            raise ValueError("queue_capacity and max_retries must be ≥ 1, first_ticket ≥ 0")
        for name in (
            "heartbeat_period_s",
            "rto_initial_s",
            "rto_min_s",
            "rto_max_s",
            "silence_down_s",
            "hello_period_s",
            "down_probe_s",
        ):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: {value!r} must be finite and > 0")
        if not self.rto_min_s <= self.rto_initial_s <= self.rto_max_s:
            raise ValueError("need rto_min_s ≤ rto_initial_s ≤ rto_max_s")


class LinkState(StrEnum):
    """The PC's view of the link."""

    CONNECTING = "connecting"  # HELLO sent, waiting for WELCOME (first time or resync)
    UP = "up"  # commands flow
    DOWN = "down"  # gave up for now: commands paused, HELLO probes until the board answers
    CLOSED = "closed"  # closed by the user


class LinkReason(StrEnum):
    """Why the link state changed."""

    STARTED = "started"  # the sender was created
    WELCOMED = "welcomed"  # the board answered HELLO
    NO_ANSWER = "no_answer"  # HELLO unanswered max_retries times
    RETRIES_EXHAUSTED = "retries_exhausted"  # a frame went unacknowledged max_retries times
    SILENCE = "silence"  # nothing heard from the board for silence_down_s
    BOARD_UNSYNCED = "board_unsynced"  # the board does not know this session: resync
    CLOSED = "closed"  # close() was called


class RefusalReason(StrEnum):
    """Why `submit` did not take a command."""

    QUEUE_FULL = "queue_full"  # queue_capacity commands already wait
    OUT_OF_LIMITS = "out_of_limits"  # outside the robot's limits (check_command)
    NOT_ENCODABLE = "not_encodable"  # the value does not fit a finite float32
    CLOSED = "closed"  # the sender is closed


@dataclass(frozen=True)
class Ticket:
    """A submitted command: its ticket (unbounded) and wire sequence number (ticket mod 2¹⁶)."""

    ticket: int
    seq: int
    command: Command


@dataclass(frozen=True)
class SubmitRefused:
    """A command `submit` did not take."""

    reason: RefusalReason
    detail: str


@dataclass(frozen=True)
class CommandResult:
    """How one submitted command ended."""

    ticket: int
    seq: int
    command: Command
    code: ResultCode
    duration_s: float  # on the board, from start to end (0 when it never started)
    finished_at_s: float  # PC clock, when the PC learned it

    @property
    def ok(self) -> bool:
        return self.code is ResultCode.DONE


@dataclass(frozen=True)
class Accepted:
    """The board queued command `ticket` (events come in ticket order)."""

    ticket: int
    command: Command
    at_s: float


@dataclass(frozen=True)
class Finished:
    """Command `result.ticket` ended (events come in ticket order)."""

    result: CommandResult


@dataclass(frozen=True)
class StateChanged:
    state: LinkState
    reason: LinkReason
    at_s: float


@dataclass(frozen=True)
class EstopAcknowledged:
    """The board carried out emergency stop `estop_id`."""

    estop_id: int
    at_s: float


@dataclass(frozen=True)
class BoardRestarted:
    """The board answered with a new session: it restarted and lost its queue."""

    old_session: int
    new_session: int
    at_s: float


@dataclass(frozen=True)
class AllDone:
    """Every submitted command has finished; `last_ticket` was the last one."""

    last_ticket: int
    at_s: float


LinkEvent = Accepted | Finished | StateChanged | EstopAcknowledged | BoardRestarted | AllDone


@dataclass(frozen=True)
class LinkHealth:
    """Link-health figures at one instant."""

    state: LinkState
    pc_session: int
    board_session: int  # 0 until the first WELCOME
    rtt_last_s: float | None  # last round trip (COMMAND → ACCEPT, never retransmitted ones)
    rtt_smoothed_s: float | None  # smoothed round trip (RFC 6298 style)
    rto_s: float  # current retransmission timeout
    last_heard_age_s: float | None  # since the last frame of the board
    frames_sent: int
    frames_received: int  # valid frames of this link
    frames_bad: int  # CRC, COBS, length or version faults, unparseable messages
    frames_foreign: int  # valid frames of another session (stale or another peer)
    commands_sent: int  # first transmissions
    retransmissions: int  # command and estop frames sent again after a timeout
    result_queries: int  # duplicates sent to ask for a result whose report was lost
    duplicates_seen: int  # ACCEPT/DONE/FAILED for commands already accepted or finished
    submitted: int
    accepted: int
    done: int
    failed: int
    queued: int  # waiting to be transmitted
    outstanding: int  # transmitted and unfinished
    link_downs: int
    reconnects: int  # WELCOMEs after DOWN or resync
    board_restarts: int
    board_state: BoardState | None  # from the last STATUS
    board_rx_bad: int  # the board's decoder faults (from STATUS)
    board_rx_dup: int  # duplicate commands the board saw (from STATUS)


@dataclass(frozen=True)
class BoardConfig:
    """Timers and sizes of the board (defaults as in docs/protocol.md)."""

    watchdog_s: float = 0.5  # hold the motors after this long without a frame from the PC
    status_period_s: float = 0.1  # STATUS (the board's heartbeat) period
    capacity: int = 8  # commands accepted and unfinished at most (queue + running)
    history: int = 64  # finished results kept to answer duplicates (≥ capacity)
    poll_interval_s: float = 0.01  # driver poll period when the driver names no due time
    retired_sessions: int = 4  # ended PC sessions whose stale HELLOs are ignored

    def __post_init__(self) -> None:
        for name in ("watchdog_s", "status_period_s", "poll_interval_s"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name}: {value!r} must be finite and > 0")
        if not 1 <= self.capacity <= 255:
            raise ValueError(f"capacity: {self.capacity!r} must be in 1..255")
        if not self.capacity <= self.history <= 4096:
            raise ValueError(f"history: {self.history!r} must be in capacity..4096")

    @classmethod
    def from_robot(cls, robot: RobotConfig) -> BoardConfig:
        """Defaults with the robot's `watchdog_s`."""
        return cls(watchdog_s=robot.watchdog_s)


@dataclass(frozen=True)
class ExecutionRecord:
    """One command that reached the front of the queue: what ran, when, and how it ended."""

    seq: int
    pc_session: int
    opcode: int
    value: float
    command: Command | None  # None when the opcode or value was not understood
    result: ResultCode
    started_s: float  # board clock
    finished_s: float
    held_s: float  # time spent held by the watchdog


@dataclass(frozen=True)
class BoardSnapshot:
    """The board's state at one instant (for telemetry, logs and tests)."""

    board_session: int
    pc_session: int  # 0 while unsynced
    state: BoardState
    expected_seq: int
    unfinished_seq: int
    queue_len: int  # accepted and unfinished, including the running command
    running_seq: int | None
    last_heard_s: float | None  # last valid frame of the session
    hold_started_s: float | None  # when the watchdog last held the motors
    watchdog_holds: int
    estops: int
    sessions: int  # links opened (new PC sessions)
    rx_frames: int
    rx_bad: int  # decoder faults and unparseable frames
    rx_dup: int  # duplicate commands
    rx_foreign: int  # frames of another session
    tx_frames: int
    records: int
