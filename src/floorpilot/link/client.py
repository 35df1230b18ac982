"""`RobotLink`: the PC's thread-safe handle on a robot, over any transport URL.

>>> from floorpilot.navigation.commands import Move
>>> with RobotLink.open("sim://?speedup=50") as link:
...     ok = link.wait_connected(5.0)
...     ticket = link.submit(Move(0.2))
...     link.wait_result(ticket.ticket, 5.0).code.name
'DONE'
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from types import TracebackType

import numpy as np

from floorpilot.config import RobotConfig
from floorpilot.link.runner import LinkThread
from floorpilot.link.sender import Sender
from floorpilot.link.transport import Transport, open_transport
from floorpilot.link.values import (
    CommandResult,
    Finished,
    LinkEvent,
    LinkHealth,
    LinkState,
    SenderConfig,
    SubmitRefused,
    Ticket,
)
from floorpilot.navigation.commands import Command

__all__ = ["RobotLink"]


class RobotLink:
    """A `Sender` running on a `LinkThread` over `transport`; results and events to wait on."""

    def __init__(
        self,
        transport: Transport,
        *,
        rng: np.random.Generator | None = None,
        config: SenderConfig | None = None,
        robot: RobotConfig | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.transport = transport
        # session ids must differ from run to run, so the default generator is OS-seeded
        generator = rng if rng is not None else np.random.default_rng()
        self.sender = Sender(generator, config=config, robot=robot, start_s=clock())
        self._cond = threading.Condition()
        self._events: deque[LinkEvent] = deque()
        self._results: dict[int, CommandResult] = {}
        self._thread = LinkThread(
            self.sender, transport, clock=clock, name="floorpilot-sender", after_cycle=self._collect
        )
        self._thread.start()

    @classmethod
    def open(
        cls,
        url: str,
        *,
        baudrate: int = 115200,
        robot: RobotConfig | None = None,
        config: SenderConfig | None = None,
        rng: np.random.Generator | None = None,
    ) -> RobotLink:
        """Open the transport `url` names (raise TransportError) and start the link."""
        return cls(
            open_transport(url, baudrate=baudrate, robot=robot), rng=rng, config=config, robot=robot
        )

    def _collect(self, sender: Sender, now_s: float) -> None:
        events = sender.take_events()
        with self._cond:
            for event in events:
                self._events.append(event)
                if isinstance(event, Finished):
                    self._results[event.result.ticket] = event.result
            self._cond.notify_all()

    # ---- commands ----------------------------------------------------------------------------
    def submit(self, command: Command) -> Ticket | SubmitRefused:
        """Queue a command (transmitted as the window allows)."""
        return self._thread.call(lambda s, now: s.submit(command, now))

    def emergency_stop(self) -> int:
        """Stop the robot ahead of the queue; return the stop's id."""
        return self._thread.call(lambda s, now: s.emergency_stop(now))

    @property
    def state(self) -> LinkState:
        return self.sender.state

    @property
    def error(self) -> str | None:
        """The transport's last error, None while it works."""
        return self._thread.error

    def health(self) -> LinkHealth:
        return self._thread.call(lambda s, now: s.health(now))

    # ---- waiting -----------------------------------------------------------------------------
    def wait_connected(self, timeout_s: float) -> bool:
        """Wait until the link is UP; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: self.sender.state is LinkState.UP, timeout_s)

    def wait_result(self, ticket: int, timeout_s: float) -> CommandResult | None:
        """The result of `ticket` once known; None if it is not known within `timeout_s`."""
        with self._cond:
            self._cond.wait_for(lambda: ticket in self._results, timeout_s)
            return self._results.get(ticket)

    def wait_idle(self, timeout_s: float) -> bool:
        """Wait until every submitted command has finished; False on timeout."""
        with self._cond:
            return self._cond.wait_for(lambda: self.sender.idle, timeout_s)

    def next_event(self, timeout_s: float) -> LinkEvent | None:
        """The next event in order; None if none comes within `timeout_s`."""
        with self._cond:
            if self._cond.wait_for(lambda: bool(self._events), timeout_s):
                return self._events.popleft()
            return None

    # ---- closing -----------------------------------------------------------------------------
    def close(self) -> None:
        """Close the link (unfinished commands end as CLOSED), the thread and the transport."""
        if self._thread.alive:
            self._thread.call(lambda s, now: s.close(now))
        self._thread.close()
        self.transport.close()

    def __enter__(self) -> RobotLink:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()
