"""Camera geometry: pixel ↔ floor models, the paper's measures, calibration."""

from floorpilot.geometry.calibration import (
    CalibrationError,
    IntrinsicsCalibration,
    MountCalibration,
    PaperCalibration,
    PaperReferences,
    calibrate_intrinsics,
    calibrate_mount,
    solve_paper_calibration,
)
from floorpilot.geometry.camera import (
    CameraModel,
    GroundPoints,
    PixelPoints,
    ProjectionStatus,
)
from floorpilot.geometry.measures import (
    PairMeasures,
    Travel,
    bearing_rad,
    ground_distance_m,
    measure_pair,
    outbound_turn_eq5_rad,
    paper_turn_sign,
    separation_m,
    theta_r_rad,
    travel_turn_rad,
    wrap_angle_rad,
)

__all__ = [
    "CalibrationError",
    "CameraModel",
    "GroundPoints",
    "IntrinsicsCalibration",
    "MountCalibration",
    "PairMeasures",
    "PaperCalibration",
    "PaperReferences",
    "PixelPoints",
    "ProjectionStatus",
    "Travel",
    "bearing_rad",
    "calibrate_intrinsics",
    "calibrate_mount",
    "ground_distance_m",
    "measure_pair",
    "outbound_turn_eq5_rad",
    "paper_turn_sign",
    "separation_m",
    "solve_paper_calibration",
    "theta_r_rad",
    "travel_turn_rad",
    "wrap_angle_rad",
]
