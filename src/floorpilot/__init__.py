"""floorpilot: vision-based floor-pattern tracking for low-cost mobile robots."""

from floorpilot.config import Config, ConfigError, load_config
from floorpilot.geometry import CameraModel, ProjectionStatus, Travel
from floorpilot.patterns import PatternKind, PatternLayout, PatternPose, layout_pattern
from floorpilot.vision import FrameResult, detect

__version__ = "0.1.0"

__all__ = [
    "CameraModel",
    "Config",
    "ConfigError",
    "FrameResult",
    "PatternKind",
    "PatternLayout",
    "PatternPose",
    "ProjectionStatus",
    "Travel",
    "__version__",
    "detect",
    "layout_pattern",
    "load_config",
]
