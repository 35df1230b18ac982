"""Typed, validated, immutable configuration: one YAML file holds a whole set-up.

Every model is a frozen pydantic v2 model that refuses unknown keys. Defaults describe the
paper's robot (D-Link DCS-930L at 0.37 m, tilted 20° down). Degrees appear only here, at the
human edge, and every such key ends in ``_deg``; code converts them once with the ``*_rad``
properties.

>>> cfg = load_config(overrides={"camera.tilt_deg": 25})
>>> cfg.camera.tilt_deg
25.0
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Annotated, Any, Literal, get_args, get_origin

import yaml
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

__all__ = [
    "CameraConfig",
    "ColourSpec",
    "Config",
    "ConfigError",
    "DetectorConfig",
    "Distortion",
    "Intrinsics",
    "NavigatorConfig",
    "PatternsConfig",
    "RobotConfig",
    "SimulatorConfig",
    "dump_config",
    "load_config",
    "parse_override",
]


class ConfigError(ValueError):
    """A configuration value was refused; the message is one line naming key, value, allowed."""


class _Model(BaseModel):
    model_config = ConfigDict(frozen=True, extra="forbid", validate_default=True)


Positive = Annotated[float, Field(gt=0)]


class Intrinsics(_Model):
    """Pinhole intrinsics in pixels (OpenCV convention: u = fx·x + cx)."""

    fx: Positive = Field(description="focal length along u, px")
    fy: Positive = Field(description="focal length along v, px")
    cx: float = Field(description="principal point u, px (pixel centres at integers)")
    cy: float = Field(description="principal point v, px")


class Distortion(_Model):
    """OpenCV Brown–Conrady lens distortion coefficients (k1, k2, p1, p2, k3)."""

    k1: float = Field(0.0, description="radial r^2")
    k2: float = Field(0.0, description="radial r^4")
    p1: float = Field(0.0, description="tangential p1")
    p2: float = Field(0.0, description="tangential p2")
    k3: float = Field(0.0, description="radial r^6")

    def as_tuple(self) -> tuple[float, float, float, float, float]:
        return (self.k1, self.k2, self.p1, self.p2, self.k3)


class CameraConfig(_Model):
    """The camera and its mount. Frame: origin on the floor under the pan axis, x forward."""

    resolution_px: tuple[Annotated[int, Field(gt=0)], Annotated[int, Field(gt=0)]] = Field(
        (640, 480), description="image width and height, px"
    )
    hfov_deg: float = Field(
        45.3, gt=0, lt=180, description="full horizontal field of view (2·Ψ), degrees"
    )
    vfov_deg: float = Field(
        34.5, gt=0, lt=180, description="full vertical field of view (2·α), degrees"
    )
    mount_height_m: float = Field(0.37, gt=0, description="lens height above the floor h, m")
    tilt_deg: float = Field(
        20.0, le=90, description="tilt θ of the optical axis below horizontal, degrees"
    )
    pan_deg: float = Field(
        0.0, ge=-180, le=180, description="camera pan, degrees, + looks left (CCW)"
    )
    model: Literal["pinhole", "paper"] = Field(
        "pinhole", description="pinhole (exact ray–floor) or paper (equations 6–12)"
    )
    intrinsics: Intrinsics | None = Field(
        None, description="calibrated {fx, fy, cx, cy}; overrides the fields of view"
    )
    distortion: Distortion | None = Field(
        None, description="calibrated OpenCV distortion {k1, k2, p1, p2, k3}"
    )

    @property
    def tilt_rad(self) -> float:
        return math.radians(self.tilt_deg)

    @property
    def pan_rad(self) -> float:
        return math.radians(self.pan_deg)

    @property
    def vertical_half_fov_rad(self) -> float:
        """α: half the vertical field of view (from the intrinsics when calibrated)."""
        if self.intrinsics is not None:
            return math.atan((self.resolution_px[1] / 2) / self.intrinsics.fy)
        return math.radians(self.vfov_deg) / 2

    @property
    def horizontal_half_fov_rad(self) -> float:
        """Ψ: half the horizontal field of view (from the intrinsics when calibrated)."""
        if self.intrinsics is not None:
            return math.atan((self.resolution_px[0] / 2) / self.intrinsics.fx)
        return math.radians(self.hfov_deg) / 2

    @model_validator(mode="after")
    def _view_must_not_reach_horizon(self) -> CameraConfig:
        alpha_deg = math.degrees(self.vertical_half_fov_rad)
        if self.tilt_deg <= alpha_deg:
            raise ValueError(
                f"camera.tilt_deg: {self.tilt_deg:g} must exceed the vertical half-angle "
                f"α = {alpha_deg:.2f}° so the view does not reach the horizon"
            )
        return self


class ColourSpec(_Model):
    """One route colour: the ink it is printed in and how the detector segments it."""

    ink_rgb: tuple[
        Annotated[int, Field(ge=0, le=255)],
        Annotated[int, Field(ge=0, le=255)],
        Annotated[int, Field(ge=0, le=255)],
    ] = Field(description="nominal sRGB ink for printing, 0–255")
    segment_by: Literal["hue", "value"] = Field(
        "hue", description="hue: hue band + saturation (colours); value: darkness (black)"
    )
    hue_deg: float = Field(0.0, ge=0, lt=360, description="centre of the hue band, degrees")
    hue_band_deg: float = Field(
        20.0, gt=0, le=180, description="half-width of the hue band, degrees"
    )
    s_min: int = Field(90, ge=0, le=255, description="paper's S_colour: minimum saturation, 0–255")
    v_max: int = Field(
        80, ge=0, le=255, description="for segment_by value: maximum value (darkness), 0–255"
    )


def _default_colours() -> dict[str, ColourSpec]:
    return {
        "black": ColourSpec(ink_rgb=(25, 25, 28), segment_by="value", s_min=0, v_max=80),
        "red": ColourSpec(ink_rgb=(205, 35, 40), hue_deg=358.0),
        "green": ColourSpec(ink_rgb=(35, 150, 70), hue_deg=138.0),
        "blue": ColourSpec(ink_rgb=(35, 70, 190), hue_deg=226.0),
    }


class PatternsConfig(_Model):
    """Physical pattern geometry (the paper fixes only the 2:1 ratio) and the colours in use."""

    large_diameter_m: float = Field(0.20, gt=0, description="large circle diameter, m")
    small_diameter_m: float = Field(0.10, gt=0, description="small circle diameter, m")
    spacing_m: float = Field(0.25, gt=0, description="distance between circle centres, m")
    colours: dict[str, ColourSpec] = Field(
        default_factory=_default_colours,
        description="route colours by name; add entries for more routes",
    )

    @model_validator(mode="after")
    def _circles_must_not_touch(self) -> PatternsConfig:
        if self.small_diameter_m >= self.large_diameter_m:
            raise ValueError(
                f"patterns.small_diameter_m: {self.small_diameter_m:g} must be smaller than "
                f"patterns.large_diameter_m ({self.large_diameter_m:g})"
            )
        min_spacing = (self.large_diameter_m + self.small_diameter_m) / 2
        if self.spacing_m <= min_spacing:
            raise ValueError(
                f"patterns.spacing_m: {self.spacing_m:g} must exceed {min_spacing:g} "
                "(half the sum of the diameters) so circles do not touch"
            )
        if not self.colours:
            raise ValueError("patterns.colours: {} must name at least one colour")
        return self


class DetectorConfig(_Model):
    """Detection parameters, named after the paper's section V where it has names."""

    mode: Literal["floorpilot", "paper"] = Field(
        "floorpilot", description="floorpilot (adaptive, metric grouping) or paper (as published)"
    )
    s_se_px: int = Field(
        1, ge=0, le=15, description="paper's S_SE: closing element radius, px (0 = none)"
    )
    t_min_area_px: int = Field(30, ge=1, description="paper's T: smallest blob kept, px")
    n_max_pairs: int = Field(
        4,
        ge=1,
        le=32,
        description="paper's n: most pairs in a frame; Dp_max = V_R/n, LD_max = H_R/n",
    )
    r_ratio: float = Field(
        0.5, gt=0, lt=1, description="paper's R as a ratio of M_L: least major-axis difference"
    )
    ellipse_tolerance: float = Field(
        0.15, gt=0, lt=1, description="equation (17) tolerance: |m1+n1 − m2−n2| / major axis"
    )
    spacing_tolerance: float = Field(
        0.2, gt=0, lt=1, description="metric grouping: accepted relative error of pattern spacing"
    )
    full_search_every: int = Field(
        5, ge=1, le=1000, description="tracking: search the whole frame at least every N frames"
    )
    min_score: float = Field(
        0.15,
        ge=0,
        le=1,
        description="floorpilot mode: least score (fit of shape, size and spacing) of a "
        "reported pattern",
    )
    edge_min_score: float = Field(
        0.45,
        ge=0,
        le=1,
        description="floorpilot mode: least score of a pattern with a circle cut by the image "
        "border (measured from part of its outline: black checker tiles and clutter at the "
        "border made paths); at least min_score",
    )
    paper_min: float = Field(
        0.02,
        ge=0,
        le=1,
        description="floorpilot mode: least share of paper-like pixels (pale, and brighter "
        "than the frame's median) in a ring round a pattern's circles; 0 turns the check off "
        "(circles not printed on paper)",
    )
    sheet_ink: bool = Field(
        True,
        description="floorpilot mode: in a dark, grainy frame also find far circles as ink "
        "between the paper of their sheet, coloured relative to that paper (off for circles "
        "not printed on pale paper)",
    )
    adaptive_s_max: int = Field(
        50,
        ge=0,
        le=255,
        description="floorpilot mode: ceiling of the adaptive saturation threshold (the rim "
        "cut then sizes each blob; dark, grainy frames keep the colour's own S)",
    )
    rim_level: float = Field(
        0.3,
        ge=0,
        lt=1,
        description="floorpilot mode: where a blob's rim is cut, from floor (0) to ink (1) "
        "strength; 0 keeps the frame's threshold",
    )
    work_height_px: int = Field(
        480,
        ge=0,
        le=4320,
        description="floorpilot mode: a frame taller than this is reduced to this height "
        "(its aspect kept) before it is searched, and the results are given in its own pixels; "
        "the detector's pixel sizes are tuned at 480 rows. 0 searches every frame as it is",
    )


class NavigatorConfig(_Model):
    """Navigation parameters of the paper's steps 4–8."""

    mode: Literal["floorpilot", "paper"] = Field(
        "floorpilot", description="floorpilot (closed-loop) or paper (open-loop as published)"
    )
    search: Literal["hemisphere_diamond", "zigzag"] = Field(
        "hemisphere_diamond", description="search strategy when nothing forward is seen"
    )
    theta_search_deg: float = Field(
        30.0, gt=0, le=90, description="paper's θ_search: camera pan step of the sweep, degrees"
    )
    theta_max_deg: float = Field(
        90.0, gt=0, le=180, description="paper's θ_Max: largest sweep pan either side, degrees"
    )
    diamond_step_m: float = Field(0.5, gt=0, description="paper's M: leg of the diamond search, m")
    align_tolerance_deg: float = Field(
        2.0, gt=0, le=45, description="Step 6: |A_L| below which the pattern counts as centred"
    )
    arrival_tolerance_m: float = Field(
        0.15, gt=0, description="distance to a middle circle that counts as arrived, m"
    )
    max_steps: int = Field(400, ge=1, description="step budget of one mission (frames looked at)")
    max_search_legs: int = Field(
        6, ge=0, description="Step 4(i): diamond or zig-zag legs before the search gives up"
    )
    align_attempts: int = Field(
        5, ge=1, description="Step 6: turns to centre one target before the mission fails"
    )
    approach_stop_m: float = Field(
        1.0, gt=0, description="floorpilot mode: stop this far from a target to look again, m"
    )
    relook_frames: int = Field(
        2, ge=0, description="floorpilot mode: frames looked at again before a target is lost"
    )
    revisit_radius_m: float = Field(
        0.6,
        ge=0,
        description="floorpilot mode: a pattern this close to one already reached "
        "in this direction is not a target again (routes that loop back), m",
    )
    jump_tolerance_m: float = Field(
        0.35,
        gt=0,
        description="floorpilot mode: a target seen farther than this from where "
        "odometry puts it is rejected as a jump, m",
    )
    route_colour: str = Field(
        "black", description="colour of the route to follow (a patterns.colours name)"
    )


class RobotConfig(_Model):
    """The robot base and its limits (differential drive, camera on the rotation axis)."""

    wheel_base_m: float = Field(0.30, gt=0, description="distance between the wheels, m")
    max_speed_m_s: float = Field(0.25, gt=0, description="top linear speed, m/s")
    max_turn_rate_deg_s: float = Field(60.0, gt=0, description="top rotation rate, degrees/s")
    max_move_m: float = Field(3.0, gt=0, description="longest single move command, m")
    pan_limit_deg: float = Field(
        120.0, gt=0, le=180, description="camera pan servo range either side, degrees"
    )
    pan_rate_deg_s: float = Field(120.0, gt=0, description="pan servo speed, degrees/s")
    watchdog_s: float = Field(
        0.5, gt=0, description="stop the motors after this long without hearing the PC, s"
    )
    odometry_distance_error: float = Field(
        0.02, ge=0, description="1-σ distance error as a fraction of distance moved"
    )
    odometry_rotation_error: float = Field(
        0.02, ge=0, description="1-σ rotation error as a fraction of the angle turned"
    )
    odometry_bias_deg_per_m: float = Field(
        0.5, description="systematic heading drift per metre moved, degrees/m (+ = left)"
    )
    pan_error_deg: float = Field(0.5, ge=0, description="1-σ pan servo error, degrees")


class SimulatorConfig(_Model):
    """The built-in simulator: the site, its light and the mission seed."""

    site_size_m: tuple[Positive, Positive] = Field(
        (12.0, 12.0), description="floor size (x, y), m; the paper's lab is 12 × 12"
    )
    floor: Literal["clean", "harsh", "wood", "carpet", "tiles", "checker"] = Field(
        "clean", description="floor kind; harsh picks wood, carpet, tiles or checker by seed"
    )
    lux: float = Field(1450.0, gt=0, le=200000, description="light level, lux")
    routes: int = Field(1, ge=1, le=8, description="number of routes, one colour each")
    n_path_patterns: int = Field(10, ge=0, description="path patterns per route")
    clutter_per_m2: float = Field(
        0.15, ge=0, le=5, description="distractors per square metre on harsh floors"
    )
    max_turn_deg: float = Field(
        60.0, ge=0, le=150, description="largest turn between route legs, degrees"
    )
    seed: int = Field(0, ge=0, description="seed of the site and the mission")


class Config(_Model):
    """A whole floorpilot configuration."""

    camera: CameraConfig = Field(default_factory=CameraConfig, description="camera and mount")
    patterns: PatternsConfig = Field(
        default_factory=PatternsConfig, description="printed floor patterns"
    )
    detector: DetectorConfig = Field(
        default_factory=DetectorConfig, description="detection pipeline"
    )
    navigator: NavigatorConfig = Field(
        default_factory=NavigatorConfig, description="navigation state machine"
    )
    robot: RobotConfig = Field(default_factory=RobotConfig, description="robot base")
    simulator: SimulatorConfig = Field(
        default_factory=SimulatorConfig, description="built-in simulator"
    )

    @model_validator(mode="after")
    def _route_colour_must_exist(self) -> Config:
        colour = self.navigator.route_colour
        if colour not in self.patterns.colours:
            allowed = ", ".join(self.patterns.colours)
            raise ValueError(
                f"navigator.route_colour: {colour!r} is not a configured colour; allowed: {allowed}"
            )
        return self


# --------------------------------------------------------------------------------------------
# Loading, overrides and one-line errors


def parse_override(text: str) -> tuple[str, Any]:
    """Parse ``key=value`` from the CLI; the value is read as a YAML scalar or list."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise ConfigError(f"--set {text!r}: expected KEY=VALUE, e.g. camera.tilt_deg=25")
    try:
        value = yaml.safe_load(raw) if raw.strip() else ""
    except yaml.YAMLError as exc:
        raise ConfigError(
            f"--set {key}: cannot read value {raw!r} ({exc.__class__.__name__})"
        ) from None
    return key, value


def _field_model(model: type[BaseModel], key: str) -> type[BaseModel] | None:
    """The section model stored under `key` of `model` (None for a plain value)."""
    annotation = model.model_fields[key].annotation
    for cand in get_args(annotation) or (annotation,):
        if isinstance(cand, type) and issubclass(cand, BaseModel):
            return cand
    return None


def _is_named_map(model: type[BaseModel], key: str) -> bool:
    """True where `key` holds a mapping of free names to sections (e.g. patterns.colours)."""
    return get_origin(model.model_fields[key].annotation) is dict


def _walk(parts: list[str]) -> type[BaseModel] | None:
    """Check a dotted key against the schema; return the model holding its last part."""
    model: type[BaseModel] | None = Config
    named = False
    for i, part in enumerate(parts):
        where = ".".join(parts[:i]) or "the top level"
        if named:  # a free name (a colour); its value is a section of the map's model
            named = False
            continue
        if model is None:
            raise ConfigError(f"{'.'.join(parts)}: {where} is a value, not a section")
        if part not in model.model_fields:
            allowed = ", ".join(model.model_fields)
            raise ConfigError(
                f"{'.'.join(parts)}: unknown key {part!r} in {where}; allowed: {allowed}"
            )
        named = _is_named_map(model, part)
        model = _field_model(model, part)
    return model


def _apply_override(data: dict[str, Any], dotted: str, value: Any) -> None:
    parts = dotted.split(".")
    _walk(parts)
    node = data
    for part in parts[:-1]:
        child = node.get(part)
        if not isinstance(child, dict):
            child = {}
            node[part] = child
        node = child
    node[parts[-1]] = value


def _describe_error(exc: ValidationError) -> str:
    err = exc.errors(include_url=False)[0]
    loc = ".".join(str(p) for p in err["loc"])
    msg = err["msg"].removeprefix("Value error, ")
    if err["type"] == "extra_forbidden":
        return f"{loc}: unknown key; allowed: {_allowed_keys([str(p) for p in err['loc'][:-1]])}"
    if msg.startswith(tuple(f"{s}." for s in Config.model_fields)):
        return msg  # our own validators already name key and value
    value = err.get("input")
    shown = "{...}" if isinstance(value, dict) else repr(value)
    return f"{loc or 'config'}: {shown} refused: {msg}"


def _allowed_keys(parts: list[str]) -> str:
    try:
        model = _walk(parts) if parts else Config
    except ConfigError:
        return "see `floorpilot config show --defaults`"
    return ", ".join(model.model_fields) if model is not None else "any name"


def config_from_dict(data: Mapping[str, Any]) -> Config:
    """Validate a plain mapping into a `Config`, raising a one-line `ConfigError`."""
    try:
        return Config.model_validate(dict(data))
    except ValidationError as exc:
        raise ConfigError(_describe_error(exc)) from None


def load_config(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> Config:
    """Load a configuration: defaults ← YAML file at `path` ← dotted-key `overrides`."""
    data: dict[str, Any] = {}
    if path is not None:
        p = Path(path)
        try:
            loaded = yaml.safe_load(p.read_text(encoding="utf-8"))
        except OSError as exc:
            raise ConfigError(f"{p}: cannot read config file ({exc.strerror})") from None
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            where = f" at line {mark.line + 1}" if mark is not None else ""
            raise ConfigError(f"{p}: not valid YAML{where}") from None
        if loaded is None:
            loaded = {}
        if not isinstance(loaded, dict):
            raise ConfigError(f"{p}: top level must be a mapping of sections, got {loaded!r}")
        data = loaded
    _walk_file(data, Config, [])
    merged = _deep_merge(Config().model_dump(mode="python"), data)
    for key, value in (overrides or {}).items():
        _apply_override(merged, key, value)
    return config_from_dict(merged)


def _deep_merge(base: dict[str, Any], top: Mapping[str, Any]) -> dict[str, Any]:
    """`top` laid over `base`: mappings merge key by key, anything else replaces."""
    out = dict(base)
    for key, value in top.items():
        if isinstance(value, Mapping) and isinstance(out.get(key), dict):
            out[key] = _deep_merge(out[key], value)
        else:
            out[key] = value
    return out


def _walk_file(data: Mapping[str, Any], model: type[BaseModel], path: list[str]) -> None:
    """Refuse unknown keys in a file before merging, naming the full dotted key."""
    for key, value in data.items():
        _walk([*path, str(key)])
        if isinstance(value, Mapping):
            sub = _field_model(model, str(key))
            if sub is None:
                continue
            if _is_named_map(model, str(key)):
                for name, entry in value.items():
                    if isinstance(entry, Mapping):
                        _walk_file(entry, sub, [*path, str(key), str(name)])
            else:
                _walk_file(value, sub, [*path, str(key)])


# --------------------------------------------------------------------------------------------
# Writing YAML with a comment on every key


def dump_config(config: Config, *, comments: bool = True) -> str:
    """YAML text of `config`; with `comments`, each key carries its description."""
    data = config.model_dump(mode="json")
    if not comments:
        return yaml.safe_dump(data, sort_keys=False)
    lines: list[str] = ["# floorpilot configuration (units in key names; degrees only as _deg)"]
    _emit(Config, data, 0, lines)
    return "\n".join(lines) + "\n"


def _emit(model: type[BaseModel], data: Mapping[str, Any], indent: int, out: list[str]) -> None:
    pad = "  " * indent
    for key, value in data.items():
        field = model.model_fields[key]
        note = f"  # {field.description}" if field.description else ""
        sub = _field_model(model, key)
        if isinstance(value, dict) and sub is not None and _is_named_map(model, key):
            out.append(f"{pad}{key}:{note}")
            for name, entry in value.items():
                out.append(f"{pad}  {name}:")
                _emit(sub, entry, indent + 2, out)
        elif isinstance(value, dict) and sub is not None:
            out.append(f"{pad}{key}:{note}")
            _emit(sub, value, indent + 1, out)
        else:
            scalar = yaml.safe_dump(value, default_flow_style=True).strip()
            scalar = scalar.removesuffix("...").strip()
            out.append(f"{pad}{key}: {scalar}{note}")
