"""`CaptureSource`: OpenCV's VideoCapture on a background thread, with reconnection.

One spec opens any of three kinds (`CaptureKind`):

* DEVICE: a USB camera by index (``0``, ``"0"``) or device path (``/dev/video0``);
* STREAM: a URL — MJPEG over HTTP (the DCS-930L serves ``http://HOST/video.cgi``), RTSP, …;
* FILE: a video file; it ENDS at its last frame and is never reopened.

A worker thread owns the `cv2.VideoCapture`: it opens, reads and reopens; the caller's
``read(timeout_s)`` only waits on a condition variable, so a stalled camera cannot hold it
beyond `timeout_s`. Streams and files go through OpenCV's FFmpeg backend with its open and
read timeouts (`CAP_PROP_OPEN_TIMEOUT_MSEC`, `CAP_PROP_READ_TIMEOUT_MSEC`), so a silent stream
turns into a failed read — a loss — after `read_timeout_s`. (Device backends such as V4L2 take
no timeouts: a stalled USB camera gives TIMEOUT events and a growing last-frame age.)

Live kinds keep only the newest frame (older unread ones count as drops): the robot steers by
what the camera sees now. A file keeps every frame: the worker waits for the reader.

Reconnection: when the stream drops or will not open, attempt k (1, 2, …) waits
min(backoff_initial_s·2^(k−1), backoff_max_s) and reopens; the attempt count restarts once a
connection delivers a frame. With `max_reconnects` = n the source FAILS when n attempts in a
row found nothing (None: retry for ever; `reconnect=False`: fail at the first loss or failed
open). A first open that fails is retried the same way (an IP camera may boot after the PC).
"""

from __future__ import annotations

import math
import threading
import time
from collections import deque
from pathlib import Path
from typing import Any

import cv2

from floorpilot.io.frames import (
    TERMINAL_STATES,
    ContextMixin,
    Frame,
    FrameStatus,
    SourceEvent,
    SourceState,
    SourceStats,
    Tally,
    check_timeout_s,
    terminal_status,
)
from floorpilot.io.spec import CaptureKind, capture_kind, display_name

__all__ = ["CaptureSource"]

_FILE_QUEUE = 4  # frames a file source decodes ahead of its reader
_CLOSE_GRACE_S = 0.5  # close() waits this much beyond the longest blocking call
_MAX_DOUBLINGS = 60  # 2**60: beyond any backoff_max_s; keeps the power finite


class CaptureSource(ContextMixin):
    """Frames from `cv2.VideoCapture`, read on a worker thread, reconnected with backoff.

    State (under one lock): the source state and its detail, the reconnection attempt, the
    frames waiting to be read, the counters. The worker starts in the constructor, which
    therefore never blocks; until the first open finishes reads give TIMEOUT (state STARTING).
    """

    def __init__(
        self,
        spec: str | int,
        *,
        reconnect: bool = True,
        backoff_initial_s: float = 0.2,
        backoff_max_s: float = 5.0,
        max_reconnects: int | None = None,
        read_timeout_s: float = 2.0,
        open_timeout_s: float = 5.0,
        backend: int | None = None,
        name: str | None = None,
    ) -> None:
        if not (math.isfinite(backoff_initial_s) and backoff_initial_s > 0):
            raise ValueError(f"backoff_initial_s: {backoff_initial_s!r} must be > 0")
        if not (math.isfinite(backoff_max_s) and backoff_max_s >= backoff_initial_s):
            raise ValueError(f"backoff_max_s: {backoff_max_s!r} must be ≥ backoff_initial_s")
        if max_reconnects is not None and max_reconnects < 0:
            raise ValueError(f"max_reconnects: {max_reconnects!r} must be ≥ 0 or None")
        for label, value in (
            ("read_timeout_s", read_timeout_s),
            ("open_timeout_s", open_timeout_s),
        ):
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{label}: {value!r} must be > 0")
        self.kind = capture_kind(spec)
        self.spec: str | int = (
            int(spec) if isinstance(spec, str) and spec.strip().isdigit() else spec
        )
        self._name = name or display_name(spec)
        self.reconnect = reconnect
        self.backoff_initial_s = float(backoff_initial_s)
        self.backoff_max_s = float(backoff_max_s)
        self.max_reconnects = max_reconnects
        self.read_timeout_s = float(read_timeout_s)
        self.open_timeout_s = float(open_timeout_s)
        self.backend = backend
        self._cond = threading.Condition()
        self._queue: deque[Frame] = deque()
        self._state = SourceState.STARTING
        self._detail = f"opening {self._name}"
        self._attempt = 0
        self._retry_in_s: float | None = None
        self._version = 0  # bumped at every state change: a read reports a change once
        self._tally = Tally()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=f"capture {self._name}", daemon=True)
        self._thread.start()

    # ---- caller side ---------------------------------------------------------------------------
    @property
    def name(self) -> str:
        return self._name

    @property
    def state(self) -> SourceState:
        with self._cond:
            return self._state

    def read(self, timeout_s: float = 1.0) -> Frame | SourceEvent:
        """The next frame not yet read, or an event, within `timeout_s`.

        Queued frames come first (a file's last frames before its ENDED, a stream's last frame
        before its RECONNECTING; `Frame.timestamp_s` tells how old it is). Otherwise the read
        waits for a frame and returns early with an event when the source turns terminal or
        starts reconnecting during the wait; a read that begins while reconnecting waits for
        the reconnection up to `timeout_s`, then says RECONNECTING."""
        deadline = time.monotonic() + check_timeout_s(timeout_s)
        with self._cond:
            version = self._version
            while True:
                if self._state is SourceState.CLOSED:
                    return self._event(FrameStatus.CLOSED)
                if self._queue:
                    frame = self._queue.popleft()
                    self._tally.frames += 1
                    self._cond.notify_all()  # a file worker may wait for room
                    return frame
                state = self._state
                if state in TERMINAL_STATES:
                    return self._event(terminal_status(state))
                if state is SourceState.RECONNECTING and self._version != version:
                    return self._event(FrameStatus.RECONNECTING)
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    if state is SourceState.RECONNECTING:
                        return self._event(FrameStatus.RECONNECTING)
                    return self._event(FrameStatus.TIMEOUT, self._timeout_detail())
                self._cond.wait(remaining)

    def stats(self) -> SourceStats:
        with self._cond:
            return self._tally.snapshot(self._state, time.monotonic(), self._detail)

    def close(self, wait_s: float | None = None) -> None:
        """Stop the worker and release the capture. Waits for the worker up to `wait_s`
        (default: the longest blocking OpenCV call, plus a little); it finishes on its own if
        that is not enough."""
        with self._cond:
            if self._state is not SourceState.CLOSED:
                was = (
                    f" ({self._state.value}: {self._detail})"
                    if self._state in TERMINAL_STATES
                    else ""
                )
                self._state, self._detail = SourceState.CLOSED, f"{self._name} closed{was}"
                self._attempt, self._retry_in_s = 0, None
                self._version += 1
            self._stop.set()
            self._cond.notify_all()
        if wait_s is None:
            wait_s = max(self.open_timeout_s, self.read_timeout_s) + _CLOSE_GRACE_S
        if self._thread is not threading.current_thread():
            self._thread.join(check_timeout_s(wait_s))

    def _event(self, status: FrameStatus, detail: str | None = None) -> SourceEvent:
        return SourceEvent(
            status=status,
            source=self._name,
            state=self._state,
            timestamp_s=time.monotonic(),
            detail=self._detail if detail is None else detail,
            attempt=self._attempt,
            retry_in_s=self._retry_in_s,
        )

    def _timeout_detail(self) -> str:
        last = self._tally.last_capture_s
        if last is None:
            return f"no frame yet ({self._detail})"
        return f"no new frame for {time.monotonic() - last:.2f} s"

    # ---- worker side ---------------------------------------------------------------------------
    def _set_state_locked(
        self, state: SourceState, detail: str, attempt: int = 0, retry_in_s: float | None = None
    ) -> None:
        if self._state in TERMINAL_STATES:
            return  # closed (or finished) stays so
        self._state, self._detail = state, detail
        self._attempt, self._retry_in_s = attempt, retry_in_s
        self._version += 1
        self._cond.notify_all()

    def _set_state(
        self, state: SourceState, detail: str, attempt: int = 0, retry_in_s: float | None = None
    ) -> None:
        with self._cond:
            self._set_state_locked(state, detail, attempt, retry_in_s)

    def _run(self) -> None:
        try:
            self._loop()
        except Exception as exc:  # never die silently: a dead worker would look like a stall
            self._set_state(SourceState.FAILED, f"capture worker error: {exc!r}")

    def _loop(self) -> None:
        attempt = 0  # reconnection attempts in a row that found no frame
        opened_before = False
        while not self._stop.is_set():
            cap, why = self._open()
            if self._stop.is_set():
                if cap is not None:
                    cap.release()
                return
            if cap is not None:
                with self._cond:
                    if opened_before or attempt > 0:
                        self._tally.reconnects += 1
                    self._set_state_locked(SourceState.OK, f"reading {self._name}")
                opened_before = True
                try:
                    n, why = self._pump(cap)
                finally:
                    cap.release()
                if self._stop.is_set():
                    return
                if self.kind is CaptureKind.FILE:
                    self._set_state(SourceState.ENDED, f"end of {self._name} after {n} frame(s)")
                    return
                with self._cond:
                    self._tally.losses += 1
                if n > 0:
                    attempt = 0
                why = f"stream lost: {why}"
            elif self.kind is CaptureKind.FILE:
                self._set_state(SourceState.FAILED, why)
                return
            if not self.reconnect:
                self._set_state(SourceState.FAILED, f"{why}; reconnect is off")
                return
            if self.max_reconnects is not None and attempt >= self.max_reconnects:
                self._set_state(
                    SourceState.FAILED, f"{why}; gave up after {attempt} reconnection attempt(s)"
                )
                return
            attempt += 1
            wait_s = self.backoff_delay_s(attempt)
            self._set_state(
                SourceState.RECONNECTING,
                f"{why}; reconnection attempt {attempt} in {wait_s:.2f} s",
                attempt,
                wait_s,
            )
            if self._stop.wait(wait_s):
                return

    def backoff_delay_s(self, attempt: int) -> float:
        """The wait before reconnection attempt `attempt` (1, 2, …)."""
        doublings = min(max(attempt - 1, 0), _MAX_DOUBLINGS)
        return min(self.backoff_initial_s * 2.0**doublings, self.backoff_max_s)

    def _open(self) -> tuple[Any | None, str]:
        """An opened VideoCapture, or None and why not."""
        if self.kind is CaptureKind.FILE and not Path(str(self.spec)).is_file():
            return None, f"no such video file: {self._name}"
        if self.kind is CaptureKind.DEVICE:
            api = cv2.CAP_ANY if self.backend is None else self.backend
            params: list[int] = []  # device backends refuse timeout parameters
        else:
            api = cv2.CAP_FFMPEG if self.backend is None else self.backend
            params = [
                cv2.CAP_PROP_OPEN_TIMEOUT_MSEC,
                max(1, round(self.open_timeout_s * 1000)),
                cv2.CAP_PROP_READ_TIMEOUT_MSEC,
                max(1, round(self.read_timeout_s * 1000)),
            ]
        try:
            cap = cv2.VideoCapture(self.spec, api, params)
        except cv2.error as exc:
            return None, f"cannot open {self._name}: {exc}"
        if not cap.isOpened():
            cap.release()
            return None, f"cannot open {self._name}"
        return cap, ""

    def _pump(self, cap: Any) -> tuple[int, str]:
        """Read until the capture fails or the source stops: (frames read, why it ended)."""
        n = 0
        lossless = self.kind is CaptureKind.FILE
        while not self._stop.is_set():
            try:
                ok, image = cap.read()
            except cv2.error as exc:
                return n, f"read error: {exc}"
            now_s, wall_s = time.monotonic(), time.time()
            if not ok or image is None or image.size == 0:
                return n, "end of stream" if lossless else "read failed"
            if image.ndim == 2:
                image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
            with self._cond:
                while lossless and len(self._queue) >= _FILE_QUEUE and not self._stop.is_set():
                    self._cond.wait(0.5)
                if self._stop.is_set():
                    return n, "closed"
                if not lossless and self._queue:
                    self._queue.clear()  # keep the newest only
                    self._tally.drops += 1
                frame = Frame(image, self._tally.captured, now_s, wall_s, self._name)
                self._queue.append(frame)
                self._tally.captured += 1
                self._tally.last_capture_s = now_s
                self._cond.notify_all()
            n += 1
        return n, "closed"

    def __repr__(self) -> str:
        return f"CaptureSource({self._name!r}, kind={self.kind.value}, state={self.state.value})"
