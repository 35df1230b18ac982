"""Configuration: defaults, YAML round trip, overrides and one-line refusals."""

from __future__ import annotations

from pathlib import Path

import pydantic
import pytest
import yaml

from floorpilot.config import Config, ConfigError, dump_config, load_config, parse_override


def test_defaults_are_the_papers_robot():
    cfg = load_config()
    cam = cfg.camera
    assert cam.resolution_px == (640, 480)
    assert (cam.hfov_deg, cam.vfov_deg) == (45.3, 34.5)
    assert (cam.mount_height_m, cam.tilt_deg, cam.pan_deg) == (0.37, 20.0, 0.0)
    assert cam.model == "pinhole"
    assert cfg.navigator.theta_search_deg == 30.0
    assert cfg.detector.n_max_pairs == 4
    assert cfg.detector.r_ratio == 0.5
    assert set(cfg.patterns.colours) == {"black", "red", "green", "blue"}


def test_models_are_frozen():
    cfg = load_config()
    with pytest.raises(pydantic.ValidationError):
        cfg.camera.tilt_deg = 30  # type: ignore[misc]


def test_commented_yaml_round_trips(tmp_path: Path):
    cfg = load_config(
        overrides={
            "camera.tilt_deg": 27.5,
            "patterns.colours.red.s_min": 120,
            "camera.intrinsics": {"fx": 700, "fy": 700, "cx": 320, "cy": 240},
        }
    )
    text = dump_config(cfg)
    path = tmp_path / "c.yaml"
    path.write_text(text)
    assert load_config(path) == cfg
    assert Config.model_validate(yaml.safe_load(text)) == cfg


def test_every_key_has_a_comment():
    text = dump_config(Config())
    for line in text.splitlines()[1:]:
        stripped = line.strip()
        is_colour_name = stripped.endswith(":") and stripped[:-1] in Config().patterns.colours
        assert is_colour_name or "  # " in line, line


def test_file_then_overrides(tmp_path: Path):
    path = tmp_path / "c.yaml"
    path.write_text("camera:\n  tilt_deg: 30\n  mount_height_m: 0.5\n")
    cfg = load_config(path, {"camera.tilt_deg": 35})
    assert cfg.camera.tilt_deg == 35
    assert cfg.camera.mount_height_m == 0.5
    assert cfg.camera.hfov_deg == 45.3  # untouched defaults survive


def test_new_colour_merges_with_defaults():
    cfg = load_config(
        overrides={
            "patterns.colours.yellow.ink_rgb": [230, 200, 30],
            "patterns.colours.yellow.hue_deg": 52,
        }
    )
    assert {"black", "red", "green", "blue", "yellow"} <= set(cfg.patterns.colours)


@pytest.mark.parametrize(
    ("overrides", "pattern"),
    [
        ({"camera.tilt_deg": 15}, r"^camera\.tilt_deg: 15 must exceed the vertical half-angle"),
        (
            {"camera.mount_height_m": -0.3},
            r"^camera\.mount_height_m: -0\.3 refused: .*greater than 0",
        ),
        (
            {"camera.tilt_dgs": 3},
            r"^camera\.tilt_dgs: unknown key 'tilt_dgs' in camera; allowed: .*tilt_deg",
        ),
        (
            {"navigator.route_colour": "pink"},
            r"^navigator\.route_colour: 'pink' is not a configured colour; allowed: black",
        ),
        ({"camera.model": "fisheye"}, r"^camera\.model: 'fisheye' refused: .*'pinhole' or 'paper'"),
        ({"patterns.small_diameter_m": 0.3}, r"^patterns\.small_diameter_m: 0\.3 must be smaller"),
        ({"detector.r_ratio": 2}, r"^detector\.r_ratio: 2 refused: .*less than 1"),
        ({"camera.tilt_deg.x": 2}, r"^camera\.tilt_deg\.x: camera\.tilt_deg is a value"),
    ],
)
def test_bad_values_are_refused_in_one_line(overrides, pattern):
    with pytest.raises(ConfigError, match=pattern) as info:
        load_config(overrides=overrides)
    assert "\n" not in str(info.value)


def test_typo_in_file_names_the_full_key(tmp_path: Path):
    path = tmp_path / "c.yaml"
    path.write_text("detector:\n  t_min_area: 20\n")
    with pytest.raises(ConfigError, match=r"^detector\.t_min_area: unknown key"):
        load_config(path)


@pytest.mark.parametrize(
    ("text", "pattern"),
    [("camera: [1, 2\n", "not valid YAML at line"), ("- 1\n- 2\n", "top level must be a mapping")],
)
def test_broken_files(tmp_path: Path, text: str, pattern: str):
    path = tmp_path / "c.yaml"
    path.write_text(text)
    with pytest.raises(ConfigError, match=pattern):
        load_config(path)


def test_missing_file():
    with pytest.raises(ConfigError, match="cannot read config file"):
        load_config("/nonexistent/floorpilot.yaml")


def test_parse_override_reads_yaml_values():
    assert parse_override("camera.tilt_deg=25") == ("camera.tilt_deg", 25)
    assert parse_override("camera.resolution_px=[1280, 720]") == (
        "camera.resolution_px",
        [1280, 720],
    )
    assert parse_override("camera.model=paper") == ("camera.model", "paper")
    with pytest.raises(ConfigError, match="expected KEY=VALUE"):
        parse_override("camera.tilt_deg")


def test_intrinsics_define_the_half_angles():
    cfg = load_config(overrides={"camera.intrinsics": {"fx": 800, "fy": 800, "cx": 320, "cy": 240}})
    import math

    assert math.degrees(cfg.camera.vertical_half_fov_rad) == pytest.approx(
        math.degrees(math.atan(240 / 800))
    )
