"""Human and JSON forms of commands and execution records; the board's JSON-lines log."""

from __future__ import annotations

import json
import math
import threading
import time
from pathlib import Path
from typing import Any, TextIO

from floorpilot.link.values import ExecutionRecord
from floorpilot.navigation.commands import Command, Move, Pan, Rotate, Stop

__all__ = ["JsonLinesLog", "command_to_dict", "describe_command", "record_to_dict"]


def describe_command(command: Command | None) -> str:
    """`move 0.5 m`, `rotate -90°`, `pan 30°`, `stop` (degrees at this human edge)."""
    if isinstance(command, Move):
        return f"move {command.distance_m:g} m"
    if isinstance(command, Rotate):
        return f"rotate {math.degrees(command.angle_rad):.4g}°"
    if isinstance(command, Pan):
        return f"pan {math.degrees(command.angle_rad):.4g}°"
    if isinstance(command, Stop):
        return "stop"
    return "unknown command"


def command_to_dict(command: Command | None) -> dict[str, Any]:
    """`{"type": "move", "distance_m": 0.5}` and so on (SI units, as in the code)."""
    if isinstance(command, Move):
        return {"type": "move", "distance_m": command.distance_m}
    if isinstance(command, Rotate):
        return {"type": "rotate", "angle_rad": command.angle_rad}
    if isinstance(command, Pan):
        return {"type": "pan", "angle_rad": command.angle_rad}
    if isinstance(command, Stop):
        return {"type": "stop"}
    return {"type": "unknown"}


def record_to_dict(record: ExecutionRecord, *, wall_time_s: float | None = None) -> dict[str, Any]:
    """One log line's fields: seq, command, times (board clock and wall clock) and result."""
    out: dict[str, Any] = {
        "seq": record.seq,
        "pc_session": f"{record.pc_session:08x}",
        "command": command_to_dict(record.command),
        "text": describe_command(record.command),
        "opcode": record.opcode,
        "value": record.value if math.isfinite(record.value) else None,
        "result": record.result.name.lower(),
        "started_s": round(record.started_s, 6),
        "finished_s": round(record.finished_s, 6),
        "duration_s": round(record.finished_s - record.started_s, 6),
        "held_s": round(record.held_s, 6),
    }
    if wall_time_s is not None:
        out["time"] = time.strftime("%Y-%m-%dT%H:%M:%S", time.gmtime(wall_time_s)) + (
            f".{int(wall_time_s % 1 * 1000):03d}Z"
        )
    return out


class JsonLinesLog:
    """Append one JSON line per execution record to a file (flushed per line).

    Use as the board's `on_record`: ``BoardRuntime(..., on_record=JsonLinesLog(path))``.
    """

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._file: TextIO = self.path.open("a", encoding="utf-8")
        self._lock = threading.Lock()
        self.lines = 0

    def __call__(self, record: ExecutionRecord) -> None:
        line = json.dumps(record_to_dict(record, wall_time_s=time.time()), ensure_ascii=False)
        with self._lock:
            self._file.write(line + "\n")
            self._file.flush()
            self.lines += 1

    def close(self) -> None:
        with self._lock:
            self._file.close()
