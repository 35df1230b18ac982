"""Hardware in the loop: `floorpilot board --sim` on one end of a real pty pair, filming its
simulated robot as an MJPEG IP camera, and `floorpilot run --camera URL --robot PTY` on the
other end — two processes, the real serial device, the real camera reader, the same loop."""

from __future__ import annotations

import json
import math
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from floorpilot.sim.site import load_site

FP = [sys.executable, "-m", "floorpilot"]


def _wait_line(proc: subprocess.Popen[str], pattern: str, timeout_s: float) -> re.Match[str]:
    assert proc.stdout is not None
    deadline = time.monotonic() + timeout_s
    seen = []
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        seen.append(line)
        if m := re.search(pattern, line):
            return m
    raise AssertionError(f"no {pattern!r} in board output: {''.join(seen)}")


@pytest.mark.slow
def test_mission_over_a_pty_with_the_board_simulating_robot_and_camera(tmp_path: Path, socat_pair):
    site = tmp_path / "site.yaml"
    made = subprocess.run(
        [
            *FP,
            "sim",
            "site",
            "--seed",
            "3",
            "--set",
            "simulator.n_path_patterns=2",
            "-o",
            str(site),
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert made.returncode == 0, made.stderr
    board_end, pc_end = socat_pair()
    board_log = tmp_path / "board.jsonl"
    board = subprocess.Popen(
        [
            *FP,
            "board",
            "--port",
            board_end,
            "--sim",
            "--site",
            str(site),
            "--camera-port",
            "0",
            "--speedup",
            "20",
            "--log",
            str(board_log),
            "--duration-s",
            "140",
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        url = _wait_line(board, r"camera on (http://\S+)", 30.0).group(1)
        out = tmp_path / "mission"
        mission = subprocess.run(
            [*FP, "run", "--camera", url, "--robot", pc_end, "--out", str(out), "--no-progress"],
            capture_output=True,
            text=True,
            timeout=120,
            check=False,
        )
        assert mission.returncode == 0, mission.stdout + mission.stderr
    finally:
        board.send_signal(signal.SIGTERM)
        rest, _ = board.communicate(timeout=30)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["outcome"] == "done"
    assert summary["navigator_state"] == "done"
    assert summary["patterns_reached"] == 4  # two path patterns, out and back
    assert summary["link"]["state"] == "up"
    # every command the mission sent was executed once, in order, by the board
    steps = [json.loads(x) for x in (out / "log.jsonl").read_text().splitlines()]
    sent = [c for s in steps if s["event"] == "step" for c in s["commands"]]
    executed = [json.loads(x) for x in board_log.read_text().splitlines()]
    assert len(executed) == len(sent)
    assert summary["link"]["commands"] == summary["link"]["done"] == len(sent)
    for e, c in zip(executed, sent, strict=True):  # the wire carries float32
        assert e["command"].keys() == c.keys()
        assert e["command"]["type"] == c["type"]
        for key in c.keys() - {"type"}:
            assert e["command"][key] == pytest.approx(c[key], rel=1e-6, abs=1e-7)
    assert len({e["seq"] for e in executed}) == len(sent)
    assert all(e["result"] == "done" for e in executed)
    # ground truth from the board's simulated robot: it stopped on Home's middle circle
    m = re.search(r"simulated robot at x (\S+) m, y (\S+) m", rest)
    assert m, rest
    home = load_site(site).routes[0].home.reference.centre_m
    assert math.dist((float(m.group(1)), float(m.group(2))), home) < 0.15
