"""Byte transports chosen by URL, kept apart from framing (which only sees bytes).

- a serial port: ``/dev/ttyUSB0``, ``COM3``, or any pyserial URL (``loop://``,
  ``socket://host:port``, ``rfc2217://...``), opened with `serial.serial_for_url`. An XBee in
  transparent mode is such a port.
- ``sim://[?speedup=S&seed=N&watchdog_s=W]``: a board running on a simulated robot in this
  process (`BoardRuntime` on a `SimDriver` in a `LinkThread`), joined by an in-memory pipe.

>>> t = open_transport("loop://")
>>> t.write(b"abc"); t.read(0.1)
b'abc'
>>> t.close()
"""

from __future__ import annotations

import contextlib
import math
import threading
import time
from dataclasses import dataclass
from typing import Any, Protocol
from urllib.parse import parse_qsl, urlsplit

import numpy as np
import serial  # type: ignore[import-untyped, unused-ignore]

from floorpilot.config import RobotConfig
from floorpilot.link.board import BoardRuntime
from floorpilot.link.drivers import SimDriver
from floorpilot.link.runner import LinkThread
from floorpilot.link.values import BoardConfig, ExecutionRecord
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose

__all__ = [
    "PipeEnd",
    "SerialTransport",
    "SimOptions",
    "SimTransport",
    "Transport",
    "TransportError",
    "byte_pipe",
    "open_transport",
    "parse_sim_url",
]


class TransportError(OSError):
    """A transport could not be opened or used; the message is one line naming the URL."""


class Transport(Protocol):
    """A byte stream in both directions."""

    url: str

    def read(self, max_wait_s: float) -> bytes:
        """Bytes that arrived, waiting up to about `max_wait_s` for the first (b"" if none)."""
        ...

    def write(self, data: bytes) -> None: ...

    def reopen(self) -> None:
        """Open again after an error (raise OSError while still unavailable)."""
        ...

    def close(self) -> None: ...


class SerialTransport:
    """A pyserial port by name or URL, 8N1, no flow control, no modem lines."""

    def __init__(self, url: str, *, baudrate: int = 115200, read_timeout_s: float = 0.01):
        self.url = url
        self.baudrate = baudrate
        self.read_timeout_s = read_timeout_s
        self._port: Any = None
        self._open()

    def _open(self) -> None:
        try:
            self._port = serial.serial_for_url(
                self.url, baudrate=self.baudrate, timeout=self.read_timeout_s, write_timeout=2.0
            )
        except (serial.SerialException, ValueError) as exc:
            raise TransportError(f"{self.url}: cannot open ({exc})") from None

    def _opened(self) -> Any:
        if self._port is None:
            raise TransportError(f"{self.url}: the port is closed")
        return self._port

    def read(self, max_wait_s: float) -> bytes:
        # the port's own timeout bounds the wait: changing it per call reconfigures the tty
        port = self._opened()
        return bytes(port.read(max(1, port.in_waiting)))

    def write(self, data: bytes) -> None:
        self._opened().write(data)

    def reopen(self) -> None:
        self.close()
        self._open()

    def close(self) -> None:
        if self._port is not None:
            with contextlib.suppress(OSError, serial.SerialException):
                self._port.close()
            self._port = None


class _Buffer:
    def __init__(self) -> None:
        self.cond = threading.Condition()
        self.data = bytearray()
        self.closed = False


class PipeEnd:
    """One end of an in-memory, thread-safe byte pipe (see `byte_pipe`)."""

    def __init__(self, rx: _Buffer, tx: _Buffer, url: str = "pipe://") -> None:
        self.url = url
        self._rx, self._tx = rx, tx

    def read(self, max_wait_s: float) -> bytes:
        with self._rx.cond:
            if not self._rx.data and not self._rx.closed:
                self._rx.cond.wait(max_wait_s)
            if not self._rx.data and self._rx.closed:
                raise TransportError(f"{self.url}: the pipe is closed")
            data = bytes(self._rx.data)
            self._rx.data.clear()
            return data

    def write(self, data: bytes) -> None:
        with self._tx.cond:
            if self._tx.closed:
                raise TransportError(f"{self.url}: the other end is closed")
            self._tx.data += data
            self._tx.cond.notify_all()

    def reopen(self) -> None:
        if self._tx.closed:
            raise TransportError(f"{self.url}: the other end is closed")

    def close(self) -> None:
        for buf in (self._rx, self._tx):
            with buf.cond:
                buf.closed = True
                buf.cond.notify_all()


def byte_pipe(url: str = "pipe://") -> tuple[PipeEnd, PipeEnd]:
    """Two joined ends: what one writes, the other reads."""
    a, b = _Buffer(), _Buffer()
    return PipeEnd(a, b, url), PipeEnd(b, a, url)


@dataclass(frozen=True)
class SimOptions:
    """The query of a ``sim://`` URL."""

    speedup: float = 1.0  # commands take their time divided by this
    seed: int = 0  # seed of the simulated robot's odometry errors and the board's session
    watchdog_s: float | None = None  # default: the robot configuration's watchdog_s


def parse_sim_url(url: str) -> SimOptions:
    """Read ``sim://?speedup=..&seed=..&watchdog_s=..``; raise TransportError on anything else."""
    parts = urlsplit(url)
    if parts.scheme != "sim" or parts.netloc or parts.path not in ("", "/"):
        raise TransportError(f"{url}: expected sim://[?speedup=S&seed=N&watchdog_s=W]")
    values: dict[str, float] = {}
    for key, raw in parse_qsl(parts.query, keep_blank_values=True):
        if key not in ("speedup", "seed", "watchdog_s"):
            raise TransportError(
                f"{url}: unknown option {key!r}; allowed: speedup, seed, watchdog_s"
            )
        try:
            value = float(raw)
        except ValueError:
            raise TransportError(f"{url}: {key}={raw!r} is not a number") from None
        if not math.isfinite(value) or (value < 0 if key == "seed" else value <= 0):
            raise TransportError(f"{url}: {key}={raw!r} must be {'≥' if key == 'seed' else '>'} 0")
        values[key] = value
    return SimOptions(
        speedup=values.get("speedup", 1.0),
        seed=int(values.get("seed", 0)),
        watchdog_s=values.get("watchdog_s"),
    )


class SimTransport:
    """``sim://``: the PC's end of a pipe whose other end is a board on a simulated robot."""

    def __init__(self, url: str, robot: RobotConfig | None = None) -> None:
        self.url = url
        opts = parse_sim_url(url)
        robot = robot or RobotConfig()
        self.records: list[ExecutionRecord] = []
        self.robot = SimRobot(robot, Pose(0.0, 0.0, 0.0), np.random.default_rng(opts.seed))
        self.driver = SimDriver(self.robot, speedup=opts.speedup)
        watchdog_s = opts.watchdog_s if opts.watchdog_s is not None else robot.watchdog_s
        self.board = BoardRuntime(
            self.driver,
            np.random.default_rng([opts.seed, 1]),
            config=BoardConfig(watchdog_s=watchdog_s),
            on_record=self.records.append,
            start_s=time.monotonic(),
        )
        self._pc_end, board_end = byte_pipe(url)
        self.board_thread = LinkThread(self.board, board_end, name="floorpilot-sim-board")
        self.board_thread.start()

    def read(self, max_wait_s: float) -> bytes:
        return self._pc_end.read(max_wait_s)

    def write(self, data: bytes) -> None:
        self._pc_end.write(data)

    def reopen(self) -> None:
        self._pc_end.reopen()

    def close(self) -> None:
        self.board_thread.close()
        self._pc_end.close()


def open_transport(
    url: str, *, baudrate: int = 115200, robot: RobotConfig | None = None
) -> Transport:
    """Open the transport a URL names (see the module docstring)."""
    if url.startswith("sim:"):
        return SimTransport(url, robot)
    return SerialTransport(url, baudrate=baudrate)
