"""Overlays: boxes and labels where the patterns are, sized to the frame."""

from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from floorpilot.config import load_config
from floorpilot.vision import detect
from floorpilot.vision.overlay import draw_overlay, ui_scale
from floorpilot.vision.result import FrameResult

GOLDEN = Path(__file__).resolve().parents[1] / "sim" / "golden"
CFG = load_config()


def _status_box_rows(shape: tuple[int, int]) -> int:
    """Rows of the status label's dark box on a white frame with nothing found."""
    frame = np.full((*shape, 3), 255, np.uint8)
    out = draw_overlay(frame, FrameResult(shape[1], shape[0], "floorpilot"), CFG)
    dark = np.flatnonzero((out[:, :40] < 40).all(axis=2).any(axis=1))
    return int(dark.max() - dark.min() + 1)


def test_labels_scale_with_the_frame():
    assert ui_scale((480, 640, 3)) == 1.0
    assert ui_scale((240, 320, 3)) == 1.0  # never smaller than a 480-row frame's
    assert ui_scale((1440, 1920, 3)) == 3.0
    small, large = _status_box_rows((480, 640)), _status_box_rows((1440, 1920))
    assert large == pytest.approx(3 * small, rel=0.2)


def test_overlay_boxes_the_patterns_in_the_frames_pixels():
    image = cv2.imread(str(GOLDEN / "harsh_bright.jpg"))
    big = cv2.resize(image, (1920, 1440), interpolation=cv2.INTER_LINEAR)
    result = detect(big, CFG)
    assert result.patterns
    out = draw_overlay(big, result, CFG, target=0)
    assert out.shape == big.shape
    assert np.array_equal(big, cv2.resize(image, (1920, 1440), interpolation=cv2.INTER_LINEAR))
    changed = (out != big).any(axis=2)
    for p in result.patterns:
        for c in p.circles:
            u0, v0, u1, v1 = c.bbox_px
            assert changed[v0, u0 : u1 + 1].mean() > 0.9  # the box's top and bottom edges
            assert changed[v1, u0 : u1 + 1].mean() > 0.9
            cu, cv = (round(x) for x in c.centroid_px)
            assert changed[cv, cu - 3 : cu + 4].all()  # the centre's cross
