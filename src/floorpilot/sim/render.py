"""The camera image of a site for a robot pose and camera pan, with ground truth.

Geometry goes through the same `CameraModel` as the vision code, so pixels are exact:

* the floor texture is sampled through the image→floor homography from a mip pyramid, one
  band of rows per level, so far floor does not shimmer;
* printed sheets, pattern circles and clutter are polygons on the floor, projected with the
  same homography (`CameraModel.ground_to_pixel` for the paper camera model); circles are
  filled with area coverage (supersampled per object), so they are anti-aliased at every
  range, sheets and clutter with OpenCV's anti-aliased fill;
* a low-resolution light map adds large-scale irradiance variation, soft shadows and sun
  patches with specular glare; `optics.PhotometricSensor` then exposes, adds noise and colour
  faults; lens distortion, defocus, motion blur and JPEG are optional.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.floors import FloorTexture, make_floor_texture
from floorpilot.sim.optics import CameraPhotometry, Exposure, PhotometricSensor
from floorpilot.sim.scene import SceneObject, build_scene
from floorpilot.sim.site import Pose, Site
from floorpilot.sim.truth import FrameTruth, frame_truth

__all__ = ["RenderOptions", "RenderedFrame", "Renderer"]

F64 = NDArray[np.float64]
U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely
F32 = NDArray[Any]  # float32 images

_NEAR_M = 0.02  # near clipping distance in front of the lens


@dataclass(frozen=True)
class RenderOptions:
    """What the renderer simulates beyond geometry."""

    texel_m: float = 0.003  # floor texture resolution
    period_m: float = 4.0  # floor texture repeat
    light_texel_m: float = 0.02  # light map resolution
    sun_patches: int = 0  # window-light patches with specular glare
    shadows: int = 0  # soft shadows on the floor
    sheets: bool = True  # draw the paper sheets the patterns are printed on
    defocus_px: float = 0.0  # Gaussian σ of defocus blur (applied in the encoded domain)
    motion_blur_px: float = 0.0  # length of a horizontal motion-blur streak
    jpeg_quality: int | None = None  # e.g. 70 for an IP camera; None: no compression
    photometry: CameraPhotometry = field(default_factory=CameraPhotometry)

    @classmethod
    def ip_camera(cls, **changes: Any) -> RenderOptions:
        """A cheap IP webcam such as the paper's DCS-930L: soft optics and JPEG at 75."""
        return replace(cls(defocus_px=0.6, jpeg_quality=75), **changes)


class RenderedFrame:
    """One rendered frame: the BGR image, what the camera did, and the ground truth.

    The truth is computed on first access (it costs about as much as a floor warp) and then
    kept; it depends only on the site, the camera, the pose and the light."""

    def __init__(
        self, image: U8, exposure: Exposure, site: Site, camera: CameraModel, pose: Pose, lux: float
    ) -> None:
        self.image = image
        self.exposure = exposure
        self._truth_args = (site, camera, pose, lux)

    @functools.cached_property
    def truth(self) -> FrameTruth:
        return frame_truth(*self._truth_args)


class Renderer:
    """Renders one site through one camera. State: textures, light map, scene, sensor."""

    def __init__(
        self,
        site: Site,
        camera: CameraModel,
        *,
        options: RenderOptions | None = None,
    ) -> None:
        self.site = site
        self.options = options or RenderOptions()
        self.camera = camera
        texture_seq, scene_seq, sensor_seq = np.random.SeedSequence(site.seed).spawn(3)
        o = self.options
        self.texture: FloorTexture = make_floor_texture(
            site.floor,
            int(texture_seq.generate_state(1)[0]),
            period_m=o.period_m,
            texel_m=o.texel_m,
        )
        rng = np.random.default_rng(scene_seq)
        irradiance, glare = _light_map(site, rng, o)
        self.irradiance_map: F32 = irradiance
        # None without sun patches: no glare to warp
        self.glare_map: F32 | None = glare if bool(np.any(glare > 0)) else None
        self.scene: tuple[SceneObject, ...] = build_scene(site, rng, sheets=o.sheets)
        self._vertices = (
            np.vstack([obj.polygon_m for obj in self.scene]) if self.scene else (np.zeros((0, 2)))
        )
        sizes = np.array([len(obj.polygon_m) for obj in self.scene], dtype=np.intp)
        self._sizes = sizes
        self._starts = np.concatenate([[0], np.cumsum(sizes)[:-1]]).astype(np.intp)
        # each vertex's index step to the previous and the next vertex of its polygon
        self._to_prev, self._to_next = _cyclic_steps(self._starts, sizes)
        self._exact = np.array([obj.exact for obj in self.scene], dtype=np.bool_)
        # A bounding circle per object (world frame) to cull whole objects before projecting.
        self._centres = np.array(
            [(obj.polygon_m.min(axis=0) + obj.polygon_m.max(axis=0)) / 2 for obj in self.scene]
        ).reshape(-1, 2)
        self._radii = np.array(
            [
                float(np.max(np.hypot(*(obj.polygon_m - c).T)))
                for obj, c in zip(self.scene, self._centres, strict=True)
            ]
        )
        self.sensor = PhotometricSensor(
            camera.width_px, camera.height_px, o.photometry, np.random.default_rng(sensor_seq)
        )
        self._undistorted = replace(camera, distortion=(0.0,) * 5)
        self._cam_from_pixel = np.linalg.inv(camera.camera_matrix)
        self._view_planes = (
            _view_planes(camera, camera.width_px, camera.height_px)
            if camera.model == "pinhole"
            else None
        )
        self._distort_maps = (
            _distortion_maps(camera, self.sensor.low_size) if camera.has_distortion else None
        )
        self._albedo = np.empty((camera.height_px, camera.width_px, 3), np.uint8)
        self._light_frames = _light_frames(o.light_texel_m, self.sensor.low_size, camera)
        self._sqrt_albedo = np.empty((camera.height_px, camera.width_px, 3), np.float32)

    @property
    def nbytes(self) -> int:
        """Memory held by the renderer's textures and maps."""
        glare = 0 if self.glare_map is None else self.glare_map.nbytes
        return self.texture.nbytes + self.irradiance_map.nbytes + glare + self.sensor.nbytes

    def render(
        self, pose: Pose, pan_rad: float, lux: float, rng: np.random.Generator
    ) -> RenderedFrame:
        """The frame seen from robot `pose` with the camera at `pan_rad`, under `lux`."""
        cam = self._undistorted.with_pan(pan_rad)
        h_img_from_world = _homography_img_from_world(cam, pose)
        world_from_img = _inverse3(h_img_from_world)
        albedo = self._floor(world_from_img)
        self._draw_scene(albedo, cam, pose, h_img_from_world)
        irr_low = self._light(self.irradiance_map, world_from_img)
        # sRGB DN = 255·√(linear albedo), γ = 2: the uint8 albedo itself unless glare or lens
        # distortion make it fractional
        sqrt_albedo: U8 | F32 = albedo
        spec_low = None if self.glare_map is None else self._light(self.glare_map, world_from_img)
        if spec_low is not None and float(spec_low.max()) > 0:  # sun glare: white light added
            glare = cv2.resize(  # in (sRGB DN)², like the square of the albedo
                spec_low / irr_low * np.float32(255.0**2),
                (cam.width_px, cam.height_px),
                interpolation=cv2.INTER_LINEAR,
            )
            amplitude = cv2.sqrt(glare)
            # √(albedo² + glare) per channel
            sqrt_albedo = cv2.magnitude(
                self._float_albedo(albedo), cv2.merge([amplitude, amplitude, amplitude])
            )
        if self._distort_maps is not None:
            full, low = self._distort_maps
            sqrt_albedo = cv2.remap(
                self._float_albedo(sqrt_albedo),
                *full,
                cv2.INTER_LINEAR,
                borderMode=cv2.BORDER_REPLICATE,
            )
            irr_low = cv2.remap(irr_low, *low, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        squares = np.square(self._metered(sqrt_albedo), dtype=np.float32).reshape(-1, 3)
        weighted = float((irr_low.reshape(1, -1) @ squares).sum())  # Σ albedo · irradiance
        scene_mean = weighted / (squares.size * 255**2)
        exposure = self.sensor.expose(scene_mean, lux, rng)
        o = self.options
        image = self.sensor.capture(
            sqrt_albedo,
            irr_low,
            exposure,
            rng,
            blur=(o.defocus_px, round(o.motion_blur_px)),
        )
        if o.jpeg_quality is not None:
            ok, buf = cv2.imencode(".jpg", image, [cv2.IMWRITE_JPEG_QUALITY, o.jpeg_quality])
            decoded = cv2.imdecode(buf, cv2.IMREAD_COLOR) if ok else None
            if decoded is not None:
                image = decoded
        return RenderedFrame(image, exposure, self.site, self.camera.with_pan(pan_rad), pose, lux)

    def _metered(self, sqrt_albedo: U8 | F32) -> U8 | F32:
        """The pixels the exposure meters: nearest neighbours at the sensor's low resolution
        (every 4th row and column, a view, where the sizes divide exactly)."""
        lw, lh = self.sensor.low_size
        h, w = sqrt_albedo.shape[:2]
        step = w // lw
        if step * lw == w and step * lh == h:  # what INTER_NEAREST picks, without a copy
            return sqrt_albedo[::step, ::step]
        return cv2.resize(sqrt_albedo, (lw, lh), interpolation=cv2.INTER_NEAREST)

    def _float_albedo(self, sqrt_albedo: U8 | F32) -> F32:
        """`sqrt_albedo` as float32 (into a reused buffer where it is uint8)."""
        if sqrt_albedo.dtype == np.float32:
            return sqrt_albedo
        np.copyto(self._sqrt_albedo, sqrt_albedo, casting="unsafe")
        return self._sqrt_albedo

    # ---- floor -------------------------------------------------------------------------------
    def _floor(self, world_from_img: F64) -> U8:
        cam = self._undistorted
        w, h = cam.width_px, cam.height_px
        tex = self.texture
        levels = _row_levels(world_from_img, cam, tex.texel_m, len(tex.levels))
        # One band of rows per mip level, its matrix built in scalars (a handful of bands)
        starts = [0, *(np.flatnonzero(np.diff(levels)) + 1).tolist()]
        ends = [*starts[1:], h]
        rows = world_from_img.tolist()
        out = self._albedo  # reused every frame (see PhotometricSensor's buffers)
        flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
        for level, start, end in zip(levels[starts].tolist(), starts, ends, strict=True):
            scale = 1.0 / (tex.texel_m * 2.0**level)
            tex_from_band = _band_matrix(rows, scale, start)
            n = tex.levels[level].shape[0]
            lo, hi = _texture_box(tex_from_band, w, end - start)
            offset = [math.floor(value / n) * n for value in lo]
            if all(b - o < tex.tiles[level] * n - 2 for b, o in zip(hi, offset, strict=True)):
                # inside the tiled copy: no wrap-around sampling
                cv2.warpPerspective(
                    tex.tiled[level],
                    np.array(_moved(tex_from_band, offset)),
                    (w, end - start),
                    dst=out[start:end],
                    flags=flags,
                    borderMode=cv2.BORDER_REPLICATE,
                )
            else:
                cv2.warpPerspective(
                    tex.levels[level],
                    np.array(tex_from_band),
                    (w, end - start),
                    dst=out[start:end],
                    flags=flags,
                    borderMode=cv2.BORDER_WRAP,
                )
        return out

    def _light(self, light_map: F32, world_from_img: F64) -> F32:
        """A light map as the camera sees it, at the sensor's low resolution (H/4, W/4).
        One channel per map: OpenCV warps single-channel float images several times faster
        than two-channel ones."""
        tex_from_world, img_from_low = self._light_frames
        m = tex_from_world @ world_from_img @ img_from_low
        return cv2.warpPerspective(
            light_map,
            m,
            self.sensor.low_size,
            flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
            borderMode=cv2.BORDER_REPLICATE,
        )

    # ---- scene objects -------------------------------------------------------------------------
    # (numpy's per-call cost dominates these small arrays: rows are gathered with `take` and
    # (N, 2) reductions run column by column, both many times faster than their generic forms)
    def _draw_scene(self, albedo: U8, cam: CameraModel, pose: Pose, h_img_from_world: F64) -> None:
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
        in_front = np.minimum.reduceat(depth, first) > _NEAR_M
        if np.all(in_front):  # the usual case: no polygon crosses the near plane
            drawn, points, sizes = visible, world_xy, counts
            to_prev, to_next = self._to_prev[chosen], self._to_next[chosen]
        else:
            partly = np.maximum.reduceat(depth, first) > _NEAR_M
            kept, polys = [], []
            for i in np.flatnonzero(partly).tolist():
                a0, a1 = int(first[i]), int(first[i] + counts[i])
                poly = world_xy[a0:a1]
                if not in_front[i]:
                    poly = _clip_near(poly, depth[a0:a1] - _NEAR_M)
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
        boxes, factors, boxed = _coverage_boxes((lo_u, lo_v), (hi_u, hi_v), w, h)
        finite = np.logical_and.reduceat(np.isfinite(u) & np.isfinite(v), first)
        circles = on_screen & exact & boxed
        others = on_screen & ~exact & finite
        # every vertex of a drawn object in OpenCV's 1/16-pixel fixed point, all at once:
        # for circles in their supersampled box, moved half a pixel in, for the rest as is
        at = _concat_ranges(first[circles], sizes[circles])
        origin = np.repeat(boxes[circles, :2], sizes[circles], axis=0)
        inset = _half_pixel_inwards(uv.take(at, axis=0), steps[0][at], steps[1][at], sizes[circles])
        factor = np.repeat(factors[circles], sizes[circles])
        local = _coverage_points(uv.take(at, axis=0), inset, origin, factor)
        plain = _aa_points(uv.take(_concat_ranges(first[others], sizes[others]), axis=0))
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
                _blend_coverage(albedo, local[end - n : end], box, f, bgr)
            else:  # sheets and clutter: OpenCV's anti-aliased fill (edges ±0.5 px) is plenty
                pts = plain[end - n : end].reshape(-1, 1, 2)
                cv2.fillPoly(albedo, [pts], bgr, cv2.LINE_AA, _SHIFT)


def _light_frames(
    light_texel_m: float, low_size: tuple[int, int], camera: CameraModel
) -> tuple[F64, F64]:
    """(light-map texel from floor, full-resolution pixel from low-resolution pixel)."""
    t = light_texel_m
    lw, lh = low_size
    qx, qy = camera.width_px / lw, camera.height_px / lh
    tex_from_world = np.array([[1 / t, 0, -0.5], [0, 1 / t, -0.5], [0, 0, 1.0]])
    img_from_low = np.array([[qx, 0, (qx - 1) / 2], [0, qy, (qy - 1) / 2], [0, 0, 1.0]])
    return tex_from_world, img_from_low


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
    keep = centres_cam[:, 2] + radii > _NEAR_M
    if planes is not None:
        for distance in (centres_cam @ planes.T).T:
            keep &= distance < radii
    return np.asarray(keep, dtype=np.bool_)


def _world_to_robot(xy_w: F64, pose: Pose) -> F64:
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    dx, dy = xy_w[:, 0] - pose.x_m, xy_w[:, 1] - pose.y_m
    return np.column_stack([c * dx + s * dy, -s * dx + c * dy])


def _homography_img_from_world(cam: CameraModel, pose: Pose) -> F64:
    """3×3 H with pixel ~ H · (x_w, y_w, 1) for floor points (undistorted pinhole).

    Written out in scalars (`CameraModel.opencv_pose` and the camera matrix, then the pose):
    numpy's small-array calls cost more than this arithmetic."""
    ct, st = math.cos(cam.tilt_rad), math.sin(cam.tilt_rad)
    cp, sp = math.cos(cam.pan_rad), math.sin(cam.pan_rad)
    # rows of R_cam_from_robot: the camera's right, down and forward axes in the robot frame
    right = (sp, -cp, 0.0)
    forward = (ct * cp, ct * sp, -st)
    down = (
        forward[1] * right[2] - forward[2] * right[1],
        forward[2] * right[0] - forward[0] * right[2],
        forward[0] * right[1] - forward[1] * right[0],
    )
    h_m = cam.height_m
    # robot floor (x, y, 1) → camera: columns R[:, 0], R[:, 1] and t = −R · (0, 0, h)
    cam_rows = [(a[0], a[1], -a[2] * h_m) for a in (right, down, forward)]
    z = cam_rows[2]
    img = (
        [cam.fx_px * x + cam.cx_px * w for x, w in zip(cam_rows[0], z, strict=True)],
        [cam.fy_px * y + cam.cy_px * w for y, w in zip(cam_rows[1], z, strict=True)],
        list(z),
    )
    c, s = math.cos(pose.heading_rad), math.sin(pose.heading_rad)
    tx, ty = -(c * pose.x_m + s * pose.y_m), s * pose.x_m - c * pose.y_m
    return np.array(
        [[r[0] * c - r[1] * s, r[0] * s + r[1] * c, r[0] * tx + r[1] * ty + r[2]] for r in img]
    )


Rows = list[list[float]]  # a 3×3 matrix as nested lists, for scalar arithmetic


def _band_matrix(world_from_img: Rows, texels_per_m: float, start_row: int) -> Rows:
    """Texture pixel (x, y, 1) from (u, v − start_row, 1) of a band of image rows:
    texture-from-floor (scale, pixel centres at half texels) · `world_from_img` · row shift."""
    w0, w1, w2 = world_from_img
    tex = [
        [texels_per_m * a - 0.5 * b for a, b in zip(w0, w2, strict=True)],
        [texels_per_m * a - 0.5 * b for a, b in zip(w1, w2, strict=True)],
        list(w2),
    ]
    return [[r[0], r[1], r[2] + start_row * r[1]] for r in tex]


def _texture_box(m: Rows, width_px: int, rows: int) -> tuple[list[float], list[float]]:
    """Bounds (x, y minima and maxima) in the texture of the corners of a `rows` × `width_px`
    band warped by `m` (the band's outer pixel edges)."""
    xs, ys = [], []
    for u in (-0.5, width_px - 0.5):
        for v in (-0.5, rows - 0.5):
            z = m[2][0] * u + m[2][1] * v + m[2][2]
            xs.append((m[0][0] * u + m[0][1] * v + m[0][2]) / z)
            ys.append((m[1][0] * u + m[1][1] * v + m[1][2]) / z)
    return [min(xs), min(ys)], [max(xs), max(ys)]


def _moved(m: Rows, offset: list[float]) -> Rows:
    """`m` followed by a move of the texture origin to `offset` (x, y)."""
    return [
        [a - offset[0] * c for a, c in zip(m[0], m[2], strict=True)],
        [b - offset[1] * c for b, c in zip(m[1], m[2], strict=True)],
        list(m[2]),
    ]


def _row_levels(
    world_from_img: F64, cam: CameraModel, texel_m: float, n_levels: int
) -> NDArray[np.int64]:
    """Mip level per image row from the floor footprint of one pixel (geometric mean of the
    floor steps to the next column and the next row, at the centre column)."""
    m = world_from_img
    v = np.arange(cam.height_px + 1, dtype=np.float64)
    hom = np.outer(m[:, 1], v) + (m[:, 0] * cam.cx_px + m[:, 2])[:, None]  # (u, v, 1) → floor
    xy = hom[:2] / hom[2]  # the floor under (u, v) for v = 0 … H
    right = (hom[:2, :-1] + m[:2, :1]) / (hom[2, :-1] + m[2, 0])  # … and under (u + 1, v)
    du, dv = right - xy[:, :-1], xy[:, 1:] - xy[:, :-1]
    area = np.sqrt((du * du).sum(axis=0) * (dv * dv).sum(axis=0)) / (texel_m * texel_m)
    with np.errstate(divide="ignore", invalid="ignore"):  # beyond the horizon: nan
        level = np.floor(0.5 * np.log2(np.maximum(area, 1e-18)) + 0.5)
    level[~(level < n_levels - 1)] = n_levels - 1  # nan and too far: the coarsest level
    return np.asarray(np.maximum(level, 0), dtype=np.int64)


def _inverse3(m: F64) -> F64:
    """The inverse of a 3×3 matrix by its adjugate (numpy's LAPACK call costs more)."""
    (a, b, c), (d, e, f), (g, h, i) = m.tolist()
    cof = (e * i - f * h, f * g - d * i, d * h - e * g)
    det = a * cof[0] + b * cof[1] + c * cof[2]
    adjugate = [
        [cof[0], c * h - b * i, b * f - c * e],
        [cof[1], a * i - c * g, c * d - a * f],
        [cof[2], b * g - a * h, a * e - b * d],
    ]
    inverse: F64 = np.array(adjugate, dtype=np.float64) / det
    return inverse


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


def _coverage_boxes(
    lo: tuple[F64, F64], hi: tuple[F64, F64], w: int, h: int
) -> tuple[NDArray[np.intp], NDArray[np.intp], NDArray[np.bool_]]:
    """Per polygon (pixel bounds `lo` = (u, v) minima and `hi` = maxima): its box
    (u0, v0, u1, v1) clipped to the image, the supersampling factor of its coverage fill,
    and whether the box is a drawable one."""
    finite = np.isfinite(lo[0]) & np.isfinite(lo[1])
    boxes = np.empty((len(finite), 4), np.intp)
    for axis, limit in ((0, w), (1, h)):
        boxes[:, axis] = np.maximum(np.floor(np.where(finite, lo[axis], 0.0)), 0)
        stop = np.ceil(np.where(finite, np.minimum(hi[axis], 2.0**20), 0.0)) + 1
        boxes[:, axis + 2] = np.minimum(stop, limit)
    extent_u, extent_v = boxes[:, 2] - boxes[:, 0], boxes[:, 3] - boxes[:, 1]
    boxed = finite & (extent_u > 0) & (extent_v > 0)
    size = np.maximum(extent_u, extent_v)
    factors = np.where(size < 24, 8, np.where(size < 96, 4, np.where(size < 320, 2, 1)))
    return boxes, factors.astype(np.intp), np.asarray(boxed, dtype=np.bool_)


_SHIFT = 4  # OpenCV's fixed-point bits for polygon vertices


def _coverage_points(
    uv: F64, inset: F64, origin: NDArray[np.intp], factor: NDArray[np.intp]
) -> NDArray[np.int32]:
    """Vertices in the supersampled canvases of their boxes (`origin` = (u0, v0) and the
    supersampling `factor` per vertex), moved `inset` inwards, in 1/16 canvas pixels."""
    local = ((uv - (origin - 0.5)) * factor[:, None] - 0.5 + inset) * (1 << _SHIFT)
    return np.round(local).astype(np.int32)


def _aa_points(uv: F64) -> NDArray[np.int32]:
    """Image vertices in 1/16 pixels for OpenCV's anti-aliased fill."""
    return np.round(np.clip(uv, -(2.0**20), 2.0**20) * (1 << _SHIFT)).astype(np.int32)


def _blend_coverage(
    albedo: U8, pts: NDArray[np.int32], box: list[int], f: int, bgr: tuple[int, int, int]
) -> None:
    """Blend a filled polygon into `albedo` with its exact-ish area coverage: `pts` from
    `_coverage_points`, filled in box (u0, v0, u1, v1) supersampled `f` times and averaged."""
    u0, v0, u1, v1 = box
    canvas = np.zeros(((v1 - v0) * f, (u1 - u0) * f), np.uint8)
    cv2.fillPoly(canvas, [pts.reshape(-1, 1, 2)], 255, cv2.LINE_8, _SHIFT)
    alpha = (
        canvas if f == 1 else cv2.resize(canvas, (u1 - u0, v1 - v0), interpolation=cv2.INTER_AREA)
    )
    # region·(255 − α)/255 + ink·α/255 in 8-bit arithmetic (each term rounded: ±1 DN at most)
    region = albedo[v0:v1, u0:u1]
    alpha3 = cv2.cvtColor(alpha, cv2.COLOR_GRAY2BGR)
    kept = cv2.multiply(region, cv2.bitwise_not(alpha3), scale=1 / 255)
    ink = cv2.multiply(alpha3, (*bgr, 0), scale=1 / 255)
    cv2.add(kept, ink, dst=region)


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


def _half_pixel_inwards(
    uv: F64, to_prev: NDArray[np.intp], to_next: NDArray[np.intp], sizes: NDArray[np.intp]
) -> F64:
    """For polygons concatenated in `uv` (`sizes`; `_cyclic_steps` to each vertex's
    neighbours), each vertex's move half a pixel inwards along the normal of its neighbours'
    chord. OpenCV fills every pixel from round(x_left) to round(x_right) on a scanline, half
    a pixel more on each side than pixel centres inside; the move does not change under the
    supersampling's scaling."""
    index = np.arange(len(uv))
    prev, nxt = index + to_prev, index + to_next
    x, y = uv[:, 0], uv[:, 1]
    tx, ty = x[nxt] - x[prev], y[nxt] - y[prev]
    length = np.sqrt(tx * tx + ty * ty)
    length[~(length > 0)] = 1.0
    starts = np.cumsum(sizes) - sizes
    area2 = np.add.reduceat(x * y[nxt] - y * x[nxt], starts) if len(uv) else np.zeros(0)
    outwards = np.repeat(np.where(area2 > 0, -0.5, 0.5), sizes)  # (ty, -tx) if area > 0
    k = outwards / length
    move = np.empty_like(uv)
    move[:, 0], move[:, 1] = k * ty, -k * tx
    return move


def _light_map(site: Site, rng: np.random.Generator, o: RenderOptions) -> tuple[F32, F32]:
    """Two (H, W) float32 maps over the site: irradiance factor and specular glare (linear)."""
    nx = math.ceil(site.size_m[0] / o.light_texel_m) + 1
    ny = math.ceil(site.size_m[1] / o.light_texel_m) + 1
    small = rng.standard_normal((max(ny // 50, 2), max(nx // 50, 2))).astype(np.float32)
    irr = 1 + 0.06 * cv2.resize(small, (nx, ny), interpolation=cv2.INTER_CUBIC)
    spec = np.zeros((ny, nx), np.float32)
    for _ in range(o.shadows):
        shadow: F32 = np.zeros((ny, nx), np.float32)
        centre = (int(rng.uniform(0, nx)), int(rng.uniform(0, ny)))
        axes = (
            int(rng.uniform(0.3, 1.5) / o.light_texel_m),
            int(rng.uniform(0.2, 0.8) / o.light_texel_m),
        )
        cv2.ellipse(shadow, centre, axes, float(rng.uniform(0, 180)), 0, 360, 1.0, -1)
        shadow = cv2.GaussianBlur(shadow, (0, 0), 0.15 / o.light_texel_m)
        irr *= 1 - rng.uniform(0.4, 0.6) * shadow
    for _ in range(o.sun_patches):
        patch: F32 = np.zeros((ny, nx), np.float32)
        cx, cy = rng.uniform(0, nx), rng.uniform(0, ny)
        half = np.array([rng.uniform(0.4, 1.2), rng.uniform(0.2, 0.6)]) / o.light_texel_m
        angle = rng.uniform(0, math.pi)
        c, s = math.cos(angle), math.sin(angle)
        corners = np.array([[-1, -1], [1, -1], [1.3, 1], [-0.7, 1]]) * half  # a skewed window
        pts = corners @ np.array([[c, s], [-s, c]]) + (cx, cy)
        cv2.fillPoly(patch, [np.round(pts).astype(np.int32)], 1.0, cv2.LINE_AA)
        patch = cv2.GaussianBlur(patch, (0, 0), 0.05 / o.light_texel_m)
        irr += rng.uniform(1.5, 3.0) * patch  # direct sun on top of room light
        spec += rng.uniform(0.6, 1.6) * patch  # glare: white light that washes out colour
    return np.ascontiguousarray(irr, np.float32), spec


Maps = tuple[F32, F32]


def _distortion_maps(camera: CameraModel, low_size: tuple[int, int]) -> tuple[Maps, Maps]:
    """Remap tables sending each distorted pixel to where the undistorted render has it,
    at full and at the sensor's low resolution."""
    w, h = camera.width_px, camera.height_px
    uu, vv = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    undist = cv2.undistortPoints(
        np.column_stack([uu.ravel(), vv.ravel()]).reshape(-1, 1, 2),
        camera.camera_matrix,
        np.array(camera.distortion),
        P=camera.camera_matrix,
        criteria=(3, 20, 1e-10),
    ).reshape(h, w, 2)
    lw, lh = low_size
    qx, qy = w / lw, h / lh
    low = cv2.resize(undist.astype(np.float32), (lw, lh), interpolation=cv2.INTER_LINEAR)
    low_x = (low[..., 0] - (qx - 1) / 2) / qx
    low_y = (low[..., 1] - (qy - 1) / 2) / qy
    full = (undist[..., 0].astype(np.float32), undist[..., 1].astype(np.float32))
    return full, (low_x.astype(np.float32), low_y.astype(np.float32))
