"""The mission loop when things go wrong, and its command sinks (simulator and robot link)."""

from __future__ import annotations

import json
import math
import time

import cv2
import numpy as np
import pytest

from floorpilot.config import load_config
from floorpilot.io.frames import FrameStatus, SourceEvent, SourceState
from floorpilot.link.client import RobotLink
from floorpilot.link.drivers import planned_duration_s
from floorpilot.mission import (
    LinkSink,
    SimSink,
    SinkResult,
    run_mission,
    run_sim_mission,
    sim_mission,
)
from floorpilot.mission.sinks import dead_reckon
from floorpilot.navigation.commands import Move, Pan, Rotate, Stop
from floorpilot.navigation.navigator import Navigator
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose


@pytest.fixture
def built():
    return sim_mission(load_config(None, {"simulator.seed": 1}))


def read_log(path):
    return [json.loads(line) for line in (path / "log.jsonl").read_text().splitlines()]


class Wrapped:
    """A sink that misbehaves on the n-th command."""

    def __init__(self, inner, n, *, exc=None, result=None):
        self.inner, self.n, self.exc, self.result, self.calls = inner, n, exc, result, []

    @property
    def name(self):
        return "wrapped"

    def execute(self, command):
        self.calls.append(command)
        if len(self.calls) == self.n:
            if self.exc is not None:
                raise self.exc
            return self.result
        return self.inner.execute(command)

    def stop(self):
        self.calls.append("stop")


def run(m, sink=None, source=None, out=None, **kw):
    return run_mission(
        config=m.config,
        source=source or m.source,
        sink=sink or m.sink,
        navigator=m.navigator,
        out_dir=out,
        start=m.start,
        truth=m.truth,
        **kw,
    )


def test_an_internal_fault_still_leaves_log_and_summary(built, tmp_path):
    sink = Wrapped(built.sink, 5, exc=RuntimeError("driver bug"))
    with pytest.raises(RuntimeError, match="driver bug"):
        run(built, sink, out=tmp_path)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["failure"] == "internal_error"
    assert "driver bug" in summary["crash"]
    assert sink.calls[-1] == "stop"
    log = read_log(tmp_path)
    assert log[0]["event"] == "start"
    assert log[-1]["event"] == "end"


def test_ctrl_c_aborts_cleanly(built, tmp_path):
    class Interrupting:
        name = "interrupting"

        def __init__(self, inner):
            self.inner, self.reads = inner, 0

        def read(self, timeout_s=1.0):
            self.reads += 1
            if self.reads == 4:
                raise KeyboardInterrupt
            return self.inner.read(timeout_s)

    result = run(built, source=Interrupting(built.source), out=tmp_path)
    assert result.summary["outcome"] == "aborted"
    assert result.summary["failure"] == "aborted"
    assert json.loads((tmp_path / "summary.json").read_text())["outcome"] == "aborted"
    assert len([x for x in read_log(tmp_path) if x["event"] == "step"]) == 3


def test_a_camera_that_dies_stops_the_robot(built, tmp_path):
    class Dying:
        name = "dying"

        def __init__(self, inner):
            self.inner, self.reads = inner, 0

        def read(self, timeout_s=1.0):
            self.reads += 1
            if self.reads > 3:
                return SourceEvent(
                    FrameStatus.FAILED, "cam", SourceState.FAILED, time.monotonic(), "unplugged"
                )
            return self.inner.read(timeout_s)

    sink = Wrapped(built.sink, 10_000)
    result = run(built, sink, source=Dying(built.source), out=tmp_path)
    assert result.summary["failure"] == "camera_lost"
    assert "unplugged" in result.summary["detail"]
    assert sink.calls[-1] == Stop()


def test_a_lost_link_stops_the_mission(built, tmp_path):
    lost = SinkResult(False, "timeout", "no result within 3 s", 0.0, link_lost=True)
    sink = Wrapped(built.sink, 3, result=lost)
    result = run(built, sink, out=tmp_path)
    assert result.summary["failure"] == "link_lost"
    assert sink.calls[-1] == "stop"
    assert any(x["event"] == "link_lost" for x in read_log(tmp_path))


def test_video_falls_back_to_gif(built, tmp_path, monkeypatch):
    class Closed:
        fourcc = staticmethod(cv2.VideoWriter.fourcc)

        def __init__(self, *a, **k):
            pass

        def isOpened(self):  # noqa: N802 - the OpenCV name
            return False

        def release(self):
            pass

    monkeypatch.setattr(cv2, "VideoWriter", Closed)
    built.config = load_config(None, {"simulator.seed": 1, "navigator.max_steps": 6})
    built.navigator = Navigator(built.config)
    result = run_sim_mission(built, tmp_path, video=True, plot=False)
    assert result.summary["artifacts"]["video"] == "video.gif"
    from PIL import Image

    with Image.open(tmp_path / "video.gif") as gif:
        assert gif.n_frames == result.summary["video_frames"] == result.summary["frames"] == 7


def test_dead_reckoning_and_durations():
    p = dead_reckon(Pose(1.0, 2.0, math.pi / 2), Move(0.5))
    assert (p.x_m, p.y_m) == pytest.approx((1.0, 2.5))
    p = dead_reckon(p, Rotate(math.pi))
    assert p.heading_rad == pytest.approx(-math.pi / 2)
    assert dead_reckon(p, Pan(0.3)) == p
    cfg = load_config(None, {}).robot
    assert planned_duration_s(Move(-0.5), cfg, 0.0) == pytest.approx(2.0)
    assert planned_duration_s(Rotate(math.radians(90)), cfg, 0.0) == pytest.approx(1.5)
    assert planned_duration_s(Pan(math.radians(60)), cfg, math.radians(-60)) == pytest.approx(1.0)


def test_sim_sink_reports_the_site_edge():
    robot = SimRobot(
        load_config(None, {}).robot,
        Pose(1.0, 1.0, math.pi),
        np.random.default_rng(0),
        bounds_m=(5.0, 5.0),
        margin_m=0.15,
    )
    out = SimSink(robot).execute(Move(2.0))
    assert out.ok
    assert out.blocked
    assert out.code == "stopped_at_boundary"
    refused = SimSink(robot).execute(Move(99.0))
    assert not refused.ok
    assert refused.code == "refused_limit"


def test_link_sink_over_the_real_protocol():
    robot = load_config(None, {}).robot
    with RobotLink.open("sim://?speedup=100", robot=robot) as link:
        assert link.wait_connected(5.0)
        sink = LinkSink(link, robot, pause_s=5.0)
        out = sink.execute(Move(0.5))
        assert out.ok
        assert out.code == "done"
        assert out.duration_s > 0
        assert sink.execute(Pan(math.radians(30))).ok
        bad = sink.execute(Move(99.0))
        assert not bad.ok
        assert not bad.link_lost


def test_link_sink_times_out_when_nobody_answers():
    robot = load_config(None, {}).robot
    with RobotLink.open("loop://", robot=robot) as link:  # our own frames come back: no board
        out = LinkSink(link, robot, pause_s=0.3).execute(Move(0.1))
    assert not out.ok
    assert out.link_lost
    assert out.code == "timeout"
