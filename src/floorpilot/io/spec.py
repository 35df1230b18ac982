"""Camera spec strings: what kind of capture a spec names, and its name for logs."""

from __future__ import annotations

import os
import stat
from enum import StrEnum
from urllib.parse import urlsplit, urlunsplit

__all__ = ["CaptureKind", "capture_kind", "display_name"]


class CaptureKind(StrEnum):
    """What a `CaptureSource` spec names."""

    DEVICE = "device"  # a camera device: USB index or /dev/video*; reconnects
    STREAM = "stream"  # a network URL (http, https, rtsp, …); reconnects
    FILE = "file"  # a video file; ENDS at its last frame


def _is_url(spec: str) -> bool:
    scheme, sep, _ = spec.partition("://")
    # a scheme is a letter then letters, digits, "+", "-", "."; one letter is a drive (C:\\)
    return (
        bool(sep)
        and len(scheme) > 1
        and scheme[0].isalpha()
        and all(c.isalnum() or c in "+-." for c in scheme)
    )


def capture_kind(spec: str | int) -> CaptureKind:
    """The kind a spec names: an int or digits → DEVICE, ``scheme://…`` → STREAM, a character
    device (``/dev/video0``) → DEVICE, anything else → FILE."""
    if isinstance(spec, int) or spec.strip().isdigit():
        return CaptureKind.DEVICE
    if _is_url(spec):
        return CaptureKind.STREAM
    try:
        if stat.S_ISCHR(os.stat(spec).st_mode):
            return CaptureKind.DEVICE
    except OSError:
        pass
    return CaptureKind.FILE


def display_name(spec: str | int) -> str:
    """A name for logs: URLs lose their user name and password (``http://***@host/…``)."""
    if isinstance(spec, int):
        return f"camera {spec}"
    if not _is_url(spec):
        return f"camera {int(spec)}" if spec.strip().isdigit() else spec
    try:
        parts = urlsplit(spec)
    except ValueError:  # e.g. an unclosed IPv6 bracket: keep only what follows any "@"
        scheme, _, rest = spec.partition("://")
        netloc, slash, path = rest.partition("/")
        return f"{scheme}://***@{netloc.rpartition('@')[2]}{slash}{path}" if "@" in netloc else spec
    if "@" not in parts.netloc:
        return spec
    host = parts.netloc.rpartition("@")[2]
    return urlunsplit(parts._replace(netloc=f"***@{host}"))
