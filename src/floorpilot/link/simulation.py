"""Deterministic link simulation: a sender and a board over two faulty channels, in sim time.

Both ends are sans-IO `Endpoint`s, so a discrete-event loop can drive them: it jumps the
clock to the next thing that happens (a timer of either end or a frame arriving), delivers,
and polls. Nothing sleeps; a seeded run is reproducible bit for bit. Replace `pc` or `board`
between steps to restart a side (frames in flight stay on the channels, as on a real wire);
set `pc_silent` to let the PC go quiet (it is no longer polled and its frames are lost).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Protocol

from floorpilot.link.channel import FaultyChannel

__all__ = ["Endpoint", "LinkSimulation", "SimulationStalledError"]


class Endpoint(Protocol):
    """A sans-IO end of the link (`Sender`, `BoardRuntime`)."""

    def receive(self, data: bytes, now_s: float) -> None: ...

    def poll(self, now_s: float) -> bytes: ...

    def next_deadline_s(self) -> float: ...


class SimulationStalledError(RuntimeError):
    """The simulation made no progress in time (an endpoint asks to be polled forever)."""


class LinkSimulation:
    """Drive `pc` and `board` over `up` (PC → board) and `down` (board → PC) channels."""

    _MAX_SAME_TIME_STEPS = 10_000

    def __init__(
        self,
        pc: Endpoint,
        board: Endpoint,
        up: FaultyChannel,
        down: FaultyChannel,
        *,
        start_s: float = 0.0,
        after_step: Callable[[LinkSimulation], None] | None = None,
    ) -> None:
        self.pc = pc
        self.board = board
        self.up = up
        self.down = down
        self.now_s = start_s
        self.pc_silent = False
        self.steps = 0
        self.after_step = after_step
        self._same = 0

    def step(self, limit_s: float = math.inf) -> None:
        """Advance to the next event (at most to `limit_s`) and handle it."""
        times = [self.board.next_deadline_s(), self.up.next_arrival_s(), self.down.next_arrival_s()]
        if not self.pc_silent:
            times.append(self.pc.next_deadline_s())
        t = max(min(*times, limit_s), self.now_s)
        if t == self.now_s:
            self._same += 1
            if self._same > self._MAX_SAME_TIME_STEPS:
                raise SimulationStalledError(f"no progress at t = {t:.6f} s")
        else:
            self._same = 0
        self.now_s = now = t
        self.steps += 1
        self.board.receive(self.up.receive(now), now)
        arrived = self.down.receive(now)
        if not self.pc_silent:
            self.pc.receive(arrived, now)
            self.up.send(self.pc.poll(now), now)
        self.down.send(self.board.poll(now), now)
        if self.after_step is not None:
            self.after_step(self)

    def run_until(self, done: Callable[[], bool], *, timeout_s: float) -> bool:
        """Step until `done()` or `timeout_s` of simulated time pass; return `done()`."""
        end_s = self.now_s + timeout_s
        while not done():
            if self.now_s >= end_s:
                return False
            self.step(end_s)
        return True

    def run_for(self, duration_s: float) -> None:
        """Step through `duration_s` of simulated time."""
        end_s = self.now_s + duration_s
        while self.now_s < end_s:
            self.step(end_s)
