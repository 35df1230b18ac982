"""The frame codec: CRC-16/CCITT-FALSE, COBS byte stuffing and a stream decoder.

A frame on the wire is ``COBS(version | type | body | crc16) 0x00`` (see docs/protocol.md).
This module knows nothing about message fields: it turns bytes into `Frame` values (version,
type and body checked) or `FrameFault` values (why a run of bytes was thrown away), and back.

>>> hex(crc16_ccitt_false(b"123456789"))
'0x29b1'
>>> cobs_decode(cobs_encode(b"\\x11\\x00\\x00\\x22"))
b'\\x11\\x00\\x00"'
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from enum import StrEnum

__all__ = [
    "CRC_INIT",
    "CRC_POLY",
    "DELIMITER",
    "MAX_FRAME_BYTES",
    "PROTOCOL_VERSION",
    "CobsError",
    "FaultReason",
    "Frame",
    "FrameDecoder",
    "FrameFault",
    "cobs_decode",
    "cobs_encode",
    "crc16_bitwise",
    "crc16_ccitt_false",
    "decode_frame",
    "encode_frame",
]

PROTOCOL_VERSION = 1  # first byte of every unstuffed frame
CRC_POLY = 0x1021  # CRC-16/CCITT-FALSE: x^16 + x^12 + x^5 + 1, not reflected, no final xor
CRC_INIT = 0xFFFF
DELIMITER = 0x00  # ends every frame; COBS guarantees it appears nowhere else
MAX_FRAME_BYTES = 64  # unstuffed: version + type + body + CRC; longer runs are discarded
_MAX_STUFFED = MAX_FRAME_BYTES + MAX_FRAME_BYTES // 254 + 1
_HEADER = 2  # version, type
_CRC = 2


def crc16_bitwise(data: Iterable[int], crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE one bit at a time: the reference a microcontroller can copy."""
    for byte in data:
        crc ^= byte << 8
        for _ in range(8):
            crc = ((crc << 1) ^ CRC_POLY) if crc & 0x8000 else (crc << 1)
            crc &= 0xFFFF
    return crc


_TABLE = tuple(crc16_bitwise([i], 0) for i in range(256))  # CRC of byte i << 8, init 0


def crc16_ccitt_false(data: bytes | bytearray | memoryview, crc: int = CRC_INIT) -> int:
    """CRC-16/CCITT-FALSE (poly 0x1021, init 0xFFFF), table driven; same as `crc16_bitwise`."""
    table = _TABLE
    for byte in data:
        crc = ((crc << 8) & 0xFFFF) ^ table[(crc >> 8) ^ byte]
    return crc


class CobsError(ValueError):
    """Bytes that are not a valid COBS encoding (a zero inside, or a block running past the end)."""


def cobs_encode(data: bytes | bytearray) -> bytes:
    """Consistent Overhead Byte Stuffing: the result holds no 0x00 (the delimiter is not added).

    Each block is a code byte n (1..255) followed by n − 1 non-zero bytes; a code below 255
    stands for its bytes plus one zero, except in the last block. Canonical: no trailing
    empty block after a full (255) block at the end of the data.
    """
    out = bytearray()
    pieces = bytes(data).split(b"\x00")
    last = len(pieces) - 1
    for i, piece in enumerate(pieces):
        start, n = 0, len(piece)
        while n - start >= 254:
            out.append(0xFF)
            out += piece[start : start + 254]
            start += 254
        if i == last and n > 0 and start == n:
            break  # data ends right after a full block: nothing implied follows
        out.append(n - start + 1)
        out += piece[start:]
    return bytes(out)


def cobs_decode(data: bytes | bytearray) -> bytes:
    """Undo `cobs_encode` (without the delimiter); raise `CobsError` on invalid input."""
    out = bytearray()
    i, n = 0, len(data)
    while i < n:
        code = data[i]
        if code == 0:
            raise CobsError(f"zero code byte at offset {i}")
        end = i + code
        if end > n:
            raise CobsError(f"block at offset {i} needs {code - 1} bytes, {n - i - 1} left")
        block = data[i + 1 : end]
        if 0 in block:
            raise CobsError(f"zero byte inside the block at offset {i}")
        out += block
        i = end
        if code < 0xFF and i < n:
            out.append(0)
    return bytes(out)


class FaultReason(StrEnum):
    """Why a run of bytes between two delimiters was thrown away."""

    COBS = "cobs"  # not a valid COBS encoding: damaged on the wire
    TOO_SHORT = "too_short"  # fewer bytes than version + type + CRC
    TOO_LONG = "too_long"  # more than MAX_FRAME_BYTES before a delimiter (or lost sync)
    CRC = "crc"  # checksum mismatch: damaged on the wire
    VERSION = "version"  # a protocol version this side does not speak


@dataclass(frozen=True)
class Frame:
    """A checked frame: its message type and body (the bytes between type and CRC)."""

    type: int
    body: bytes


@dataclass(frozen=True)
class FrameFault:
    """A discarded run of bytes: why, and how many stuffed bytes it held."""

    reason: FaultReason
    size: int


def encode_frame(msg_type: int, body: bytes) -> bytes:
    """Wire bytes of one frame: COBS(version, type, body, CRC big-endian) and the delimiter."""
    if not 0 <= msg_type <= 0xFF:
        raise ValueError(f"message type {msg_type!r} must fit one byte")
    raw = bytes((PROTOCOL_VERSION, msg_type)) + body
    if len(raw) + _CRC > MAX_FRAME_BYTES:
        raise ValueError(f"frame of {len(raw) + _CRC} bytes exceeds {MAX_FRAME_BYTES}")
    crc = crc16_ccitt_false(raw)
    return cobs_encode(raw + crc.to_bytes(2, "big")) + b"\x00"


def decode_frame(stuffed: bytes | bytearray) -> Frame | FrameFault:
    """Check one stuffed frame (delimiter removed): COBS, length, CRC, version."""
    size = len(stuffed)
    if size > _MAX_STUFFED:
        return FrameFault(FaultReason.TOO_LONG, size)
    try:
        raw = cobs_decode(stuffed)
    except CobsError:
        return FrameFault(FaultReason.COBS, size)
    if len(raw) < _HEADER + _CRC:
        return FrameFault(FaultReason.TOO_SHORT, size)
    if len(raw) > MAX_FRAME_BYTES:
        return FrameFault(FaultReason.TOO_LONG, size)
    if crc16_ccitt_false(raw) != 0:  # the CRC over data + big-endian CRC leaves 0
        return FrameFault(FaultReason.CRC, size)
    if raw[0] != PROTOCOL_VERSION:
        return FrameFault(FaultReason.VERSION, size)
    return Frame(raw[1], bytes(raw[_HEADER:-_CRC]))


class FrameDecoder:
    """Split a byte stream at delimiters into `Frame`s and `FrameFault`s.

    Feed it whatever the transport delivered, in any chunking. Empty runs (two delimiters in
    a row, used to flush a half-sent frame) are skipped silently. A run that grows past the
    longest legal frame is dropped at once and reported as TOO_LONG when its delimiter comes.
    """

    def __init__(self) -> None:
        self._buffer = bytearray()
        self._overflow = 0  # bytes dropped from the current run
        self.frames = 0
        self.faults = 0

    def feed(self, data: bytes | bytearray) -> list[Frame | FrameFault]:
        out: list[Frame | FrameFault] = []
        start = 0
        while True:
            end = data.find(b"\x00", start)
            if end < 0:
                self._append(data[start:])
                return out
            self._append(data[start:end])
            start = end + 1
            item: Frame | FrameFault | None = None
            if self._overflow:
                item = FrameFault(FaultReason.TOO_LONG, self._overflow + len(self._buffer))
            elif self._buffer:
                item = decode_frame(self._buffer)
            self._buffer.clear()
            self._overflow = 0
            if item is not None:
                out.append(item)
                if isinstance(item, Frame):
                    self.frames += 1
                else:
                    self.faults += 1

    def _append(self, chunk: bytes | bytearray) -> None:
        if self._overflow:
            self._overflow += len(chunk)
            return
        self._buffer += chunk
        if len(self._buffer) > _MAX_STUFFED:
            self._overflow = len(self._buffer)
            self._buffer.clear()
