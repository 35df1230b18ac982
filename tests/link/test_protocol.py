"""Messages: byte layouts, round trips, refusals, sequence arithmetic, command encoding."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.link import protocol as wire
from floorpilot.link.frame import Frame, FrameDecoder, encode_frame
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop

SETTINGS = settings(derandomize=True, max_examples=200, deadline=None)
u8, u16, u32 = st.integers(0, 0xFF), st.integers(0, 0xFFFF), st.integers(0, 0xFFFFFFFF)
f32 = st.floats(allow_nan=False, width=32)

MESSAGES = st.one_of(
    st.builds(wire.Hello, u32, u32, u16, u16),
    st.builds(wire.Welcome, u32, u32, u16, u16, u16, u8, st.sampled_from(wire.BoardState)),
    st.builds(wire.CommandMsg, u32, u32, u16, u8, f32),
    st.builds(wire.Accept, u32, u32, u16, u16),
    st.builds(wire.Done, u32, u32, u16, f32),
    st.builds(wire.Failed, u32, u32, u16, st.sampled_from(list(wire.ResultCode)[:7]), f32),
    st.builds(wire.Heartbeat, u32, u32),
    st.builds(wire.Status, u32, u32, st.sampled_from(wire.BoardState), u16, u16, u8, u16, u16, u32),
    st.builds(wire.Estop, u32, u32, u16, u16),
    st.builds(wire.EstopAck, u32, u32, u16, u16),
)


@SETTINGS
@given(MESSAGES)
def test_every_message_round_trips(msg):
    (frame,) = FrameDecoder().feed(wire.encode_message(msg))
    assert isinstance(frame, Frame)
    assert wire.decode_message(frame) == msg


def test_command_frame_bytes_are_stable():
    """A fixed frame: any change to the layout shows here (and in docs/protocol.md's dump)."""
    msg = wire.CommandMsg(0x11223344, 0x55667788, 7, wire.Opcode.MOVE, 0.5)
    assert wire.encode_message(msg).hex(" ") == (
        "0c 01 10 44 33 22 11 88 77 66 55 07 02 01 01 01 04 3f bd 2e 00"
    )


def test_refusals_are_values():
    assert wire.decode_message(Frame(0x7E, b"")) is wire.MessageFault.UNKNOWN_TYPE
    assert wire.decode_message(Frame(wire.MsgType.ACCEPT, b"\x00" * 11)) is (
        wire.MessageFault.BAD_LENGTH
    )
    bad_reason = b"\x00" * 8 + b"\x01\x00" + b"\x7f" + b"\x00" * 4
    assert wire.decode_message(Frame(wire.MsgType.FAILED, bad_reason)) is (
        wire.MessageFault.BAD_FIELD
    )
    with pytest.raises(ValueError, match="does not fit"):
        wire.encode_message(wire.Accept(1, 2, 0x10000, 0))
    assert encode_frame(wire.MsgType.STATUS, b"\x00" * 22)  # STATUS is the longest: 26 bytes


@SETTINGS
@given(u16, st.integers(-32768, 32767))
def test_seq_diff_inverts_seq_add(a, n):
    assert wire.seq_diff(wire.seq_add(a, n), a) == n


def test_seq_wraps():
    assert wire.seq_add(0xFFFF, 1) == 0
    assert wire.seq_diff(0, 0xFFFF) == 1
    assert wire.seq_diff(0xFFFF, 0) == -1
    assert wire.seq_diff(0x8000, 0) == -0x8000


def test_commands_to_and_from_the_wire():
    for command, opcode in [
        (Move(0.5), wire.Opcode.MOVE),
        (Rotate(-math.pi / 2), wire.Opcode.ROTATE),
        (Pan(math.radians(30)), wire.Opcode.PAN),
        (Stop(), wire.Opcode.STOP),
    ]:
        op, value = wire.command_to_wire(command)
        assert op is opcode
        back = wire.command_from_wire(op, value)
        assert type(back) is type(command)
        for field in ("distance_m", "angle_rad"):
            if hasattr(command, field):
                assert getattr(back, field) == pytest.approx(getattr(command, field), rel=1e-7)
    assert wire.command_from_wire(9, 1.0) is wire.ResultCode.REFUSED_UNKNOWN
    assert wire.command_from_wire(1, math.nan) is wire.ResultCode.REFUSED_UNKNOWN
    with pytest.raises(ValueError, match="float32"):
        wire.command_to_wire(Move(1e39))
    with pytest.raises(ValueError, match="finite"):
        wire.command_to_wire(Move(math.inf))
