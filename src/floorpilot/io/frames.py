"""What every camera source hands out: a `Frame`, or a `SourceEvent` saying why there is none.

A source is read with ``read(timeout_s)``; it never raises for a camera problem and never
blocks longer than ``timeout_s`` (a live capture reads on its own thread). Either a frame comes
back, or an event whose `FrameStatus` names the reason: no frame in time, the stream is being
reconnected, a file was skipped, the source ended, failed, or was closed. A robot that loses
its camera sees RECONNECTING (and then FAILED, if reconnection is bounded) and stops.

Clocks: ``timestamp_s`` is `time.monotonic()` when the frame was received (compare it only
with other monotonic times of the same process); ``wall_time_s`` is `time.time()` then, for
logs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from types import TracebackType
from typing import Any, Protocol, Self, runtime_checkable

from numpy.typing import NDArray

__all__ = [
    "Frame",
    "FrameSource",
    "FrameStatus",
    "SourceEvent",
    "SourceState",
    "SourceStats",
]

U8 = NDArray[Any]  # BGR uint8 images; OpenCV's stubs type its results loosely


class SourceState(StrEnum):
    """Where a source stands (`FrameSource.stats().state`)."""

    STARTING = "starting"  # opening for the first time; no frame yet
    OK = "ok"  # open and delivering frames
    RECONNECTING = "reconnecting"  # the stream was lost or would not open; retrying with backoff
    ENDED = "ended"  # a finite source (video file, folder) has no more frames; terminal
    FAILED = "failed"  # cannot open, or gave up reconnecting; terminal
    CLOSED = "closed"  # close() was called; terminal


class FrameStatus(StrEnum):
    """Why a read gave no frame (the reason a `SourceEvent` carries)."""

    TIMEOUT = "timeout"  # no new frame within timeout_s, though the source is (still) open
    RECONNECTING = "reconnecting"  # the stream is lost; the source is trying to reopen it
    SKIPPED = "skipped"  # one item could not be decoded (a corrupt file); the next read goes on
    ENDED = "ended"  # the end of a finite source; every later read says ENDED again
    FAILED = "failed"  # the source cannot deliver frames any more; every later read says FAILED
    CLOSED = "closed"  # the source was closed


TERMINAL_STATES = frozenset({SourceState.ENDED, SourceState.FAILED, SourceState.CLOSED})
_TERMINAL_STATUS = {
    SourceState.ENDED: FrameStatus.ENDED,
    SourceState.FAILED: FrameStatus.FAILED,
    SourceState.CLOSED: FrameStatus.CLOSED,
}


def terminal_status(state: SourceState) -> FrameStatus:
    """The event status a terminal state answers every read with."""
    return _TERMINAL_STATUS[state]


@dataclass(frozen=True, eq=False)
class Frame:
    """One captured image.

    `image` is BGR uint8, shape (H, W, 3), owned by the receiver (a source never writes to an
    array it has handed out). `index` counts the frames the source captured, from 0 and across
    reconnections, so a gap means frames were dropped. `label` names the item within the source
    (the file name for a folder source; empty for streams)."""

    image: U8
    index: int
    timestamp_s: float  # time.monotonic() when the frame was received
    wall_time_s: float  # time.time() at the same moment
    source: str
    label: str = ""

    @property
    def size_px(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        h, w = self.image.shape[:2]
        return int(w), int(h)


@dataclass(frozen=True)
class SourceEvent:
    """A read that gave no frame, and why.

    `state` is the source's state when the event was made; `attempt` the reconnection attempt
    under way (0 when none) and `retry_in_s` the wait before it, when one is scheduled."""

    status: FrameStatus
    source: str
    state: SourceState
    timestamp_s: float  # time.monotonic() when the event was made
    detail: str = ""
    attempt: int = 0
    retry_in_s: float | None = None

    @property
    def terminal(self) -> bool:
        """True when no frame will ever come from this source again."""
        return self.status in (FrameStatus.ENDED, FrameStatus.FAILED, FrameStatus.CLOSED)


@dataclass(frozen=True)
class SourceStats:
    """Counters of a source since it was made.

    `frames` were delivered by read(); `drops` were captured but replaced by a newer frame
    before anyone read them (a live source keeps only the newest); `skipped` items could not
    be decoded; `losses` counts streams lost after opening and `reconnects` successful
    re-openings after a loss or a failed open. `last_frame_age_s` is the time since the last
    captured frame (None before the first)."""

    state: SourceState
    frames: int
    drops: int
    skipped: int
    losses: int
    reconnects: int
    last_frame_age_s: float | None
    detail: str = ""


@runtime_checkable
class FrameSource(Protocol):
    """A camera: a USB device, an IP stream, a video file, a folder, the simulator."""

    @property
    def name(self) -> str:
        """A display name (URLs without their credentials)."""
        ...

    def read(self, timeout_s: float = 1.0) -> Frame | SourceEvent:
        """The next frame, or an event saying why there is none; returns within `timeout_s`."""
        ...

    def stats(self) -> SourceStats:
        """Counters and state now."""
        ...

    def close(self) -> None:
        """Release the camera; later reads answer CLOSED. Closing twice is harmless."""
        ...

    def __enter__(self) -> Self: ...

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None: ...


def check_timeout_s(timeout_s: float) -> float:
    """`timeout_s` as a float, or ValueError when it is negative or not finite."""
    t = float(timeout_s)
    if not (math.isfinite(t) and t >= 0):
        raise ValueError(f"timeout_s: {timeout_s!r} must be a finite number ≥ 0")
    return t


class Tally:
    """The mutable counters behind `SourceStats` (guarded by the owner's lock, if any)."""

    def __init__(self) -> None:
        self.frames = 0
        self.drops = 0
        self.skipped = 0
        self.losses = 0
        self.reconnects = 0
        self.captured = 0  # frames captured (the next frame's index)
        self.last_capture_s: float | None = None

    def snapshot(self, state: SourceState, now_s: float, detail: str = "") -> SourceStats:
        age = None if self.last_capture_s is None else max(0.0, now_s - self.last_capture_s)
        return SourceStats(
            state=state,
            frames=self.frames,
            drops=self.drops,
            skipped=self.skipped,
            losses=self.losses,
            reconnects=self.reconnects,
            last_frame_age_s=age,
            detail=detail,
        )


class ContextMixin:
    """`with source:` closes the source on the way out."""

    def close(self) -> None:  # pragma: no cover - every source defines its own
        raise NotImplementedError

    def __enter__(self) -> Self:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
