"""THE mission loop, the same for the simulator and a real robot:

    frame source → detect → navigator → command sink (wait for completion) → next frame

`run_mission` owns nothing but the loop: the caller builds the source, the sink and the
navigator (`floorpilot.mission.simulated` does it for the simulator). It keeps the odometry
pose (the sink's own when it reports one, else the commands integrated), feeds the detector the
camera's pan and a prediction of where the last patterns should now be (tracking, floorpilot
mode), and records every step. A lost camera or link, Ctrl-C or an internal fault stop the
robot and still end in a complete log and `summary.json`.
"""

from __future__ import annotations

import contextlib
import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from rich.console import Console
from rich.progress import BarColumn, Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.io.frames import Frame, FrameSource, SourceEvent
from floorpilot.link.log import describe_command
from floorpilot.mission.record import MissionRecorder, PlotFn, StepRecord, pose_dict
from floorpilot.mission.sinks import CommandSink, SinkResult, dead_reckon
from floorpilot.navigation.commands import Command, Move, Pan, Rotate
from floorpilot.navigation.navigator import (
    Decision,
    FailureReason,
    Navigator,
    NavState,
    RobotReport,
)
from floorpilot.navigation.predict import predict_frame
from floorpilot.patterns.layout import PatternKind
from floorpilot.sim.site import Pose
from floorpilot.vision.pipeline import detect
from floorpilot.vision.result import FrameResult

__all__ = ["MissionResult", "TruthProbe", "run_mission"]

_FRAME_TIMEOUT_S = 2.0
_ORIGIN = Pose(0.0, 0.0, 0.0)
_STALE_READS = 20  # frames from before the robot stopped, skipped at most per step


@dataclass
class TruthProbe:
    """What only the simulator knows: the true pose and its clock. Hardware missions pass
    None."""

    true_pose: Callable[[], Pose]
    clock_s: Callable[[], float]


@dataclass
class MissionResult:
    """What `run_mission` returns: the navigator's end and the figures of the summary."""

    decision: Decision
    summary: dict[str, Any]
    at_destination_true: Pose | None = None  # simulator: true pose at the declared arrival
    final_true: Pose | None = None
    met_edge: bool = False  # a move was cut short by the site's edge
    crash: str | None = None
    out_dir: Path = field(default_factory=Path)


class _Display:
    """The rich progress line: state, patterns reached, steps against the budget, elapsed."""

    def __init__(self, enabled: bool, max_steps: int, console: Console | None) -> None:
        self.progress: Progress | None = None
        if enabled:
            self.progress = Progress(
                SpinnerColumn(),
                TextColumn("[bold]{task.fields[travel]:<8}[/] {task.fields[state]:<14}"),
                BarColumn(bar_width=24),
                TextColumn("step {task.completed:>3.0f}/{task.total:.0f}"),
                TextColumn("patterns {task.fields[reached]:>2}"),
                TimeElapsedColumn(),
                console=console or Console(stderr=True),
                transient=False,
            )
            self.task = self.progress.add_task(
                "mission", total=max_steps, travel="outbound", state="acquire", reached=0
            )
            self.progress.start()

    def update(self, navigator: Navigator) -> None:
        if self.progress is not None:
            s = navigator.status()
            self.progress.update(
                self.task,
                completed=s.steps,
                travel=s.travel.value,
                state=s.state.value,
                reached=s.patterns_reached,
            )

    def close(self) -> None:
        if self.progress is not None:
            self.progress.stop()


class _PanConfigs:
    """The configuration and camera model for each commanded pan (few distinct values)."""

    def __init__(self, config: Config) -> None:
        self.config = config
        self._cache: dict[float, tuple[Config, CameraModel]] = {}

    def get(self, pan_rad: float) -> tuple[Config, CameraModel]:
        key = round(pan_rad, 9)
        if key not in self._cache:
            camera = self.config.camera.model_copy(update={"pan_deg": math.degrees(pan_rad)})
            cfg = self.config.model_copy(update={"camera": camera})
            self._cache[key] = (cfg, CameraModel.from_config(camera))
        return self._cache[key]


def run_mission(
    *,
    config: Config,
    source: FrameSource,
    sink: CommandSink,
    navigator: Navigator,
    out_dir: Path,
    start: Pose = _ORIGIN,
    truth: TruthProbe | None = None,
    judge: Callable[[MissionResult], dict[str, Any]] | None = None,
    plot: PlotFn | None = None,
    summary_extra: dict[str, Any] | Callable[[], dict[str, Any]] | None = None,
    progress: bool = False,
    video: bool = True,
    console: Console | None = None,
    settle_s: float = 0.0,
) -> MissionResult:
    """Run one mission to its end and write its folder; see the module docstring.

    `judge(result)` adds the verdict (simulator) to the summary; it must set ``outcome``.
    Without one, the outcome is ``done`` or ``failed`` as the navigator ended. Ctrl-C ends
    the mission as ``aborted``; an internal fault is re-raised after the folder is written.
    `settle_s`: a live camera's frame must be taken this long after the robot stopped.
    `summary_extra`: more summary fields, or a function giving them at the end."""
    t0 = time.monotonic()
    loop = _Loop(config, sink, navigator, start, truth, settle_s)
    recorder = MissionRecorder(out_dir, config, video=video)
    recorder.event(
        "start",
        route=navigator.route_colour,
        mode=config.navigator.mode,
        sink=sink.name,
        source=source.name,
        start_pose=pose_dict(start),
    )
    display = _Display(progress, config.navigator.max_steps, console)
    result = MissionResult(
        decision=Decision((), navigator.state, navigator.travel, ""),
        summary={},
        out_dir=Path(out_dir),
    )
    try:
        while not navigator.finished:
            loop.step(source, recorder, result, t0)
            display.update(navigator)
    except KeyboardInterrupt:
        loop.last = navigator.abort(FailureReason.ABORTED, "interrupted (Ctrl-C)")
        _safe_stop(sink)
    except Exception as exc:
        result.crash = f"{type(exc).__name__}: {exc}"
        loop.last = navigator.abort(FailureReason.INTERNAL_ERROR, result.crash)
        _safe_stop(sink)
        raise
    finally:
        display.close()
        result.decision = loop.last
        result.final_true = truth.true_pose() if truth is not None else None
        extra = summary_extra() if callable(summary_extra) else summary_extra
        summary = {**loop.summary(time.monotonic() - t0), **(extra or {})}
        summary["met_edge"] = result.met_edge
        if result.crash is not None:
            summary["crash"] = result.crash
        status = navigator.status()
        summary["outcome"] = "done" if status.state is NavState.DONE else "failed"
        if status.failure is FailureReason.ABORTED:
            summary["outcome"] = "aborted"
        if judge is not None and status.failure is not FailureReason.ABORTED:
            try:
                summary.update(judge(result))
            except Exception as exc:  # the verdict must not cost the summary
                summary["judge_error"] = repr(exc)
        result.summary = recorder.finish(summary, plot)
    return result


class _Loop:
    """The loop's state between steps: odometry, pan, the last detections, counters."""

    def __init__(
        self,
        config: Config,
        sink: CommandSink,
        navigator: Navigator,
        start: Pose,
        truth: TruthProbe | None,
        settle_s: float,
    ) -> None:
        self.config, self.sink, self.navigator, self.truth = config, sink, navigator, truth
        self.pans = _PanConfigs(config)
        self.tracking = (
            config.detector.mode == "floorpilot" and config.navigator.mode == "floorpilot"
        )
        self.believed, self.pan_rad = start, 0.0
        self.report = RobotReport(start, 0.0)
        self.previous: tuple[FrameResult, Pose] | None = None
        self.robot_time_s = 0.0
        self.frames = self.frame_events = 0
        self.distance_m = self.rotation_rad = 0.0
        self.detect_ms: list[float] = []
        self.last = Decision((), navigator.state, navigator.travel, "")
        self.settle_s = settle_s
        self.done_at_s = -math.inf
        self.stale_frames = 0

    def now_s(self) -> float:
        return self.truth.clock_s() if self.truth is not None else self.robot_time_s

    def step(
        self, source: FrameSource, recorder: MissionRecorder, result: MissionResult, t0: float
    ) -> None:
        nav = self.navigator
        got = self.fresh_frame(source)
        at_frame, pan_at_frame = self.believed, self.pan_rad
        true_at_frame = self.truth.true_pose() if self.truth is not None else None
        frame: Frame | None = None
        det: FrameResult | None = None
        issue: str | None = None
        if isinstance(got, SourceEvent):
            self.frame_events += 1
            issue = f"{got.status.value}: {got.detail}"
            if got.terminal:
                decision = nav.abort(FailureReason.CAMERA_LOST, issue)
            else:
                decision = nav.step(None, self.report)
        else:
            frame = got
            self.frames += 1
            cfg, camera = self.pans.get(self.pan_rad)
            hint = None
            if self.tracking and self.previous is not None:
                hint = predict_frame(self.previous[0], self.previous[1], self.believed, camera)
            det = detect(frame.image, cfg, previous=hint, colours=(nav.route_colour,))
            self.detect_ms.append(det.time_ms)
            self.previous = (det, self.believed) if det.patterns else None
            decision = nav.step(det, self.report)
        outcomes, why, lost = self.execute(decision.commands)
        if decision.arrival is not None:
            where = self.truth.true_pose() if self.truth is not None else self.believed
            if decision.arrival is PatternKind.DESTINATION and self.truth is not None:
                result.at_destination_true = where
            recorder.track.arrivals.append((decision.arrival.value, where))
        if any(o.blocked for o in outcomes):
            result.met_edge = True

        def write(d: Decision, done: tuple[SinkResult, ...]) -> None:
            recorder.step(
                StepRecord(
                    step=nav.steps,
                    mission_time_s=self.now_s(),
                    wall_s=time.monotonic() - t0,
                    state=d.state,
                    travel=d.travel,
                    note=d.note,
                    believed=at_frame,
                    true=true_at_frame,
                    pan_rad=pan_at_frame,
                    frame_index=None if frame is None else frame.index,
                    frame_issue=issue,
                    result=det,
                    target=d.target,
                    commands=d.commands,
                    outcomes=done,
                ),
                None if frame is None else frame.image,
            )

        write(decision, outcomes)
        if lost and not nav.finished:  # a robot that loses its link stops
            decision = nav.abort(FailureReason.LINK_LOST, why or "link lost")
            _safe_stop(self.sink)
            recorder.event("link_lost", detail=why)
        blocked = any(o.blocked for o in outcomes)
        self.report = RobotReport(self.believed, self.pan_rad, why, blocked)
        self.last = decision

    def fresh_frame(self, source: FrameSource) -> Frame | SourceEvent:
        """The next frame taken at least `settle_s` after the last command finished (a live
        camera may hand over a frame from before or during the motion)."""
        got = source.read(_FRAME_TIMEOUT_S)
        if self.settle_s <= 0:
            return got
        for _ in range(_STALE_READS):
            if isinstance(got, SourceEvent) or got.timestamp_s >= self.done_at_s + self.settle_s:
                return got
            self.stale_frames += 1
            got = source.read(_FRAME_TIMEOUT_S)
        return got

    def execute(
        self, commands: tuple[Command, ...]
    ) -> tuple[tuple[SinkResult, ...], str | None, bool]:
        """Carry out `commands` in order, stopping at the first that fails."""
        outcomes: list[SinkResult] = []
        for command in commands:
            out = self.sink.execute(command)
            outcomes.append(out)
            self.robot_time_s += out.duration_s
            if out.ok:
                reckoned = dead_reckon(self.believed, command)
                self.believed = out.odometry if out.odometry is not None else reckoned
                if isinstance(command, Pan):
                    self.pan_rad = command.angle_rad
                elif isinstance(command, Move):
                    self.distance_m += abs(command.distance_m)
                elif isinstance(command, Rotate):
                    self.rotation_rad += abs(command.angle_rad)
            if out.link_lost or not out.ok:
                what = f"{describe_command(command)}: {out.code}: {out.detail}"
                self.done_at_s = time.monotonic()
                return tuple(outcomes), what, out.link_lost
        self.done_at_s = time.monotonic()
        return tuple(outcomes), None, False

    def summary(self, wall_s: float) -> dict[str, Any]:
        s = self.navigator.status()
        ms = sorted(self.detect_ms)
        return {
            "schema": "floorpilot.mission/1",
            "navigator_state": s.state.value,
            "failure": None if s.failure is None else s.failure.value,
            "detail": s.detail,
            "route": self.navigator.route_colour,
            "mode": self.config.navigator.mode,
            "search": self.config.navigator.search,
            "steps": s.steps,
            "frames": self.frames,
            "frame_events": self.frame_events,
            "stale_frames_skipped": self.stale_frames,
            "mission_time_s": round(self.now_s(), 2),
            "wall_time_s": round(wall_s, 2),
            "distance_m": round(self.distance_m, 3),
            "rotation_deg": round(math.degrees(self.rotation_rad), 1),
            "patterns_reached": s.patterns_reached,
            "sweeps": s.sweeps,
            "search_legs": s.search_legs,
            "jumps_rejected": s.jumps_rejected,
            "revisits_rejected": s.revisits_rejected,
            "relooks": s.relooks,
            "detect_ms_median": round(ms[len(ms) // 2], 3) if ms else None,
            "final_believed_pose": pose_dict(self.believed),
        }


def _safe_stop(sink: CommandSink) -> None:
    with contextlib.suppress(Exception):  # best effort once something already failed
        sink.stop()
