"""CLI: `calibrate paper|chessboard|mount`, on the sub-app, with synthetic images."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from floorpilot.cli import calibrate_cmd
from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.geometry.synthetic import (
    Chessboard,
    look_at_pose,
    render_board,
    render_floor_board,
)

runner = CliRunner()
W, H = 640, 480
ALPHA = math.radians(34.5 / 2)
PSI = math.radians(45.3 / 2)


def _error_line(output: str) -> str:
    lines = [ln for ln in output.splitlines() if ln.strip()]
    assert len(lines) == 1, output
    return lines[0]


def _paper_camera(tilt_deg: float) -> CameraModel:
    return CameraModel(
        W,
        H,
        (W / 2) / math.tan(PSI),
        (H / 2) / math.tan(ALPHA),
        (W - 1) / 2,
        (H - 1) / 2,
        0.37,
        math.radians(tilt_deg),
        model="paper",
    )


def _reference_pixels() -> dict[str, tuple[float, float]]:
    """What the paper's own camera (h 0.37 m, θ 20°) shows for k = 0.3, l = h/tan θ, d = 0.8."""
    cam = _paper_camera(20.0)
    l_m = 0.37 / math.tan(math.radians(20.0))
    uv = cam.ground_to_pixel([[l_m - 0.3, 0.0], [l_m, -0.3], [0.8, 0.0]]).uv_px
    names = ("alpha_point_px", "psi_point_px", "theta_point_px")
    return {n: (float(u), float(v)) for n, (u, v) in zip(names, uv, strict=True)}


def _refs_yaml(path: Path, scale: int = 1) -> Path:
    """The references as YAML; `scale` > 1: as a camera with `scale`× the resolution sees them."""
    px = _reference_pixels()
    l_m = 0.37 / math.tan(math.radians(20.0))
    lines = ["k_m: 0.3", "h_m: 0.37", f"l_m: {l_m!r}", "d_m: 0.8"]
    # pixel centres at integers: u' + 0.5 = scale·(u + 0.5)
    lines += [
        f"{name}: [{scale * (u + 0.5) - 0.5!r}, {scale * (v + 0.5) - 0.5!r}]"
        for name, (u, v) in px.items()
    ]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_paper_from_yaml_writes_loadable_config(tmp_path: Path):
    refs = _refs_yaml(tmp_path / "refs.yaml")
    out = tmp_path / "out.yaml"
    result = runner.invoke(calibrate_cmd.app, ["paper", "--from", str(refs), "-o", str(out)])
    assert result.exit_code == 0, result.output
    assert "α = 17.25°" in result.output
    assert "Ψ = 22.65°" in result.output
    assert "θ = 20.00°" in result.output
    cfg = load_config(out)
    assert cfg.camera.vfov_deg == pytest.approx(34.5, abs=1e-6)
    assert cfg.camera.hfov_deg == pytest.approx(45.3, abs=1e-6)
    assert cfg.camera.tilt_deg == pytest.approx(20.0, abs=1e-6)
    assert cfg.camera.mount_height_m == 0.37
    assert "note: camera.model is pinhole" in result.output


def test_paper_takes_resolution_from_config(tmp_path: Path):
    refs = _refs_yaml(tmp_path / "refs.yaml", scale=2)  # no resolution_px in the file
    out = tmp_path / "out.yaml"
    result = runner.invoke(
        calibrate_cmd.app,
        ["paper", "--from", str(refs), "--set", "camera.resolution_px=[1280, 960]", "-o", str(out)],
    )
    assert result.exit_code == 0, result.output
    assert "α = 17.25°" in result.output
    assert load_config(out).camera.resolution_px == (1280, 960)


def test_paper_guided_prompts(tmp_path: Path):
    px = _reference_pixels()
    l_m = 0.37 / math.tan(math.radians(20.0))
    answers = [
        "0.3",
        "0.37",
        repr(l_m),
        "not a pixel",  # refused, asked again
        "{} {}".format(*px["alpha_point_px"]),
        "{}, {}".format(*px["psi_point_px"]),
        "0.8",
        "{} {}".format(*px["theta_point_px"]),
    ]
    out = tmp_path / "guided.yaml"
    result = runner.invoke(
        calibrate_cmd.app,
        ["paper", "--set", "camera.model=paper", "-o", str(out)],
        input="\n".join(answers) + "\n",
    )
    assert result.exit_code == 0, result.output
    assert "Step 1" in result.output
    assert "Step 4" in result.output
    assert "two numbers" in result.output
    assert "α = 17.25°" in result.output
    cfg = load_config(out)
    assert cfg.camera.model == "paper"
    assert cfg.camera.tilt_deg == pytest.approx(20.0, abs=1e-6)


def test_paper_pinhole_model_differs(tmp_path: Path):
    refs = _refs_yaml(tmp_path / "refs.yaml")
    result = runner.invoke(calibrate_cmd.app, ["paper", "--from", str(refs), "--model", "pinhole"])
    assert result.exit_code == 0, result.output
    assert "model pinhole" in result.output
    assert "α = 17.25°" not in result.output


@pytest.mark.parametrize(
    ("args", "start"),
    [
        (["paper", "--from", "/nonexistent/refs.yaml"], "error: /nonexistent/refs.yaml: cannot"),
        (["paper", "--model", "fisheye"], "error: --model 'fisheye'"),
        (["chessboard", ".", "--board", "9by6", "-o", "x.yaml"], "error: --board '9by6'"),
        (["chessboard", "/nonexistent/dir", "-o", "x.yaml"], "error: /nonexistent/dir: not a"),
        (["chessboard", ".", "--square-mm", "-3", "-o", "x.yaml"], "error: --square-mm -3"),
        (
            ["mount", "x.png", "--board-centre-m", "one", "-o", "x.yaml"],
            "error: --board-centre-m 'one'",
        ),
    ],
)
def test_one_line_errors(args, start):
    result = runner.invoke(calibrate_cmd.app, args)
    assert result.exit_code == 2
    assert _error_line(result.output).startswith(start)


def test_paper_refuses_tilt_not_above_alpha(tmp_path: Path):
    refs = _refs_yaml(tmp_path / "refs.yaml")
    out = tmp_path / "o.yaml"
    result = runner.invoke(
        calibrate_cmd.app,
        ["paper", "--from", str(refs), "-o", str(out), "--set", "camera.tilt_deg=10"],
    )
    assert result.exit_code == 2
    assert "error: camera.tilt_deg: 10 must exceed" in result.output
    assert not out.exists()


K = np.array([[700.0, 0.0, 322.0], [0.0, 705.0, 236.0], [0.0, 0.0, 1.0]])
DIST = (-0.25, 0.08, 0.001, -0.0005, 0.0)
POSES = [
    (0.45, 0.0, 0.0, 0.0, (0.0, 0.0)),
    (0.5, 0.5, 0.0, 0.1, (0.06, 0.0)),
    (0.5, 0.0, -0.5, 0.0, (0.0, -0.04)),
    (0.55, 0.35, 0.35, 0.3, (0.1, 0.07)),
    (0.55, -0.35, -0.35, -0.2, (-0.1, -0.07)),
    (0.45, 0.1, 0.6, -0.4, (0.03, -0.02)),
]


def test_chessboard_end_to_end(tmp_path: Path):
    board = Chessboard(inner=(9, 6), square_m=0.025)
    rng = np.random.default_rng(11)
    folder = tmp_path / "shots"
    folder.mkdir()
    for i, (d, yaw, pitch, roll, off) in enumerate(POSES):
        rot, t = look_at_pose(d, yaw_rad=yaw, pitch_rad=pitch, roll_rad=roll, offset_m=off)
        img = render_board(board, K, DIST, (W, H), rot, t, noise_sigma=1.0, rng=rng)
        assert cv2.imwrite(str(folder / f"shot{i:02d}.png"), img)
    (folder / "zz_corrupt.jpg").write_bytes(b"\xff\xd8\xff\xe0 truncated")
    out = tmp_path / "intr.yaml"
    result = runner.invoke(
        calibrate_cmd.app,
        ["chessboard", str(folder), "--board", "9x6", "--square-mm", "25", "-o", str(out)],
    )
    assert result.exit_code == 0, result.output
    assert "skipped zz_corrupt.jpg: unreadable" in result.output
    assert "shot05.png" in result.output  # the per-image table
    assert "RMS reprojection error" in result.output
    cfg = load_config(out)
    intr = cfg.camera.intrinsics
    assert intr is not None
    assert intr.fx == pytest.approx(700.0, rel=5e-3)
    assert intr.fy == pytest.approx(705.0, rel=5e-3)
    assert cfg.camera.distortion is not None
    assert cfg.camera.distortion.k1 == pytest.approx(-0.25, abs=0.05)


def test_chessboard_without_boards_fails(tmp_path: Path):
    cv2.imwrite(str(tmp_path / "blank.png"), np.full((H, W, 3), 128, np.uint8))
    result = runner.invoke(
        calibrate_cmd.app, ["chessboard", str(tmp_path), "-o", str(tmp_path / "o.yaml")]
    )
    assert result.exit_code == 2
    assert "need at least 3" in _error_line(result.output)


def _intrinsics_config(path: Path, **camera: object) -> Path:
    lines = [
        "camera:",
        "  intrinsics: {fx: 700.0, fy: 705.0, cx: 322.0, cy: 236.0}",
        "  distortion: {k1: -0.25, k2: 0.08, p1: 0.001, p2: -0.0005, k3: 0.0}",
    ]
    lines += [f"  {key}: {value}" for key, value in camera.items()]
    path.write_text("\n".join(lines) + "\n")
    return path


def test_mount_end_to_end(tmp_path: Path):
    truth = load_config(
        _intrinsics_config(tmp_path / "truth.yaml", mount_height_m=0.37, tilt_deg=20.0, pan_deg=5.0)
    )
    cam = CameraModel.from_config(truth.camera)
    board = Chessboard(inner=(9, 6), square_m=0.035)
    img = render_floor_board(
        board, cam, (0.75, 0.05), noise_sigma=1.0, rng=np.random.default_rng(2)
    )
    image = tmp_path / "floor.png"
    assert cv2.imwrite(str(image), img)
    start = _intrinsics_config(tmp_path / "start.yaml", mount_height_m=0.5, tilt_deg=30.0)
    out = tmp_path / "mount.yaml"
    result = runner.invoke(
        calibrate_cmd.app,
        [
            "mount",
            str(image),
            "--board",
            "9x6",
            "--square-mm",
            "35",
            "--board-centre-m",
            "0.75,0.05",
            "--config",
            str(start),
            "-o",
            str(out),
        ],
    )
    assert result.exit_code == 0, result.output
    assert "height 0.37" in result.output
    cfg = load_config(out)
    assert cfg.camera.mount_height_m == pytest.approx(0.37, abs=0.005)
    assert cfg.camera.tilt_deg == pytest.approx(20.0, abs=0.3)
    assert cfg.camera.pan_deg == pytest.approx(5.0, abs=0.3)
    assert cfg.camera.intrinsics == truth.camera.intrinsics


def test_mount_errors(tmp_path: Path):
    cfg = _intrinsics_config(tmp_path / "c.yaml")
    blank = tmp_path / "blank.png"
    cv2.imwrite(str(blank), np.full((H, W, 3), 128, np.uint8))
    corrupt = tmp_path / "bad.png"
    corrupt.write_bytes(b"not a png")
    small = tmp_path / "small.png"
    cv2.imwrite(str(small), np.full((240, 320, 3), 128, np.uint8))
    common = ["--board-centre-m", "0.7,0", "--config", str(cfg), "-o", str(tmp_path / "o.yaml")]
    for image, message in [
        (blank, "no chessboard found"),
        (corrupt, "cannot read image"),
        (small, "image is 320x240, config says 640x480"),
    ]:
        result = runner.invoke(calibrate_cmd.app, ["mount", str(image), *common])
        assert result.exit_code == 2
        assert message in _error_line(result.output)
