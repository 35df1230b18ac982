"""Camera geometry: pixel ↔ floor models, the paper's measures, calibration."""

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
    "CameraModel",
    "GroundPoints",
    "PairMeasures",
    "PixelPoints",
    "ProjectionStatus",
    "Travel",
    "bearing_rad",
    "ground_distance_m",
    "measure_pair",
    "outbound_turn_eq5_rad",
    "paper_turn_sign",
    "separation_m",
    "theta_r_rad",
    "travel_turn_rad",
    "wrap_angle_rad",
]
