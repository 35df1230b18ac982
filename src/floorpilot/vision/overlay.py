"""Annotated frames: bounding boxes and labels with distances (the paper's Fig. 5.10)."""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.vision.result import FrameResult

__all__ = ["draw_overlay", "ui_scale"]

_FONT = cv2.FONT_HERSHEY_SIMPLEX


def _bgr(config: Config, colour: str) -> tuple[int, int, int]:
    spec = config.patterns.colours.get(colour)
    if spec is None or sum(spec.ink_rgb) < 150:  # black ink: draw in yellow to be seen
        return (0, 220, 255)
    r, g, b = spec.ink_rgb
    return (b, g, r)


def ui_scale(frame_shape: tuple[int, ...]) -> float:
    """How much larger labels and lines are drawn than on a 480-row frame (never smaller),
    so an annotated 1080p frame reads as a 480-row one does."""
    return max(1.0, frame_shape[0] / 480)


def _text(
    img: NDArray[Any],
    text: str,
    org: tuple[int, int],
    colour: tuple[int, int, int],
    k: float = 1.0,
) -> None:
    """Text on a dark box, readable on any floor (a thicker outline would not line up: Hershey
    glyphs advance further at a greater thickness), `k` times the size of a 480-row frame's."""
    thick = max(1, round(k))
    (w, h), base = cv2.getTextSize(text, _FONT, 0.42 * k, thick)
    u, v = org
    pad = round(2 * k)
    cv2.rectangle(img, (u - pad, v - h - pad), (u + w + pad, v + base), (0, 0, 0), cv2.FILLED)
    cv2.putText(img, text, org, _FONT, 0.42 * k, colour, thick, cv2.LINE_AA)


def draw_overlay(
    frame: NDArray[Any], result: FrameResult, config: Config, *, target: int | None = None
) -> NDArray[Any]:
    """A copy of `frame` with every pattern boxed and labelled: kind, colour, D_L, A_L and
    θ_R; each circle boxed and marked at its floor-correct centre; `target` highlighted."""
    out = np.array(frame, copy=True)
    k = ui_scale(out.shape)
    line = max(1, round(k))
    gap = round(3 * k)
    for i, p in enumerate(result.patterns):
        colour = _bgr(config, p.colour)
        u0 = min(c.bbox_px[0] for c in p.circles)
        v0 = min(c.bbox_px[1] for c in p.circles)
        u1 = max(c.bbox_px[2] for c in p.circles)
        v1 = max(c.bbox_px[3] for c in p.circles)
        thick = 3 * line if i == target else line
        cv2.rectangle(out, (u0 - gap, v0 - gap), (u1 + gap, v1 + gap), colour, thick, cv2.LINE_AA)
        for c in p.circles:
            cv2.rectangle(out, c.bbox_px[:2], c.bbox_px[2:], colour, line, cv2.LINE_AA)
            cu, cv = (round(x) for x in c.centroid_px)
            cv2.drawMarker(out, (cu, cv), colour, cv2.MARKER_CROSS, round(7 * k), line, cv2.LINE_AA)
            at = (c.bbox_px[2] + gap, c.bbox_px[3])
            _text(out, f"{math.hypot(*c.ground_m):.2f}m", at, colour, k)
        label = f"{p.kind.value} {p.colour}"
        if p.direction is not None:
            label += f" {p.direction.value}"
        line2 = f"D_L {p.d_l_m:.2f}m A_L {math.degrees(p.a_l_rad):+.1f}"
        if p.theta_r_rad is not None:
            line2 += f" thR {math.degrees(p.theta_r_rad):.0f}"
        top = max(v0 - round(22 * k), round(12 * k))
        _text(out, label, (u0, top), colour, k)
        _text(out, line2, (u0, top + round(13 * k)), colour, k)
    status = f"{result.mode} {result.time_ms:.1f} ms {len(result.patterns)} pattern(s)"
    if result.tracked:
        status += " (tracked)"
    if result.issue.value != "none":
        status += f" - {result.issue.value}"
    _text(out, status, (round(6 * k), out.shape[0] - round(8 * k)), (255, 255, 255), k)
    return out
