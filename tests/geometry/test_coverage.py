"""The placement helper: visible band, circle sizes, spacing; the paper-model error table."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.coverage import (
    camera_info,
    circle_image,
    circle_image_bounds,
    floor_footprint_m,
    paper_model_error,
    view_width_m,
)


def test_band_of_the_papers_robot():
    info = camera_info(load_config())
    h, tilt, alpha = 0.37, math.radians(20), math.radians(17.25)
    assert info.near_m == pytest.approx(h / math.tan(tilt + alpha), rel=1e-9)
    assert info.far_m == pytest.approx(h / math.tan(tilt - alpha), rel=1e-9)


def test_view_width_grows_linearly_for_a_pinhole_at_pan_zero():
    cam = CameraModel.from_config(load_config().camera)
    fp = floor_footprint_m(cam)
    w1, w2, w3 = (view_width_m(fp, d) for d in (1.0, 2.0, 3.0))
    assert w2 - w1 == pytest.approx(w3 - w2, rel=1e-3)
    assert view_width_m(fp, 0.1) == 0.0  # under the robot: nothing seen


def test_circle_image_shrinks_with_distance_and_is_flattened():
    cam = CameraModel.from_config(load_config().camera)
    near, far = circle_image(cam, 1.0, 0.1), circle_image(cam, 2.0, 0.1)
    assert near.area_px > far.area_px > 0
    assert near.width_px > near.height_px  # seen from the side: flattened ellipse


def test_far_detectable_and_legs_are_consistent():
    cfg = load_config()
    info = camera_info(cfg)
    cam = CameraModel.from_config(cfg.camera)
    at_limit = circle_image(cam, info.far_detectable_m, cfg.patterns.small_diameter_m)
    assert at_limit.area_px == pytest.approx(cfg.detector.t_min_area_px, rel=0.01)
    legs = info.legs
    assert legs.feasible
    assert info.near_m < legs.min_m < legs.recommended_m < legs.max_m < info.far_detectable_m


def test_higher_tilt_shortens_the_view_and_the_legs():
    low, high = (
        camera_info(load_config()),
        camera_info(load_config(overrides={"camera.tilt_deg": 40})),
    )
    assert high.far_m < low.far_m
    assert high.legs.max_m < low.legs.max_m


def test_paper_error_table_zero_at_centre_and_grows():
    rows = paper_model_error(load_config(), (1.0, 2.0), (0.0, 10.0))
    assert all(e is not None and e >= 0 for row in rows for e in row.errors_cm)
    at_2m = rows[0].errors_cm[1]
    assert at_2m is not None
    assert at_2m > 1.0  # cm at 2 m
    # out of view is reported as such
    far_side = paper_model_error(load_config(), (1.0,), (80.0,))
    assert far_side[0].errors_cm == (None,)


def test_a_coarse_rim_gives_the_area_within_a_per_cent():
    cfg = load_config()
    cam = CameraModel.from_config(cfg.camera)
    for forward_m in (0.8, 2.0, 4.5):
        fine = circle_image(cam, forward_m, 0.1, 0.3)
        coarse = circle_image(cam, forward_m, 0.1, 0.3, rim_points=32)
        assert coarse.area_px == pytest.approx(fine.area_px, rel=0.01)


@pytest.mark.parametrize("pan_deg", [0.0, 35.0])
def test_circle_image_bounds_never_contradict_the_projection(pan_deg):
    cfg = load_config(overrides={"camera.pan_deg": pan_deg})
    cam = CameraModel.from_config(cfg.camera)
    rng = np.random.default_rng(3)
    decided = 0
    for _ in range(3000):
        forward_m, lateral_m = rng.uniform(-1.0, 8.0), rng.uniform(-4.0, 4.0)
        diameter_m = rng.choice([0.1, 0.2, rng.uniform(0.02, 1.5)])
        img = circle_image(cam, forward_m, diameter_m, lateral_m, rim_points=32)
        bounds = circle_image_bounds(cam, forward_m, diameter_m, lateral_m)
        assert bounds is not None
        assert bounds.area_px_min <= img.area_px <= bounds.area_px_max
        assert not (bounds.off_view and img.fully_in_view)
        assert img.fully_in_view or not bounds.in_view
        decided += bounds.off_view or bounds.in_view
    assert decided > 1500  # most circles are told apart without projecting their rim


def test_circle_image_bounds_need_a_homography():
    cfg = load_config()
    cam = CameraModel.from_config(cfg.camera)
    assert circle_image_bounds(cam.with_pan(0.2), 2.0, 0.1) is not None
    assert circle_image_bounds(dataclasses.replace(cam, model="paper"), 2.0, 0.1) is None
    distorted = dataclasses.replace(cam, distortion=(0.1, 0.0, 0.0, 0.0, 0.0))
    assert circle_image_bounds(distorted, 2.0, 0.1) is None
