"""`FolderSource`: the image files of one folder, in name order, as frames.

Files are listed once, when the source is made: those whose suffix is an image suffix, sorted
by name (as `floorpilot detect FOLDER` does; zero-pad frame numbers: ``f0009`` < ``f0010``).
A file that does not decode is skipped with a SKIPPED event naming it, never an exception.
At the end the source ENDS, or with ``loop=True`` starts again (and FAILS if a whole pass had
no readable image, rather than loop on errors for ever). Reading is synchronous: decoding one
file is bounded, so `timeout_s` is only checked, not waited on.
"""

from __future__ import annotations

import os
import time
from collections.abc import Callable, Iterable
from pathlib import Path

import cv2

from floorpilot.io.frames import (
    TERMINAL_STATES,
    ContextMixin,
    Frame,
    FrameStatus,
    SourceEvent,
    SourceState,
    SourceStats,
    Tally,
    check_timeout_s,
    terminal_status,
)

__all__ = ["IMAGE_SUFFIXES", "FolderSource"]

IMAGE_SUFFIXES = frozenset({".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"})


class FolderSource(ContextMixin):
    """Frames from the image files of a folder. State: the file list, the next position, the
    state and its detail, the counters."""

    def __init__(
        self,
        path: str | os.PathLike[str],
        *,
        loop: bool = False,
        suffixes: Iterable[str] = IMAGE_SUFFIXES,
        name: str | None = None,
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        self.path = Path(path)
        self.loop = loop
        self._name = name or str(self.path)
        self._clock = clock
        wanted = {s.lower() for s in suffixes}
        self._tally = Tally()
        self._pos = 0
        self._pass_frames = 0  # frames decoded in the current pass
        if not self.path.is_dir():
            self.files: tuple[Path, ...] = ()
            self._state, self._detail = SourceState.FAILED, f"not a folder: {self._name}"
            return
        self.files = tuple(
            sorted(p for p in self.path.iterdir() if p.is_file() and p.suffix.lower() in wanted)
        )
        if self.files:
            self._state, self._detail = SourceState.OK, f"{len(self.files)} image file(s)"
        else:
            self._state, self._detail = SourceState.FAILED, f"no image files in {self._name}"

    @property
    def name(self) -> str:
        return self._name

    @property
    def state(self) -> SourceState:
        return self._state

    def read(self, timeout_s: float = 1.0) -> Frame | SourceEvent:
        """The next decodable file as a frame; SKIPPED for a file that does not decode."""
        check_timeout_s(timeout_s)
        if self._state in TERMINAL_STATES:
            return self._event(terminal_status(self._state))
        if self._pos >= len(self.files):
            if not self.loop:
                self._state = SourceState.ENDED
                self._detail = f"end of {self._name} after {len(self.files)} file(s)"
                return self._event(FrameStatus.ENDED)
            if self._pass_frames == 0:
                self._state = SourceState.FAILED
                self._detail = f"no readable image in {self._name}"
                return self._event(FrameStatus.FAILED)
            self._pos, self._pass_frames = 0, 0
        path = self.files[self._pos]
        self._pos += 1
        image = cv2.imread(str(path), cv2.IMREAD_COLOR)
        now_s, wall_s = self._clock(), time.time()
        if image is None or image.size == 0:
            self._tally.skipped += 1
            return self._event(FrameStatus.SKIPPED, f"{path.name}: not a readable image")
        frame = Frame(image, self._tally.captured, now_s, wall_s, self._name, label=path.name)
        self._tally.captured += 1
        self._tally.frames += 1
        self._tally.last_capture_s = now_s
        self._pass_frames += 1
        return frame

    def stats(self) -> SourceStats:
        return self._tally.snapshot(self._state, self._clock(), self._detail)

    def close(self) -> None:
        self._state, self._detail = SourceState.CLOSED, f"{self._name} closed"

    def _event(self, status: FrameStatus, detail: str | None = None) -> SourceEvent:
        return SourceEvent(
            status=status,
            source=self._name,
            state=self._state,
            timestamp_s=self._clock(),
            detail=self._detail if detail is None else detail,
        )

    def __repr__(self) -> str:
        return f"FolderSource({self._name!r}, files={len(self.files)}, state={self._state.value})"
