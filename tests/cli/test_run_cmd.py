"""CLI: `floorpilot run`, the main job."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

from typer.testing import CliRunner

from floorpilot.cli import app

runner = CliRunner()


def test_make_run_default_mission_succeeds_in_under_a_minute(tmp_path: Path):
    """What `make run` does, as a fresh process in a fresh folder: no arguments at all."""
    t0 = time.monotonic()
    env = {**os.environ, "COLUMNS": "120"}
    done = subprocess.run(
        [sys.executable, "-m", "floorpilot", "run"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        check=False,
    )
    wall_s = time.monotonic() - t0
    assert done.returncode == 0, done.stdout + done.stderr
    assert wall_s < 60
    runs = list((tmp_path / "runs").iterdir())
    assert len(runs) == 1
    assert {p.name for p in runs[0].iterdir()} == {
        "log.jsonl",
        "summary.json",
        "trajectory.png",
        "video.mp4",
    }
    assert "outcome" in done.stdout
    assert "success" in done.stdout
    assert f"artifacts in runs/{runs[0].name}/" in done.stdout


def test_options_reach_the_mission(tmp_path: Path):
    out = tmp_path / "m"
    result = runner.invoke(
        app,
        [
            "run",
            "--floor",
            "harsh",
            "--routes",
            "3",
            "--route",
            "green",
            "--seed",
            "2",
            "--light",
            "bright",
            "--mode",
            "paper",
            "--search",
            "zigzag",
            "--out",
            str(out),
            "--no-video",
            "--no-progress",
            "--set",
            "navigator.max_steps=5",
        ],
    )
    summary = json.loads((out / "summary.json").read_text())
    assert summary["route"] == "green"
    assert summary["mode"] == "paper"
    assert summary["search"] == "zigzag"
    assert 1060 <= summary["simulator"]["lux"] <= 1250
    assert summary["simulator"]["routes"] == ["red", "green", "blue"]
    assert result.exit_code == 1  # 5 steps cannot finish: non-zero, with the reason
    assert "mission failed: step_budget" in result.output
    assert summary["artifacts"]["video"] is None


def test_a_site_file_and_a_facing_away_start(tmp_path: Path):
    site = tmp_path / "site.yaml"
    assert runner.invoke(app, ["sim", "site", "--seed", "5", "-o", str(site)]).exit_code == 0
    out = tmp_path / "m"
    result = runner.invoke(
        app,
        [
            "run",
            "--site",
            str(site),
            "--start-heading-deg",
            "180",
            "--out",
            str(out),
            "--no-video",
            "--no-progress",
        ],
    )
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulator"]["start_pose"]["heading_deg"] != 0


def test_bad_arguments_are_one_line_errors(tmp_path: Path):
    cases = [
        (["run", "--camera", "0"], "--camera and --robot go together"),
        (["run", "--site", str(tmp_path / "missing.yaml")], "missing.yaml"),
        (["run", "--mode", "fast"], "'fast' refused"),
        (["run", "--route", "purple"], "purple"),
        (["run", "--camera", str(tmp_path), "--robot", "nonsense://x"], "nonsense"),
        (["run", "--camera", "0", "--robot", "sim://", "--floor", "harsh"], "simulator options"),
    ]
    for args, text in cases:
        result = runner.invoke(app, [*args, "--out", str(tmp_path / "o"), "--no-progress"])
        assert result.exit_code == 2, (args, result.output)
        assert text in result.output, (args, result.output)
