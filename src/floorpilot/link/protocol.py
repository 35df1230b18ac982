"""The link's messages: typed frozen values, their byte layouts, and sequence arithmetic.

Every message starts with the link's two session ids (``pc_session``, ``board_session``,
uint32 little-endian; 0 = not known yet) and then its own fields, little-endian, floats as
IEEE-754 float32. Byte layouts are the `struct` formats below and are tabulated in
docs/protocol.md. Sequence numbers are 16 bits and compared with wrap-around (`seq_diff`).
"""

from __future__ import annotations

import math
import struct
from dataclasses import dataclass
from enum import IntEnum, StrEnum

from floorpilot.link.frame import Frame, encode_frame
from floorpilot.navigation.commands import Command, Move, Pan, Rotate, Stop

__all__ = [
    "SEQ_MOD",
    "Accept",
    "BoardState",
    "CommandMsg",
    "Done",
    "Estop",
    "EstopAck",
    "Failed",
    "Heartbeat",
    "Hello",
    "Message",
    "MessageFault",
    "MsgType",
    "Opcode",
    "ResultCode",
    "Status",
    "Welcome",
    "command_from_wire",
    "command_to_wire",
    "decode_message",
    "encode_message",
    "float32",
    "seq_add",
    "seq_diff",
]

SEQ_MOD = 1 << 16


def seq_add(seq: int, n: int) -> int:
    """`seq` + `n` modulo 2¹⁶."""
    return (seq + n) % SEQ_MOD


def seq_diff(a: int, b: int) -> int:
    """Signed distance a − b of two 16-bit sequence numbers, in [−32768, 32767]."""
    return (a - b + 0x8000) % SEQ_MOD - 0x8000


def float32(value: float) -> float:
    """`value` rounded to the nearest float32, as it travels on the wire."""
    return float(struct.unpack("<f", struct.pack("<f", value))[0])


class MsgType(IntEnum):
    """The type byte of a frame (direction in the comment)."""

    HELLO = 0x01  # PC → board: open or resume the link
    WELCOME = 0x02  # board → PC: answer to HELLO
    COMMAND = 0x10  # PC → board: one command of the queue
    ACCEPT = 0x11  # board → PC: command queued (cumulative)
    DONE = 0x12  # board → PC: command carried out
    FAILED = 0x13  # board → PC: command ended otherwise, with a reason
    HEARTBEAT = 0x20  # PC → board: "still here" (feeds the watchdog)
    STATUS = 0x21  # board → PC: periodic telemetry (the board's heartbeat)
    ESTOP = 0x30  # PC → board: emergency stop, overtakes the queue
    ESTOP_ACK = 0x31  # board → PC: emergency stop carried out


class Opcode(IntEnum):
    """The command byte of a COMMAND message; the float32 value's meaning in the comment."""

    MOVE = 1  # distance_m, + forwards
    ROTATE = 2  # angle_rad, + counter-clockwise
    PAN = 3  # absolute camera pan angle_rad, + left
    STOP = 4  # value unused (0.0)


class ResultCode(IntEnum):
    """How a command ended. Values below 0x80 travel in FAILED; 0x80+ exist only on the PC."""

    DONE = 0  # carried out in full
    REFUSED_LIMIT = 1  # outside the robot's limits; nothing moved
    REFUSED_UNKNOWN = 2  # opcode not understood or value not finite; nothing moved
    CUT_SHORT = 3  # the robot stopped early by itself (site boundary, obstacle, stall)
    ABORTED_ESTOP = 4  # stopped, or discarded before it started, by an emergency stop
    ABORTED_SESSION = 5  # discarded because a new PC session began (its PC never hears)
    MOTOR_FAULT = 6  # the motor driver reported a fault
    CANCELLED = 0x80  # PC only: never transmitted, cancelled by an emergency stop
    LOST_IN_RESET = 0x81  # PC only: the board restarted before reporting it (may have moved)
    CLOSED = 0x82  # PC only: the link was closed before the command finished


class BoardState(IntEnum):
    """What the board is doing (STATUS and WELCOME carry it)."""

    UNSYNCED = 0  # no PC session yet (after power-up)
    READY = 1  # linked, queue empty, motors idle
    EXECUTING = 2  # linked, carrying out a command
    HOLD = 3  # watchdog: nothing heard for watchdog_s; motors stopped, command held


@dataclass(frozen=True)
class Hello:
    """Open a link (new `pc_session`) or resume it (same one). `next_seq`: first new seq."""

    pc_session: int
    board_session: int
    hello_id: int
    next_seq: int


@dataclass(frozen=True)
class Welcome:
    """Answer to HELLO `hello_id`: where the board's queue stands."""

    pc_session: int
    board_session: int
    hello_id: int
    expected_seq: int  # next seq the board will accept; all before are accepted
    unfinished_seq: int  # oldest seq not yet finished; all before are finished
    capacity: int  # commands the board holds accepted-but-unfinished at most
    state: BoardState


@dataclass(frozen=True)
class CommandMsg:
    """One command: `opcode` and its SI `value` (float32 on the wire)."""

    pc_session: int
    board_session: int
    seq: int
    opcode: int
    value: float


@dataclass(frozen=True)
class Accept:
    """Command `seq` is accepted; so is every seq before `expected_seq` (cumulative)."""

    pc_session: int
    board_session: int
    seq: int
    expected_seq: int


@dataclass(frozen=True)
class Done:
    """Command `seq` was carried out in full, taking `duration_s` on the board."""

    pc_session: int
    board_session: int
    seq: int
    duration_s: float


@dataclass(frozen=True)
class Failed:
    """Command `seq` ended with `reason` after `duration_s`."""

    pc_session: int
    board_session: int
    seq: int
    reason: ResultCode
    duration_s: float


@dataclass(frozen=True)
class Heartbeat:
    """The PC is alive (any valid frame of the session feeds the watchdog)."""

    pc_session: int
    board_session: int


@dataclass(frozen=True)
class Status:
    """The board's periodic telemetry; also its heartbeat."""

    pc_session: int
    board_session: int
    state: BoardState
    expected_seq: int
    unfinished_seq: int
    queue_len: int  # accepted and unfinished (including the one executing)
    rx_bad: int  # frames dropped by the board's decoder (mod 2¹⁶)
    rx_dup: int  # duplicate commands seen by the board (mod 2¹⁶)
    uptime_ms: int  # since the board started (mod 2³²)


@dataclass(frozen=True)
class Estop:
    """Emergency stop `estop_id`; after it the board expects `resume_seq`."""

    pc_session: int
    board_session: int
    estop_id: int
    resume_seq: int


@dataclass(frozen=True)
class EstopAck:
    """Emergency stop `estop_id` is carried out; the board now expects `expected_seq`."""

    pc_session: int
    board_session: int
    estop_id: int
    expected_seq: int


Message = (
    Hello | Welcome | CommandMsg | Accept | Done | Failed | Heartbeat | Status | Estop | EstopAck
)


class MessageFault(StrEnum):
    """Why a frame with a good CRC was still not a message."""

    UNKNOWN_TYPE = "unknown_type"  # a type byte this side does not know
    BAD_LENGTH = "bad_length"  # the body is not the exact size of the type's fields
    BAD_FIELD = "bad_field"  # an enum field with a value outside its enum


_SESSIONS = "II"
_LAYOUT: dict[MsgType, tuple[type[Message], struct.Struct]] = {
    MsgType.HELLO: (Hello, struct.Struct("<" + _SESSIONS + "HH")),
    MsgType.WELCOME: (Welcome, struct.Struct("<" + _SESSIONS + "HHHBB")),
    MsgType.COMMAND: (CommandMsg, struct.Struct("<" + _SESSIONS + "HBf")),
    MsgType.ACCEPT: (Accept, struct.Struct("<" + _SESSIONS + "HH")),
    MsgType.DONE: (Done, struct.Struct("<" + _SESSIONS + "Hf")),
    MsgType.FAILED: (Failed, struct.Struct("<" + _SESSIONS + "HBf")),
    MsgType.HEARTBEAT: (Heartbeat, struct.Struct("<" + _SESSIONS)),
    MsgType.STATUS: (Status, struct.Struct("<" + _SESSIONS + "BHHBHHI")),
    MsgType.ESTOP: (Estop, struct.Struct("<" + _SESSIONS + "HH")),
    MsgType.ESTOP_ACK: (EstopAck, struct.Struct("<" + _SESSIONS + "HH")),
}
_TYPE_OF: dict[type[Message], MsgType] = {cls: t for t, (cls, _) in _LAYOUT.items()}
_MASKS = {"B": 0xFF, "H": 0xFFFF, "I": 0xFFFFFFFF}


def encode_message(msg: Message) -> bytes:
    """The wire bytes of `msg` (a whole frame with its delimiter)."""
    msg_type = _TYPE_OF[type(msg)]
    layout = _LAYOUT[msg_type][1]
    codes = layout.format.lstrip("<")
    values = []
    for code, value in zip(codes, vars(msg).values(), strict=True):
        if code == "f":
            values.append(float(value))
        elif not 0 <= int(value) <= _MASKS[code]:
            raise ValueError(f"{type(msg).__name__}: {value!r} does not fit field type {code}")
        else:
            values.append(int(value))
    return encode_frame(msg_type, layout.pack(*values))


def decode_message(frame: Frame) -> Message | MessageFault:
    """The message a checked frame holds, or why it holds none."""
    try:
        cls, layout = _LAYOUT[MsgType(frame.type)]
    except ValueError:
        return MessageFault.UNKNOWN_TYPE
    if len(frame.body) != layout.size:
        return MessageFault.BAD_LENGTH
    fields = list(layout.unpack(frame.body))
    try:
        if cls is Welcome or cls is Status:
            index = 6 if cls is Welcome else 2
            fields[index] = BoardState(fields[index])
        elif cls is Failed:
            fields[3] = ResultCode(fields[3])
    except ValueError:
        return MessageFault.BAD_FIELD
    return cls(*fields)


def command_to_wire(command: Command) -> tuple[Opcode, float]:
    """Opcode and float32 value of a command (raise ValueError if not representable)."""
    if isinstance(command, Move):
        opcode, value = Opcode.MOVE, command.distance_m
    elif isinstance(command, Rotate):
        opcode, value = Opcode.ROTATE, command.angle_rad
    elif isinstance(command, Pan):
        opcode, value = Opcode.PAN, command.angle_rad
    elif isinstance(command, Stop):
        opcode, value = Opcode.STOP, 0.0
    else:
        raise ValueError(f"not a command: {command!r}")
    try:
        wire = float32(value)
    except OverflowError:
        raise ValueError(f"{command!r}: value does not fit a float32") from None
    if not math.isfinite(wire):
        raise ValueError(f"{command!r}: value must be finite")
    return opcode, wire


def command_from_wire(opcode: int, value: float) -> Command | ResultCode:
    """The command an opcode and value stand for, or REFUSED_UNKNOWN when not understood."""
    if not math.isfinite(value):
        return ResultCode.REFUSED_UNKNOWN
    if opcode == Opcode.MOVE:
        return Move(value)
    if opcode == Opcode.ROTATE:
        return Rotate(value)
    if opcode == Opcode.PAN:
        return Pan(value)
    if opcode == Opcode.STOP:
        return Stop()
    return ResultCode.REFUSED_UNKNOWN
