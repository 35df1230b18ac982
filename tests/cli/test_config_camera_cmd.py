"""CLI: `config` and `camera` commands, in process."""

from __future__ import annotations

from pathlib import Path

from typer.testing import CliRunner

from floorpilot.cli import app
from floorpilot.config import load_config

runner = CliRunner()


def test_config_show_defaults_is_loadable_commented_yaml(tmp_path: Path):
    result = runner.invoke(app, ["config", "show", "--defaults"])
    assert result.exit_code == 0, result.output
    assert "tilt_deg: 20.0  # tilt" in result.output
    path = tmp_path / "c.yaml"
    path.write_text(result.output)
    assert load_config(path) == load_config()


def test_config_show_with_set():
    result = runner.invoke(app, ["config", "show", "--set", "camera.tilt_deg=33", "--plain"])
    assert result.exit_code == 0
    assert "tilt_deg: 33" in result.output


def test_bad_config_file_gives_one_line_error(tmp_path: Path):
    path = tmp_path / "bad.yaml"
    path.write_text("camera:\n  tilt_deg: 12\n")
    result = runner.invoke(app, ["config", "check", str(path)])
    assert result.exit_code == 2
    lines = [ln for ln in result.output.splitlines() if ln.strip()]
    assert len(lines) == 1
    assert lines[0].startswith("error: camera.tilt_deg: 12 must exceed")


def test_config_check_ok(tmp_path: Path):
    path = tmp_path / "ok.yaml"
    path.write_text("camera:\n  tilt_deg: 30\n")
    result = runner.invoke(app, ["config", "check", str(path)])
    assert result.exit_code == 0
    assert "ok" in result.output


def test_camera_info_prints_band_and_spacing():
    result = runner.invoke(app, ["camera", "info"])
    assert result.exit_code == 0, result.output
    assert "0.487 m to 7.703 m" in result.output
    assert "recommended" in result.output


def test_camera_info_bad_set_is_one_line():
    result = runner.invoke(app, ["camera", "info", "--set", "camera.tilt_dgs=3"])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error: camera.tilt_dgs: unknown key")


def test_camera_compare_and_pixel():
    result = runner.invoke(app, ["camera", "compare", "--ranges-m", "1,2"])
    assert result.exit_code == 0
    assert "at 2 m" in result.output
    result = runner.invoke(app, ["camera", "pixel", "319.5", "239.5"])
    assert result.exit_code == 0
    assert "x = 1.0166 m, y = 0.0000 m" in result.output
    result = runner.invoke(app, ["camera", "pixel", "--", "320", "-3000"])
    assert result.exit_code == 1
    assert "above_horizon" in result.output
