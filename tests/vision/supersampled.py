"""Floor scenes for stage tests: discs on a grey floor drawn 4× supersampled through the
camera model, then reduced and blurred like a webcam's optics; and `red_path_needing`, the
check that a scene's red path is found only with the step under test."""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
import pytest
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.vision import detect
from floorpilot.vision.result import DetectedPattern

_K = 4  # supersampling per axis
_RIM = np.linspace(0, math.tau, 96, endpoint=False)


class Floor:
    """A 640×480 view of a grey floor, drawn on at `_K`× resolution."""

    def __init__(self, camera: CameraModel, grey: int = 120) -> None:
        self.camera = camera
        self.big = np.full((480 * _K, 640 * _K, 3), grey, np.uint8)

    def polygon(self, centre_m: tuple[float, float], radius_m: float) -> NDArray[np.int32]:
        """The image (supersampled pixels) of a floor circle, as a polygon."""
        rim = np.column_stack(
            [centre_m[0] + radius_m * np.cos(_RIM), centre_m[1] + radius_m * np.sin(_RIM)]
        )
        return np.round(self.camera.ground_to_pixel(rim).uv_px * _K).astype(np.int32)

    def disc(self, centre_m: tuple[float, float], radius_m: float, bgr: tuple[int, ...]) -> None:
        """Paint a floor disc."""
        cv2.fillPoly(self.big, [self.polygon(centre_m, radius_m)], bgr)

    def fill(self, corners_m: list[tuple[float, float]], bgr: tuple[int, ...]) -> None:
        """Paint a floor polygon (a sheet, a tile) given by its corners on the floor."""
        uv = self.camera.ground_to_pixel(np.asarray(corners_m, np.float64)).uv_px
        cv2.fillPoly(self.big, [np.round(uv * _K).astype(np.int32)], bgr)

    def frame(self) -> NDArray[np.uint8]:
        """The 640×480 frame: area-averaged, then blurred (σ 0.8 px)."""
        small = cv2.resize(self.big, (640, 480), interpolation=cv2.INTER_AREA)
        return np.asarray(cv2.GaussianBlur(small, (0, 0), 0.8), np.uint8)


def red_path_needing(
    monkeypatch: pytest.MonkeyPatch, name: str, stub: Any, frame: NDArray[np.uint8], config: Config
) -> DetectedPattern:
    """The one red path `detect` finds in `frame`, once it is checked that none is found with
    `per_colour.<name>` replaced by `stub` (the step under test turned off)."""
    import floorpilot.vision.per_colour as per_colour

    with monkeypatch.context() as m:
        m.setattr(per_colour, name, stub)
        assert [p for p in detect(frame, config).patterns if p.colour == "red"] == []
    (path,) = [p for p in detect(frame, config).patterns if p.colour == "red"]
    assert path.kind.value == "path"
    return path
