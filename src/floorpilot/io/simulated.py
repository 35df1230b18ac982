"""`SimSource`: the simulator's camera as a frame source.

Each read renders one frame from wherever `pose_fn` says the camera is now — typically
``SimRobot.camera_pose`` (x, y, heading and pan), or any callable giving a `Pose` (pan then
from `pan_fn`, or 0). The mission loop, or a board-side simulated robot, moves the robot; the
source only looks. Rendering is synchronous (≈ 10 ms at 640×480), so `timeout_s` is checked,
not waited on. All noise comes from the `rng` given, so a seed reproduces the frames.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Protocol

import numpy as np

from floorpilot.io.frames import (
    ContextMixin,
    Frame,
    FrameStatus,
    SourceEvent,
    SourceState,
    SourceStats,
    Tally,
    check_timeout_s,
)
from floorpilot.sim.render import RenderedFrame
from floorpilot.sim.robot import CameraPose
from floorpilot.sim.site import Pose

__all__ = ["FrameRenderer", "SimSource"]


class FrameRenderer(Protocol):
    """What `SimSource` needs of a renderer (`floorpilot.sim.render.Renderer` is one)."""

    def render(
        self, pose: Pose, pan_rad: float, lux: float, rng: np.random.Generator
    ) -> RenderedFrame: ...


class SimSource(ContextMixin):
    """Rendered frames of the simulated camera. State: the counters, the last rendering (its
    ground truth is `last_render.truth`) and whether the source is closed."""

    def __init__(
        self,
        renderer: FrameRenderer,
        pose_fn: Callable[[], Pose | CameraPose],
        *,
        lux: float,
        rng: np.random.Generator,
        pan_fn: Callable[[], float] | None = None,
        name: str = "sim",
        clock: Callable[[], float] = time.monotonic,
    ) -> None:
        if not lux > 0:
            raise ValueError(f"lux: {lux!r} must be > 0")
        self.renderer = renderer
        self.pose_fn = pose_fn
        self.pan_fn = pan_fn
        self.lux = float(lux)
        self._rng = rng
        self._name = name
        self._clock = clock
        self._tally = Tally()
        self._state = SourceState.OK
        self.last_render: RenderedFrame | None = None

    @property
    def name(self) -> str:
        return self._name

    @property
    def state(self) -> SourceState:
        return self._state

    def read(self, timeout_s: float = 1.0) -> Frame | SourceEvent:
        """Render the view from the current camera pose."""
        check_timeout_s(timeout_s)
        if self._state is SourceState.CLOSED:
            return SourceEvent(
                FrameStatus.CLOSED, self._name, self._state, self._clock(), f"{self._name} closed"
            )
        where = self.pose_fn()
        if isinstance(where, CameraPose):
            pose, pan_rad = Pose(where.x_m, where.y_m, where.heading_rad), where.pan_rad
        else:
            pose, pan_rad = where, 0.0
        if self.pan_fn is not None:
            pan_rad = self.pan_fn()
        rendered = self.renderer.render(pose, float(pan_rad), self.lux, self._rng)
        now_s, wall_s = self._clock(), time.time()
        frame = Frame(rendered.image, self._tally.captured, now_s, wall_s, self._name)
        self._tally.captured += 1
        self._tally.frames += 1
        self._tally.last_capture_s = now_s
        self.last_render = rendered
        return frame

    def stats(self) -> SourceStats:
        return self._tally.snapshot(self._state, self._clock())

    def close(self) -> None:
        self._state = SourceState.CLOSED

    def __repr__(self) -> str:
        return f"SimSource({self._name!r}, frames={self._tally.frames}, state={self._state.value})"
