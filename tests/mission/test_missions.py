"""Seeded missions through the one mission loop, judged from ground truth, and their folders."""

from __future__ import annotations

import json
import math

import cv2
import pytest

from floorpilot.config import load_config
from floorpilot.mission import run_sim_mission, sim_mission


def mission(tmp_path, *, heading_deg=0.0, video=False, plot=False, **over):
    cfg = load_config(None, {k.replace("__", "."): v for k, v in over.items()})
    m = sim_mission(cfg, heading_offset_rad=math.radians(heading_deg))
    return m, run_sim_mission(m, tmp_path / "run", video=video, plot=plot)


def assert_success(result):
    s = result.summary
    assert s["outcome"] == "success", (s.get("failure"), s.get("verdict"), s.get("detail"))
    v = s["verdict"]
    assert v["destination_error_m"] <= 0.15
    assert v["home_error_m"] <= 0.15
    assert not s["met_edge"]
    assert s["steps"] <= 400


def test_single_route_clean_floor_with_all_artifacts(tmp_path):
    m, result = mission(tmp_path, video=True, plot=True, simulator__seed=1)
    assert_success(result)
    out = tmp_path / "run"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "success"
    assert summary["artifacts"]["video"] == "video.mp4"
    lines = [json.loads(line) for line in (out / "log.jsonl").read_text().splitlines()]
    steps = [x for x in lines if x["event"] == "step"]
    assert lines[0]["event"] == "start"
    assert lines[-1]["event"] == "end"
    assert len(steps) == summary["steps"] == summary["frames"]
    assert {"state", "travel", "believed_pose", "true_pose", "commands", "patterns"} <= set(
        steps[0]
    )
    assert steps[-1]["state"] == "done"
    assert any(s["state"] == "at_destination" for s in steps)
    png = cv2.imread(str(out / "trajectory.png"))
    assert png is not None
    assert png.shape[0] > 500
    cap = cv2.VideoCapture(str(out / "video.mp4"))
    n = 0
    while cap.read()[0]:
        n += 1
    assert n == summary["video_frames"] == summary["frames"]
    # a path pattern reached on the way out and on the way back, about all of them
    assert summary["patterns_reached"] >= len(m.route.patterns) - 2


def test_three_routes_on_a_harsh_floor(tmp_path):
    m, result = mission(tmp_path, simulator__floor="harsh", simulator__routes=3, simulator__seed=2)
    assert len(m.site.routes) == 3
    assert m.site.clutter
    assert_success(result)


def test_dim_light(tmp_path):
    _, result = mission(tmp_path, simulator__lux=45, simulator__seed=4)
    assert_success(result)


def test_start_facing_away_finds_the_first_pattern_by_searching(tmp_path):
    _, result = mission(tmp_path, heading_deg=180, simulator__seed=5)
    assert_success(result)
    assert result.summary["sweeps"] >= 1


def test_paper_navigator(tmp_path):
    _, result = mission(tmp_path, navigator__mode="paper", simulator__seed=6)
    assert_success(result)
    assert result.summary["mode"] == "paper"
    assert result.summary["relooks"] == 0


def test_the_same_seed_gives_the_same_mission(tmp_path):
    a = mission(tmp_path / "a", simulator__seed=7)[1].summary
    b = mission(tmp_path / "b", simulator__seed=7)[1].summary
    keys = ("steps", "distance_m", "mission_time_s", "verdict", "patterns_reached")
    assert {k: a[k] for k in keys} == {k: b[k] for k in keys}


def test_a_failed_mission_says_why(tmp_path):
    _, result = mission(tmp_path, navigator__max_steps=3, simulator__seed=1)
    s = result.summary
    assert s["outcome"] == "failed"
    assert s["failure"] == "step_budget"
    assert s["verdict"]["reason"] == "not_finished"
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["failure"] == "step_budget"


@pytest.mark.parametrize("route", ["red", "blue"])
def test_route_colour_is_chosen_per_mission(tmp_path, route):
    cfg = load_config(
        None, {"simulator.floor": "harsh", "simulator.routes": 3, "simulator.seed": 2}
    )
    m = sim_mission(cfg, route_colour=route)
    assert m.route.colour == route
    assert m.navigator.route_colour == route
