"""Camera calibration: the paper's reference-point procedures and OpenCV chessboards.

The paper's procedures (Wong et al., section IV, equations 13–16) find the vertical and
horizontal half-angles of view α and Ψ and the tilt θ from a few points on the floor. Pixel
ratios follow the paper's definition with floorpilot's pixel-centre convention:

    r₁ = (v − c_v) / (H/2)   (+ below the centre line),   c_v = (H − 1)/2
    r₂ = (u − c_u) / (W/2)   (+ right of the centre line), c_u = (W − 1)/2

Two camera models map a ratio to an angle from the optical axis:

* ``model="paper"`` — the paper's linear-angle model, β = r₁·α and φ = r₂·Ψ (equation 8);
  the formulas below are exact for a camera that follows it;
* ``model="pinhole"`` — a real (undistorted) pinhole camera, tan β = r₁·tan α and
  tan φ = r₂·tan Ψ, exact for `CameraModel` with ``model="pinhole"``.

**Erratum, equation (14).** From (13), d₂ = (h·l − h²·tan β)/(h + l·tan β). With the
second reference point nearer the camera than the first by k (d₂ = l − k, the point below
the image centre):

    h·l − h²·t = (l − k)(h + l·t)  ⇒  t·(h² + l² − k·l) = k·h  ⇒  tan β = k·h / (h² + l² − k·l)

The paper prints −h² in the denominator. For its own robot (h = 0.37 m, θ = 20°,
l = h/tan θ = 1.017 m) and k = 0.30 m the true β is 7.31°, the printed formula gives
10.63° — α comes out 45 % too large. :func:`alpha_eq14_rad` uses the corrected form;
:func:`alpha_eq14_as_printed_rad` keeps the printed one for comparison. A point placed
farther than the first (d₂ = l + |k|, above the centre, r₁ < 0) is the same formula with a
negative k: tan β = −|k|·h / (h² + l² + |k|·l).

The OpenCV parts (intrinsics from chessboard views, mount pose from a board on the floor)
live in `floorpilot.geometry.chessboard` and are re-exported here.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated, Any, Literal

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from floorpilot.geometry.chessboard import (
    BoardDetection,
    BoardStatus,
    CalibrationError,
    ImageFile,
    IntrinsicsCalibration,
    LoadedImages,
    MountCalibration,
    SkippedFile,
    SkipReason,
    ViewError,
    board_object_points,
    calibrate_intrinsics,
    calibrate_intrinsics_folder,
    calibrate_mount,
    find_chessboard,
    load_images,
    solve_mount,
)

__all__ = [
    "AngleModel",
    "BoardDetection",
    "BoardStatus",
    "CalibrationError",
    "ImageFile",
    "IntrinsicsCalibration",
    "LoadedImages",
    "MountCalibration",
    "PaperCalibration",
    "PaperReferences",
    "SkipReason",
    "SkippedFile",
    "ViewError",
    "alpha_eq14_as_printed_rad",
    "alpha_eq14_rad",
    "board_object_points",
    "calibrate_intrinsics",
    "calibrate_intrinsics_folder",
    "calibrate_mount",
    "depression_offset_rad",
    "find_chessboard",
    "load_images",
    "load_paper_references",
    "psi_eq15_rad",
    "ratio_r1",
    "ratio_r2",
    "solve_mount",
    "solve_paper_calibration",
    "theta_eq16_rad",
]

AngleModel = Literal["paper", "pinhole"]

_MIN_RATIO = 1e-6


def ratio_r1(v_px: float, height_px: int) -> float:
    """r₁ = (v − c_v)/(H/2) with c_v = (H − 1)/2: + below the centre line, ±1 at the edges."""
    return (v_px - (height_px - 1) / 2) / (height_px / 2)


def ratio_r2(u_px: float, width_px: int) -> float:
    """r₂ = (u − c_u)/(W/2) with c_u = (W − 1)/2: + right of the centre line."""
    return (u_px - (width_px - 1) / 2) / (width_px / 2)


def _angle_from_ratio(offset_rad: float, ratio: float, model: AngleModel) -> float:
    """Half-angle of view from an angle off the axis and its pixel ratio, under `model`."""
    if abs(ratio) < _MIN_RATIO:
        raise CalibrationError("the reference point lies on the image centre line (ratio 0)")
    if model == "paper":
        return abs(offset_rad / ratio)  # β = r·α
    if model == "pinhole":
        return abs(math.atan(math.tan(offset_rad) / ratio))  # tan β = r·tan α
    raise CalibrationError(f"model {model!r}: expected 'paper' or 'pinhole'")


def _ratio_to_tan(ratio: float, half_angle_rad: float, model: AngleModel) -> float:
    if model == "paper":
        return math.tan(ratio * half_angle_rad)
    if model == "pinhole":
        return ratio * math.tan(half_angle_rad)
    raise CalibrationError(f"model {model!r}: expected 'paper' or 'pinhole'")


def _check_lengths(**lengths_m: float) -> None:
    for name, value in lengths_m.items():
        if not (math.isfinite(value) and value > 0):
            raise CalibrationError(f"{name}: {value} must be a positive length in metres")


def depression_offset_rad(k_m: float, h_m: float, l_m: float) -> float:
    """β of the second α reference point below the optical axis (corrected eq. 14 inner term).

    ``k_m`` is signed: + the second point is nearer the camera than the first (at d₂ = l − k,
    below the image centre), − it is farther (d₂ = l + |k|, above the centre).
    """
    _check_lengths(h_m=h_m, l_m=l_m)
    if not k_m < l_m:
        raise CalibrationError(f"k_m: {k_m} must be less than l_m ({l_m}): d₂ = l − k > 0")
    return math.atan2(k_m * h_m, h_m * h_m + l_m * l_m - k_m * l_m)


def alpha_eq14_rad(
    k_m: float, h_m: float, l_m: float, r1: float, *, model: AngleModel = "paper"
) -> float:
    """Vertical half-angle of view α, equation (14) with its sign error corrected.

    The first reference point is at the image centre at floor distance ``l_m``; the second
    lies on the vertical centre line, ``k_m`` nearer (+) or farther (−) along the view, and
    shows at ratio ``r1``. Its sign must agree with k's (nearer points are below the centre).
    """
    beta = depression_offset_rad(k_m, h_m, l_m)
    if beta * r1 < 0:
        raise CalibrationError(
            f"r1 = {r1:.3f} but k_m = {k_m:g}: a nearer point (k > 0) must show below the "
            "image centre (r1 > 0), a farther one (k < 0) above it"
        )
    return _angle_from_ratio(beta, r1, model)


def alpha_eq14_as_printed_rad(k_m: float, h_m: float, l_m: float, r1: float) -> float:
    """Equation (14) exactly as printed: |atan(k·h / (−h² + l² − k·l)) / r₁|. It is wrong.

    Kept to document the erratum: it does not recover α (see the module docstring).
    """
    if abs(r1) < _MIN_RATIO:
        raise CalibrationError("the reference point lies on the image centre line (ratio 0)")
    return abs(math.atan(k_m * h_m / (-h_m * h_m + l_m * l_m - k_m * l_m)) / r1)


def psi_eq15_rad(
    k_m: float, h_m: float, l_m: float, r2: float, *, model: AngleModel = "paper"
) -> float:
    """Horizontal half-angle of view Ψ, equation (15): |atan(k/√(l² + h²)) / r₂| (paper).

    The second reference point lies |k| to the side of the first (the image centre, at
    floor distance l), square to the view; the side follows from the sign of ``r2``.
    """
    _check_lengths(h_m=h_m, l_m=l_m)
    phi = math.atan(abs(k_m) / math.hypot(l_m, h_m))
    return _angle_from_ratio(phi, r2, model)


def theta_eq16_rad(
    h_m: float, d_m: float, r1: float, alpha_rad: float, *, model: AngleModel = "paper"
) -> float:
    """Tilt θ below horizontal, equation (16): atan((h − d·tan β)/(d + h·tan β)).

    One reference point on the vertical centre line at floor distance ``d_m`` shows at
    ratio ``r1``; β = r₁·α (paper) or tan β = r₁·tan α (pinhole).
    """
    _check_lengths(h_m=h_m, d_m=d_m)
    if not 0 < alpha_rad < math.pi / 2:
        raise CalibrationError(f"alpha_rad: {alpha_rad} must be in (0, π/2)")
    tan_beta = _ratio_to_tan(r1, alpha_rad, model)
    return math.atan2(h_m - d_m * tan_beta, d_m + h_m * tan_beta)


# --------------------------------------------------------------------------------------------
# The whole procedure: references in, α, Ψ, θ and config updates out

PixelUV = tuple[float, float]


class PaperReferences(BaseModel):
    """Measured set-up and observed pixels of the paper's summary steps (YAML-loadable).

    Steps 1–2: the camera's centre looks at a floor point ``l_m`` ahead; the α point lies
    ``k_m`` nearer (+) or farther (−) on the vertical centre line, the Ψ point |k| to the
    side. Steps 3–4: with h and θ fixed, one point at floor distance ``d_m`` on the
    vertical centre line gives θ. Pixels are (u, v), pixel centres at integers.
    """

    model_config = ConfigDict(frozen=True, extra="forbid")

    k_m: float = Field(description="α/Ψ point offset from the centre point, m (+ nearer)")
    h_m: Annotated[float, Field(gt=0, description="lens height above the floor, m")]
    l_m: Annotated[float, Field(gt=0, description="floor distance of the centre point, m")]
    alpha_point_px: PixelUV = Field(description="pixel (u, v) of the α reference point")
    psi_point_px: PixelUV = Field(description="pixel (u, v) of the Ψ reference point")
    d_m: Annotated[float, Field(gt=0, description="floor distance of the θ point, m")]
    theta_point_px: PixelUV = Field(description="pixel (u, v) of the θ reference point")
    resolution_px: tuple[Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]] = Field(
        (640, 480), description="image width and height, px"
    )

    @model_validator(mode="after")
    def _k_is_not_zero(self) -> PaperReferences:
        if self.k_m == 0:
            raise ValueError("k_m must not be 0")
        return self


def load_paper_references(
    path: str | Path, *, resolution_px: tuple[int, int] | None = None
) -> PaperReferences:
    """Read `PaperReferences` from a YAML mapping; `CalibrationError` with one line if bad.

    ``resolution_px`` (e.g. the configured camera's) fills in a file that does not give one.
    """
    p = Path(path)
    try:
        data: Any = yaml.safe_load(p.read_text(encoding="utf-8"))
    except OSError as exc:
        raise CalibrationError(f"{p}: cannot read ({exc.strerror})") from None
    except yaml.YAMLError:
        raise CalibrationError(f"{p}: not valid YAML") from None
    if not isinstance(data, dict):
        raise CalibrationError(f"{p}: expected a mapping of reference values")
    if resolution_px is not None:
        data.setdefault("resolution_px", list(resolution_px))
    try:
        return PaperReferences.model_validate(data)
    except ValidationError as exc:
        err = exc.errors(include_url=False)[0]
        loc = ".".join(str(x) for x in err["loc"]) or "references"
        raise CalibrationError(f"{p}: {loc}: {err['msg']}") from None


class PaperCalibration(BaseModel):
    """α, Ψ (half-angles of view), θ (tilt below horizontal) and h from the paper's steps."""

    model_config = ConfigDict(frozen=True)

    alpha_rad: float
    psi_rad: float
    theta_rad: float
    h_m: float
    model: AngleModel
    resolution_px: tuple[int, int] = (640, 480)

    def config_updates(self) -> dict[str, Any]:
        """Dotted config keys: vfov_deg = 2α, hfov_deg = 2Ψ, tilt_deg = θ, mount_height_m = h."""
        return {
            "camera.resolution_px": list(self.resolution_px),
            "camera.vfov_deg": math.degrees(2 * self.alpha_rad),
            "camera.hfov_deg": math.degrees(2 * self.psi_rad),
            "camera.tilt_deg": math.degrees(self.theta_rad),
            "camera.mount_height_m": self.h_m,
        }


def solve_paper_calibration(
    refs: PaperReferences, *, model: AngleModel = "paper"
) -> PaperCalibration:
    """Run the paper's steps 1–4: α by eq. (14, corrected), Ψ by (15), θ by (16)."""
    width_px, height_px = refs.resolution_px
    r1_alpha = ratio_r1(refs.alpha_point_px[1], height_px)
    r2_psi = ratio_r2(refs.psi_point_px[0], width_px)
    r1_theta = ratio_r1(refs.theta_point_px[1], height_px)
    alpha = alpha_eq14_rad(refs.k_m, refs.h_m, refs.l_m, r1_alpha, model=model)
    psi = psi_eq15_rad(refs.k_m, refs.h_m, refs.l_m, r2_psi, model=model)
    if not alpha < math.pi / 2:
        raise CalibrationError(f"α = {math.degrees(alpha):.1f}° is not a half-angle of view")
    theta = theta_eq16_rad(refs.h_m, refs.d_m, r1_theta, alpha, model=model)
    return PaperCalibration(
        alpha_rad=alpha,
        psi_rad=psi,
        theta_rad=theta,
        h_m=refs.h_m,
        model=model,
        resolution_px=(width_px, height_px),
    )
