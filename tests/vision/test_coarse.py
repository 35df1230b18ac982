"""The half-resolution candidate search: a far pattern joined into one piece too wide for a
circle is cut at its own rim level, as at full resolution, and still searched."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.vision import detect
from floorpilot.vision.coarse import coarse_boxes
from vision.supersampled import Floor

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)
BLUE_BGR = (150, 40, 30)


def _far_destination(middle_m: tuple[float, float], angle_deg: float) -> NDArray[np.uint8]:
    """Grey floor, a pale sheet, a blue destination (large, small, large) whose line is
    `angle_deg` off the view: 4× supersampled and blurred like a webcam's optics."""
    floor = Floor(CAMERA)
    a, sp = math.radians(angle_deg), CFG.patterns.spacing_m
    step = (sp * math.cos(a), sp * math.sin(a))
    floor.disc(middle_m, 0.45, (205, 210, 212))  # the sheet
    for j, d in ((-1, CFG.patterns.large_diameter_m), (0, CFG.patterns.small_diameter_m)):
        for side in (j, -j):
            floor.disc(
                (middle_m[0] + side * step[0], middle_m[1] + side * step[1]), d / 2, BLUE_BGR
            )
    return floor.frame()


def test_a_far_destination_joined_at_half_resolution_is_still_searched(monkeypatch):
    """At 3.6 m, 15° off the view, the lenient half-resolution mask joins the three
    circles into one piece wider than a circle could be there; its rim cut parts them, so
    the region is searched at full resolution and the destination found (it was not: the
    piece was dropped for its width)."""
    import floorpilot.vision.coarse as coarse

    middle = (3.6, -0.5)
    frame = _far_destination(middle, 15.0)
    centre = CAMERA.ground_to_pixel([list(middle)]).uv_px[0]
    boxes, _ = coarse_boxes(frame, CFG, CAMERA)
    assert any(b[0] <= centre[0] <= b[2] and b[1] <= centre[1] <= b[3] for b in boxes["blue"])
    (found,) = [p for p in detect(frame, CFG).patterns if p.colour == "blue"]
    assert found.kind.value == "destination"
    assert math.dist(found.position_m, middle) < 0.1
    with monkeypatch.context() as m:
        m.setattr(coarse, "_parts_a_circle", lambda *args, **kwargs: False)
        assert "blue" not in coarse_boxes(frame, CFG, CAMERA)[0]
        assert [p for p in detect(frame, CFG).patterns if p.colour == "blue"] == []
