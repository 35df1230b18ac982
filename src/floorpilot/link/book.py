"""The PC side's explicit state: the command book, the handshake, a pending stop, counters.

The command book holds every submitted command by ticket, from queued to its result.

Tickets are unbounded integers handed out in order; a command's wire sequence number is its
ticket modulo 2¹⁶, and `ticket_of` maps a sequence number back near the oldest unfinished
ticket. Results are released strictly in ticket order, whatever order they arrive in.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from enum import Enum

from floorpilot.link.protocol import SEQ_MOD, ResultCode, seq_diff
from floorpilot.link.values import CommandResult
from floorpilot.navigation.commands import Command

__all__ = ["CommandBook", "Counts", "Entry", "EstopPending", "Handshake", "Stage"]


class Stage(Enum):
    QUEUED = 0  # not transmitted yet
    SENT = 1  # transmitted, no ACCEPT yet: retransmit on timeout
    ACCEPTED = 2  # queued on the board; its result is awaited


@dataclass
class Entry:
    """One command and its transmission state."""

    ticket: int
    command: Command
    opcode: int
    value: float
    stage: Stage = Stage.QUEUED
    first_sent_s: float = 0.0
    next_tx_s: float = 0.0
    retries: int = 0
    rto_s: float = 0.0
    retransmitted: bool = False
    query: bool = False  # finished on the board but its report is missing: ask again

    @property
    def seq(self) -> int:
        return self.ticket % SEQ_MOD

    @property
    def timed(self) -> bool:
        """Whether a retransmission timer runs (waiting for ACCEPT, or asking for a result)."""
        return self.stage is Stage.SENT or self.query


class CommandBook:
    """Queued and transmitted-but-unfinished commands, and the in-order release of results."""

    def __init__(self, first_ticket: int, queue_capacity: int) -> None:
        self.queue_capacity = queue_capacity
        self.queued: deque[Entry] = deque()
        self.transmitted: dict[int, Entry] = {}  # unfinished, in ticket order
        self._next_ticket = self._release_next = first_ticket
        self._held: dict[int, CommandResult] = {}

    @property
    def full(self) -> bool:
        return len(self.queued) >= self.queue_capacity

    @property
    def empty(self) -> bool:
        """Nothing queued, nothing transmitted, no result held back."""
        return not self.queued and not self.transmitted and not self._held

    @property
    def first_new_ticket(self) -> int:
        """The first ticket not transmitted yet."""
        return self.queued[0].ticket if self.queued else self._next_ticket

    @property
    def last_released(self) -> int:
        return self._release_next - 1

    def add(self, command: Command, opcode: int, value: float) -> Entry:
        entry = Entry(self._next_ticket, command, opcode, value)
        self._next_ticket += 1
        self.queued.append(entry)
        return entry

    def ticket_of(self, seq: int) -> int:
        """The ticket a 16-bit seq stands for, near the oldest unfinished ticket."""
        ref = next(iter(self.transmitted)) if self.transmitted else self.first_new_ticket
        return ref + seq_diff(seq, ref % SEQ_MOD)

    def window_open(self, window: int) -> bool:
        """Whether the next queued command fits the window.

        The window spans tickets from the oldest unfinished one, so the board never runs
        more than `window` commands ahead of a result the PC still waits for.
        """
        if not self.queued:
            return False
        oldest = next(iter(self.transmitted)) if self.transmitted else self.queued[0].ticket
        return self.queued[0].ticket - oldest < window

    def transmit_next(self) -> Entry:
        entry = self.queued.popleft()
        self.transmitted[entry.ticket] = entry
        return entry

    def finish(
        self, entry: Entry, code: ResultCode, duration_s: float, now_s: float
    ) -> list[CommandResult]:
        """Record how `entry` ended; return the results now released, in ticket order."""
        self.transmitted.pop(entry.ticket, None)
        self._held[entry.ticket] = CommandResult(
            entry.ticket, entry.seq, entry.command, code, duration_s, now_s
        )
        released = []
        while self._release_next in self._held:
            released.append(self._held.pop(self._release_next))
            self._release_next += 1
        return released

    def finish_transmitted(self, code: ResultCode, now_s: float) -> list[CommandResult]:
        """End every transmitted, unfinished command with `code`."""
        released = []
        for entry in list(self.transmitted.values()):
            released += self.finish(entry, code, 0.0, now_s)
        return released

    def finish_queued(self, code: ResultCode, now_s: float) -> list[CommandResult]:
        """End every command not transmitted yet with `code`."""
        released = []
        while self.queued:
            released += self.finish(self.queued.popleft(), code, 0.0, now_s)
        return released


@dataclass
class Handshake:
    """The HELLO exchange in progress: its id (WELCOME must echo it), tries, next send."""

    hello_id: int = 0
    tries: int = 0
    first_s: float | None = None
    next_s: float = 0.0

    def restart(self, now_s: float) -> None:
        """A new exchange (a fresh id, so stale WELCOMEs of older ones are ignored)."""
        self.hello_id = (self.hello_id + 1) % SEQ_MOD
        self.tries, self.first_s, self.next_s = 0, None, now_s

    def sent(self, now_s: float, period_s: float) -> None:
        self.tries += 1
        if self.tries == 1:
            self.first_s = now_s
        self.next_s = now_s + period_s

    def round_trip_s(self, now_s: float) -> float | None:
        """HELLO → WELCOME time when HELLO went out once (Karn's rule), else None."""
        return now_s - self.first_s if self.tries == 1 and self.first_s is not None else None


@dataclass
class EstopPending:
    """An emergency stop sent until the board acknowledges it."""

    estop_id: int
    next_tx_s: float
    rto_s: float
    retries: int = 0


@dataclass
class Counts:
    """The counters of `LinkHealth`, by the same names."""

    frames_sent: int = 0
    frames_received: int = 0
    frames_bad: int = 0
    frames_foreign: int = 0
    commands_sent: int = 0
    retransmissions: int = 0
    result_queries: int = 0
    duplicates_seen: int = 0
    submitted: int = 0
    accepted: int = 0
    done: int = 0
    failed: int = 0
    link_downs: int = 0
    reconnects: int = 0
    board_restarts: int = 0
