"""Loopback camera servers for the camera-source tests: ffmpeg's MJPEG-over-HTTP output, and a
small MJPEG server of our own that can go silent mid-stream."""

from __future__ import annotations

import shutil
import socket
import subprocess
import threading
import time
from collections.abc import Callable, Iterator
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from typing import Any

import cv2
import numpy as np
import pytest

FFMPEG = shutil.which("ffmpeg")
BOUNDARY = "floorpilotframe"


def free_port() -> int:
    """A TCP port on 127.0.0.1 nobody listens on (bound to port 0, then closed)."""
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


class FfmpegCamera:
    """``ffmpeg -re … -f mpjpeg -listen 1 http://127.0.0.1:PORT/video.cgi``: one client per
    process (it exits when its client leaves), so `start` is called again after `kill`."""

    def __init__(self, port: int, *, fps: int = 20) -> None:
        assert FFMPEG is not None
        self.port, self.fps = port, fps
        self.url = f"http://127.0.0.1:{port}/video.cgi"
        self.process: subprocess.Popen[bytes] | None = None

    def start(self) -> None:
        assert self.process is None
        self.process = subprocess.Popen(
            [
                str(FFMPEG),
                "-hide_banner",
                "-loglevel",
                "error",
                "-nostdin",
                "-re",
                "-f",
                "lavfi",
                "-i",
                f"testsrc=size=640x480:rate={self.fps}",
                "-t",
                "120",
                "-f",
                "mpjpeg",
                "-q:v",
                "5",
                "-listen",
                "1",
                self.url,
            ],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )

    def kill(self) -> None:
        if self.process is not None:
            self.process.kill()
            self.process.wait(timeout=10)
            self.process = None


@pytest.fixture
def ffmpeg_camera() -> Iterator[FfmpegCamera]:
    if FFMPEG is None:
        pytest.skip("ffmpeg is not installed (apt-get install -y ffmpeg): no live MJPEG server")
    camera = FfmpegCamera(free_port())
    try:
        yield camera
    finally:
        camera.kill()


def jpeg(i: int, size_px: tuple[int, int] = (320, 240)) -> bytes:
    image = np.full((size_px[1], size_px[0], 3), (40 + 7 * i) % 256, np.uint8)
    cv2.putText(image, str(i), (20, 120), cv2.FONT_HERSHEY_SIMPLEX, 2, (0, 0, 255), 3)
    ok, buf = cv2.imencode(".jpg", image)
    assert ok
    return bytes(buf.tobytes())


class MjpegServer:
    """multipart/x-mixed-replace JPEG parts over http.server on 127.0.0.1. Connection k gets
    `silent_after[k]` frames and then goes silent (socket kept open) — a stalled camera;
    connections past the list stream until the server stops."""

    def __init__(self, *, period_s: float = 0.04, silent_after: tuple[int, ...] = ()) -> None:
        self.period_s = period_s
        self.silent_after = silent_after
        self.connections = 0
        self.stopping = threading.Event()
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.0"

            def log_message(self, format: str, *args: object) -> None:
                pass

            def do_GET(self) -> None:
                k = server.connections
                server.connections += 1
                limit = server.silent_after[k] if k < len(server.silent_after) else None
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace;boundary={BOUNDARY}")
                self.end_headers()
                i = 0
                try:
                    while not server.stopping.is_set():
                        if limit is not None and i >= limit:
                            time.sleep(0.02)  # silent, connection open
                            continue
                        data = jpeg(i)
                        head = f"--{BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                        head += f"Content-Length: {len(data)}\r\n\r\n"
                        self.wfile.write(head.encode() + data + b"\r\n")
                        self.wfile.flush()
                        i += 1
                        time.sleep(server.period_s)
                except OSError:  # the client left
                    pass

        self.httpd = ThreadingHTTPServer(("127.0.0.1", 0), Handler)
        self.httpd.daemon_threads = True
        self.url = f"http://127.0.0.1:{self.httpd.server_address[1]}/video.cgi"
        self.thread = threading.Thread(target=self.httpd.serve_forever, daemon=True)

    def __enter__(self) -> MjpegServer:
        self.thread.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stopping.set()
        self.httpd.shutdown()
        self.httpd.server_close()
        self.thread.join(timeout=5)


@pytest.fixture
def mjpeg_server() -> Iterator[Callable[..., MjpegServer]]:
    """A factory of started `MjpegServer`s, all stopped at the end of the test."""
    started: list[MjpegServer] = []

    def start(**options: Any) -> MjpegServer:
        server = MjpegServer(**options).__enter__()
        started.append(server)
        return server

    try:
        yield start
    finally:
        for server in started:
            server.__exit__()


@pytest.fixture
def unused_port() -> int:
    return free_port()
