"""Synthetic chessboard renderer: detected corners land where projection says they should."""

from __future__ import annotations

import math

import cv2
import numpy as np
import pytest

from floorpilot.geometry.calibration import board_object_points, find_chessboard
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.synthetic import (
    Chessboard,
    look_at_pose,
    render_board,
    render_floor_board,
)

W, H = 640, 480
K = np.array([[700.0, 0.0, 322.0], [0.0, 705.0, 236.0], [0.0, 0.0, 1.0]])
DIST = (-0.25, 0.08, 0.001, -0.0005, 0.0)


def _match(detected: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Detected minus expected corners, allowing OpenCV's reversed corner order."""
    err = detected - expected
    back = detected[::-1] - expected
    return err if np.abs(err).max() < np.abs(back).max() else back


def test_object_points_follow_opencv_order_centred():
    board = Chessboard(inner=(9, 6), square_m=0.025)
    pts = board.object_points()
    assert pts.shape == (54, 3)
    ref = board_object_points((9, 6), 0.025)
    np.testing.assert_allclose(pts - pts.mean(axis=0), ref - ref.mean(axis=0), atol=1e-15)
    np.testing.assert_allclose(pts.mean(axis=0), 0.0, atol=1e-15)
    assert board.half_size_m == pytest.approx((0.15, 0.1125))


def test_shade_squares_and_margin():
    board = Chessboard(inner=(9, 6), square_m=0.025, margin_squares=1.0)
    s = board.square_m
    # square index tx = x/s + 5, ty = y/s + 3.5; square (0, 0) spans x ∈ [−5s, −4s)
    x = np.array([-4.9 * s, -3.9 * s, -5.5 * s, 1.0])
    y = np.array([-3.4 * s, -3.4 * s, 0.0, 0.0])
    out = board.shade(x, y)
    assert out[0] == pytest.approx(board.black)  # corner square (0, 0) is dark
    assert out[1] == pytest.approx(board.white)  # its neighbour along x is light
    assert out[2] == pytest.approx(board.white)  # the margin
    assert np.isnan(out[3])  # off the sheet
    # box filtering: straddling an edge gives the mean, inside a square the square's colour
    wide = np.full(2, 0.5 * s)
    mixed = board.shade(
        np.array([-4.0 * s, -3.5 * s]), np.array([-3.4 * s, -3.4 * s]), (wide, np.zeros(2))
    )
    assert mixed[0] == pytest.approx((board.black + board.white) / 2)
    assert mixed[1] == pytest.approx(board.white, abs=0.01)
    # the sheet's edge (x = −6s) blends into the background; white squares meet the margin
    # without a seam (x = −5s beside the light square (0, 1))
    edge = board.shade(
        np.array([-6.0 * s, -5.0 * s]), np.array([0.0, -2.0 * s]), (wide, wide), background=100.0
    )
    assert edge[0] == pytest.approx((board.white + 100.0) / 2, abs=0.01)
    assert edge[1] == pytest.approx(board.white, abs=0.01)


@pytest.mark.parametrize(
    ("distance_m", "yaw", "pitch", "roll", "offset"),
    [
        (0.45, 0.0, 0.0, 0.0, (0.0, 0.0)),
        (0.55, 0.4, -0.3, 0.25, (0.08, 0.05)),
        (0.5, -0.5, 0.4, -1.0, (-0.07, -0.04)),
    ],
)
def test_held_board_corners_match_projection(distance_m, yaw, pitch, roll, offset):
    board = Chessboard(inner=(9, 6), square_m=0.025)
    rot, t = look_at_pose(distance_m, yaw_rad=yaw, pitch_rad=pitch, roll_rad=roll, offset_m=offset)
    img = render_board(board, K, DIST, (W, H), rot, t)
    assert img.shape == (H, W, 3)
    assert img.dtype == np.uint8
    det = find_chessboard(img, board.inner)
    assert det.found
    expected, _ = cv2.projectPoints(
        board.object_points(), cv2.Rodrigues(rot)[0], t, K, np.array(DIST)
    )
    err = _match(det.corners_px, expected.reshape(-1, 2))
    assert np.abs(err).max() < 0.15  # anti-aliased edges: no ~1/(2s) px quantisation
    assert np.sqrt(np.mean(err**2)) < 0.07


def test_floor_board_corners_match_camera_model():
    cam = CameraModel(W, H, 700.0, 705.0, 322.0, 236.0, 0.37, math.radians(20.0), 0.0, DIST)
    board = Chessboard(inner=(9, 6), square_m=0.035)
    centre = (0.7, 0.05)
    img = render_floor_board(board, cam, centre)
    det = find_chessboard(img, board.inner)
    assert det.found
    obj = board.object_points()
    floor = np.column_stack([centre[0] + obj[:, 1], centre[1] + obj[:, 0]])  # board x → y
    expected = cam.ground_to_pixel(floor)
    assert expected.valid.all()
    err = _match(det.corners_px, expected.uv_px)
    assert np.abs(err).max() < 0.2
    # the board's longer side runs across the image (along robot y)
    grid = det.corners_px.reshape(6, 9, 2)
    assert abs(grid[0, -1, 0] - grid[0, 0, 0]) > abs(grid[-1, 0, 1] - grid[0, 0, 1])


def test_noise_is_seeded_and_required_rng():
    board = Chessboard()
    rot, t = look_at_pose(0.5)
    a = render_board(board, K, DIST, (W, H), rot, t, noise_sigma=2.0, rng=np.random.default_rng(5))
    b = render_board(board, K, DIST, (W, H), rot, t, noise_sigma=2.0, rng=np.random.default_rng(5))
    c = render_board(board, K, DIST, (W, H), rot, t, noise_sigma=2.0, rng=np.random.default_rng(6))
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    with pytest.raises(ValueError, match="rng"):
        render_board(board, K, DIST, (W, H), rot, t, noise_sigma=1.0)


def test_board_out_of_view_gives_background():
    board = Chessboard()
    rot, t = look_at_pose(-0.5)  # behind the camera
    img = render_board(board, K, DIST, (W, H), rot, t, background=90.0)
    assert (img == 90).all()
    cam = CameraModel(W, H, 700.0, 705.0, 322.0, 236.0, 0.37, math.radians(20.0))
    assert (render_floor_board(board, cam, (-2.0, 0.0), background=77.0) == 77).all()


def test_look_at_pose_identity_and_rodrigues_input():
    rot, t = look_at_pose(0.6)
    np.testing.assert_allclose(rot, np.eye(3), atol=1e-15)
    np.testing.assert_allclose(t, [0.0, 0.0, 0.6])
    board = Chessboard()
    rot, t = look_at_pose(0.5, yaw_rad=0.3)
    by_matrix = render_board(board, K, DIST, (W, H), rot, t)
    by_vector = render_board(board, K, DIST, (W, H), cv2.Rodrigues(rot)[0], t)
    assert np.array_equal(by_matrix, by_vector)
    # grey anti-aliased edge pixels, not just two levels plus background
    assert len(np.unique(by_matrix)) > 20
