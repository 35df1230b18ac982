"""Step 2 (vii)–(viii): connected blobs of one colour, their size, centroid, bounds and axes.

Blob measures come from the image moments of each component (centroid, and the ellipse of
equal second moments: full axes 4·√λ with the pixel's own 1/12 variance added), so they are
sub-pixel and need no contour. The outer contour is kept for the paper's eq. (17) and for
circles cut by the image edge.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.vision.result import Blob, BlobRejection, RejectedBlob

__all__ = ["BlobCandidate", "find_blobs", "moment_ellipse"]

Image = NDArray[Any]


@dataclass(frozen=True)
class BlobCandidate:
    """A blob with what later stages need beyond its measures: its outer contour (N, 2),
    full-image pixels, and its filled mask over its bounding box."""

    blob: Blob
    contour_px: NDArray[np.float64]
    mask: Image


def moment_ellipse(m: dict[str, float]) -> tuple[tuple[float, float], tuple[float, float], float]:
    """(centroid, full axes (major, minor), major-axis angle) from cv2.moments of a region."""
    m00 = m["m00"]
    cu, cv = m["m10"] / m00, m["m01"] / m00
    a, b, c = m["mu20"] / m00 + 1 / 12, m["mu11"] / m00, m["mu02"] / m00 + 1 / 12
    root = math.sqrt(max(((a - c) / 2) ** 2 + b * b, 0.0))
    l1, l2 = (a + c) / 2 + root, max((a + c) / 2 - root, 1e-12)
    angle = 0.5 * math.atan2(2 * b, a - c)
    return (cu, cv), (4 * math.sqrt(l1), 4 * math.sqrt(l2)), angle


def find_blobs(
    mask: Image,
    colour: str,
    *,
    t_min_area_px: int,
    offset_px: tuple[int, int] = (0, 0),
    image_size_px: tuple[int, int] | None = None,
) -> tuple[list[BlobCandidate], list[RejectedBlob]]:
    """Blobs of `mask` (uint8, non-zero = colour) of at least T pixels; `offset_px` places a
    region of interest in the full image of `image_size_px` (width, height)."""
    n, labels, stats, _ = cv2.connectedComponentsWithStatsWithAlgorithm(
        mask, 8, cv2.CV_32S, cv2.CCL_GRANA
    )
    ou, ov = offset_px
    width, height = image_size_px or (mask.shape[1], mask.shape[0])
    kept: list[BlobCandidate] = []
    rejected: list[RejectedBlob] = []
    for i in range(1, n):
        x, y, w, h, area = (int(v) for v in stats[i])
        bbox = (x + ou, y + ov, x + ou + w - 1, y + ov + h - 1)
        edge = bbox[0] <= 0 or bbox[1] <= 0 or bbox[2] >= width - 1 or bbox[3] >= height - 1
        if area < t_min_area_px:
            if area >= max(4, t_min_area_px // 4):  # report near misses, not speckle
                blob = Blob(
                    colour,
                    float(area),
                    (x + ou + w / 2, y + ov + h / 2),
                    bbox,
                    (float(max(w, h)), float(min(w, h))),
                    0.0,
                    edge,
                )
                rejected.append(RejectedBlob(blob, BlobRejection.TOO_SMALL))
            continue
        crop = np.ascontiguousarray((labels[y : y + h, x : x + w] == i).astype(np.uint8))
        m = cv2.moments(crop, binaryImage=True)
        (cu, cv), axes, angle = moment_ellipse(m)
        contours, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_NONE)
        outline = max(contours, key=len).reshape(-1, 2).astype(np.float64)
        contour = outline + np.array([x + ou, y + ov], np.float64)
        blob = Blob(colour, float(m["m00"]), (cu + x + ou, cv + y + ov), bbox, axes, angle, edge)
        kept.append(BlobCandidate(blob, contour, crop))
    return kept, rejected
