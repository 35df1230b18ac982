"""Drawing the scene objects (sheets, circles, clutter) into a frame's floor albedo.

`ScenePolygons` holds a site's object polygons concatenated into one vertex array, with a
bounding circle per object. Per frame it drops whole objects out of view by their bounding
circles, clips the survivors to the near plane where they cross it, projects the vertices
(for a pinhole camera through the floor's homography, else `CameraModel.ground_to_pixel`)
and fills them bottom to top with `floorpilot.sim.polyfill`.

numpy's per-call cost dominates these small arrays: rows are gathered with `take` and (N, 2)
reductions run column by column, both many times faster than their generic forms.
"""

from __future__ import annotations

import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.polyfill import (
    SHIFT,
    aa_points,
    blend_coverage,
    coverage_boxes,
    coverage_points,
    half_pixel_inwards,
)
from floorpilot.sim.scene import SceneObject
from floorpilot.sim.site import Pose

__all__ = ["NEAR_M", "ScenePolygons"]

F64 = NDArray[np.float64]
U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely

NEAR_M = 0.02  # near clipping distance in front of the lens


class ScenePolygons:
    """A site's scene objects, ready to draw through one camera. State: the concatenated
    world vertices, per-object index ranges and bounding circles, the camera's view planes."""

    def __init__(self, scene: tuple[SceneObject, ...], camera: CameraModel) -> None:
        self.scene = scene
        self._vertices = np.vstack([obj.polygon_m for obj in scene]) if scene else np.zeros((0, 2))
        sizes = np.array([len(obj.polygon_m) for obj in scene], dtype=np.intp)
        self._sizes = sizes
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        # each vertex's index step to the previous and the next vertex of its polygon
        self._to_prev, self._to_next = _cyclic_steps(self._starts, sizes)
        self._exact = np.array([obj.exact for obj in scene], dtype=np.bool_)
        # A bounding circle per object (world frame) to cull whole objects before projecting.
        self._centres = np.array(
            [(obj.polygon_m.min(axis=0) + obj.polygon_m.max(axis=0)) / 2 for obj in scene]
        ).reshape(-1, 2)
        self._radii = np.array(
            [
                float(np.max(np.hypot(*(obj.polygon_m - c).T)))
                for obj, c in zip(scene, self._centres, strict=True)
            ]
        )
        self._cam_from_pixel = np.linalg.inv(camera.camera_matrix)
        self._view_planes = (
            _view_planes(camera, camera.width_px, camera.height_px)
            if camera.model == "pinhole"
            else None
        )

    def draw(self, albedo: U8, cam: CameraModel, pose: Pose, h_img_from_world: F64) -> None:
        """Draw every object in view of `cam` (undistorted, panned) at robot `pose` into
        `albedo`; `h_img_from_world` is the floor's homography for that view."""
        if not self.scene:
            return
        # Whole objects out of view are dropped by their bounding circles before any vertex
        # is projected; the survivors are clipped to the near plane where they cross it.
        cam_from_world = self._cam_from_pixel @ h_img_from_world  # floor (x, y, 1) → camera
        centres = self._centres @ cam_from_world[:, :2].T + cam_from_world[:, 2]
        visible = np.flatnonzero(_in_view(centres, self._radii, self._view_planes))
        if len(visible) == 0:
            return
        counts = self._sizes[visible]
        first = np.cumsum(counts) - counts
        chosen = _concat_ranges(self._starts[visible], counts)
        world_xy = self._vertices.take(chosen, axis=0)
        # the homography's last row is the depth (the camera matrix's last row is 0, 0, 1)
        depth = world_xy @ h_img_from_world[2, :2] + h_img_from_world[2, 2]
        in_front = np.minimum.reduceat(depth, first) > NEAR_M
        if np.all(in_front):  # the usual case: no polygon crosses the near plane
            drawn, points, sizes = visible, world_xy, counts
            to_prev, to_next = self._to_prev[chosen], self._to_next[chosen]
        else:
            partly = np.maximum.reduceat(depth, first) > NEAR_M
            kept, polys = [], []
            for i in np.flatnonzero(partly).tolist():
                a0, a1 = int(first[i]), int(first[i] + counts[i])
                poly = world_xy[a0:a1]
                if not in_front[i]:
                    poly = _clip_near(poly, depth[a0:a1] - NEAR_M)
                    if len(poly) < 3:
                        continue
                kept.append(int(visible[i]))
                polys.append(poly)
            if not polys:
                return
            drawn, points = np.array(kept, dtype=np.intp), np.concatenate(polys)
            sizes = np.array([len(poly) for poly in polys], dtype=np.intp)
            first = np.cumsum(sizes) - sizes
            to_prev, to_next = _cyclic_steps(first, sizes)
        if cam.model == "pinhole":  # one projection for all, the floor's homography
            hom = points @ h_img_from_world[:, :2].T + h_img_from_world[:, 2]
            uv = hom[:, :2] / hom[:, 2:]
        else:
            uv = cam.ground_to_pixel(_world_to_robot(points, pose)).uv_px
        self._fill_polygons(albedo, drawn, uv, first, sizes, (to_prev, to_next))

    def _fill_polygons(
        self,
        albedo: U8,
        drawn: NDArray[np.intp],
        uv: F64,
        first: NDArray[np.intp],
        sizes: NDArray[np.intp],
        steps: tuple[NDArray[np.intp], NDArray[np.intp]],
    ) -> None:
        """Fill the scene objects `drawn`, whose image polygons are concatenated in `uv`
        (`first`, `sizes`; `steps`: `_cyclic_steps`), bottom to top."""
        h, w = albedo.shape[:2]
        u, v = uv[:, 0], uv[:, 1]
        lo_u, lo_v = np.minimum.reduceat(u, first), np.minimum.reduceat(v, first)
        hi_u, hi_v = np.maximum.reduceat(u, first), np.maximum.reduceat(v, first)
        on_screen = (lo_u < w) & (lo_v < h) & (hi_u > -1) & (hi_v > -1)
        exact = self._exact[drawn]
        boxes, factors, boxed = coverage_boxes((lo_u, lo_v), (hi_u, hi_v), w, h)
        finite = np.logical_and.reduceat(np.isfinite(u) & np.isfinite(v), first)
        circles = on_screen & exact & boxed
        others = on_screen & ~exact & finite
        # every vertex of a drawn object in OpenCV's 1/16-pixel fixed point, all at once:
        # for circles in their supersampled box, moved half a pixel in, for the rest as is
        at = _concat_ranges(first[circles], sizes[circles])
        origin = np.repeat(boxes[circles, :2], sizes[circles], axis=0)
        inset = half_pixel_inwards(uv.take(at, axis=0), steps[0][at], steps[1][at], sizes[circles])
        factor = np.repeat(factors[circles], sizes[circles])
        local = coverage_points(uv.take(at, axis=0), inset, origin, factor)
        plain = aa_points(uv.take(_concat_ranges(first[others], sizes[others]), axis=0))
        # the objects in drawing order, each with its vertices' end in `local` or `plain`
        order = np.flatnonzero(circles | others)
        ends = np.where(
            circles, np.cumsum(np.where(circles, sizes, 0)), np.cumsum(np.where(others, sizes, 0))
        )[order]
        for end, n, is_circle, obj_index, box, f in zip(
            ends.tolist(),
            sizes[order].tolist(),
            circles[order].tolist(),
            drawn[order].tolist(),
            boxes[order].tolist(),
            factors[order].tolist(),
            strict=True,
        ):
            bgr = self.scene[obj_index].bgr
            if is_circle:
                blend_coverage(albedo, local[end - n : end], box, f, bgr)
            else:  # sheets and clutter: OpenCV's anti-aliased fill (edges ±0.5 px) is plenty
                pts = plain[end - n : end].reshape(-1, 1, 2)
                cv2.fillPoly(albedo, [pts], bgr, cv2.LINE_AA, SHIFT)


def _view_planes(cam: CameraModel, w: int, h: int) -> F64:
    """(4, 3) unit normals, in camera coordinates, of the planes through the lens and lines
    two pixels outside the image edges, pointing out of the view."""
    margin = 2.0
    planes = []
    for lim, axis, focal, centre, sign in (
        (-1 - margin, 0, cam.fx_px, cam.cx_px, -1.0),
        (w + margin, 0, cam.fx_px, cam.cx_px, 1.0),
        (-1 - margin, 1, cam.fy_px, cam.cy_px, -1.0),
        (h + margin, 1, cam.fy_px, cam.cy_px, 1.0),
    ):
        slope = (lim - centre) / focal  # on the plane, coordinate `axis` = slope · z
        normal = np.zeros(3)
        normal[axis], normal[2] = sign, -sign * slope
        planes.append(normal / math.sqrt(1 + slope * slope))
    return np.array(planes)


def _in_view(centres_cam: F64, radii: F64, planes: F64 | None) -> NDArray[np.bool_]:
    """Objects whose bounding circle (centre in camera coordinates) may reach the image:
    in front of the near plane and, for a pinhole camera, inside the four `_view_planes`.
    Conservative: an object dropped here would draw nothing."""
    keep = centres_cam[:, 2] + radii > NEAR_M
    if planes is not None:
        for distance in (centres_cam @ planes.T).T:
            keep &= distance < radii
    return np.asarray(keep, dtype=np.bool_)


def _world_to_robot(xy_w: F64, pose: Pose) -> F64:
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    dx, dy = xy_w[:, 0] - pose.x_m, xy_w[:, 1] - pose.y_m
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])


def _clip_near(poly_r: F64, depth: F64) -> F64:
    """Clip a floor polygon (any frame) to the vertices of positive `depth`
    (Sutherland–Hodgman, one plane): the part in front of the camera's near plane."""
    out: list[F64] = []
    n = len(poly_r)
    for i in range(n):
        a, b = poly_r[i], poly_r[(i + 1) % n]
        da, db = depth[i], depth[(i + 1) % n]
        if da > 0:
            out.append(a)
        if (da > 0) != (db > 0):
            out.append(a + (b - a) * (da / (da - db)))
    return np.array(out).reshape(-1, 2)


def _concat_ranges(starts: NDArray[np.intp], counts: NDArray[np.intp]) -> NDArray[np.intp]:
    """The indices starts[0] … starts[0] + counts[0] − 1, starts[1] …, concatenated."""
    first = np.cumsum(counts) - counts  # where each range starts in the output
    return np.asarray(
        np.arange(int(counts.sum())) + np.repeat(starts - first, counts), dtype=np.intp
    )


def _cyclic_steps(
    starts: NDArray[np.intp], sizes: NDArray[np.intp]
) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    """For polygons concatenated at `starts` with `sizes`: each vertex's index step to the
    previous and to the next vertex of its polygon."""
    index = np.arange(int(sizes.sum()))
    start_of = np.repeat(starts, sizes)
    end_of = start_of + np.repeat(sizes, sizes) - 1
    to_prev = np.where(index == start_of, end_of - index, -1)
    to_next = np.where(index == end_of, start_of - index, 1)
    return to_prev.astype(np.intp), to_next.astype(np.intp)
