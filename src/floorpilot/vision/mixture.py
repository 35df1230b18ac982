"""Ink by its mix with the paper: pixels a far circle's blur made part ink, part paper.

Far away, a small circle images as a sliver two pixels high, every pixel of it a blend of
its ink and the white paper round it. The blend keeps little saturation, and its hue drifts
towards the paper's own slight tint, so a hue-and-saturation mask misses it; but in colour
space every such pixel lies on the line from the paper's colour to the ink's, a fraction α
of the way along it. A found circle of the same pattern shows both colours as this frame's
camera sees them (white balance, exposure and all): the ink in its core, the paper beside it.
`mixture_mask` keeps the pixels near that line, at least `least` of the way to the ink; a
floor's grey or a differently coloured mark sits off the line and stays out.

`remix` uses the same line for a blob that high camera gain broke up: its own pixels give
the ink, a ring just beyond it the paper, and the mask gives the whole circle back.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.vision.blobs import BlobCandidate, component_crop, components, measure_component
from floorpilot.vision.result import Blob

__all__ = ["InkLine", "core_bgr", "ink_line", "mixture_mask", "remix"]

Image = NDArray[Any]
_CORE = (0.0, 0.25, 0.5)  # ink samples: the centroid and ellipses at these fractions of the axes
_CORE_ANGLES = 8
_PAPER_PX = (2.0, 3.0, 4.0, 5.0)  # paper samples: this far past each end of the major axis
_PAPER_ACROSS = (-0.3, 0.0, 0.3)  # ... and off the axis by these fractions of the minor one
_LEAST_CONTRAST = 20.0  # least ink-to-paper distance (DN) for the line to mean anything
_REMIX_PAD_PX = 4  # `remix`: the paper ring at least this far beyond a blob's bounding box
_REMIX_LEAST = 0.4  # ... and its ink at least this far from paper to ink


@dataclass(frozen=True)
class InkLine:
    """The colour line from paper to ink (BGR, as the camera sees them)."""

    paper_bgr: NDArray[np.float32]
    ink_bgr: NDArray[np.float32]

    @functools.cached_property
    def contrast(self) -> float:
        """Distance from paper to ink in BGR, DN."""
        return float(np.linalg.norm(self.ink_bgr - self.paper_bgr))

    @functools.cached_property
    def affine(self) -> NDArray[np.float32]:
        """(3, 4) affine map of BGR to (α along the line, two offsets across it in DN): the
        paper maps to (0, 0, 0) and the ink to (1, 0, 0)."""
        u = [float(v) for v in self.ink_bgr - self.paper_bgr]
        length = math.sqrt(sum(v * v for v in u))
        n = [v / length for v in u]
        k = min(range(3), key=lambda i: abs(n[i]))  # the axis least along the line
        helper = [1.0 if i == k else 0.0 for i in range(3)]
        a = _unit(_cross(n, helper))
        b = _cross(n, a)
        rows = [[v / (length * length) for v in u], a, b]
        paper = [float(v) for v in self.paper_bgr]
        return np.array(
            [[*row, -sum(r * p for r, p in zip(row, paper, strict=True))] for row in rows],
            np.float32,
        )


def _cross(p: list[float], q: list[float]) -> list[float]:
    return [p[1] * q[2] - p[2] * q[1], p[2] * q[0] - p[0] * q[2], p[0] * q[1] - p[1] * q[0]]


def _unit(p: list[float]) -> list[float]:
    length = math.sqrt(sum(v * v for v in p))
    return [v / length for v in p]


def _sample_pattern() -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """(a, b, c) with the samples at x = a · major/2 + b, y = c · minor/2 along and across
    a blob's axes: first the core (`_CORE`, `_CORE_ANGLES`), then the paper (`_PAPER_PX`
    past each end, `_PAPER_ACROSS` off the axis)."""
    t = np.linspace(0.0, math.tau, _CORE_ANGLES, endpoint=False)
    core_a = np.concatenate([[0.0]] + [k * np.cos(t) for k in _CORE[1:]])
    core_c = np.concatenate([[0.0]] + [k * np.sin(t) for k in _CORE[1:]])
    ends = [(sign, m, f) for sign in (-1.0, 1.0) for m in _PAPER_PX for f in _PAPER_ACROSS]
    a = np.concatenate([core_a, [sign for sign, _, _ in ends]])
    b = np.concatenate([np.zeros(len(core_a)), [sign * m for sign, m, _ in ends]])
    c = np.concatenate([core_c, [f for _, _, f in ends]])
    for arr in (a, b, c):
        arr.setflags(write=False)
    return a, b, c


_SAMPLES = _sample_pattern()
_N_CORE = 1 + _CORE_ANGLES * (len(_CORE) - 1)


def _sampled_bgr(frame: Image, blob: Blob, part: slice) -> NDArray[np.float32] | None:
    """The median colour (BGR) of the samples `part` of `_SAMPLES` round `blob`; None when
    half of them are out of view."""
    (cu, cv), (major, minor), angle = blob.centroid_px, blob.axes_px, blob.angle_rad
    ca, sa = math.cos(angle), math.sin(angle)
    along, shift, across = (a[part] for a in _SAMPLES)
    x = along * (major / 2) + shift
    y = across * (minor / 2)
    u = np.rint(cu + ca * x - sa * y).astype(np.intp)
    v = np.rint(cv + sa * x + ca * y).astype(np.intp)
    h, w = frame.shape[:2]
    ok = (u >= 0) & (v >= 0) & (u < w) & (v < h)
    if 2 * int(np.count_nonzero(ok)) < len(ok):
        return None
    median: NDArray[np.float32] = np.median(frame[v[ok], u[ok]], axis=0).astype(np.float32)
    return median


_CORE_PART = slice(0, _N_CORE)
_PAPER_PART = slice(_N_CORE, None)


def core_bgr(frame: Image, blob: Blob) -> NDArray[np.float32] | None:
    """The median colour (BGR) of a found circle's core: its centroid and ellipses at a
    quarter and half of its axes (the ink of `ink_line`); None when half is out of view."""
    return _sampled_bgr(frame, blob, _CORE_PART)


def ink_line(frame: Image, blob: Blob) -> InkLine | None:
    """The ink and paper colours of a found circle's `blob`: the median of its core pixels,
    and of pixels a few past each end of its major axis (the paper beside a far circle's
    sliver; above and below it the next circle or the floor may be a pixel or two away).
    None when half of either is out of view or they hardly differ."""
    ink = core_bgr(frame, blob)
    paper = _sampled_bgr(frame, blob, _PAPER_PART)
    if ink is None or paper is None:
        return None
    line = InkLine(paper_bgr=paper, ink_bgr=ink)
    return line if line.contrast >= _LEAST_CONTRAST else None


def mixture_mask(
    crop_bgr: Image, line: InkLine, *, least: float = 0.25, spread: float = 0.3
) -> NDArray[np.bool_]:
    """Pixels of `crop_bgr` that blend the line's paper and ink: at least `least` of the way
    from paper to ink (at most 1.5 of it), and off the line by at most `spread` times how
    far along it they are."""
    coords = cv2.transform(np.asarray(crop_bgr, np.float32), line.affine)
    alpha, off_a, off_b = coords[..., 0], coords[..., 1], coords[..., 2]
    reach = alpha * np.float32(spread * line.contrast)
    off2 = off_a * off_a + off_b * off_b
    return np.asarray((alpha >= least) & (alpha <= 1.5) & (off2 <= reach * reach))


def remix(
    cand: BlobCandidate, frame: Image, image_size_px: tuple[int, int]
) -> BlobCandidate | None:
    """A grainy frame's blob segmented again by its own ink's blend with the paper round it:
    the ink is the median colour of its pixels, the paper that of the brighter half of the
    pixels round its bounding box, out to `_REMIX_PAD_PX` or half its minor axis beyond it;
    then, within its convex hull a few pixels wider, the part of the mixture mask (at least
    `_REMIX_LEAST` of the way to the ink) that overlaps the blob most, re-measured.
    None when it is no larger than the blob or the two colours hardly differ. At high gain
    chroma noise and blotches push half an ink's pixels under the saturation threshold, while
    the ink stays plainly darker and of its colour against the paper."""
    u0, v0, u1, v1 = cand.blob.bbox_px
    w, h = image_size_px
    pad = max(_REMIX_PAD_PX, int(cand.blob.axes_px[1] / 2))
    wu0, wv0, wu1, wv1 = (
        max(0, u0 - pad),
        max(0, v0 - pad),
        min(w - 1, u1 + pad),
        min(h - 1, v1 + pad),
    )
    window = np.ascontiguousarray(frame[wv0 : wv1 + 1, wu0 : wu1 + 1])
    inside = np.zeros(window.shape[:2], np.uint8)
    mask = cand.mask.astype(bool)
    inside[v0 - wv0 : v1 - wv0 + 1, u0 - wu0 : u1 - wu0 + 1][mask] = 1
    ring = np.ones_like(inside)
    ring[max(0, v0 - wv0 - 1) : v1 - wv0 + 2, max(0, u0 - wu0 - 1) : u1 - wu0 + 2] = 0
    around = window[ring > 0]
    if len(around) < 16 or not mask.any():
        return None
    grey = around.astype(np.float32) @ np.array([0.114, 0.587, 0.299], np.float32)
    paper = around[grey >= np.median(grey)]
    line = InkLine(
        np.median(paper, axis=0).astype(np.float32),
        np.median(window[inside > 0], axis=0).astype(np.float32),
    )
    if line.contrast < _LEAST_CONTRAST:
        return None
    # only near the blob: its convex hull a few pixels wider (the floor beyond a sheet's
    # edge is dark too, and at high gain of little colour)
    hull = cv2.convexHull(np.round(cand.contour_px - (wu0, wv0)).astype(np.int32))
    hull_mask = np.zeros_like(inside)
    cv2.fillConvexPoly(hull_mask, hull, 1)
    grow = 2 * max(1, round(cand.blob.axes_px[1] / 8)) + 1
    near: Image = cv2.dilate(hull_mask, np.ones((grow, grow), np.uint8))
    mixed = mixture_mask(window, line, least=_REMIX_LEAST).astype(np.uint8) & near
    n, labels, stats, _ = components(mixed)
    if n < 2:
        return None
    overlap = np.bincount(labels[inside > 0], minlength=n)
    overlap[0] = 0
    best = int(np.argmax(overlap))
    if best == 0 or stats[best, 4] <= cand.blob.area_px:
        return None
    x, y, bw, bh = (int(v) for v in stats[best, :4])
    part = component_crop(labels, best, x, y, bw, bh)
    return measure_component(part, stats[best], cand.blob.colour, (wu0, wv0), image_size_px)
