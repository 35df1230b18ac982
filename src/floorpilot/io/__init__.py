"""Camera input: frames from a USB camera, an IP stream, a video file, a folder or the simulator.

See `floorpilot.io.camera` for the spec strings `open_source` understands and the read loop.
"""

from floorpilot.io.camera import SIM_SPEC, SourceSpecError, open_source
from floorpilot.io.capture import CaptureSource
from floorpilot.io.folder import IMAGE_SUFFIXES, FolderSource
from floorpilot.io.frames import (
    Frame,
    FrameSource,
    FrameStatus,
    SourceEvent,
    SourceState,
    SourceStats,
)
from floorpilot.io.simulated import FrameRenderer, SimSource
from floorpilot.io.spec import CaptureKind, capture_kind, display_name

__all__ = [
    "IMAGE_SUFFIXES",
    "SIM_SPEC",
    "CaptureKind",
    "CaptureSource",
    "FolderSource",
    "Frame",
    "FrameRenderer",
    "FrameSource",
    "FrameStatus",
    "SimSource",
    "SourceEvent",
    "SourceSpecError",
    "SourceState",
    "SourceStats",
    "capture_kind",
    "display_name",
    "open_source",
]
