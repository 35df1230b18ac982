"""The accuracy benchmark's scoring by seed (`benchmarks/detect_accuracy.py --seeds`)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

BENCHMARKS = Path(__file__).resolve().parents[2] / "benchmarks"


@pytest.fixture(scope="module")
def accuracy():
    sys.path.insert(0, str(BENCHMARKS))
    try:
        import detect_accuracy

        yield detect_accuracy
    finally:
        sys.path.remove(str(BENCHMARKS))


def _cells(accuracy, correct: int, expected: int, false_pos: int = 0):
    """Every cell of floorpilot mode with these counts (the detections as found)."""
    out = {}
    for light in accuracy.RECALL_GOALS:
        for floor in ("clean", "harsh"):
            c = accuracy.Cell(frames=1, expected=expected, correct=correct)
            c.detections, c.false_pos = correct + false_pos, false_pos
            c.d_l.append(0.1)
            c.a_l.append(0.01)
            c.theta_r.append(0.2)
            out[(light, floor, "floorpilot")] = c
    return out


def test_goals_by_seed_pool_the_counts_and_mark_what_is_missed(accuracy):
    lights = list(accuracy.RECALL_GOALS)
    per_seed = {1: _cells(accuracy, 100, 100), 2: _cells(accuracy, 96, 100, false_pos=1)}
    head, rows = accuracy.seeds_table(per_seed, lights)
    assert head == ["goal", "1", "2", "pooled"]
    by_goal = {r[0]: r[1:] for r in rows}
    assert by_goal["recall, full: ≥ 99 %"] == ["100.00", "**96.00**", "**98.00**"]
    assert by_goal["recall, dark: ≥ 90 %"] == ["100.00", "96.00", "98.00"]
    # 96 correct of 97 counted, then 196 of 197
    assert by_goal["precision, bright: ≥ 99.5 %"] == ["100.00", "**98.97**", "**99.49**"]
    assert by_goal["median D_L error: ≤ 1 %"] == ["0.10", "0.10", "0.10"]
    text = accuracy.seeds_markdown(per_seed, lights, 1, ["--seeds", "1,2"], 1.0, "detector")
    assert "pooled, 6 of 11 goals are missed" in text  # recall and precision in good light
    assert "| recall, full: ≥ 99 % | 100.00 | **96.00** | **98.00** |" in text


def test_held_out_seeds_are_pooled_apart_from_studied_ones(accuracy):
    lights = list(accuracy.RECALL_GOALS)
    studied, held = sorted(accuracy.STUDIED_SEEDS)[0], 1 + max(accuracy.STUDIED_SEEDS)
    per_seed = {studied: _cells(accuracy, 100, 100), held: _cells(accuracy, 96, 100)}
    head, rows = accuracy.seeds_table(per_seed, lights)
    assert head == ["goal", str(studied), str(held), "pooled", "held out, pooled"]
    by_goal = {r[0]: r[1:] for r in rows}
    assert by_goal["recall, full: ≥ 99 %"] == ["100.00", "**96.00**", "**98.00**", "**96.00**"]
    args = ["--seeds", f"{studied},{held}"]
    text = accuracy.seeds_markdown(per_seed, lights, 1, args, 1.0, "detector")
    assert f"seed {held} is held out" in text
    assert "pooled, 3 of 11 goals are missed; held out, 4." in text  # and dim recall, 96


def test_the_script_scores_each_seed(tmp_path: Path):
    run = subprocess.run(
        [sys.executable, str(BENCHMARKS / "detect_accuracy.py"), "--frames", "1", "--seeds", "5,6"],
        capture_output=True,
        text=True,
        timeout=300,
        env={"TMPDIR": str(tmp_path), "PATH": "/usr/bin:/bin", "COLUMNS": "200"},
    )
    assert run.returncode == 0, run.stderr
    assert "goals by seed" in run.stdout
    assert "recall, dark" in run.stdout
    bad = subprocess.run(
        [sys.executable, str(BENCHMARKS / "detect_accuracy.py"), "--seeds", "5,5"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert bad.returncode == 2
    assert "repeats a seed" in bad.stderr
