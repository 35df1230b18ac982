"""`floorpilot calibrate ...`: the paper's reference points, chessboard intrinsics, mount pose.

Each command can write a full configuration (``-o``): the ``--config`` file, then the
calibrated values, then any ``--set`` overrides, validated and written with comments.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Annotated, Any

import cv2
import numpy as np
import typer
from pydantic import ValidationError
from rich.table import Table

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.config import Config, ConfigError, dump_config, load_config, parse_override
from floorpilot.geometry.calibration import (
    AngleModel,
    CalibrationError,
    PaperReferences,
    calibrate_intrinsics_folder,
    calibrate_mount,
    load_paper_references,
    solve_paper_calibration,
)
from floorpilot.geometry.camera import CameraModel

app = typer.Typer(
    help="Calibrate the camera: paper reference points, chessboard intrinsics, mount pose.",
    no_args_is_help=True,
)

OutOpt = Annotated[
    Path, typer.Option("--output", "-o", help="Write the updated configuration here.")
]
BoardOpt = Annotated[str, typer.Option("--board", help="Inner corners COLSxROWS, e.g. 9x6.")]
SquareOpt = Annotated[
    float, typer.Option("--square-mm", help="Side of one board square, millimetres.")
]


def parse_board(text: str) -> tuple[int, int]:
    """'9x6' → (9, 6); one-line failure otherwise."""
    m = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if m is None or min(int(m[1]), int(m[2])) < 2:
        fail(f"--board {text!r}: expected inner corners as COLSxROWS, each ≥ 2, e.g. 9x6")
    return int(m[1]), int(m[2])


def _square_m(square_mm: float) -> float:
    if not (math.isfinite(square_mm) and square_mm > 0):
        fail(f"--square-mm {square_mm:g}: must be a positive length")
    return square_mm / 1000.0


def _parse_xy(text: str, option: str) -> tuple[float, float]:
    parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) != 2 or not all(math.isfinite(v) for v in values):
        fail(f"{option} {text!r}: expected two numbers X,Y")
    return values[0], values[1]


def _write_config(
    path: Path | None, config: Path | None, sets: list[str] | None, updates: dict[str, Any]
) -> Config:
    """Load `config`, lay `updates` then `--set` over it, validate and write it to `path`."""
    try:
        overrides = {**updates, **dict(parse_override(s) for s in sets or [])}
        cfg = load_config(config, overrides)
    except ConfigError as exc:
        fail(str(exc))
    if path is not None:
        try:
            path.write_text(dump_config(cfg), encoding="utf-8")
        except OSError as exc:
            fail(f"{path}: cannot write ({exc.strerror})")
        console.print(f"wrote {path}", markup=False)
    return cfg


def _read_image(path: Path) -> np.ndarray[Any, np.dtype[np.uint8]]:
    try:
        data = np.fromfile(path, dtype=np.uint8)
        image = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
    except (OSError, cv2.error):
        image = None
    if image is None:
        fail(f"{path}: cannot read image")
    return np.asarray(image, dtype=np.uint8)


# --------------------------------------------------------------------------------------------
# paper


def _prompt_uv(label: str) -> tuple[float, float]:
    def parse(text: str) -> tuple[float, float]:
        parts = [p for p in re.split(r"[,\s]+", text.strip()) if p]
        try:
            u, v = (float(p) for p in parts)
        except ValueError:
            raise typer.BadParameter("type two numbers: u v") from None
        return u, v

    value: tuple[float, float] = typer.prompt(f"{label} pixel (u v)", value_proc=parse)
    return value


def _prompt_references(resolution_px: tuple[int, int]) -> PaperReferences:
    w, h = resolution_px
    console.print(
        f"Image {w}×{h} px; centre at u = {(w - 1) / 2:g}, v = {(h - 1) / 2:g}.\n"
        "[bold]Step 1[/]: set k, h and l. Put reference point 1 on the floor l ahead of the "
        "camera and aim the image centre at it; put the α point k nearer (negative k: "
        "farther) on the vertical centre line, and the Ψ point |k| to the side of point 1."
    )
    k_m = typer.prompt("k: distance between the reference points, m (+ nearer)", type=float)
    h_m = typer.prompt("h: lens height above the floor, m", type=float)
    l_m = typer.prompt("l: floor distance of reference point 1, m", type=float)
    console.print("[bold]Step 2[/]: read the two points off the image (α, then Ψ).")
    alpha_uv = _prompt_uv("α point")
    psi_uv = _prompt_uv("Ψ point")
    console.print(
        "[bold]Step 3[/]: fix h and θ for operation; put a point on the vertical centre "
        "line at floor distance d ahead of the camera."
    )
    d_m = typer.prompt("d: floor distance of the θ point, m", type=float)
    console.print("[bold]Step 4[/]: read the θ point off the image.")
    theta_uv = _prompt_uv("θ point")
    try:
        return PaperReferences(
            k_m=k_m,
            h_m=h_m,
            l_m=l_m,
            alpha_point_px=alpha_uv,
            psi_point_px=psi_uv,
            d_m=d_m,
            theta_point_px=theta_uv,
            resolution_px=resolution_px,
        )
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        fail(f"{'.'.join(str(x) for x in err['loc']) or 'references'}: {err['msg']}")


@app.command("paper")
def paper(
    refs_path: Annotated[
        Path | None,
        typer.Option(
            "--from", help="Reference values (YAML); without it, prompts.", dir_okay=False
        ),
    ] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    model: Annotated[
        str, typer.Option("--model", help="Pixel-to-angle model: paper (β = r·α) or pinhole.")
    ] = "paper",
    output: Annotated[
        Path | None, typer.Option("--output", "-o", help="Write the updated configuration.")
    ] = None,
) -> None:
    """α, Ψ and θ by the paper's reference-point steps (equations 14–16, 14 corrected)."""
    if model not in ("paper", "pinhole"):
        fail(f"--model {model!r}: expected paper or pinhole")
    angle_model: AngleModel = "paper" if model == "paper" else "pinhole"
    base = load_cli_config(config, sets)
    try:
        refs = (
            load_paper_references(refs_path, resolution_px=base.camera.resolution_px)
            if refs_path is not None
            else _prompt_references(base.camera.resolution_px)
        )
        result = solve_paper_calibration(refs, model=angle_model)
    except CalibrationError as exc:
        fail(str(exc))
    a, p, t = (math.degrees(x) for x in (result.alpha_rad, result.psi_rad, result.theta_rad))
    console.print(f"model {angle_model}", markup=False)
    console.print(f"α = {a:.2f}° (vertical field of view {2 * a:.2f}°)", markup=False)
    console.print(f"Ψ = {p:.2f}° (horizontal field of view {2 * p:.2f}°)", markup=False)
    console.print(f"θ = {t:.2f}° (tilt below horizontal), h = {result.h_m:.3f} m", markup=False)
    if output is not None:
        cfg = _write_config(output, config, sets, result.config_updates())
        if cfg.camera.intrinsics is not None:
            console.print(
                "note: camera.intrinsics is set and overrides hfov_deg/vfov_deg", markup=False
            )
        if cfg.camera.model != angle_model:
            console.print(
                f"note: camera.model is {cfg.camera.model}; these angles assume {angle_model}",
                markup=False,
            )


# --------------------------------------------------------------------------------------------
# chessboard


@app.command("chessboard")
def chessboard(
    folder: Annotated[Path, typer.Argument(help="Folder of images of the board.", file_okay=False)],
    output: OutOpt,
    board: BoardOpt = "9x6",
    square_mm: SquareOpt = 25.0,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Intrinsics and distortion from chessboard images (cv2.calibrateCamera)."""
    inner = parse_board(board)
    square_m = _square_m(square_mm)
    load_cli_config(config, sets)  # refuse a bad config before the slow part
    if not folder.is_dir():
        fail(f"{folder}: not a folder")
    try:
        result = calibrate_intrinsics_folder(folder, inner, square_m)
    except CalibrationError as exc:
        fail(f"{folder}: {exc}")
    for skip in result.skipped:
        detail = f" ({skip.detail})" if skip.detail else ""
        console.print(f"skipped {skip.name}: {skip.reason.value}{detail}", markup=False)
    table = Table(title=f"{result.n_images_used} images used")
    table.add_column("image")
    table.add_column("rms px", justify="right")
    for view in result.per_image:
        table.add_row(view.name, f"{view.rms_px:.3f}")
    console.print(table)
    k1, k2, p1, p2, k3 = result.distortion
    console.print(
        f"RMS reprojection error {result.rms_px:.3f} px\n"
        f"fx = {result.fx_px:.2f} px, fy = {result.fy_px:.2f} px, "
        f"cx = {result.cx_px:.2f} px, cy = {result.cy_px:.2f} px\n"
        f"k1 = {k1:.5f}, k2 = {k2:.5f}, p1 = {p1:.6f}, p2 = {p2:.6f}, k3 = {k3:.5f}",
        markup=False,
    )
    _write_config(output, config, sets, result.config_updates())


# --------------------------------------------------------------------------------------------
# mount


@app.command("mount")
def mount(
    image_path: Annotated[
        Path, typer.Argument(help="Image of the board lying on the floor.", dir_okay=False)
    ],
    output: OutOpt,
    board_centre: Annotated[
        str,
        typer.Option(
            "--board-centre-m",
            help="Floor point X,Y (robot frame, m) under the board's corner-grid centre; "
            "board edges along the robot axes, its longer side along y.",
        ),
    ],
    board: BoardOpt = "9x6",
    square_mm: SquareOpt = 25.0,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    no_pan: Annotated[bool, typer.Option("--no-pan", help="Do not write camera.pan_deg.")] = False,
) -> None:
    """Lens height, tilt and pan from one image of a board on the floor (cv2.solvePnP)."""
    inner = parse_board(board)
    square_m = _square_m(square_mm)
    centre = _parse_xy(board_centre, "--board-centre-m")
    cfg = load_cli_config(config, sets)
    image = _read_image(image_path)
    w, h = cfg.camera.resolution_px
    if image.shape[1] != w or image.shape[0] != h:
        fail(f"{image_path}: image is {image.shape[1]}x{image.shape[0]}, config says {w}x{h}")
    if cfg.camera.intrinsics is None:
        console.print(
            "note: no calibrated intrinsics in the config; using its fields of view",
            markup=False,
        )
    cam = CameraModel.from_config(cfg.camera)
    try:
        result = calibrate_mount(
            image,
            board_inner=inner,
            square_m=square_m,
            board_centre_m=centre,
            camera_matrix=cam.camera_matrix,
            distortion=cam.distortion,
        )
    except CalibrationError as exc:
        fail(f"{image_path}: {exc}")
    x, y = result.camera_xy_m
    console.print(
        f"height {result.height_m:.4f} m, tilt {math.degrees(result.tilt_rad):.2f}°, "
        f"pan {math.degrees(result.pan_rad):.2f}°, roll {math.degrees(result.roll_rad):.2f}°\n"
        f"lens over floor point ({x:.3f}, {y:.3f}) m; "
        f"reprojection RMS {result.reprojection_rms_px:.3f} px",
        markup=False,
    )
    if math.hypot(x, y) > 0.05 or abs(math.degrees(result.roll_rad)) > 2:
        console.print(
            "note: lens far from the pan axis or camera rolled; check the board placement",
            markup=False,
        )
    _write_config(output, config, sets, result.config_updates(include_pan=not no_pan))


__all__ = ["app", "parse_board"]
