"""OpenCV chessboard calibration: camera intrinsics and the camera's mount on the robot.

* :func:`find_chessboard` — inner corners of a board (``cv2.findChessboardCorners`` then
  ``cv2.cornerSubPix``), as a value with a status, never an exception;
* :func:`load_images` — every image of a folder; unreadable or non-image files are skipped
  with a reason (a corrupt file never crashes the calibration);
* :func:`calibrate_intrinsics` / :func:`calibrate_intrinsics_folder` — ``cv2.calibrateCamera``
  over several views of a board held at varied poses;
* :func:`solve_mount` / :func:`calibrate_mount` — ``cv2.solvePnP`` of one view of a board
  lying on the floor at a known place, giving the lens height, tilt, pan and roll.

Board object frame (intrinsics): inner corner (row r, column c) at ``(c·s, r·s, 0)``, row by
row as OpenCV lists them; ``board_inner = (cols, rows)`` is OpenCV's ``patternSize``.

Mount placement convention: the board lies flat on the floor, the centre of its inner-corner
grid at the known floor point ``board_centre_m = (x, y)`` of the robot frame (x forward,
y left, origin under the pan axis), its edges along the robot axes, and its longer side
(the ``cols`` direction of a 9 × 6 board) across the view, along robot y. The detected corner
order can come out rotated by 180° or mirrored relative to any fixed labelling; all four
labellings are solved (the grid must have cols ≠ rows: a square grid would add 90° turns
that no physical constraint here tells apart), and only solutions with the camera
above the floor (z > 0) and behind the board (its floor position nearer the robot origin
than the board centre, along the origin → board direction: ``x_cam < x_board`` for a board
straight ahead) are kept; the one that reprojects best wins.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from enum import StrEnum
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "BoardDetection",
    "BoardStatus",
    "CalibrationError",
    "ImageFile",
    "IntrinsicsCalibration",
    "LoadedImages",
    "MountCalibration",
    "SkipReason",
    "SkippedFile",
    "ViewError",
    "board_object_points",
    "calibrate_intrinsics",
    "calibrate_intrinsics_folder",
    "calibrate_mount",
    "find_chessboard",
    "load_images",
    "solve_mount",
]

FloatArray = NDArray[np.float64]
Distortion5 = tuple[float, float, float, float, float]

IMAGE_SUFFIXES = frozenset(
    {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp", ".pgm", ".ppm", ".pbm"}
)
_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 100, 1e-4)
_CALIB_CRITERIA = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-12)
MIN_INTRINSICS_VIEWS = 3


class CalibrationError(ValueError):
    """A calibration could not be made; the message is one line saying why."""


class BoardStatus(StrEnum):
    """Outcome of looking for a chessboard in one image."""

    FOUND = "found"  # all inner corners found and refined to sub-pixel accuracy
    NOT_FOUND = "no chessboard found"  # the detector did not find the full inner-corner grid
    BAD_IMAGE = "not an image array"  # not a (H, W) or (H, W, 3|4) uint8 array


class SkipReason(StrEnum):
    """Why a file or an image was left out of a calibration."""

    NOT_AN_IMAGE = "not an image file"  # suffix is not one of IMAGE_SUFFIXES
    UNREADABLE = "unreadable"  # cannot be read or decoded (corrupt, empty, no permission)
    SIZE_MISMATCH = "size mismatch"  # resolution differs from the first usable image
    NO_BOARD = "no chessboard found"  # decoded, but the full board was not detected


@dataclass(frozen=True)
class BoardDetection:
    """Inner corners ``corners_px`` (N, 2) in OpenCV's order; (0, 2) unless FOUND."""

    status: BoardStatus
    corners_px: FloatArray
    image_size_px: tuple[int, int]  # (W, H)

    @property
    def found(self) -> bool:
        return self.status is BoardStatus.FOUND


@dataclass(frozen=True)
class ImageFile:
    """One decoded image (BGR uint8) and where it came from."""

    path: Path
    image: NDArray[np.uint8]


@dataclass(frozen=True)
class SkippedFile:
    """A file or image left out, with the reason and a one-line detail."""

    name: str
    reason: SkipReason
    detail: str = ""


@dataclass(frozen=True)
class LoadedImages:
    """The images of a folder that decoded, and the files that did not."""

    images: tuple[ImageFile, ...]
    skipped: tuple[SkippedFile, ...]


@dataclass(frozen=True)
class ViewError:
    """RMS reprojection error of one calibration view."""

    name: str
    rms_px: float


@dataclass(frozen=True)
class IntrinsicsCalibration:
    """Result of ``cv2.calibrateCamera``; distortion in OpenCV order (k1, k2, p1, p2, k3)."""

    fx_px: float
    fy_px: float
    cx_px: float
    cy_px: float
    distortion: Distortion5
    rms_px: float
    n_images_used: int
    per_image: tuple[ViewError, ...]
    image_size_px: tuple[int, int]  # (W, H)
    skipped: tuple[SkippedFile, ...] = field(default=())

    @property
    def camera_matrix(self) -> FloatArray:
        return np.array(
            [[self.fx_px, 0.0, self.cx_px], [0.0, self.fy_px, self.cy_px], [0.0, 0.0, 1.0]]
        )

    def config_updates(self) -> dict[str, Any]:
        """Dotted config keys for `floorpilot.config.load_config` overrides."""
        w, h = self.image_size_px
        k1, k2, p1, p2, k3 = self.distortion
        return {
            "camera.resolution_px": [w, h],
            "camera.intrinsics": dict(fx=self.fx_px, fy=self.fy_px, cx=self.cx_px, cy=self.cy_px),
            "camera.distortion": {"k1": k1, "k2": k2, "p1": p1, "p2": p2, "k3": k3},
            "camera.hfov_deg": math.degrees(2 * math.atan((w / 2) / self.fx_px)),
            "camera.vfov_deg": math.degrees(2 * math.atan((h / 2) / self.fy_px)),
        }


@dataclass(frozen=True)
class MountCalibration:
    """The camera's mount recovered from a board on the floor (robot frame, SI units).

    ``tilt_rad`` is the optical axis below horizontal, ``pan_rad`` its heading (+ left),
    ``roll_rad`` the rotation about the optical axis (+ when the camera's right side dips;
    ≈ 0 for a well-built mount, a sanity figure), ``camera_xy_m`` the lens's floor position
    (≈ (0, 0) when the lens sits on the pan axis).
    """

    height_m: float
    tilt_rad: float
    pan_rad: float
    roll_rad: float
    camera_xy_m: tuple[float, float]
    reprojection_rms_px: float

    def config_updates(self, *, include_pan: bool = True) -> dict[str, Any]:
        """Dotted config keys: mount height, tilt (and pan) in the config's units."""
        out: dict[str, Any] = {"camera.mount_height_m": self.height_m}
        out["camera.tilt_deg"] = math.degrees(self.tilt_rad)
        if include_pan:
            out["camera.pan_deg"] = math.degrees(self.pan_rad)
        return out


# --------------------------------------------------------------------------------------------
# Detection and loading


def _grey(image: NDArray[Any]) -> NDArray[np.uint8] | None:
    """Grey uint8 view of a (H, W) or BGR(A) uint8 image; None for anything else."""
    if not isinstance(image, np.ndarray) or image.dtype != np.uint8 or image.size == 0:
        return None
    if image.ndim == 2:
        return image
    codes = {3: cv2.COLOR_BGR2GRAY, 4: cv2.COLOR_BGRA2GRAY}
    if image.ndim != 3 or image.shape[2] not in codes:
        return None
    return np.asarray(cv2.cvtColor(image, codes[image.shape[2]]), dtype=np.uint8)


def find_chessboard(image: NDArray[Any], board_inner: tuple[int, int] = (9, 6)) -> BoardDetection:
    """Find the (cols, rows) inner corners of a chessboard, refined to sub-pixel accuracy.

    The refinement window adapts to the board's size in the image (0.4 × the smallest
    corner spacing, 2–11 px half-width) so it never reaches a neighbouring corner.
    """
    grey = _grey(image)
    if grey is None:
        return BoardDetection(BoardStatus.BAD_IMAGE, np.zeros((0, 2)), (0, 0))
    size = (int(grey.shape[1]), int(grey.shape[0]))
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(grey, board_inner, flags=flags)
    if not ok or corners is None or len(corners) != board_inner[0] * board_inner[1]:
        return BoardDetection(BoardStatus.NOT_FOUND, np.zeros((0, 2)), size)
    grid = corners.reshape(board_inner[1], board_inner[0], 2).astype(np.float64)
    spacing = min(
        float(np.linalg.norm(np.diff(grid, axis=0), axis=2).min()),
        float(np.linalg.norm(np.diff(grid, axis=1), axis=2).min()),
    )
    half = int(np.clip(math.floor(0.4 * spacing), 2, 11))
    refined = cv2.cornerSubPix(
        grey, corners.astype(np.float32), (half, half), (-1, -1), _SUBPIX_CRITERIA
    )
    return BoardDetection(BoardStatus.FOUND, refined.reshape(-1, 2).astype(np.float64), size)


def load_images(folder: str | Path) -> LoadedImages:
    """Decode every image file in `folder` (sorted by name); report the rest as skipped."""
    root = Path(folder)
    if not root.is_dir():
        raise CalibrationError(f"{root}: not a folder")
    images: list[ImageFile] = []
    skipped: list[SkippedFile] = []
    for path in sorted(p for p in root.iterdir() if p.is_file()):
        if path.suffix.lower() not in IMAGE_SUFFIXES:
            skipped.append(SkippedFile(path.name, SkipReason.NOT_AN_IMAGE, path.suffix or "-"))
            continue
        try:
            data = np.fromfile(path, dtype=np.uint8)
            decoded = cv2.imdecode(data, cv2.IMREAD_COLOR) if data.size else None
        except (OSError, cv2.error) as exc:
            skipped.append(SkippedFile(path.name, SkipReason.UNREADABLE, type(exc).__name__))
            continue
        if decoded is None:
            detail = "empty file" if data.size == 0 else "cannot decode (corrupt?)"
            skipped.append(SkippedFile(path.name, SkipReason.UNREADABLE, detail))
            continue
        images.append(ImageFile(path, np.asarray(decoded, dtype=np.uint8)))
    return LoadedImages(tuple(images), tuple(skipped))


def board_object_points(board_inner: tuple[int, int], square_m: float) -> FloatArray:
    """(cols·rows, 3) inner corners ``(c·s, r·s, 0)``, row by row as OpenCV orders them."""
    cols, rows = board_inner
    c, r = np.meshgrid(np.arange(cols), np.arange(rows))
    return np.column_stack(
        [c.ravel() * square_m, r.ravel() * square_m, np.zeros(cols * rows)]
    ).astype(np.float64)


# --------------------------------------------------------------------------------------------
# Intrinsics


def _rms(a: ArrayLike, b: ArrayLike) -> float:
    diff = np.asarray(a, dtype=np.float64).reshape(-1, 2) - np.asarray(b, dtype=np.float64)
    return float(np.sqrt(np.mean(np.sum(diff**2, axis=1))))


def calibrate_intrinsics(
    images: Sequence[NDArray[Any]],
    board_inner: tuple[int, int],
    square_m: float,
    *,
    names: Sequence[str] | None = None,
) -> IntrinsicsCalibration:
    """Calibrate fx, fy, cx, cy and (k1, k2, p1, p2, k3) from views of a chessboard.

    Images without a full board, or of another size than the first usable one, are left out
    and listed in ``skipped``. Raises `CalibrationError` with fewer than 3 usable views.
    """
    if square_m <= 0:
        raise CalibrationError(f"square size {square_m} m must be > 0")
    labels = list(names) if names is not None else [f"image {i}" for i in range(len(images))]
    if len(labels) != len(images):
        raise CalibrationError(f"{len(labels)} names given for {len(images)} images")
    obj = board_object_points(board_inner, square_m).astype(np.float32)
    used: list[tuple[str, FloatArray]] = []
    skipped: list[SkippedFile] = []
    size: tuple[int, int] | None = None
    for label, image in zip(labels, images, strict=True):
        det = find_chessboard(image, board_inner)
        if not det.found:
            bad = det.status is BoardStatus.BAD_IMAGE
            reason = SkipReason.UNREADABLE if bad else SkipReason.NO_BOARD
            skipped.append(SkippedFile(label, reason, det.status.value))
            continue
        if size is not None and det.image_size_px != size:
            detail = f"{det.image_size_px[0]}x{det.image_size_px[1]}, not {size[0]}x{size[1]}"
            skipped.append(SkippedFile(label, SkipReason.SIZE_MISMATCH, detail))
            continue
        size = det.image_size_px
        used.append((label, det.corners_px))
    if size is None or len(used) < MIN_INTRINSICS_VIEWS:
        raise CalibrationError(
            f"{len(used)} image(s) with a {board_inner[0]}x{board_inner[1]} board found; "
            f"need at least {MIN_INTRINSICS_VIEWS}"
        )
    img_pts = [c.astype(np.float32).reshape(-1, 1, 2) for _, c in used]
    rms, k, dist, rvecs, tvecs = cv2.calibrateCamera(
        [obj] * len(used), img_pts, size, None, None, criteria=_CALIB_CRITERIA
    )
    dist5 = np.zeros(5)
    dist5[: min(5, dist.size)] = np.asarray(dist, dtype=np.float64).ravel()[:5]
    per_image = []
    for (label, corners), rvec, tvec in zip(used, rvecs, tvecs, strict=True):
        proj, _ = cv2.projectPoints(obj.astype(np.float64), rvec, tvec, k, dist5)
        per_image.append(ViewError(label, _rms(proj.reshape(-1, 2), corners)))
    d0, d1, d2, d3, d4 = (float(x) for x in dist5)
    return IntrinsicsCalibration(
        float(k[0, 0]),
        float(k[1, 1]),
        float(k[0, 2]),
        float(k[1, 2]),
        (d0, d1, d2, d3, d4),
        rms_px=float(rms),
        n_images_used=len(used),
        per_image=tuple(per_image),
        image_size_px=size,
        skipped=tuple(skipped),
    )


def calibrate_intrinsics_folder(
    folder: str | Path, board_inner: tuple[int, int], square_m: float
) -> IntrinsicsCalibration:
    """`calibrate_intrinsics` over the image files of a folder; bad files are skipped."""
    loaded = load_images(folder)
    result = calibrate_intrinsics(
        [f.image for f in loaded.images],
        board_inner,
        square_m,
        names=[f.path.name for f in loaded.images],
    )
    skipped = tuple(sorted((*loaded.skipped, *result.skipped), key=lambda s: s.name))
    return replace(result, skipped=skipped)


# --------------------------------------------------------------------------------------------
# Mount (solvePnP of a board on the floor)


def _floor_labellings(
    board_inner: tuple[int, int], square_m: float, centre: tuple[float, float]
) -> list[FloatArray]:
    """Robot-frame floor points (N, 3) for the four labellings of a cols ≠ rows grid.

    Nominal: the cols direction along robot y, rows along robot x. Flipping one axis gives
    a mirror image, flipping both the 180° turn.
    """
    cols, rows = board_inner
    c, r = np.meshgrid(np.arange(cols), np.arange(rows))
    along_y = (c.ravel() - (cols - 1) / 2) * square_m
    along_x = (r.ravel() - (rows - 1) / 2) * square_m
    return [
        np.column_stack([centre[0] + sx * along_x, centre[1] + sy * along_y, 0 * along_x])
        for sx in (1.0, -1.0)
        for sy in (1.0, -1.0)
    ]


def _pose_figures(rvec: ArrayLike, tvec: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """(camera centre in the robot frame, R_world_from_camera)."""
    r_cw = np.asarray(cv2.Rodrigues(np.asarray(rvec, dtype=np.float64))[0], dtype=np.float64)
    return -r_cw.T @ np.asarray(tvec, dtype=np.float64).reshape(3), r_cw.T


def solve_mount(
    corners_px: ArrayLike,
    *,
    board_inner: tuple[int, int],
    square_m: float,
    board_centre_m: tuple[float, float],
    camera_matrix: ArrayLike,
    distortion: ArrayLike = (0.0, 0.0, 0.0, 0.0, 0.0),
) -> MountCalibration:
    """Mount pose from detected inner corners of a board on the floor (see module doc)."""
    img = np.asarray(corners_px, dtype=np.float64).reshape(-1, 2)
    k = np.asarray(camera_matrix, dtype=np.float64)
    dist = np.asarray(distortion, dtype=np.float64).ravel()
    centre = np.array(board_centre_m, dtype=np.float64)
    reach = float(np.hypot(*centre))
    if reach < 1e-6:
        raise CalibrationError("board centre must not be the floor point under the camera")
    if board_inner[0] == board_inner[1]:
        raise CalibrationError(
            f"a square {board_inner[0]}x{board_inner[1]} inner grid is ambiguous under 90° "
            "turns; use a board with different corner counts (e.g. 9x6)"
        )
    if len(img) != board_inner[0] * board_inner[1]:
        raise CalibrationError(f"{len(img)} corners given for a {board_inner} board")
    best: tuple[float, FloatArray, FloatArray] | None = None
    for obj in _floor_labellings(board_inner, square_m, board_centre_m):
        n, rvecs, tvecs, _ = cv2.solvePnPGeneric(obj, img, k, dist, flags=cv2.SOLVEPNP_IPPE)
        for rvec, tvec in zip(rvecs[:n], tvecs[:n], strict=True):
            refined = cv2.solvePnPRefineLM(obj, img, k, dist, rvec.copy(), tvec.copy())
            rvec, tvec = (np.asarray(x, dtype=np.float64) for x in refined)
            cam, _ = _pose_figures(rvec, tvec)
            behind = float(cam[:2] @ centre) / reach < reach
            if cam[2] <= 0 or not behind:
                continue  # below the floor (mirror labelling) or beyond the board (180° turn)
            proj, _ = cv2.projectPoints(obj, rvec, tvec, k, dist)
            rms = _rms(proj.reshape(-1, 2), img)
            if best is None or rms < best[0]:
                best = (rms, rvec, tvec)
    if best is None:
        raise CalibrationError("no pose puts the camera above the floor and behind the board")
    rms, rvec, tvec = best
    cam, r_wc = _pose_figures(rvec, tvec)
    right, forward = r_wc[:, 0], r_wc[:, 2]
    tilt = math.atan2(-forward[2], math.hypot(forward[0], forward[1]))
    pan = math.atan2(forward[1], forward[0])
    level_right = np.array([math.sin(pan), -math.cos(pan), 0.0])
    level_down = np.cross(forward, level_right)
    roll = math.atan2(float(right @ level_down), float(right @ level_right))
    return MountCalibration(
        height_m=float(cam[2]),
        tilt_rad=tilt,
        pan_rad=pan,
        roll_rad=roll,
        camera_xy_m=(float(cam[0]), float(cam[1])),
        reprojection_rms_px=rms,
    )


def calibrate_mount(
    image: NDArray[Any],
    *,
    board_inner: tuple[int, int],
    square_m: float,
    board_centre_m: tuple[float, float],
    camera_matrix: ArrayLike,
    distortion: ArrayLike = (0.0, 0.0, 0.0, 0.0, 0.0),
) -> MountCalibration:
    """Find the board in `image` and `solve_mount`; `CalibrationError` when it is not seen."""
    det = find_chessboard(image, board_inner)
    if not det.found:
        raise CalibrationError(f"{det.status.value} ({board_inner[0]}x{board_inner[1]} inner)")
    return solve_mount(
        det.corners_px,
        board_inner=board_inner,
        square_m=square_m,
        board_centre_m=board_centre_m,
        camera_matrix=camera_matrix,
        distortion=distortion,
    )
