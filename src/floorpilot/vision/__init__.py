"""Vision: segment → blobs → ellipses → group → measure, one module a stage; `detect`."""

from floorpilot.vision.pipeline import detect
from floorpilot.vision.result import (
    SCHEMA,
    BlobRejection,
    DetectedCircle,
    DetectedPattern,
    FrameIssue,
    FrameResult,
    GroupRejection,
)

__all__ = [
    "SCHEMA",
    "BlobRejection",
    "DetectedCircle",
    "DetectedPattern",
    "FrameIssue",
    "FrameResult",
    "GroupRejection",
    "detect",
]
