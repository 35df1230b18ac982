"""One colour's blobs to its patterns: which lone large circles seek their partner."""

from __future__ import annotations

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import CircleSize, PatternKind
from floorpilot.vision.group import Grouping, Ring
from floorpilot.vision.per_colour import _lone_large
from floorpilot.vision.result import Blob

CFG = load_config()
CAMERA = CameraModel.from_config(CFG.camera)


def _ring(x: float, size: CircleSize) -> Ring:
    uv = CAMERA.ground_to_pixel([[x, 0.0]]).uv_px[0]
    blob = Blob("red", 400.0, (float(uv[0]), float(uv[1])), (0, 0, 1, 1), (60.0, 12.0), 0.0, False)
    radius = (CFG.patterns.large_diameter_m if size is CircleSize.LARGE else 0.1) / 2
    return Ring(blob, (x, 0.0), radius, size, 1.0)


def test_near_lone_large_circles_seek_a_partner_only_in_a_grainy_frame():
    near, far, paired = (
        _ring(1.8, CircleSize.LARGE),
        _ring(3.2, CircleSize.LARGE),
        _ring(1.2, CircleSize.LARGE),
    )
    small = _ring(0.95, CircleSize.SMALL)
    path = Grouping(PatternKind.PATH, "red", (small, paired), None, 0.9)
    rings = [near, far, paired, small]
    assert _lone_large(rings, [path], CFG, CAMERA) == [far]  # nearer, segmentation finds it
    assert _lone_large(rings, [path], CFG, CAMERA, grainy=True) == [near, far]
