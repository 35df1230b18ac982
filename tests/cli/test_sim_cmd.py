"""CLI: `floorpilot sim site | view | map | study`, in process."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
from typer.testing import CliRunner

from floorpilot.cli import app
from floorpilot.sim.site import load_site

runner = CliRunner()


def test_site_view_map(tmp_path: Path):
    site = tmp_path / "site.yaml"
    result = runner.invoke(
        app, ["sim", "site", "--routes", "3", "--floor", "harsh", "--seed", "7", "-o", str(site)]
    )
    assert result.exit_code == 0, result.output
    loaded = load_site(site)
    assert [r.colour for r in loaded.routes] == ["red", "green", "blue"]
    home = loaded.routes[0].home.reference
    view = tmp_path / "view.png"
    result = runner.invoke(
        app,
        [
            "sim",
            "view",
            str(site),
            f"--pose={home.x_m},{home.y_m},30",
            "--pan-deg",
            "10",
            "--lux",
            "45",
            "-o",
            str(view),
        ],
    )
    assert result.exit_code == 0, result.output
    assert cv2.imread(str(view)).shape == (480, 640, 3)
    truth = json.loads(view.with_suffix(".json").read_text())
    assert truth["lux"] == 45
    assert truth["pan_deg"] == 10
    png = tmp_path / "map.png"
    result = runner.invoke(app, ["sim", "map", str(site), "-o", str(png)])
    assert result.exit_code == 0, result.output
    assert cv2.imread(str(png)) is not None


def test_errors_are_one_line(tmp_path: Path):
    result = runner.invoke(app, ["sim", "site", "--floor", "lava", "-o", str(tmp_path / "s")])
    assert result.exit_code == 2
    assert result.output.strip().startswith("error: simulator.floor: 'lava' refused")
    bad = tmp_path / "bad.yaml"
    bad.write_text("schema: nope\n")
    result = runner.invoke(
        app, ["sim", "view", str(bad), "--pose=1,1,0", "-o", str(tmp_path / "v.png")]
    )
    assert result.exit_code == 2
    assert "schema" in result.output
    good = tmp_path / "good.yaml"
    runner.invoke(app, ["sim", "site", "-o", str(good)])
    result = runner.invoke(
        app, ["sim", "view", str(good), "--pose=1,1", "-o", str(tmp_path / "v.png")]
    )
    assert result.exit_code == 2
    assert "--pose" in result.output


def test_study(tmp_path: Path):
    result = runner.invoke(app, ["sim", "study", "-o", str(tmp_path), "--frames", "1"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "light.md").exists()
    assert (tmp_path / "contact.jpg").exists()
