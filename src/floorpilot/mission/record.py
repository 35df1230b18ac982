"""A mission's folder: `log.jsonl` (one line a step), `video.mp4` (annotated camera frames;
`video.gif` where MP4 cannot be written), `trajectory.png` and `summary.json`.

Every log line is flushed as it is written, so a crash or Ctrl-C leaves a complete log up to
the last step; `MissionRecorder.finish` writes the summary and the plot in a `finally`.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.measures import Travel
from floorpilot.link.log import command_to_dict
from floorpilot.mission.sinks import SinkResult
from floorpilot.navigation.commands import Command
from floorpilot.navigation.navigator import NavState
from floorpilot.navigation.observe import Sighting
from floorpilot.sim.site import Pose, to_world
from floorpilot.vision.overlay import draw_overlay, ui_scale
from floorpilot.vision.result import FrameResult

__all__ = ["LOG_SCHEMA", "MissionRecorder", "PlotFn", "StepRecord", "Track", "pose_dict"]

LOG_SCHEMA = "floorpilot.mission-log/1"

#: Draws a mission's plot: (its track, the PNG path, the summary so far).
PlotFn = Callable[["Track", Path, dict[str, Any]], object]
_HUD_PX = 34


def pose_dict(pose: Pose | None) -> dict[str, float] | None:
    if pose is None:
        return None
    return {
        "x_m": round(pose.x_m, 4),
        "y_m": round(pose.y_m, 4),
        "heading_deg": round(math.degrees(pose.heading_rad), 2),
    }


@dataclass(frozen=True)
class StepRecord:
    """One step of the loop: the frame, what was seen, what was decided and how it went."""

    step: int
    mission_time_s: float  # robot time (simulated clock, or the sum of command durations)
    wall_s: float  # since the mission started
    state: NavState  # after the decision
    travel: Travel
    note: str
    believed: Pose  # odometry pose when the frame was taken
    true: Pose | None  # simulator only
    pan_rad: float
    frame_index: int | None = None
    frame_issue: str | None = None  # why there was no usable frame
    result: FrameResult | None = None
    target: Sighting | None = None
    commands: tuple[Command, ...] = ()
    outcomes: tuple[SinkResult, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        r = self.result
        t = self.target
        return {
            "step": self.step,
            "time_s": round(self.mission_time_s, 3),
            "wall_s": round(self.wall_s, 3),
            "state": self.state.value,
            "travel": self.travel.value,
            "note": self.note,
            "frame": self.frame_index,
            "frame_issue": self.frame_issue,
            "pan_deg": round(math.degrees(self.pan_rad), 2),
            "believed_pose": pose_dict(self.believed),
            "true_pose": pose_dict(self.true),
            "detect_ms": None if r is None else round(r.time_ms, 3),
            "tracked": False if r is None else r.tracked,
            "patterns": []
            if r is None
            else [
                {
                    "kind": p.kind.value,
                    "colour": p.colour,
                    "direction": None if p.direction is None else p.direction.value,
                    "D_L_m": round(p.d_l_m, 3),
                    "A_L_deg": round(math.degrees(p.a_l_rad), 2),
                }
                for p in r.patterns
            ],
            "target": None
            if t is None
            else {
                "index": t.index,
                "kind": t.kind.value,
                "D_L_m": round(t.distance_m, 3),
                "A_L_deg": round(math.degrees(t.bearing_rad), 2),
            },
            "commands": [command_to_dict(c) for c in self.commands],
            "outcomes": [
                {
                    "code": o.code,
                    "ok": o.ok,
                    "detail": o.detail,
                    "duration_s": round(o.duration_s, 3),
                }
                for o in self.outcomes
            ],
        }


@dataclass
class Track:
    """The path points of a mission, kept for its plot (floor frame of the poses)."""

    believed: list[Pose] = field(default_factory=list)
    true: list[Pose] = field(default_factory=list)
    sightings: list[tuple[float, float]] = field(default_factory=list)  # target positions
    arrivals: list[tuple[str, Pose]] = field(default_factory=list)


class MissionRecorder:
    """Writes a mission's folder; see the module docstring. State: the open files and the
    path points kept for the plot."""

    def __init__(self, out_dir: Path, config: Config, *, video: bool = True, fps: float = 5.0):
        self.out_dir = Path(out_dir)
        self.out_dir.mkdir(parents=True, exist_ok=True)
        self.config = config
        self.fps = fps
        self.log_path = self.out_dir / "log.jsonl"
        self._log = self.log_path.open("w", encoding="utf-8")
        self._want_video = video
        self._writer: cv2.VideoWriter | None = None
        self._gif_frames: list[NDArray[np.uint8]] = []
        self.video_path: Path | None = None
        self.video_frames = 0
        self.video_error: str | None = None
        self.track = Track()
        self.steps = 0

    def event(self, kind: str, **fields: Any) -> None:
        """A log line that is not a step (start, end, link events)."""
        self._write({"event": kind, **fields})

    def _write(self, line: dict[str, Any]) -> None:
        self._log.write(json.dumps(line, ensure_ascii=False) + "\n")
        self._log.flush()

    def step(self, record: StepRecord, image: NDArray[np.uint8] | None) -> None:
        self.steps += 1
        self._write({"event": "step", **record.to_dict()})
        where = record.true if record.true is not None else record.believed
        self.track.believed.append(record.believed)
        if record.true is not None:
            self.track.true.append(record.true)
        if record.target is not None:
            self.track.sightings.append(to_world(where, record.target.reference_m))
        if image is not None and self._want_video:
            self._video_frame(self._annotate(image, record))

    # ---- video ---------------------------------------------------------------------------
    def _annotate(self, image: NDArray[np.uint8], record: StepRecord) -> NDArray[np.uint8]:
        r = record.result
        if r is not None and r.patterns:
            target = None if record.target is None else record.target.index
            image = draw_overlay(image, r, self.config, target=target)
        h, w = image.shape[:2]
        k = ui_scale(image.shape)  # the status lines as large on a 1080p frame as on 480 rows
        hud, thick = round(_HUD_PX * k), max(1, round(k))
        out = np.zeros((h + hud, w, 3), np.uint8)
        out[hud:] = image
        head = (
            f"step {record.step}  t {record.mission_time_s:6.1f} s  {record.travel.value}  "
            f"{record.state.value}  pan {math.degrees(record.pan_rad):+.0f}"
        )
        font = cv2.FONT_HERSHEY_SIMPLEX
        org = (round(6 * k), round(13 * k))
        cv2.putText(out, head, org, font, 0.42 * k, (255, 255, 255), thick, cv2.LINE_AA)
        note = record.note[: int(w // (6 * k))]
        org = (round(6 * k), round(28 * k))
        cv2.putText(out, note, org, font, 0.38 * k, (120, 220, 255), thick, cv2.LINE_AA)
        return out

    def _video_frame(self, frame: NDArray[np.uint8]) -> None:
        if self._writer is None and not self._gif_frames and self.video_path is None:
            h, w = frame.shape[:2]
            path = self.out_dir / "video.mp4"
            writer = cv2.VideoWriter(str(path), cv2.VideoWriter.fourcc(*"mp4v"), self.fps, (w, h))
            if writer.isOpened():
                self._writer, self.video_path = writer, path
            else:
                writer.release()
                path.unlink(missing_ok=True)
                self.video_path = self.out_dir / "video.gif"
                self.video_error = "MP4 could not be opened; writing a GIF"
        if self._writer is not None:
            self._writer.write(frame)
        else:  # GIF: half size keeps the file small
            half = cv2.resize(frame, None, fx=0.5, fy=0.5)
            self._gif_frames.append(np.ascontiguousarray(half[..., ::-1], dtype=np.uint8))
        self.video_frames += 1

    def _close_video(self) -> None:
        if self._writer is not None:
            self._writer.release()
            self._writer = None
        elif self._gif_frames and self.video_path is not None:
            try:
                from PIL import Image
            except ImportError:
                self.video_error = "neither MP4 nor GIF can be written (install Pillow)"
                self.video_path = None
                return
            frames = [Image.fromarray(f) for f in self._gif_frames]
            frames[0].save(
                self.video_path,
                save_all=True,
                append_images=frames[1:],
                duration=int(1000 / self.fps),
                loop=0,
            )
            self._gif_frames = []

    # ---- end -----------------------------------------------------------------------------
    def finish(self, summary: dict[str, Any], plot: PlotFn | None = None) -> dict[str, Any]:
        """Close the video, draw the plot (`plot(track, path, summary)`), write the summary.
        Each part is attempted even when an earlier one fails; failures are named in the
        summary's `artifact_errors`."""
        errors: dict[str, str] = {}
        try:
            self._close_video()
        except Exception as exc:  # a broken video must not lose the summary
            errors["video"] = repr(exc)
        if self.video_error:
            errors.setdefault("video", self.video_error)
        artifacts: dict[str, str | None] = {
            "log": self.log_path.name,
            "video": self.video_path.name if self.video_path and self.video_frames else None,
            "trajectory": None,
        }
        if plot is not None:
            path = self.out_dir / "trajectory.png"
            try:
                plot(self.track, path, summary)
                artifacts["trajectory"] = path.name
            except Exception as exc:
                errors["trajectory"] = repr(exc)
        summary = {**summary, "video_frames": self.video_frames, "artifacts": artifacts}
        if errors:
            summary["artifact_errors"] = errors
        self.event("end", outcome=summary.get("outcome"), reason=summary.get("reason"))
        self._log.close()
        (self.out_dir / "summary.json").write_text(
            json.dumps(summary, indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
        )
        return summary
