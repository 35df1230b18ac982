"""Frame codec: CRC-16/CCITT-FALSE, COBS, the stream decoder; properties with hypothesis."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.link.frame import (
    MAX_FRAME_BYTES,
    FaultReason,
    Frame,
    FrameDecoder,
    FrameFault,
    cobs_decode,
    cobs_encode,
    crc16_bitwise,
    crc16_ccitt_false,
    decode_frame,
    encode_frame,
)
from floorpilot.link.protocol import CommandMsg, Opcode, decode_message, encode_message, float32

SETTINGS = settings(derandomize=True, max_examples=300, deadline=None)


def test_crc_check_value():
    assert crc16_ccitt_false(b"123456789") == 0x29B1
    assert crc16_bitwise(b"123456789") == 0x29B1
    assert crc16_ccitt_false(b"") == 0xFFFF


@SETTINGS
@given(st.binary(max_size=200))
def test_crc_table_equals_bitwise(data):
    assert crc16_ccitt_false(data) == crc16_bitwise(data)
    # appending the CRC big-endian leaves a zero remainder (what the decoder checks)
    assert crc16_ccitt_false(data + crc16_ccitt_false(data).to_bytes(2, "big")) == 0


@pytest.mark.parametrize(
    ("raw", "stuffed"),
    [  # the examples of the COBS paper / Wikipedia
        (b"\x00", b"\x01\x01"),
        (b"\x00\x00", b"\x01\x01\x01"),
        (b"\x00\x11\x00", b"\x01\x02\x11\x01"),
        (b"\x11\x22\x00\x33", b"\x03\x11\x22\x02\x33"),
        (b"\x11\x22\x33\x44", b"\x05\x11\x22\x33\x44"),
        (b"\x11\x00\x00\x00", b"\x02\x11\x01\x01\x01"),
        (bytes(range(1, 255)), b"\xff" + bytes(range(1, 255))),
        (bytes(range(0, 255)), b"\x01\xff" + bytes(range(1, 255))),
        (bytes(range(1, 256)), b"\xff" + bytes(range(1, 255)) + b"\x02\xff"),
    ],
)
def test_cobs_known_vectors(raw, stuffed):
    assert cobs_encode(raw) == stuffed
    assert cobs_decode(stuffed) == raw


@SETTINGS
@given(st.binary(max_size=1200))
def test_cobs_round_trip_and_no_zero(data):
    stuffed = cobs_encode(data)
    assert 0 not in stuffed
    assert len(stuffed) <= len(data) + 1 + len(data) // 254
    assert cobs_decode(stuffed) == data


@SETTINGS
@given(st.integers(0, 255), st.binary(max_size=MAX_FRAME_BYTES - 4))
def test_frame_round_trip(msg_type, body):
    wire = encode_frame(msg_type, body)
    assert wire.endswith(b"\x00")
    assert wire.count(0) == 1
    assert decode_frame(wire[:-1]) == Frame(msg_type, body)


def test_frame_faults_are_values_with_reasons():
    good = encode_frame(0x10, b"\x01\x02\x03")[:-1]
    damaged = bytearray(good)
    damaged[3] ^= 0x10
    assert decode_frame(bytes(damaged)) == FrameFault(FaultReason.CRC, len(good))
    assert decode_frame(b"\x05\x01").reason is FaultReason.COBS
    assert decode_frame(cobs_encode(b"\x01\x10")).reason is FaultReason.TOO_SHORT
    assert decode_frame(b"\x01" * 200).reason is FaultReason.TOO_LONG
    raw = b"\x02\x10abc"  # version 2
    other = cobs_encode(raw + crc16_ccitt_false(raw).to_bytes(2, "big"))
    assert decode_frame(other).reason is FaultReason.VERSION
    with pytest.raises(ValueError, match="exceeds"):
        encode_frame(1, bytes(MAX_FRAME_BYTES))


@SETTINGS
@given(
    st.lists(st.tuples(st.integers(0, 255), st.binary(max_size=40)), max_size=12),
    st.lists(st.integers(1, 30), min_size=1, max_size=20),
)
def test_stream_decoder_any_chunking(frames, cuts):
    wire = b"".join(encode_frame(t, b) for t, b in frames)
    decoder, out, i, k = FrameDecoder(), [], 0, 0
    while i < len(wire):
        n = cuts[k % len(cuts)]
        out += decoder.feed(wire[i : i + n])
        i, k = i + n, k + 1
    assert out == [Frame(t, b) for t, b in frames]


def test_stream_decoder_skips_empty_runs_and_resyncs_after_garbage():
    wire = b"\x00\x00" + b"\x07" * 300 + b"\x00" + encode_frame(0x20, b"hb")
    out = FrameDecoder().feed(wire)
    assert out[0] == FrameFault(FaultReason.TOO_LONG, 300)
    assert out[1:] == [Frame(0x20, b"hb")]


# ---- the decoder never crashes and never yields a command that was not sent -------------
def _commands() -> st.SearchStrategy[CommandMsg]:
    finite = st.floats(allow_nan=False, allow_infinity=False, width=32)
    return st.builds(
        CommandMsg,
        st.integers(1, 2**32 - 1),
        st.integers(1, 2**32 - 1),
        st.integers(0, 0xFFFF),
        st.sampled_from([int(o) for o in Opcode]),
        finite,
    )


def _decoded_commands(wire: bytes) -> list[CommandMsg]:
    out = []
    for item in FrameDecoder().feed(wire):
        if isinstance(item, Frame):
            msg = decode_message(item)
            if isinstance(msg, CommandMsg):
                out.append(msg)
    return out


@SETTINGS
@given(st.binary(max_size=2000))
def test_random_bytes_never_crash_and_yield_no_command(data):
    FrameDecoder().feed(data)  # no exception
    assert _decoded_commands(data) == []


@SETTINGS
@given(
    st.lists(_commands(), min_size=1, max_size=8),
    st.lists(st.tuples(st.integers(0, 10_000), st.integers(0, 7)), min_size=1, max_size=3),
)
def test_bit_flips_never_yield_a_command_that_was_not_sent(msgs, flips):
    wire = bytearray(b"".join(encode_message(m) for m in msgs))
    for pos, bit in flips:
        wire[pos % len(wire)] ^= 1 << bit
    sent = set(msgs)
    for got in _decoded_commands(bytes(wire)):
        assert got in sent
        assert math.isfinite(got.value)


@SETTINGS
@given(
    st.lists(_commands(), min_size=1, max_size=8),
    st.integers(0, 10_000),
    st.integers(1, 8),
    st.binary(max_size=6),
)
def test_cut_and_spliced_streams_never_yield_a_command_that_was_not_sent(msgs, at, n, junk):
    wire = b"".join(encode_message(m) for m in msgs)
    at %= len(wire)
    mangled = wire[:at] + junk + wire[at + n :]  # bytes lost and garbage inserted
    sent = set(msgs)
    assert all(got in sent for got in _decoded_commands(mangled))


def test_float32_values_travel_rounded():
    msg = CommandMsg(1, 2, 3, Opcode.MOVE, 0.1)
    (item,) = FrameDecoder().feed(encode_message(msg))
    assert isinstance(item, Frame)
    got = decode_message(item)
    assert isinstance(got, CommandMsg)
    assert got.value == float32(0.1) != 0.1
