"""docs/protocol.md: its byte dump and timer defaults are recomputed here, so they cannot drift."""

from __future__ import annotations

import re
from pathlib import Path

from floorpilot.link import protocol as wire
from floorpilot.link.frame import cobs_decode
from floorpilot.link.values import BoardConfig, SenderConfig

DOC = Path(__file__).resolve().parents[2] / "docs" / "protocol.md"
P, B = 0x11223344, 0x55667788
EXAMPLE = [
    ("PC → board", "HELLO hello_id=1 next_seq=0", wire.Hello(P, 0, 1, 0)),
    ("board → PC", "WELCOME expected=0 unfinished=0 capacity=8 READY",
     wire.Welcome(P, B, 1, 0, 0, 8, wire.BoardState.READY)),
    ("PC → board", "COMMAND seq=0 MOVE 0.5 m", wire.CommandMsg(P, B, 0, wire.Opcode.MOVE, 0.5)),
    ("board → PC", "ACCEPT seq=0 expected=1", wire.Accept(P, B, 0, 1)),
    ("PC → board", "HEARTBEAT", wire.Heartbeat(P, B)),
    ("board → PC", "STATUS EXECUTING expected=1 unfinished=0 queue=1 uptime 1.234 s",
     wire.Status(P, B, wire.BoardState.EXECUTING, 1, 0, 1, 0, 0, 1234)),
    ("board → PC", "DONE seq=0 2.0 s", wire.Done(P, B, 0, 2.0)),
    ("PC → board", "COMMAND seq=1 ROTATE -π/2 rad",
     wire.CommandMsg(P, B, 1, wire.Opcode.ROTATE, -1.5707963267948966)),
    ("PC → board", "ESTOP estop_id=1 resume_seq=2", wire.Estop(P, B, 1, 2)),
    ("board → PC", "FAILED seq=1 ABORTED_ESTOP 0.25 s",
     wire.Failed(P, B, 1, wire.ResultCode.ABORTED_ESTOP, 0.25)),
    ("board → PC", "ESTOP_ACK estop_id=1 expected=2", wire.EstopAck(P, B, 1, 2)),
]  # fmt: skip


def example_dump() -> str:
    lines = []
    for direction, title, msg in EXAMPLE:
        stuffed = wire.encode_message(msg)
        lines.append(f"{direction}  {title}")
        lines.append(f"  frame: {cobs_decode(stuffed[:-1]).hex(' ')}")
        lines.append(f"  wire:  {stuffed.hex(' ')}")
    return "\n".join(lines) + "\n"


def block(name: str) -> str:
    text = DOC.read_text(encoding="utf-8")
    match = re.search(rf"<!-- {name} -->\n```text\n(.*?)```\n<!-- end -->", text, re.S)
    assert match, name
    return match.group(1)


def test_example_byte_dump_is_current():
    assert block("dump") == example_dump()


def test_defaults_in_the_doc_are_the_code_defaults():
    text = DOC.read_text(encoding="utf-8")
    s, b = SenderConfig(), BoardConfig()
    for name, value in [
        ("watchdog_s", b.watchdog_s),
        ("status_period_s", b.status_period_s),
        ("capacity", b.capacity),
        ("history", b.history),
        ("window", s.window),
        ("heartbeat_period_s", s.heartbeat_period_s),
        ("rto_initial_s", s.rto_initial_s),
        ("rto_min_s", s.rto_min_s),
        ("rto_max_s", s.rto_max_s),
        ("max_retries", s.max_retries),
        ("silence_down_s", s.silence_down_s),
        ("hello_period_s", s.hello_period_s),
        ("down_probe_s", s.down_probe_s),
    ]:
        assert re.search(rf"\| `{name}` \| {value:g} \|", text), name
