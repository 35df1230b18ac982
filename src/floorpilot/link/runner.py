"""Run a sans-IO endpoint (`Sender`, `BoardRuntime`) on a byte transport with a real thread.

One thread reads the transport, feeds the endpoint, polls it and writes what it returns,
waking at the endpoint's next deadline. Other threads talk to the endpoint through `call`,
which runs under the same lock and sends at once whatever the call produced. A transport
error (a serial adapter unplugged) is recorded and the transport reopened every
`reopen_s`; the endpoint meanwhile keeps its timers, so the sender goes DOWN and resumes.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Generic, Protocol, TypeVar

from floorpilot.link.simulation import Endpoint

__all__ = ["ByteStream", "LinkThread"]

E = TypeVar("E", bound=Endpoint)
T = TypeVar("T")


class ByteStream(Protocol):
    """What the thread needs of a transport (see `floorpilot.link.transport.Transport`)."""

    def read(self, max_wait_s: float) -> bytes: ...

    def write(self, data: bytes) -> None: ...

    def reopen(self) -> None: ...


class LinkThread(Generic[E]):
    """Drive `endpoint` over `stream` in a daemon thread until `close`."""

    def __init__(
        self,
        endpoint: E,
        stream: ByteStream,
        *,
        clock: Callable[[], float] = time.monotonic,
        name: str = "floorpilot-link",
        max_wait_s: float = 0.02,
        reopen_s: float = 0.5,
        after_cycle: Callable[[E, float], None] | None = None,
    ) -> None:
        self.endpoint = endpoint
        self.stream = stream
        self.clock = clock
        self.max_wait_s = max_wait_s
        self.reopen_s = reopen_s
        self.error: str | None = None  # the last transport error, None while healthy
        self._after = after_cycle
        self._lock = threading.RLock()
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)

    def start(self) -> LinkThread[E]:
        self._thread.start()
        return self

    def close(self, timeout_s: float = 2.0) -> None:
        """Stop the thread (the transport is left to its owner)."""
        self._stop.set()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout_s)

    @property
    def alive(self) -> bool:
        return self._thread.is_alive()

    def call(self, fn: Callable[[E, float], T]) -> T:
        """Run `fn(endpoint, now_s)` under the lock, then send what the endpoint has to send."""
        with self._lock:
            now = self.clock()
            result = fn(self.endpoint, now)
            self._flush(now)
            return result

    def _flush(self, now_s: float) -> None:
        out = self.endpoint.poll(now_s)
        if out and self.error is None:
            try:
                self.stream.write(out)
            except OSError as exc:
                self.error = f"write: {exc}"
        if self._after is not None:
            self._after(self.endpoint, now_s)

    def _run(self) -> None:
        while not self._stop.is_set():
            if self.error is not None:
                self._stop.wait(self.reopen_s)
                try:
                    self.stream.reopen()
                    self.error = None
                except OSError as exc:
                    self.error = f"reopen: {exc}"
                with self._lock:
                    self._flush(self.clock())  # keep the endpoint's timers running
                continue
            with self._lock:
                wait = self.endpoint.next_deadline_s() - self.clock()
            try:
                data = self.stream.read(min(max(wait, 0.0), self.max_wait_s))
            except OSError as exc:
                self.error = f"read: {exc}"
                data = b""
            with self._lock:
                now = self.clock()
                if data:
                    self.endpoint.receive(data, now)
                self._flush(now)
