"""The camera image of a site for a robot pose and camera pan, with ground truth.

Geometry goes through the same `CameraModel` as the vision code, so pixels are exact. The
`Renderer` runs one stage per module:

* `floorwarp`: the floor texture sampled through the image→floor homography from a mip
  pyramid, one band of rows per level, so far floor does not shimmer;
* `scenedraw` and `polyfill`: printed sheets, pattern circles and clutter as polygons on the
  floor, projected with the same homography (`CameraModel.ground_to_pixel` for the paper
  camera model); circles are filled with area coverage (supersampled per object), so they
  are anti-aliased at every range, sheets and clutter with OpenCV's anti-aliased fill;
* `lightmap`: a low-resolution light map adds large-scale irradiance variation, soft shadows
  and sun patches with specular glare;
* `imaging` and `optics`: glare and lens distortion on the image, then
  `optics.PhotometricSensor` exposes, adds noise and colour faults; defocus, motion blur and
  JPEG are optional.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np
from numpy.typing import NDArray

from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.floors import FloorTexture, make_floor_texture
from floorpilot.sim.floorwarp import homography_img_from_world, inverse3, warp_floor
from floorpilot.sim.imaging import (
    add_glare,
    as_float32,
    distort,
    distortion_maps,
    jpeg_roundtrip,
    metered_mean,
)
from floorpilot.sim.lightmap import light_frames, light_map, warp_light
from floorpilot.sim.optics import CameraPhotometry, Exposure, PhotometricSensor
from floorpilot.sim.scene import SceneObject, build_scene
from floorpilot.sim.scenedraw import ScenePolygons
from floorpilot.sim.site import Pose, Site
from floorpilot.sim.truth import FrameTruth, frame_truth

__all__ = ["RenderOptions", "RenderedFrame", "Renderer"]

F64 = NDArray[np.float64]
U8 = NDArray[Any]  # uint8 images; OpenCV's stubs type its results loosely
F32 = NDArray[Any]  # float32 images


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
        irradiance, glare = light_map(
            site, rng, light_texel_m=o.light_texel_m, shadows=o.shadows, sun_patches=o.sun_patches
        )
        self.irradiance_map: F32 = irradiance
        # None without sun patches: no glare to warp
        self.glare_map: F32 | None = glare if bool(np.any(glare > 0)) else None
        self.scene: tuple[SceneObject, ...] = build_scene(site, rng, sheets=o.sheets)
        self._polygons = ScenePolygons(self.scene, camera)
        self.sensor = PhotometricSensor(
            camera.width_px, camera.height_px, o.photometry, np.random.default_rng(sensor_seq)
        )
        self._undistorted = replace(camera, distortion=(0.0,) * 5)
        self._distort_maps = (
            distortion_maps(camera, self.sensor.low_size) if camera.has_distortion else None
        )
        self._albedo = np.empty((camera.height_px, camera.width_px, 3), np.uint8)
        self._light_frames = light_frames(o.light_texel_m, self.sensor.low_size, camera)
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
        h_img_from_world = homography_img_from_world(cam, pose)
        world_from_img = inverse3(h_img_from_world)
        # the albedo buffer is reused every frame (see PhotometricSensor's buffers)
        albedo = warp_floor(self.texture, world_from_img, self._undistorted, self._albedo)
        self._polygons.draw(albedo, cam, pose, h_img_from_world)
        irr_low = self._light(self.irradiance_map, world_from_img)
        # sRGB DN = 255·√(linear albedo), γ = 2: the uint8 albedo itself unless glare or lens
        # distortion make it fractional
        sqrt_albedo: U8 | F32 = albedo
        spec_low = None if self.glare_map is None else self._light(self.glare_map, world_from_img)
        if spec_low is not None and float(spec_low.max()) > 0:  # sun glare: white light added
            sqrt_albedo = add_glare(as_float32(albedo, self._sqrt_albedo), spec_low, irr_low)
        if self._distort_maps is not None:
            sqrt_albedo, irr_low = distort(
                as_float32(sqrt_albedo, self._sqrt_albedo), irr_low, self._distort_maps
            )
        scene_mean = metered_mean(sqrt_albedo, irr_low, self.sensor.low_size)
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
            image = jpeg_roundtrip(image, o.jpeg_quality)
        return RenderedFrame(image, exposure, self.site, self.camera.with_pan(pan_rad), pose, lux)

    def _light(self, light_map: F32, world_from_img: F64) -> F32:
        """A light map as the camera sees it, at the sensor's low resolution (H/4, W/4)."""
        return warp_light(light_map, self._light_frames, world_from_img, self.sensor.low_size)
