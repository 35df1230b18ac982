"""Step 1: is this frame something the pipeline can search? (A bad frame is a value.)"""

from __future__ import annotations

from typing import Any

import cv2
import numpy as np

from floorpilot.vision.result import FrameIssue
from floorpilot.vision.segment import subsampled

__all__ = ["check_frame"]

_DARK_V, _BRIGHT_V = 6, 250  # mean value (0–255) beyond which nothing can be seen
_MIN_SIDE_PX = 32


def check_frame(frame: Any) -> FrameIssue:
    """`FrameIssue.NONE` for a searchable BGR uint8 (H, W, 3) frame, else the reason."""
    if frame is None:
        return FrameIssue.MISSING
    if not isinstance(frame, np.ndarray):
        return FrameIssue.BAD_SHAPE
    if frame.size == 0 or 0 in frame.shape:
        return FrameIssue.EMPTY
    if frame.dtype != np.uint8:
        return FrameIssue.BAD_DTYPE
    if frame.ndim != 3 or frame.shape[2] != 3:
        return FrameIssue.BAD_SHAPE
    if frame.shape[0] < _MIN_SIDE_PX or frame.shape[1] < _MIN_SIDE_PX:
        return FrameIssue.TOO_SMALL
    grey = cv2.cvtColor(subsampled(frame, 16), cv2.COLOR_BGR2GRAY)
    # the exact integer sum over the count: what np.mean gives, as its sum is exact too
    mean = float(cv2.sumElems(grey)[0]) / grey.size
    if mean < _DARK_V:
        return FrameIssue.TOO_DARK
    if mean > _BRIGHT_V:
        return FrameIssue.TOO_BRIGHT
    return FrameIssue.NONE
