"""Renderer: exact geometry, photometry against light, determinism, ground truth, memory."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from floorpilot.config import Distortion, load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import Circle, PatternKind, PatternPose, layout_pattern
from floorpilot.sim import scenedraw
from floorpilot.sim.optics import LIGHT_CLASSES, LightClass
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import FloorKind, Pose, Route, Site
from floorpilot.sim.truth import Visibility
from floorpilot.sim.world import generate_site_seeded

CFG = load_config()
ROBOT = Pose(1.0, 6.0, 0.0)


def one_pattern_site(
    distance_m: float, bearing_rad: float, floor: FloorKind = FloorKind.CLEAN, colour: str = "red"
) -> Site:
    x = ROBOT.x_m + distance_m * math.cos(bearing_rad)
    y = ROBOT.y_m + distance_m * math.sin(bearing_rad)
    layout = layout_pattern(
        PatternKind.PATH, PatternPose(x, y, bearing_rad + 0.7), CFG.patterns, colour
    )
    return Site((12.0, 12.0), floor, 3, (Route(colour, (layout,)),))


def polygon_moments(uv: np.ndarray) -> tuple[float, float, np.ndarray]:
    """Area, centroid and central second moments of a polygon (exact formulas)."""
    x, y = uv[:, 0], uv[:, 1]
    x2, y2 = np.roll(x, -1), np.roll(y, -1)
    cr = x * y2 - x2 * y
    area = cr.sum() / 2
    cx = ((x + x2) * cr).sum() / (6 * area)
    cy = ((y + y2) * cr).sum() / (6 * area)
    ixx = ((x * x + x * x2 + x2 * x2) * cr).sum() / (12 * area) - cx * cx
    iyy = ((y * y + y * y2 + y2 * y2) * cr).sum() / (12 * area) - cy * cy
    ixy = ((x * y2 + 2 * x * y + 2 * x2 * y2 + x2 * y) * cr).sum() / (24 * area) - cx * cy
    return float(area), float(cx), np.array([[ixx, ixy], [ixy, iyy]]), float(cy)  # type: ignore[return-value]


def measure_blob(image: np.ndarray, expected_uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Coverage-weighted centroid and full equivalent-ellipse axes of the red ink near
    `expected_uv` (the projected rim)."""
    img = image.astype(np.float32)
    redness = img[..., 2] - np.maximum(img[..., 0], img[..., 1])
    u0, v0 = np.floor(expected_uv.min(axis=0)).astype(int) - 3
    u1, v1 = np.ceil(expected_uv.max(axis=0)).astype(int) + 4
    win = redness[v0:v1, u0:u1]
    inside = (
        cv2.fillPoly(
            np.zeros(win.shape, np.uint8), [np.round(expected_uv - (u0, v0)).astype(np.int32)], 1
        )
        > 0
    )
    ink = float(np.median(win[cv2.erode(inside.astype(np.uint8), np.ones((3, 3))) > 0]))
    ring = cv2.dilate(inside.astype(np.uint8), np.ones((7, 7))) - cv2.dilate(
        inside.astype(np.uint8), np.ones((3, 3))
    )
    paper = float(np.median(win[ring > 0]))
    cov = np.clip((win - paper) / (ink - paper), 0, 1)
    cov[cov < 0.08] = 0  # noise floor
    yy, xx = np.mgrid[v0:v1, u0:u1]
    m = cov.sum()
    cx, cy = (cov * xx).sum() / m, (cov * yy).sum() / m
    cxx = (cov * (xx - cx) ** 2).sum() / m + 1 / 12  # + pixel box variance
    cyy = (cov * (yy - cy) ** 2).sum() / m + 1 / 12
    cxy = (cov * (xx - cx) * (yy - cy)).sum() / m
    axes = 4 * np.sqrt(np.linalg.eigvalsh(np.array([[cxx, cxy], [cxy, cyy]])))
    return np.array([cx, cy]), axes


@pytest.mark.parametrize(
    ("distance_m", "pan_deg"), [(0.8, 0.0), (1.5, 0.0), (3.0, 0.0), (1.2, 30.0), (2.5, -40.0)]
)
def test_circles_land_where_the_camera_model_says(distance_m, pan_deg):
    pan = math.radians(pan_deg)
    site = one_pattern_site(distance_m, pan)
    camera = CameraModel.from_config(CFG.camera)
    frame = Renderer(site, camera).render(ROBOT, pan, 1450.0, np.random.default_rng(1))
    panned = camera.with_pan(pan)
    for circle in site.routes[0].patterns[0].circles:
        rim = circle_rim_robot(circle)
        uv = panned.ground_to_pixel(rim).uv_px
        _area, cx, cov, cy = polygon_moments(uv)
        expected_axes = 4 * np.sqrt(np.linalg.eigvalsh(cov))
        centroid, axes = measure_blob(frame.image, uv)
        assert np.hypot(*(centroid - (cx, cy))) < 0.5, (circle.size, centroid, (cx, cy))
        np.testing.assert_allclose(axes, expected_axes, atol=0.5)


def circle_rim_robot(circle: Circle) -> np.ndarray:
    t = np.linspace(0, math.tau, 720, endpoint=False)
    return np.column_stack(
        [
            circle.x_m - ROBOT.x_m + circle.radius_m * np.cos(t),
            circle.y_m - ROBOT.y_m + circle.radius_m * np.sin(t),
        ]
    )


def test_same_seed_same_frame_bit_for_bit():
    site = one_pattern_site(1.5, 0.1, FloorKind.WOOD)
    camera = CameraModel.from_config(CFG.camera)
    a = Renderer(site, camera).render(ROBOT, 0.1, 45.0, np.random.default_rng(9)).image
    b = Renderer(site, camera).render(ROBOT, 0.1, 45.0, np.random.default_rng(9)).image
    c = Renderer(site, camera).render(ROBOT, 0.1, 45.0, np.random.default_rng(10)).image
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_ink_saturation_falls_and_noise_rises_with_light():
    site = one_pattern_site(1.2, 0.0)
    camera = CameraModel.from_config(CFG.camera)
    renderer = Renderer(site, camera)
    large = site.routes[0].patterns[0].circles[1]
    uv = camera.ground_to_pixel(np.array([[large.x_m - ROBOT.x_m, large.y_m - ROBOT.y_m]]))
    u, v = np.round(uv.uv_px[0]).astype(int)
    rng = np.random.default_rng(3)
    sats, noises = [], []
    for light in LightClass:
        lux = float(np.mean(LIGHT_CLASSES[light]))
        patch = renderer.render(ROBOT, 0.0, lux, rng).image[v - 4 : v + 5, u - 12 : u + 13]
        hsv = cv2.cvtColor(patch, cv2.COLOR_BGR2HSV)
        sats.append(float(np.median(hsv[..., 1])))
        noises.append(float(np.std(patch.astype(np.float32)[..., 2])))
    # full, bright, medium: auto-exposure holds the picture; then gain takes over
    assert max(sats[:3]) - min(sats[:3]) < 8, sats
    assert sats[3] < min(sats[:3]) - 3, sats
    assert sats[4] < sats[3] - 20, sats
    assert noises[3] > 1.3 * max(noises[:3]), noises
    assert noises[4] > 2 * noises[3], noises


def test_ground_truth_visibility():
    camera = CameraModel.from_config(CFG.camera)
    ahead = one_pattern_site(1.5, 0.0)
    truth = Renderer(ahead, camera).render(ROBOT, 0.0, 900, np.random.default_rng(0)).truth
    assert truth.patterns[0].visibility is Visibility.FULL
    assert truth.patterns[0].robot_xy_m == pytest.approx((1.5, 0.0))
    behind = one_pattern_site(1.5, math.pi)
    truth = Renderer(behind, camera).render(ROBOT, 0.0, 900, np.random.default_rng(0)).truth
    assert truth.patterns[0].visibility is Visibility.OUT
    assert truth.visible() == ()
    edge = one_pattern_site(1.3, math.radians(22))  # straddles the left image edge
    truth = Renderer(edge, camera).render(ROBOT, 0.0, 900, np.random.default_rng(0)).truth
    assert truth.patterns[0].visibility is Visibility.PARTIAL
    d = truth.to_dict()
    assert d["patterns"][0]["visibility"] == "partial"


def test_distorted_camera_keeps_geometry():
    cam_cfg = CFG.camera.model_copy(update={"distortion": Distortion(k1=-0.25, k2=0.08)})
    camera = CameraModel.from_config(cam_cfg)
    site = one_pattern_site(1.2, 0.25)
    frame = Renderer(site, camera).render(ROBOT, 0.0, 1450, np.random.default_rng(2))
    large = site.routes[0].patterns[0].circles[1]
    uv = camera.ground_to_pixel(circle_rim_robot(large)).uv_px
    _, cx, _, cy = polygon_moments(uv)
    centroid, _ = measure_blob(frame.image, uv)
    assert np.hypot(*(centroid - (cx, cy))) < 0.6


def test_options_blur_glare_and_jpeg_run():
    site = one_pattern_site(1.5, 0.0, FloorKind.CARPET)
    camera = CameraModel.from_config(CFG.camera)
    opts = RenderOptions(
        sun_patches=4, shadows=3, defocus_px=1.0, motion_blur_px=3, jpeg_quality=60
    )
    frame = Renderer(site, camera, options=opts).render(ROBOT, 0.0, 1200, np.random.default_rng(0))
    assert frame.image.shape == (480, 640, 3)
    assert frame.image.dtype == np.uint8


def test_memory_of_a_full_site_renderer_is_bounded():
    site = one_pattern_site(1.5, 0.0, FloorKind.TILES)
    renderer = Renderer(site, CameraModel.from_config(CFG.camera))
    assert renderer.nbytes < 500e6


def test_culling_whole_objects_changes_no_pixel(monkeypatch):
    cfg = load_config(
        None, {"simulator.seed": 5, "simulator.floor": "harsh", "simulator.routes": 2}
    )
    site = generate_site_seeded(cfg)
    camera = CameraModel.from_config(cfg.camera)
    renderer = Renderer(site, camera)
    rng = np.random.default_rng(4)
    centres = [c.centre_m for r in site.routes for p in r.patterns for c in p.circles]
    views = []
    for _ in range(30):  # near, far, crossing the near plane and the image edges
        x, y = centres[int(rng.integers(len(centres)))]
        heading = rng.uniform(-math.pi, math.pi)
        back = rng.uniform(-0.3, 3.0)
        pose = Pose(x - back * math.cos(heading), y - back * math.sin(heading), heading)
        views.append((pose, float(rng.uniform(-0.8, 0.8))))
    culled = [renderer.render(p, pan, 900.0, np.random.default_rng(0)).image for p, pan in views]
    monkeypatch.setattr(scenedraw, "_in_view", lambda centres, *_: np.ones(len(centres), bool))
    for (pose, pan), image in zip(views, culled, strict=True):
        drawn_all = renderer.render(pose, pan, 900.0, np.random.default_rng(0)).image
        assert np.array_equal(image, drawn_all)
