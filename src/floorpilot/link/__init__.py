"""The robot link: frame codec, reliable command protocol, transports, the robot-side board.

Layers, each a module: `frame` (COBS + CRC-16 frames), `protocol` (messages and their byte
layouts), `sender` (the PC side) and `board` (the robot side) as sans-IO state machines,
`drivers` (the motors the board runs on), `transport` (bytes by URL: serial ports, pyserial
URLs, ``sim://``), `runner` (a thread driving an end over a transport), `client`
(`RobotLink`, the PC's handle), `channel` and `simulation` (fault injection in simulated
time), `log` (the board's JSON-lines log). docs/protocol.md is the specification.
"""

from floorpilot.link.board import BoardRuntime
from floorpilot.link.channel import ChannelStats, FaultSpec, FaultyChannel
from floorpilot.link.client import RobotLink
from floorpilot.link.drivers import MotorDriver, PrintDriver, SimDriver
from floorpilot.link.frame import (
    FaultReason,
    Frame,
    FrameDecoder,
    FrameFault,
    cobs_decode,
    cobs_encode,
    crc16_ccitt_false,
    decode_frame,
    encode_frame,
)
from floorpilot.link.log import JsonLinesLog, describe_command
from floorpilot.link.protocol import (
    BoardState,
    MsgType,
    Opcode,
    ResultCode,
    decode_message,
    encode_message,
    seq_diff,
)
from floorpilot.link.runner import LinkThread
from floorpilot.link.sender import Sender
from floorpilot.link.simulation import LinkSimulation
from floorpilot.link.transport import (
    SerialTransport,
    SimTransport,
    Transport,
    TransportError,
    byte_pipe,
    open_transport,
)
from floorpilot.link.values import (
    Accepted,
    AllDone,
    BoardConfig,
    BoardRestarted,
    BoardSnapshot,
    CommandResult,
    EstopAcknowledged,
    ExecutionRecord,
    Finished,
    LinkEvent,
    LinkHealth,
    LinkReason,
    LinkState,
    RefusalReason,
    SenderConfig,
    StateChanged,
    SubmitRefused,
    Ticket,
)

__all__ = [
    "Accepted",
    "AllDone",
    "BoardConfig",
    "BoardRestarted",
    "BoardRuntime",
    "BoardSnapshot",
    "BoardState",
    "ChannelStats",
    "CommandResult",
    "EstopAcknowledged",
    "ExecutionRecord",
    "FaultReason",
    "FaultSpec",
    "FaultyChannel",
    "Finished",
    "Frame",
    "FrameDecoder",
    "FrameFault",
    "JsonLinesLog",
    "LinkEvent",
    "LinkHealth",
    "LinkReason",
    "LinkSimulation",
    "LinkState",
    "LinkThread",
    "MotorDriver",
    "MsgType",
    "Opcode",
    "PrintDriver",
    "RefusalReason",
    "ResultCode",
    "RobotLink",
    "Sender",
    "SenderConfig",
    "SerialTransport",
    "SimDriver",
    "SimTransport",
    "StateChanged",
    "SubmitRefused",
    "Ticket",
    "Transport",
    "TransportError",
    "byte_pipe",
    "cobs_decode",
    "cobs_encode",
    "crc16_ccitt_false",
    "decode_frame",
    "decode_message",
    "describe_command",
    "encode_frame",
    "encode_message",
    "open_transport",
    "seq_diff",
]
