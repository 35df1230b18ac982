"""Fault injection: a one-way channel that loses, duplicates, corrupts and reorders frames.

`FaultyChannel` takes the byte stream one side writes, cuts it into frames at the 0x00
delimiters and delivers each frame after a latency, unless it drops it; it may also deliver
a copy, flip one bit of it, or hold it back so that later frames overtake it. All randomness
comes from the `numpy.random.Generator` it is given, so a seed reproduces a run. It runs on
any clock: simulated time (`floorpilot.link.simulation`) or real time (a serial proxy).
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np

__all__ = ["ChannelStats", "FaultSpec", "FaultyChannel"]


@dataclass(frozen=True)
class FaultSpec:
    """Probabilities (per frame) and delays of one direction."""

    drop: float = 0.0  # frame lost
    duplicate: float = 0.0  # frame delivered twice (the copy with its own delay)
    corrupt: float = 0.0  # one random bit of the frame (delimiter included) flipped
    reorder: float = 0.0  # frame held back by up to reorder_delay_s extra
    latency_s: float = 0.005  # fixed one-way delay
    jitter_s: float = 0.001  # plus uniform [0, jitter_s)
    reorder_delay_s: float = 0.03

    def __post_init__(self) -> None:
        for name in ("drop", "duplicate", "corrupt", "reorder"):
            p = getattr(self, name)
            if not 0.0 <= p <= 1.0:
                raise ValueError(f"{name}: {p!r} must be a probability in [0, 1]")
        for name in ("latency_s", "jitter_s", "reorder_delay_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise ValueError(f"{name}: {v!r} must be finite and ≥ 0")


@dataclass(frozen=True)
class ChannelStats:
    """What the channel did so far."""

    frames_in: int
    dropped: int
    duplicated: int
    corrupted: int
    reordered: int
    delivered: int
    in_flight: int


class FaultyChannel:
    """One direction of a lossy link; see the module docstring."""

    def __init__(self, spec: FaultSpec, rng: np.random.Generator, *, blocked: bool = False):
        self.spec = spec
        self.blocked = blocked  # while True every frame is dropped (a blackout)
        self._rng = rng
        self._partial = bytearray()
        self._queue: list[tuple[float, int, bytes]] = []
        self._order = 0
        self._n = dict.fromkeys(
            ("in", "dropped", "duplicated", "corrupted", "reordered", "delivered"), 0
        )

    def send(self, data: bytes, now_s: float) -> None:
        """Put bytes on the channel at `now_s`."""
        if not data:
            return
        self._partial += data
        while True:
            end = self._partial.find(b"\x00")
            if end < 0:
                return
            frame = bytes(self._partial[: end + 1])
            del self._partial[: end + 1]
            self._frame(frame, now_s)

    def _frame(self, frame: bytes, now_s: float) -> None:
        spec, rng = self.spec, self._rng
        self._n["in"] += 1
        u = rng.random(5)  # always five draws: the stream does not depend on the outcome
        if self.blocked or u[0] < spec.drop:
            self._n["dropped"] += 1
            return
        if u[1] < spec.corrupt:
            self._n["corrupted"] += 1
            bit = int(rng.integers(0, len(frame) * 8))
            damaged = bytearray(frame)
            damaged[bit // 8] ^= 1 << (bit % 8)
            frame = bytes(damaged)
        copies = 2 if u[2] < spec.duplicate else 1
        self._n["duplicated"] += copies - 1
        for k in range(copies):
            delay = spec.latency_s + spec.jitter_s * float(rng.random())
            if (u[3] if k == 0 else u[4]) < spec.reorder:
                self._n["reordered"] += 1
                delay += spec.reorder_delay_s * float(rng.random())
            self._order += 1
            heapq.heappush(self._queue, (now_s + delay, self._order, frame))

    def receive(self, now_s: float) -> bytes:
        """The bytes that have arrived by `now_s`, in arrival order."""
        out = bytearray()
        while self._queue and self._queue[0][0] <= now_s:
            out += heapq.heappop(self._queue)[2]
            self._n["delivered"] += 1
        return bytes(out)

    def next_arrival_s(self) -> float:
        """When the next frame arrives (inf when none is in flight)."""
        return self._queue[0][0] if self._queue else math.inf

    def stats(self) -> ChannelStats:
        n = self._n
        return ChannelStats(
            n["in"],
            n["dropped"],
            n["duplicated"],
            n["corrupted"],
            n["reordered"],
            n["delivered"],
            len(self._queue),
        )
