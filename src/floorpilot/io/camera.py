"""Camera sources: pick one from a spec string, read frames or events from it.

    with open_source("http://127.0.0.1:8099/video.cgi") as camera:
        got = camera.read(timeout_s=1.0)
        if isinstance(got, Frame):
            ...                         # got.image, got.timestamp_s
        elif got.terminal:              # ENDED / FAILED / CLOSED: stop the robot
            ...
        else:                           # TIMEOUT / RECONNECTING / SKIPPED: wait, maybe stop
            ...

`open_source` chooses by the spec:

====================================  =========================================
``"0"``, ``"1"`` (digits), an int     USB camera by index (`CaptureSource`)
``scheme://…`` (http, https, rtsp…)   network stream (`CaptureSource`), e.g. the
                                      DCS-930L's ``http://HOST/video.cgi``
an existing folder                    its image files (`FolderSource`)
an existing file or ``/dev/video*``   video file or device (`CaptureSource`)
``"sim"``                             not here: the caller builds a `SimSource`
                                      from its renderer and robot
====================================  =========================================

Anything else raises `SourceSpecError` (a ValueError) with one line naming the spec.
"""

from __future__ import annotations

import os
from pathlib import Path

from floorpilot.io.capture import CaptureSource
from floorpilot.io.folder import FolderSource
from floorpilot.io.frames import (
    FrameSource,
)
from floorpilot.io.spec import CaptureKind, capture_kind

__all__ = ["SIM_SPEC", "SourceSpecError", "open_source"]

SIM_SPEC = "sim"  # the spec that names the simulator (handled by the caller)


class SourceSpecError(ValueError):
    """A spec that names no source `open_source` can open."""


def open_source(
    spec: str | int,
    *,
    loop: bool = False,
    reconnect: bool = True,
    backoff_initial_s: float = 0.2,
    backoff_max_s: float = 5.0,
    max_reconnects: int | None = None,
    read_timeout_s: float = 2.0,
    open_timeout_s: float = 5.0,
) -> FrameSource:
    """The source a spec names (see the module docstring); `loop` is for folders, the rest
    for `CaptureSource`. Opening never blocks: problems come back as events from read()."""
    if isinstance(spec, str):
        text = spec.strip()
        if not text:
            raise SourceSpecError("empty camera spec: give a USB index, a URL, a folder or a file")
        if text.lower() == SIM_SPEC:
            raise SourceSpecError(
                "'sim' is the simulator: build floorpilot.io.SimSource(renderer, robot.camera_pose,"
                " lux=..., rng=...) where the site and robot are known"
            )
        spec = text

    def capture(target: str | int) -> CaptureSource:
        return CaptureSource(
            target,
            reconnect=reconnect,
            backoff_initial_s=backoff_initial_s,
            backoff_max_s=backoff_max_s,
            max_reconnects=max_reconnects,
            read_timeout_s=read_timeout_s,
            open_timeout_s=open_timeout_s,
        )

    kind = capture_kind(spec)
    if kind is not CaptureKind.FILE:
        return capture(spec)
    path = Path(os.path.expanduser(str(spec)))
    if path.is_dir():
        return FolderSource(path, loop=loop)
    if path.is_file():
        return capture(str(path))
    raise SourceSpecError(
        f"camera spec {spec!r} is not a USB index, a URL (scheme://…), an existing folder or file"
    )
