"""A simulated IP camera: the rendered view of a (simulated) robot served as MJPEG over HTTP.

It stands in for the paper's DCS-930L on a robot that exists only in the simulator, so the
real camera path (OpenCV's FFmpeg reader, reconnection, frame age) is exercised end to end:
``GET /video.cgi`` streams ``multipart/x-mixed-replace`` JPEG parts as the DCS-930L does, and
``GET /image.jpg`` returns one JPEG. A render thread draws the view from ``pose_fn()`` at
`fps` and keeps only the newest JPEG; every client gets that one at its own pace.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from types import TracebackType

import cv2
import numpy as np

from floorpilot.io.simulated import FrameRenderer
from floorpilot.sim.robot import CameraPose
from floorpilot.sim.site import Pose

__all__ = ["SimCameraServer"]

_BOUNDARY = "floorpilotframe"


class SimCameraServer:
    """MJPEG server of rendered views; see the module docstring. Start with `start()` or a
    `with` block; `url` is the stream's address."""

    def __init__(
        self,
        renderer: FrameRenderer,
        pose_fn: Callable[[], CameraPose],
        *,
        lux: float,
        rng: np.random.Generator,
        host: str = "127.0.0.1",
        port: int = 0,
        fps: float = 10.0,
        jpeg_quality: int = 80,
    ) -> None:
        if not (lux > 0 and fps > 0 and 1 <= jpeg_quality <= 100):
            raise ValueError("lux and fps must be > 0 and jpeg_quality in 1..100")
        self.renderer, self.pose_fn, self.lux = renderer, pose_fn, lux
        self.period_s = 1.0 / fps
        self.jpeg_quality = jpeg_quality
        self._rng = rng
        self._cond = threading.Condition()
        self._jpeg: bytes | None = None
        self._version = 0
        self.frames = 0
        self._stop = threading.Event()
        self._httpd = ThreadingHTTPServer((host, port), self._handler())
        self._httpd.daemon_threads = True
        self.host, self.port = host, int(self._httpd.server_address[1])
        self.url = f"http://{host}:{self.port}/video.cgi"
        self._threads = [
            threading.Thread(target=self._render_loop, name="sim-camera render", daemon=True),
            threading.Thread(target=self._httpd.serve_forever, name="sim-camera http", daemon=True),
        ]

    def start(self) -> SimCameraServer:
        for t in self._threads:
            t.start()
        return self

    def close(self) -> None:
        self._stop.set()
        with self._cond:
            self._cond.notify_all()
        self._httpd.shutdown()
        self._httpd.server_close()
        for t in self._threads:
            if t.is_alive():
                t.join(timeout=5.0)

    def __enter__(self) -> SimCameraServer:
        return self.start()

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # ---- rendering ---------------------------------------------------------------------
    def render_jpeg(self) -> bytes:
        """One view from the current pose, JPEG-encoded."""
        where = self.pose_fn()
        frame = self.renderer.render(
            Pose(where.x_m, where.y_m, where.heading_rad), where.pan_rad, self.lux, self._rng
        )
        ok, buf = cv2.imencode(".jpg", frame.image, [cv2.IMWRITE_JPEG_QUALITY, self.jpeg_quality])
        if not ok:  # pragma: no cover - OpenCV encodes any uint8 BGR image
            raise RuntimeError("JPEG encoding failed")
        return bytes(buf.tobytes())

    def _render_loop(self) -> None:
        while not self._stop.is_set():
            t0 = time.monotonic()
            data = self.render_jpeg()
            with self._cond:
                self._jpeg, self._version = data, self._version + 1
                self.frames += 1
                self._cond.notify_all()
            self._stop.wait(max(0.0, self.period_s - (time.monotonic() - t0)))

    def _next(self, after: int) -> tuple[bytes, int] | None:
        """The newest JPEG newer than version `after` (waits for it); None when stopping."""
        with self._cond:
            while not self._stop.is_set():
                if self._jpeg is not None and self._version > after:
                    return self._jpeg, self._version
                self._cond.wait(1.0)
        return None

    # ---- HTTP --------------------------------------------------------------------------
    def _handler(self) -> type[BaseHTTPRequestHandler]:
        server = self

        class Handler(BaseHTTPRequestHandler):
            protocol_version = "HTTP/1.0"

            def log_message(self, format: str, *args: object) -> None:
                pass

            def do_GET(self) -> None:
                path = self.path.split("?")[0]
                if path == "/image.jpg":
                    got = server._next(0)
                    if got is None:
                        self.send_error(503)
                        return
                    self.send_response(200)
                    self.send_header("Content-Type", "image/jpeg")
                    self.send_header("Content-Length", str(len(got[0])))
                    self.end_headers()
                    self.wfile.write(got[0])
                    return
                if path != "/video.cgi":
                    self.send_error(404, "try /video.cgi (MJPEG) or /image.jpg")
                    return
                self.send_response(200)
                self.send_header("Content-Type", f"multipart/x-mixed-replace;boundary={_BOUNDARY}")
                self.end_headers()
                seen = 0
                try:
                    while (got := server._next(seen)) is not None:
                        data, seen = got
                        head = f"--{_BOUNDARY}\r\nContent-Type: image/jpeg\r\n"
                        head += f"Content-Length: {len(data)}\r\n\r\n"
                        self.wfile.write(head.encode() + data + b"\r\n")
                        self.wfile.flush()
                except OSError:  # the client left
                    pass

        return Handler
