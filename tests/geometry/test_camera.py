"""CameraModel: agreement with cv2.projectPoints, round trips, paper-model exactness."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel, ProjectionStatus


def make_camera(
    tilt_deg: float, pan_deg: float, height_m: float, dist: tuple[float, ...] = (0.0,) * 5
) -> CameraModel:
    d = (dist[0], dist[1], dist[2], dist[3], dist[4])
    return CameraModel(
        640,
        480,
        560.0,
        555.0,
        322.3,
        236.8,
        height_m,
        math.radians(tilt_deg),
        math.radians(pan_deg),
        d,
    )


def visible_floor_points(cam: CameraModel, rng: np.random.Generator, n: int) -> np.ndarray:
    """Random floor points the camera sees within 30 m (near the horizon a pixel spans
    kilometres and no absolute tolerance holds): back-projected random pixels."""
    uv = rng.uniform([0, 0], [cam.width_px - 1, cam.height_px - 1], (n, 2))
    ground = cam.pixel_to_ground(uv)
    xy = ground.xy_m[ground.valid]
    return xy[np.hypot(xy[:, 0], xy[:, 1]) < 30.0]


poses = st.tuples(
    st.floats(15, 45), st.floats(-90, 90), st.floats(0.2, 1.5), st.integers(0, 2**32 - 1)
)
distortions = st.sampled_from(
    [(0.0, 0.0, 0.0, 0.0, 0.0), (-0.28, 0.09, 0.001, -0.0005, -0.01), (0.12, -0.05, 0.0, 0.0, 0.0)]
)


@settings(max_examples=60, deadline=None)
@given(poses, distortions)
def test_ground_to_pixel_matches_opencv_project_points(pose, dist):
    tilt, pan, height, seed = pose
    cam = make_camera(tilt, pan, height, dist)
    pts = visible_floor_points(cam, np.random.default_rng(seed), 200)
    assert len(pts) > 50
    r_cw, t = cam.opencv_pose()
    rvec, _ = cv2.Rodrigues(r_cw)
    ref, _ = cv2.projectPoints(
        np.column_stack([pts, np.zeros(len(pts))]), rvec, t, cam.camera_matrix, np.array(dist)
    )
    mine = cam.ground_to_pixel(pts)
    assert np.all(mine.valid)
    np.testing.assert_allclose(mine.uv_px, ref[:, 0, :], atol=1e-6, rtol=0)


@settings(max_examples=60, deadline=None)
@given(poses, distortions)
def test_pixel_to_ground_inverts_ground_to_pixel(pose, dist):
    tilt, pan, height, seed = pose
    cam = make_camera(tilt, pan, height, dist)
    pts = visible_floor_points(cam, np.random.default_rng(seed), 200)
    back = cam.pixel_to_ground(cam.ground_to_pixel(pts).uv_px)
    assert np.all(back.valid)
    np.testing.assert_allclose(back.xy_m, pts, atol=1e-9, rtol=0)


def test_principal_ray_hits_floor_at_h_over_tan_tilt_in_pan_direction():
    cam = make_camera(30, 40, 0.5)
    xy = cam.pixel_to_ground([cam.cx_px, cam.cy_px]).xy_m[0]
    dist = 0.5 / math.tan(math.radians(30))
    np.testing.assert_allclose(
        xy, [dist * math.cos(math.radians(40)), dist * math.sin(math.radians(40))], atol=1e-12
    )


def test_positive_pan_looks_left_and_right_of_image_is_right_of_robot():
    cam = make_camera(25, 0, 0.4)
    right_px = cam.pixel_to_ground([600, 240]).xy_m[0]
    assert right_px[1] < 0  # u right → y negative (robot's right)
    left_cam = cam.with_pan(math.radians(30))
    assert left_cam.pixel_to_ground([cam.cx_px, cam.cy_px]).xy_m[0, 1] > 0


def test_above_horizon_and_behind_camera_are_reported_not_garbage():
    cam = make_camera(20, 0, 0.4)
    # a ray far above the top edge points at the sky
    sky = cam.pixel_to_ground([320, -2000])
    assert sky.status[0] == ProjectionStatus.ABOVE_HORIZON
    assert np.all(np.isnan(sky.xy_m))
    behind = cam.ground_to_pixel([-1.0, 0.0])
    assert behind.status[0] == ProjectionStatus.BEHIND_CAMERA
    assert np.all(np.isnan(behind.uv_px))
    off = cam.ground_to_pixel([1.0, 5.0])
    assert off.status[0] == ProjectionStatus.OUTSIDE_IMAGE
    assert np.all(np.isfinite(off.uv_px))
    off_px = cam.pixel_to_ground([700, 240])
    assert off_px.status[0] == ProjectionStatus.OUTSIDE_IMAGE


def test_sensor_edges_count_as_inside():
    cam = make_camera(30, 0, 0.4)
    corners = np.array([[-0.5, -0.5], [639.5, 479.5]])
    assert np.all(cam.pixel_to_ground(corners).valid)


def test_shape_errors_are_clear():
    cam = make_camera(20, 0, 0.4)
    with pytest.raises(ValueError, match=r"shape \(N, 2\)"):
        cam.pixel_to_ground(np.zeros((3, 3)))


def test_from_config_uses_half_angles_and_centre_convention():
    cam = CameraModel.from_config(load_config().camera)
    assert cam.cx_px == pytest.approx(319.5)
    assert cam.cy_px == pytest.approx(239.5)
    assert math.degrees(cam.alpha_rad) == pytest.approx(17.25)
    assert math.degrees(cam.psi_rad) == pytest.approx(22.65)


# ---- the paper model -------------------------------------------------------------------------


def paper_and_pinhole(tilt_deg: float = 20.0, pan_deg: float = 0.0):
    cfg = load_config(overrides={"camera.tilt_deg": tilt_deg, "camera.pan_deg": pan_deg})
    pin = CameraModel.from_config(cfg.camera)
    paper = CameraModel.from_config(cfg.camera.model_copy(update={"model": "paper"}))
    return pin, paper


@pytest.mark.parametrize(("tilt_deg", "pan_deg"), [(20, 0), (35, 0), (25, 40), (45, -70)])
def test_paper_model_is_exact_where_the_paper_is_exact(tilt_deg, pan_deg):
    pin, paper = paper_and_pinhole(tilt_deg, pan_deg)
    cu, cv = pin.cx_px, pin.cy_px
    # centre and the four edge midpoints of the centre lines
    exact = np.array([[cu, cv], [cu, -0.5], [cu, 479.5], [-0.5, cv], [639.5, cv]])
    np.testing.assert_allclose(
        paper.pixel_to_ground(exact).xy_m, pin.pixel_to_ground(exact).xy_m, atol=1e-12
    )
    # on the vertical centre line the lateral offset is exact everywhere
    column = np.column_stack([np.full(50, cu), np.linspace(-0.5, 479.5, 50)])
    lateral = lambda xy: -xy[:, 0] * math.sin(pin.pan_rad) + xy[:, 1] * math.cos(pin.pan_rad)  # noqa: E731
    np.testing.assert_allclose(lateral(paper.pixel_to_ground(column).xy_m), 0, atol=1e-12)
    # on the horizontal centre line the depth is exact everywhere
    row = np.column_stack([np.linspace(-0.5, 639.5, 50), np.full(50, cv)])
    depth = lambda xy: xy[:, 0] * math.cos(pin.pan_rad) + xy[:, 1] * math.sin(pin.pan_rad)  # noqa: E731
    np.testing.assert_allclose(
        depth(paper.pixel_to_ground(row).xy_m), depth(pin.pixel_to_ground(row).xy_m), atol=1e-12
    )


def test_paper_model_differs_off_the_exact_lines():
    pin, paper = paper_and_pinhole()
    uv = np.array([[100.0, 100.0]])
    err = np.hypot(*(paper.pixel_to_ground(uv).xy_m - pin.pixel_to_ground(uv).xy_m)[0])
    assert err > 0.01


@settings(max_examples=40, deadline=None)
@given(st.floats(18, 60), st.floats(-90, 90), st.integers(0, 2**32 - 1))
def test_paper_model_round_trip(tilt_deg, pan_deg, seed):
    _, paper = paper_and_pinhole(tilt_deg, pan_deg)
    uv = np.random.default_rng(seed).uniform([0, 0], [639, 479], (100, 2))
    ground = paper.pixel_to_ground(uv)
    assert np.all(ground.valid)
    back = paper.ground_to_pixel(ground.xy_m)
    np.testing.assert_allclose(back.uv_px, uv, atol=1e-7)


def test_floor_homography_gives_the_projected_pixels():
    cam = CameraModel.from_config(load_config(overrides={"camera.pan_deg": 25.0}).camera)
    hom = cam.floor_homography
    assert hom is not None
    xy = np.array([[0.8, -0.3], [2.5, 0.4], [4.0, 1.5]])
    h = np.array(hom)
    mapped = np.column_stack([xy, np.ones(len(xy))]) @ h.T
    uv = mapped[:, :2] / mapped[:, 2:]
    np.testing.assert_allclose(uv, cam.ground_to_pixel(xy).uv_px, atol=1e-9)
