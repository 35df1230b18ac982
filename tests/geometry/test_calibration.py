"""Calibration: the paper's procedures (eq. 14 erratum), chessboard intrinsics, mount solve."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from floorpilot.config import load_config
from floorpilot.geometry import calibration as cal
from floorpilot.geometry.calibration import (
    BoardStatus,
    CalibrationError,
    PaperReferences,
    SkipReason,
    alpha_eq14_as_printed_rad,
    alpha_eq14_rad,
    calibrate_intrinsics,
    calibrate_intrinsics_folder,
    calibrate_mount,
    depression_offset_rad,
    find_chessboard,
    load_images,
    load_paper_references,
    psi_eq15_rad,
    ratio_r1,
    ratio_r2,
    solve_mount,
    solve_paper_calibration,
    theta_eq16_rad,
)
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.synthetic import (
    Chessboard,
    look_at_pose,
    render_board,
    render_floor_board,
)

W, H = 640, 480
PAPER_ALPHA = math.radians(34.5 / 2)
PAPER_PSI = math.radians(45.3 / 2)


def test_all_names_exist():
    for name in cal.__all__:
        assert hasattr(cal, name), name


# --------------------------------------------------------------------------------------------
# Pixel ratios and the paper's equations


def test_ratios_use_pixel_centres():
    assert ratio_r1((H - 1) / 2, H) == 0.0
    assert ratio_r2((W - 1) / 2, W) == 0.0
    assert ratio_r1(H - 0.5, H) == pytest.approx(1.0)  # bottom edge of the sensor
    assert ratio_r1(-0.5, H) == pytest.approx(-1.0)
    assert ratio_r2(W - 0.5, W) == pytest.approx(1.0)
    assert ratio_r2(-0.5, W) == pytest.approx(-1.0)


def test_eq14_erratum_numbers():
    """Corrected (14) gives the geometric β; the printed −h² does not (h = 0.37, θ = 20°)."""
    h, theta, k = 0.37, math.radians(20.0), 0.3
    l_m = h / math.tan(theta)
    beta_geometry = math.atan2(h, l_m - k) - theta  # depression of the point minus the tilt
    beta = depression_offset_rad(k, h, l_m)
    assert math.degrees(beta) == pytest.approx(7.31, abs=0.005)
    assert beta == pytest.approx(beta_geometry, abs=1e-12)
    printed = math.atan(k * h / (-h * h + l_m * l_m - k * l_m))
    assert math.degrees(printed) == pytest.approx(10.63, abs=0.005)
    r1 = beta / PAPER_ALPHA  # where the paper's camera shows that point
    assert alpha_eq14_rad(k, h, l_m, r1) == pytest.approx(PAPER_ALPHA, abs=1e-12)
    wrong = alpha_eq14_as_printed_rad(k, h, l_m, r1)
    assert abs(math.degrees(wrong - PAPER_ALPHA)) > 5.0  # 25.1° instead of 17.25°


def test_farther_point_uses_negative_k():
    h, theta, k = 0.37, math.radians(30.0), 0.4
    l_m = h / math.tan(theta)
    beta = depression_offset_rad(-k, h, l_m)  # second point at l + k: above the centre
    assert beta == pytest.approx(math.atan2(h, l_m + k) - theta, abs=1e-12)
    assert beta < 0
    assert alpha_eq14_rad(-k, h, l_m, beta / PAPER_ALPHA) == pytest.approx(PAPER_ALPHA)


def test_eq14_refuses_inconsistent_or_degenerate_input():
    with pytest.raises(CalibrationError, match="below the"):
        alpha_eq14_rad(0.3, 0.37, 1.0, -0.4)  # nearer point seen above the centre
    with pytest.raises(CalibrationError, match="centre line"):
        alpha_eq14_rad(0.3, 0.37, 1.0, 0.0)
    with pytest.raises(CalibrationError, match="less than l_m"):
        alpha_eq14_rad(1.5, 0.37, 1.0, 0.4)
    with pytest.raises(CalibrationError, match="positive length"):
        psi_eq15_rad(0.3, -0.37, 1.0, 0.4)
    with pytest.raises(CalibrationError, match="model"):
        psi_eq15_rad(0.3, 0.37, 1.0, 0.4, model="fisheye")  # type: ignore[arg-type]


def test_eq15_and_eq16_invert_the_paper_model():
    h, l_m, k = 0.37, 1.0, 0.25
    phi = math.atan(k / math.hypot(l_m, h))
    assert psi_eq15_rad(k, h, l_m, -phi / PAPER_PSI) == pytest.approx(PAPER_PSI)
    theta, d = math.radians(20.0), 0.8
    beta = math.atan2(h, d) - theta
    assert theta_eq16_rad(h, d, beta / PAPER_ALPHA, PAPER_ALPHA) == pytest.approx(theta)
    r1 = math.tan(beta) / math.tan(PAPER_ALPHA)  # where a pinhole camera shows it
    assert theta_eq16_rad(h, d, r1, PAPER_ALPHA, model="pinhole") == pytest.approx(theta)


def _camera(alpha: float, h: float, tilt: float, model: str) -> CameraModel:
    psi = math.atan(math.tan(alpha) * W / H)  # square pixels
    return CameraModel(
        W,
        H,
        (W / 2) / math.tan(psi),
        (H / 2) / math.tan(alpha),
        (W - 1) / 2,
        (H - 1) / 2,
        h,
        tilt,
        0.0,
        model=model,  # type: ignore[arg-type]
    )


def make_references(
    model: str, alpha: float, h: float, tilt1: float, tilt2: float, frac: float, farther: bool
) -> tuple[PaperReferences, CameraModel]:
    """Reference pixels as a camera following `model` sees the paper's set-up."""
    cam = _camera(alpha, h, tilt1, model)
    l_m = h / math.tan(tilt1)
    d_near = h / math.tan(tilt1 + alpha) if tilt1 + alpha < math.pi / 2 else 0.0
    d_far = min(h / math.tan(tilt1 - alpha), 50.0)
    span = (d_far - l_m) if farther else (l_m - d_near)
    k = frac * min(span, math.hypot(l_m, h) * math.tan(cam.psi_rad))
    k_signed = -k if farther else k
    uv = cam.ground_to_pixel([[l_m - k_signed, 0.0], [l_m, -k]])  # α point, Ψ point (right)
    assert uv.valid.all()
    cam2 = _camera(alpha, h, tilt2, model)
    near2 = h / math.tan(tilt2 + alpha) if tilt2 + alpha < math.pi / 2 else 0.05
    d = near2 + frac * (min(h / math.tan(tilt2 - alpha), 20.0) - near2)
    uv2 = cam2.ground_to_pixel([[d, 0.0]])
    assert uv2.valid.all()
    refs = PaperReferences(
        k_m=k_signed,
        h_m=h,
        l_m=l_m,
        d_m=d,
        alpha_point_px=(float(uv.uv_px[0, 0]), float(uv.uv_px[0, 1])),
        psi_point_px=(float(uv.uv_px[1, 0]), float(uv.uv_px[1, 1])),
        theta_point_px=(float(uv2.uv_px[0, 0]), float(uv2.uv_px[0, 1])),
        resolution_px=(W, H),
    )
    return refs, cam2


@pytest.mark.parametrize("model", ["paper", "pinhole"])
def test_paper_robot_recovered(model):
    refs, cam = make_references(
        model, PAPER_ALPHA, 0.37, math.radians(20), math.radians(20), 0.7, False
    )
    got = solve_paper_calibration(refs, model=model)
    assert math.degrees(got.alpha_rad) == pytest.approx(17.25, abs=1e-6)
    assert math.degrees(got.psi_rad) == pytest.approx(math.degrees(cam.psi_rad), abs=1e-6)
    assert math.degrees(got.theta_rad) == pytest.approx(20.0, abs=1e-6)


def test_paper_variant_is_not_exact_for_a_pinhole_camera():
    """The linear β = r·α model misreads a real pinhole camera (away from centre and edges)."""
    refs, _ = make_references(
        "pinhole", PAPER_ALPHA, 0.37, math.radians(20), math.radians(25), 0.5, False
    )
    got = solve_paper_calibration(refs, model="paper")
    assert abs(math.degrees(got.alpha_rad - PAPER_ALPHA)) > 0.2


@settings(max_examples=60, deadline=None)
@given(
    model=st.sampled_from(["paper", "pinhole"]),
    alpha_deg=st.floats(12.0, 30.0),
    h=st.floats(0.2, 1.5),
    extra1=st.floats(2.0, 50.0),
    extra2=st.floats(2.0, 50.0),
    frac=st.floats(0.15, 0.95),
    farther=st.booleans(),
)
def test_paper_procedures_recover_generating_angles(
    model, alpha_deg, h, extra1, extra2, frac, farther
):
    alpha = math.radians(alpha_deg)
    tilt1, tilt2 = alpha + math.radians(extra1), alpha + math.radians(extra2)
    refs, cam = make_references(model, alpha, h, tilt1, tilt2, frac, farther)
    got = solve_paper_calibration(refs, model=model)
    assert abs(math.degrees(got.alpha_rad - alpha)) < 0.1
    assert abs(math.degrees(got.psi_rad - cam.psi_rad)) < 0.1
    assert abs(math.degrees(got.theta_rad - tilt2)) < 0.1
    assert got.h_m == h


def test_references_yaml_and_config_updates(tmp_path: Path):
    refs, _ = make_references(
        "paper", PAPER_ALPHA, 0.37, math.radians(20), math.radians(22), 0.6, True
    )
    path = tmp_path / "refs.yaml"
    path.write_text(
        "\n".join(
            f"{key}: {list(value) if isinstance(value, tuple) else value}"
            for key, value in refs.model_dump().items()
        )
    )
    assert load_paper_references(path) == refs
    got = solve_paper_calibration(load_paper_references(path))
    cfg = load_config(overrides=got.config_updates())
    assert cfg.camera.vfov_deg == pytest.approx(34.5)
    psi = _camera(PAPER_ALPHA, 1.0, 1.0, "paper").psi_rad
    assert cfg.camera.hfov_deg == pytest.approx(math.degrees(2 * psi))
    assert cfg.camera.tilt_deg == pytest.approx(22.0)
    assert cfg.camera.mount_height_m == 0.37


@pytest.mark.parametrize(
    ("text", "match"),
    [
        ("k_m: [1", "not valid YAML"),
        ("- 1\n- 2", "mapping"),
        ("k_m: 0.3\nh_m: 0.37\n", "l_m"),
        ("colour: red", "k_m"),
    ],
)
def test_bad_references_file_is_one_line_error(tmp_path: Path, text, match):
    path = tmp_path / "refs.yaml"
    path.write_text(text)
    with pytest.raises(CalibrationError, match=match) as info:
        load_paper_references(path)
    assert "\n" not in str(info.value)


# --------------------------------------------------------------------------------------------
# Chessboard intrinsics on synthetic views

K_TRUE = np.array([[700.0, 0.0, 322.0], [0.0, 705.0, 236.0], [0.0, 0.0, 1.0]])
DIST_TRUE = np.array([-0.25, 0.08, 0.001, -0.0005, 0.0])
BOARD = Chessboard(inner=(9, 6), square_m=0.025)
# (distance, yaw, pitch, roll, offset): fronto-parallel, tilted both ways, corners of the view
POSES = [
    (0.45, 0.0, 0.0, 0.0, (0.0, 0.0)),
    (0.5, 0.5, 0.0, 0.1, (0.06, 0.0)),
    (0.5, -0.5, 0.0, -0.1, (-0.06, 0.0)),
    (0.5, 0.0, 0.5, 0.05, (0.0, 0.04)),
    (0.5, 0.0, -0.5, 0.0, (0.0, -0.04)),
    (0.55, 0.35, 0.35, 0.3, (0.1, 0.07)),
    (0.55, -0.35, 0.35, -0.3, (-0.1, 0.07)),
    (0.55, 0.35, -0.35, 0.2, (0.1, -0.07)),
    (0.55, -0.35, -0.35, -0.2, (-0.1, -0.07)),
    (0.4, 0.2, -0.2, 1.2, (0.0, 0.0)),
    (0.6, -0.6, 0.1, 0.0, (0.0, 0.0)),
    (0.45, 0.1, 0.6, -0.4, (0.03, -0.02)),
]


@pytest.fixture(scope="module")
def views() -> list[np.ndarray]:
    rng = np.random.default_rng(7)
    out = []
    for dist_m, yaw, pitch, roll, off in POSES:
        rot, t = look_at_pose(dist_m, yaw_rad=yaw, pitch_rad=pitch, roll_rad=roll, offset_m=off)
        out.append(render_board(BOARD, K_TRUE, DIST_TRUE, (W, H), rot, t, noise_sigma=1.5, rng=rng))
    return out


def _distorted_grid(k: np.ndarray, dist: np.ndarray) -> np.ndarray:
    """Where rays through a grid over the views' corners land (to compare lens models).

    The grid spans the part of the image the board covered; beyond it the high-order
    distortion terms are extrapolated and trade off against each other.
    """
    uv = np.stack(np.meshgrid(np.linspace(60, W - 60, 9), np.linspace(60, H - 60, 7)), -1)
    criteria = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-9)
    rays = cv2.undistortPoints(uv.reshape(-1, 1, 2), K_TRUE, DIST_TRUE, criteria=criteria)
    rays = rays.reshape(-1, 2)
    pts = np.column_stack([rays, np.ones(len(rays))])
    proj, _ = cv2.projectPoints(pts, np.zeros(3), np.zeros(3), k, dist)
    return proj.reshape(-1, 2)


def test_intrinsics_recovered_from_twelve_views(views):
    res = calibrate_intrinsics(views, BOARD.inner, BOARD.square_m)
    assert res.n_images_used == 12
    assert res.skipped == ()
    assert abs(res.fx_px / 700.0 - 1) < 1e-3  # required 0.5 %; measured ≈ 1e-5
    assert abs(res.fy_px / 705.0 - 1) < 1e-3
    assert abs(res.cx_px - 322.0) < 2.0
    assert abs(res.cy_px - 236.0) < 2.0
    assert res.distortion[0] == pytest.approx(-0.25, abs=0.02)
    # the lens model as a whole: rays land within 0.5 px of where the true lens puts them
    err = _distorted_grid(res.camera_matrix, np.array(res.distortion)) - _distorted_grid(
        K_TRUE, DIST_TRUE
    )
    assert np.hypot(err[:, 0], err[:, 1]).max() < 0.5
    assert res.rms_px < 0.3
    assert len(res.per_image) == 12
    assert all(v.rms_px < 0.3 for v in res.per_image)
    cfg = load_config(overrides=res.config_updates())
    assert cfg.camera.intrinsics is not None
    assert cfg.camera.intrinsics.fx == res.fx_px
    assert cfg.camera.distortion is not None
    assert cfg.camera.distortion.as_tuple() == res.distortion


def test_folder_loader_skips_bad_files_with_reasons(tmp_path: Path, views):
    for i, img in enumerate(views[:4]):
        assert cv2.imwrite(str(tmp_path / f"view{i}.png"), img)
    (tmp_path / "corrupt.png").write_bytes(b"\x89PNG\r\n\x1a\n" + b"garbage" * 50)
    (tmp_path / "empty.jpg").write_bytes(b"")
    (tmp_path / "notes.txt").write_text("not an image")
    cv2.imwrite(str(tmp_path / "blank.png"), np.full((H, W, 3), 128, np.uint8))
    (tmp_path / "sub").mkdir()
    loaded = load_images(tmp_path)
    assert [f.path.name for f in loaded.images] == [
        "blank.png",
        "view0.png",
        "view1.png",
        "view2.png",
        "view3.png",
    ]
    reasons = {s.name: s.reason for s in loaded.skipped}
    assert reasons == {
        "corrupt.png": SkipReason.UNREADABLE,
        "empty.jpg": SkipReason.UNREADABLE,
        "notes.txt": SkipReason.NOT_AN_IMAGE,
    }
    res = calibrate_intrinsics_folder(tmp_path, BOARD.inner, BOARD.square_m)
    assert res.n_images_used == 4
    assert {s.name: s.reason for s in res.skipped}["blank.png"] is SkipReason.NO_BOARD
    assert abs(res.fx_px / 700.0 - 1) < 5e-3


def test_too_few_views_or_wrong_sizes():
    blank = np.full((H, W, 3), 128, np.uint8)
    with pytest.raises(CalibrationError, match="need at least 3"):
        calibrate_intrinsics([blank, blank], BOARD.inner, BOARD.square_m)
    with pytest.raises(CalibrationError, match="not a folder"):
        calibrate_intrinsics_folder("/nonexistent/dir", BOARD.inner, BOARD.square_m)


def test_size_mismatch_is_skipped(views):
    small = cv2.resize(views[0], (W // 2, H // 2), interpolation=cv2.INTER_AREA)
    res = calibrate_intrinsics([*views[:4], small], BOARD.inner, BOARD.square_m)
    assert res.n_images_used == 4
    assert res.skipped[0].reason is SkipReason.SIZE_MISMATCH


def test_find_chessboard_statuses(views):
    assert find_chessboard(views[0], BOARD.inner).found
    det = find_chessboard(np.full((H, W, 3), 200, np.uint8), BOARD.inner)
    assert det.status is BoardStatus.NOT_FOUND
    assert det.corners_px.shape == (0, 2)
    assert find_chessboard(np.zeros((4, 4), np.float32), BOARD.inner).status is (
        BoardStatus.BAD_IMAGE
    )


# --------------------------------------------------------------------------------------------
# Mount calibration from a board on the floor

FLOOR_BOARD = Chessboard(inner=(9, 6), square_m=0.035)


@pytest.mark.parametrize(
    ("height_m", "tilt_deg", "pan_deg", "centre"),
    [
        (0.37, 20.0, 0.0, (0.7, 0.0)),  # the paper's robot
        (0.6, 30.0, 10.0, (0.9, 0.15)),
        (1.0, 45.0, -15.0, (1.0, -0.27)),
        (0.25, 25.0, 0.0, (0.5, 0.05)),
    ],
)
def test_mount_recovered(height_m, tilt_deg, pan_deg, centre):
    dist = tuple(float(x) for x in DIST_TRUE)
    cam = CameraModel(
        W,
        H,
        700.0,
        705.0,
        322.0,
        236.0,
        height_m,
        math.radians(tilt_deg),
        math.radians(pan_deg),
        dist,
    )  # type: ignore[arg-type]
    board = FLOOR_BOARD if height_m < 0.8 else Chessboard(inner=(9, 6), square_m=0.05)
    img = render_floor_board(board, cam, centre, noise_sigma=1.5, rng=np.random.default_rng(3))
    m = calibrate_mount(
        img,
        board_inner=board.inner,
        square_m=board.square_m,
        board_centre_m=centre,
        camera_matrix=cam.camera_matrix,
        distortion=dist,
    )
    assert abs(m.height_m - height_m) < 0.002  # required 5 mm
    assert abs(math.degrees(m.tilt_rad) - tilt_deg) < 0.1  # required 0.3°
    assert abs(math.degrees(m.pan_rad) - pan_deg) < 0.2
    assert abs(math.degrees(m.roll_rad)) < 0.2
    assert np.hypot(*m.camera_xy_m) < 0.005
    assert m.reprojection_rms_px < 0.3
    cfg = load_config(overrides=m.config_updates())
    assert cfg.camera.tilt_deg == pytest.approx(math.degrees(m.tilt_rad))


def _paper_robot_corners() -> tuple[np.ndarray, CameraModel]:
    cam = CameraModel(W, H, 700.0, 705.0, 322.0, 236.0, 0.37, math.radians(20.0))
    img = render_floor_board(FLOOR_BOARD, cam, (0.7, 0.0))
    det = find_chessboard(img, FLOOR_BOARD.inner)
    assert det.found
    return det.corners_px, cam


def test_mount_resolves_corner_order_ambiguity():
    """Reversed (180°) or mirrored corner lists solve to the same physical mount."""
    corners, cam = _paper_robot_corners()
    cols, rows = FLOOR_BOARD.inner
    grid = corners.reshape(rows, cols, 2)
    orders = [grid, grid[::-1, ::-1], grid[:, ::-1], grid[::-1, :]]
    results = [
        solve_mount(
            g.reshape(-1, 2),
            board_inner=FLOOR_BOARD.inner,
            square_m=FLOOR_BOARD.square_m,
            board_centre_m=(0.7, 0.0),
            camera_matrix=cam.camera_matrix,
        )
        for g in orders
    ]
    for m in results:
        assert m.height_m == pytest.approx(0.37, abs=0.002)
        assert math.degrees(m.tilt_rad) == pytest.approx(20.0, abs=0.1)
        assert math.degrees(m.pan_rad) == pytest.approx(0.0, abs=0.2)
        assert m.camera_xy_m[0] == pytest.approx(0.0, abs=0.005)


def test_mount_refusals():
    corners, cam = _paper_robot_corners()
    kwargs = {"square_m": 0.035, "camera_matrix": cam.camera_matrix}
    with pytest.raises(CalibrationError, match="square"):
        solve_mount(corners[:36], board_inner=(6, 6), board_centre_m=(0.7, 0.0), **kwargs)
    with pytest.raises(CalibrationError, match="corners given"):
        solve_mount(corners[:10], board_inner=(9, 6), board_centre_m=(0.7, 0.0), **kwargs)
    with pytest.raises(CalibrationError, match="under the camera"):
        solve_mount(corners, board_inner=(9, 6), board_centre_m=(0.0, 0.0), **kwargs)
    with pytest.raises(CalibrationError, match="no chessboard"):
        calibrate_mount(
            np.full((H, W, 3), 90, np.uint8),
            board_inner=(9, 6),
            board_centre_m=(0.7, 0.0),
            **kwargs,
        )
