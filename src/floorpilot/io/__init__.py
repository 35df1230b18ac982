"""Camera input: frames from a USB camera, an IP stream, a video file, a folder or the simulator.

See `floorpilot.io.camera` for the spec strings `open_source` understands and the read loop.
"""

from floorpilot.io.camera import (
    IMAGE_SUFFIXES,
    SIM_SPEC,
    CaptureKind,
    CaptureSource,
    FolderSource,
    Frame,
    FrameRenderer,
    FrameSource,
    FrameStatus,
    SimSource,
    SourceEvent,
    SourceSpecError,
    SourceState,
    SourceStats,
    capture_kind,
    display_name,
    open_source,
)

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
