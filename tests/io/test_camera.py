"""Camera sources: folders, video files, the simulator, and live MJPEG over HTTP on 127.0.0.1
read through OpenCV — including a stream that drops, stalls or refuses, which must give events
within the read timeout, never a hang or an exception."""

from __future__ import annotations

import itertools
import math
import socket
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import pytest

import floorpilot.io as fio
from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.io import (
    CaptureKind,
    CaptureSource,
    FolderSource,
    Frame,
    FrameSource,
    FrameStatus,
    SimSource,
    SourceEvent,
    SourceSpecError,
    SourceState,
    capture_kind,
    display_name,
    open_source,
)
from floorpilot.sim.render import Renderer
from floorpilot.sim.robot import CameraPose, SimRobot
from floorpilot.sim.site import Pose
from floorpilot.sim.world import generate_site

SLACK_S = 0.5  # scheduling slack on two shared cores


def read_checked(source: FrameSource, timeout_s: float) -> Frame | SourceEvent:
    """One read, asserting it came back within its timeout."""
    t0 = time.monotonic()
    got = source.read(timeout_s)
    elapsed_s = time.monotonic() - t0
    assert elapsed_s <= timeout_s + SLACK_S, f"read({timeout_s}) took {elapsed_s:.2f} s"
    return got


def read_until(
    source: FrameSource,
    done: Callable[[list[Frame | SourceEvent]], bool],
    *,
    within_s: float,
    timeout_s: float = 0.5,
) -> list[Frame | SourceEvent]:
    """Read until `done(results so far)`, failing the test after `within_s`."""
    got: list[Frame | SourceEvent] = []
    deadline = time.monotonic() + within_s
    while time.monotonic() < deadline:
        got.append(read_checked(source, timeout_s))
        if done(got):
            return got
    raise AssertionError(f"not done within {within_s} s; last results: {got[-5:]}")


def is_status(status: FrameStatus) -> Callable[[list[Frame | SourceEvent]], bool]:
    return lambda got: isinstance(got[-1], SourceEvent) and got[-1].status is status


def got_frame(got: list[Frame | SourceEvent]) -> bool:
    return isinstance(got[-1], Frame)


def n_frames(n: int) -> Callable[[list[Frame | SourceEvent]], bool]:
    return lambda got: len(frames_of(got)) >= n


def as_event(got: Frame | SourceEvent) -> SourceEvent:
    assert isinstance(got, SourceEvent), f"expected an event, got frame {got}"
    return got


def as_frame(got: Frame | SourceEvent) -> Frame:
    assert isinstance(got, Frame), f"expected a frame, got {got}"
    return got


def frames_of(results: list[Frame | SourceEvent]) -> list[Frame]:
    return [r for r in results if isinstance(r, Frame)]


# ---- folders ---------------------------------------------------------------------------------
def test_folder_reads_sorted_images_and_skips_corrupt_files(tmp_path: Path) -> None:
    images = {}
    for name, level in [("f0002.png", 90), ("f0000.png", 10), ("f0001.jpg", 50)]:
        images[name] = np.full((48, 64, 3), level, np.uint8)
        assert cv2.imwrite(str(tmp_path / name), images[name])
    (tmp_path / "f0001b.png").write_bytes(b"\x89PNG not really an image")
    (tmp_path / "notes.txt").write_text("not an image suffix: ignored")
    with FolderSource(tmp_path) as source:
        assert [p.name for p in source.files] == [
            "f0000.png",
            "f0001.jpg",
            "f0001b.png",
            "f0002.png",
        ]
        got = [source.read(0.1) for _ in range(6)]
        stats = source.stats()
    labels = [r.label if isinstance(r, Frame) else r.status for r in got]
    assert labels == [
        "f0000.png",
        "f0001.jpg",
        FrameStatus.SKIPPED,
        "f0002.png",
        FrameStatus.ENDED,
        FrameStatus.ENDED,
    ]
    skipped = got[2]
    assert isinstance(skipped, SourceEvent)
    assert "f0001b.png" in skipped.detail
    assert not skipped.terminal
    assert got[4].terminal
    frames = frames_of(got)
    assert [f.index for f in frames] == [0, 1, 2]
    assert np.array_equal(frames[0].image, images["f0000.png"])
    assert abs(float(frames[1].image.mean()) - 50) < 3  # JPEG
    assert all(a.timestamp_s <= b.timestamp_s for a, b in itertools.pairwise(frames))
    assert (stats.frames, stats.skipped, stats.state) == (3, 1, SourceState.ENDED)


def test_folder_loop_and_failures(tmp_path: Path) -> None:
    cv2.imwrite(str(tmp_path / "a.png"), np.zeros((8, 8, 3), np.uint8))
    cv2.imwrite(str(tmp_path / "b.png"), np.ones((8, 8, 3), np.uint8))
    with FolderSource(tmp_path, loop=True) as source:
        got = [source.read(0.1) for _ in range(5)]
        assert [as_frame(r).label for r in got] == ["a.png", "b.png", "a.png", "b.png", "a.png"]
    assert as_event(source.read(0.1)).status is FrameStatus.CLOSED

    bad = tmp_path / "bad"
    bad.mkdir()
    (bad / "x.png").write_bytes(b"junk")
    with FolderSource(bad, loop=True) as source:
        statuses = [as_event(source.read(0.1)).status for _ in range(3)]
    assert statuses == [FrameStatus.SKIPPED, FrameStatus.FAILED, FrameStatus.FAILED]

    for path in (tmp_path / "missing", tmp_path / "empty"):
        if path.name == "empty":
            path.mkdir()
        with FolderSource(path) as source:
            event = source.read(0.1)
            assert isinstance(event, SourceEvent)
            assert event.status is FrameStatus.FAILED


# ---- video files -----------------------------------------------------------------------------
def test_video_file_round_trip_ends(tmp_path: Path) -> None:
    path = tmp_path / "clip.mp4"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10.0, (160, 120))
    assert writer.isOpened()
    levels = [20 + 15 * i for i in range(12)]
    for level in levels:
        writer.write(np.full((120, 160, 3), level, np.uint8))
    writer.release()
    with open_source(str(path)) as source:
        assert isinstance(source, CaptureSource)
        assert source.kind is CaptureKind.FILE
        got = read_until(
            source, lambda got: isinstance(got[-1], SourceEvent) and got[-1].terminal, within_s=10
        )
        stats = source.stats()
    frames = frames_of(got)
    assert len(frames) == 12
    assert as_event(got[-1]).status is FrameStatus.ENDED
    assert [f.index for f in frames] == list(range(12))
    assert all(f.image.shape == (120, 160, 3) and f.image.dtype == np.uint8 for f in frames)
    measured = [float(f.image.mean()) for f in frames]
    assert np.allclose(measured, levels, atol=4)  # every frame, in order (none dropped)
    assert all(a.timestamp_s < b.timestamp_s for a, b in itertools.pairwise(frames))
    assert (stats.frames, stats.drops, stats.reconnects) == (12, 0, 0)


def test_missing_video_file_fails_at_once(tmp_path: Path) -> None:
    with CaptureSource(str(tmp_path / "none.mp4")) as source:
        event = read_checked(source, 2.0)
    assert isinstance(event, SourceEvent)
    assert event.status is FrameStatus.FAILED
    assert "no such video file" in event.detail


# ---- simulator -------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def renderer() -> Renderer:
    cfg = load_config()
    small = cfg.simulator.model_copy(update={"site_size_m": (4.0, 4.0), "n_path_patterns": 2})
    site = generate_site(cfg.model_copy(update={"simulator": small}), np.random.default_rng(0))
    return Renderer(site, CameraModel.from_config(cfg.camera))


def test_sim_source_renders_from_the_robot_pose(renderer: Renderer) -> None:
    cfg = load_config()
    robot = SimRobot(cfg.robot, Pose(1.0, 1.0, 0.6), np.random.default_rng(3))
    with SimSource(renderer, robot.camera_pose, lux=1450.0, rng=np.random.default_rng(4)) as source:
        frames = [source.read(1.0) for _ in range(4)]
        assert source.last_render is not None
    assert all(isinstance(f, Frame) for f in frames)
    frames_ = frames_of(frames)
    assert all(f.image.shape == (480, 640, 3) and f.image.dtype == np.uint8 for f in frames_)
    assert [f.index for f in frames_] == [0, 1, 2, 3]
    assert all(a.timestamp_s < b.timestamp_s for a, b in itertools.pairwise(frames_))
    assert as_event(source.read(1.0)).status is FrameStatus.CLOSED
    assert source.stats().frames == 4


def test_sim_source_renders_what_the_renderer_renders(renderer: Renderer) -> None:
    """The pan comes from a CameraPose, or from pan_fn; the noise from the rng given."""
    pan_rad = math.radians(30)
    expected = renderer.render(Pose(1.0, 1.0, 0.6), pan_rad, 900.0, np.random.default_rng(7))
    by_camera_pose = SimSource(
        renderer,
        lambda: CameraPose(1.0, 1.0, 0.6, pan_rad),
        lux=900.0,
        rng=np.random.default_rng(7),
    )
    by_pan_fn = SimSource(
        renderer,
        lambda: Pose(1.0, 1.0, 0.6),
        lux=900.0,
        rng=np.random.default_rng(7),
        pan_fn=lambda: pan_rad,
    )
    unpanned = SimSource(
        renderer, lambda: Pose(1.0, 1.0, 0.6), lux=900.0, rng=np.random.default_rng(7)
    )
    with by_camera_pose, by_pan_fn, unpanned:
        images = [as_frame(s.read(1.0)).image for s in (by_camera_pose, by_pan_fn, unpanned)]
    assert np.array_equal(images[0], expected.image)
    assert np.array_equal(images[1], expected.image)
    assert not np.array_equal(images[2], expected.image)


# ---- live MJPEG over HTTP on 127.0.0.1 -------------------------------------------------------
def test_live_mjpeg_stream_drop_and_reconnect(ffmpeg_camera: Any) -> None:
    """ffmpeg serves MJPEG over HTTP; killing it drops the stream (RECONNECTING, not a hang);
    restarting it on the same port brings frames back through a reconnection."""
    ffmpeg_camera.start()
    source = CaptureSource(
        ffmpeg_camera.url,
        backoff_initial_s=0.1,
        backoff_max_s=0.4,
        read_timeout_s=1.0,
        open_timeout_s=2.0,
    )
    with source:
        got = read_until(source, n_frames(10), within_s=10)
        before = frames_of(got)
        assert len(before) >= 10
        assert before[0].image.shape == (480, 640, 3)
        assert all(a.index < b.index for a, b in itertools.pairwise(before))
        opened = source.stats()  # the first open may have needed retries while ffmpeg started

        ffmpeg_camera.kill()
        t_kill = time.monotonic()
        lost = read_until(source, is_status(FrameStatus.RECONNECTING), within_s=5)
        drop_detect_s = time.monotonic() - t_kill
        event = lost[-1]
        assert isinstance(event, SourceEvent)
        assert event.state is SourceState.RECONNECTING
        assert "stream lost" in event.detail or "cannot open" in event.detail

        ffmpeg_camera.start()
        t_restart = time.monotonic()
        back = read_until(source, got_frame, within_s=10)
        reconnect_s = time.monotonic() - t_restart
        back += read_until(source, n_frames(4), within_s=10)
        stats = source.stats()
    after_frames = frames_of(back)
    assert len(after_frames) >= 5
    assert after_frames[0].index > before[-1].index
    assert opened.losses == 0
    assert stats.losses >= 1
    assert stats.reconnects >= opened.reconnects + 1
    assert source.state is SourceState.CLOSED
    print(
        f"\nlive MJPEG (ffmpeg): {len(before)} frames before the drop, drop seen after "
        f"{drop_detect_s:.3f} s, first frame {reconnect_s:.3f} s after restart, "
        f"stats {stats}"
    )


def test_refused_url_reports_within_the_timeout(unused_port: int) -> None:
    url = f"http://127.0.0.1:{unused_port}/video.cgi"
    with CaptureSource(url, backoff_initial_s=0.05, backoff_max_s=0.1) as source:
        event = read_checked(source, 2.0)
        assert isinstance(event, SourceEvent)
        assert event.status is FrameStatus.RECONNECTING
        assert event.attempt >= 1
        assert event.retry_in_s is not None
    with CaptureSource(url, reconnect=False) as source:
        event = read_checked(source, 2.0)
        assert isinstance(event, SourceEvent)
        assert event.status is FrameStatus.FAILED
    with CaptureSource(url, backoff_initial_s=0.05, backoff_max_s=0.1, max_reconnects=2) as source:
        got = read_until(source, is_status(FrameStatus.FAILED), within_s=5)
        assert "gave up after 2" in as_event(got[-1]).detail
        assert source.stats().reconnects == 0


def test_silent_stream_times_out_then_reconnects(mjpeg_server: Any) -> None:
    """Our own MJPEG server goes silent mid-stream on its first connection: reads give TIMEOUT
    within their timeout, the read timeout turns the silence into a loss, and the second
    connection streams again — all through OpenCV's VideoCapture."""
    server = mjpeg_server(silent_after=(8,))
    source = CaptureSource(
        server.url, backoff_initial_s=0.1, read_timeout_s=0.8, open_timeout_s=2.0
    )
    with source:
        got = read_until(source, is_status(FrameStatus.TIMEOUT), within_s=10, timeout_s=0.3)
        assert 1 <= len(frames_of(got)) <= 8
        assert frames_of(got)[0].image.shape == (240, 320, 3)
        got += read_until(source, is_status(FrameStatus.RECONNECTING), within_s=5, timeout_s=0.3)
        got += read_until(source, got_frame, within_s=5, timeout_s=0.3)
        stats = source.stats()
    assert stats.losses == 1
    assert stats.reconnects == 1
    assert server.connections >= 2


def test_slow_reader_gets_the_newest_frame_and_drops_are_counted(mjpeg_server: Any) -> None:
    server = mjpeg_server(period_s=0.02)
    with CaptureSource(server.url, read_timeout_s=1.0, open_timeout_s=2.0) as source:
        first = as_frame(read_until(source, got_frame, within_s=5)[-1])
        time.sleep(0.4)  # the camera goes on at 50 fps
        late = as_frame(read_checked(source, 1.0))
        stats = source.stats()
    assert late.index >= first.index + 5  # the newest frame, not the next one
    assert stats.drops >= 4
    assert stats.last_frame_age_s is not None
    assert stats.last_frame_age_s < 0.5
    assert time.monotonic() - late.timestamp_s < 1.5


def test_server_that_never_answers_cannot_hang_the_reader() -> None:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as listener:
        listener.bind(("127.0.0.1", 0))
        listener.listen(8)  # the kernel accepts; nobody ever answers
        url = f"http://127.0.0.1:{listener.getsockname()[1]}/video.cgi"
        with CaptureSource(
            url, open_timeout_s=0.6, read_timeout_s=0.6, backoff_initial_s=0.1
        ) as source:
            event = as_event(read_checked(source, 0.2))
            assert event.status is FrameStatus.TIMEOUT
            assert event.state is SourceState.STARTING
            assert as_event(read_checked(source, 3.0)).status is FrameStatus.RECONNECTING
            t0 = time.monotonic()
            source.close()
            assert time.monotonic() - t0 < 0.6 + 0.5 + SLACK_S
            assert as_event(source.read(0.1)).status is FrameStatus.CLOSED


# ---- specs, values, API ----------------------------------------------------------------------
def test_open_source_chooses_by_spec(tmp_path: Path, unused_port: int) -> None:
    assert capture_kind("0") is CaptureKind.DEVICE
    assert capture_kind(2) is CaptureKind.DEVICE
    assert capture_kind("rtsp://127.0.0.1/live") is CaptureKind.STREAM
    assert capture_kind("http://127.0.0.1:8099/video.cgi") is CaptureKind.STREAM
    assert capture_kind("clip.mp4") is CaptureKind.FILE
    assert capture_kind("C://clip.mp4") is CaptureKind.FILE  # a drive letter, not a scheme
    with open_source(str(tmp_path), loop=True) as folder:
        assert isinstance(folder, FolderSource)
        assert folder.loop
    with open_source(f"http://127.0.0.1:{unused_port}/video.cgi", reconnect=False) as stream:
        assert isinstance(stream, CaptureSource)
        assert stream.kind is CaptureKind.STREAM
    for spec in ("sim", "", str(tmp_path / "nothing-here.mp4")):
        with pytest.raises(SourceSpecError):
            open_source(spec)
    assert (
        display_name("http://admin:secret@127.0.0.1/video.cgi") == "http://***@127.0.0.1/video.cgi"
    )
    assert display_name("0") == "camera 0"


def test_sources_meet_the_protocol(tmp_path: Path, renderer: Renderer) -> None:
    folder = FolderSource(tmp_path)
    capture = CaptureSource(str(tmp_path / "none.mp4"))
    sim = SimSource(renderer, lambda: Pose(1, 1, 0), lux=500.0, rng=np.random.default_rng(0))
    for source in (folder, capture, sim):
        assert isinstance(source, FrameSource)
        source.close()
        source.close()  # twice is harmless
        assert source.stats().state is SourceState.CLOSED
    with pytest.raises(ValueError, match="timeout_s"):
        folder.read(-1.0)
    with pytest.raises(ValueError, match="backoff_max_s"):
        CaptureSource("x.mp4", backoff_initial_s=1.0, backoff_max_s=0.5)
    assert [capture.backoff_delay_s(k) for k in (1, 2, 3, 7, 10_000)] == [0.2, 0.4, 0.8, 5.0, 5.0]


def test_public_api() -> None:
    assert len(set(fio.__all__)) == len(fio.__all__)
    for name in fio.__all__:
        assert hasattr(fio, name), name
