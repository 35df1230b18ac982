"""The link over real OS serial devices: socat pty pairs, a lossy proxy, the board process."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
from typer.testing import CliRunner

from floorpilot.cli.link_cmd import drive_app
from floorpilot.config import RobotConfig
from floorpilot.link import (
    BoardRuntime,
    ExecutionRecord,
    FaultSpec,
    FaultyChannel,
    LinkThread,
    ResultCode,
    RobotLink,
    SenderConfig,
    SerialTransport,
    SimDriver,
    Ticket,
)
from floorpilot.link import protocol as wire
from floorpilot.navigation.commands import Move, Pan, Rotate
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose

REPO = Path(__file__).resolve().parents[2]


class LossyProxy:
    """Copy bytes between two pty devices through a `FaultyChannel` each way, in real time."""

    def __init__(self, pc_path: str, board_path: str, up: FaultyChannel, down: FaultyChannel):
        flags = os.O_RDWR | os.O_NOCTTY | os.O_NONBLOCK
        self.fa, self.fb = os.open(pc_path, flags), os.open(board_path, flags)
        self.up, self.down = up, down
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="lossy-proxy", daemon=True)
        self._thread.start()

    @staticmethod
    def _write(fd: int, data: bytes) -> None:
        while data:
            try:
                data = data[os.write(fd, data) :]
            except BlockingIOError:
                time.sleep(0.001)

    def _run(self) -> None:
        while not self._stop.is_set():
            now = time.monotonic()
            wait = min(self.up.next_arrival_s(), self.down.next_arrival_s(), now + 0.01) - now
            ready, _, _ = select.select([self.fa, self.fb], [], [], max(wait, 0.0))
            now = time.monotonic()
            if self.fa in ready:
                self.up.send(os.read(self.fa, 4096), now)
            if self.fb in ready:
                self.down.send(os.read(self.fb, 4096), now)
            self._write(self.fb, self.up.receive(now))
            self._write(self.fa, self.down.receive(now))

    def close(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        os.close(self.fa)
        os.close(self.fb)


def _board_thread(
    transport: SerialTransport, records: list[ExecutionRecord]
) -> LinkThread[BoardRuntime]:
    robot = SimRobot(RobotConfig(), Pose(0.0, 0.0), np.random.default_rng(0))
    board = BoardRuntime(
        SimDriver(robot, speedup=1000.0),
        np.random.default_rng(1),
        on_record=records.append,
        start_s=time.monotonic(),
    )
    return LinkThread(board, transport, name="pty-board").start()


def _command(i: int):
    return (Move(0.001 * (i % 5 + 1)), Rotate(0.01 * (i % 3)), Pan(0.02 * (i % 4)))[i % 3]


def test_commands_over_a_lossy_serial_proxy_exactly_once_in_order(socat_pair):
    pc_a, proxy_a = socat_pair()
    proxy_b, board_b = socat_pair()
    faults = FaultSpec(drop=0.10, duplicate=0.05, corrupt=0.05, reorder=0.05, latency_s=0.001)
    proxy = LossyProxy(
        proxy_a,
        proxy_b,
        FaultyChannel(faults, np.random.default_rng(10)),
        FaultyChannel(faults, np.random.default_rng(11)),
    )
    records: list[ExecutionRecord] = []
    board_port = SerialTransport(board_b)
    board = _board_thread(board_port, records)
    n = 300
    config = SenderConfig(queue_capacity=n)
    link = RobotLink(SerialTransport(pc_a), rng=np.random.default_rng(3), config=config)
    try:
        assert link.wait_connected(10.0)
        started = time.monotonic()
        tickets = [link.submit(_command(i)) for i in range(n)]
        assert all(isinstance(t, Ticket) for t in tickets)
        assert link.wait_idle(45.0), link.health()
        took = time.monotonic() - started
        results = [link.wait_result(t.ticket, 0.0) for t in tickets]
        assert [r.code for r in results if r is not None] == [ResultCode.DONE] * n
        assert [r.seq for r in records] == list(range(n))
        on_wire = [wire.command_from_wire(*wire.command_to_wire(_command(i))) for i in range(n)]
        assert [r.command for r in records] == on_wire
        h, up, down = link.health(), proxy.up.stats(), proxy.down.stats()
        assert up.dropped
        assert down.dropped
        assert up.corrupted
        assert down.corrupted
        print(
            f"\npty + lossy proxy: {n} commands in {took:.2f} s ({n / took:.0f} commands/s), "
            f"srtt {h.rtt_smoothed_s * 1000:.1f} ms, retransmissions {h.retransmissions}, "
            f"result queries {h.result_queries}, bad frames PC {h.frames_bad} / board "
            f"{h.board_rx_bad}, dropped {up.dropped} + {down.dropped} of "
            f"{up.frames_in} + {down.frames_in} frames, link downs {h.link_downs}"
        )
    finally:
        link.close()
        board.close()
        board_port.close()
        proxy.close()


def test_board_process_and_drive_cli_over_a_pty_pair(socat_pair, tmp_path):
    pc_a, board_b = socat_pair()
    log = tmp_path / "board.jsonl"
    args = ["--port", board_b, "--sim", "--log", str(log), "--speedup", "20", "--duration-s", "60"]
    proc = subprocess.Popen(
        [sys.executable, "-m", "floorpilot.link", *args],
        cwd=REPO,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
    )
    try:
        assert proc.stdout is not None
        banner = proc.stdout.readline()
        assert banner.startswith(f"board on {board_b}: session "), banner
        result = CliRunner().invoke(
            drive_app, ["--robot", pc_a, "move 0.5", "rotate -90", "pan 30", "stop"]
        )
        assert result.exit_code == 0, result.output
        out = result.output
        for i, text in enumerate(["move 0.5 m", "rotate -90°", "pan 30°", "stop"]):
            assert f"#{i} {text}: accepted" in out
            assert f"#{i} {text}: done in" in out
        assert "all done: 4 done, 0 failed" in out
    finally:
        proc.send_signal(signal.SIGINT)
        rest, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, rest
    assert "board stopped: 4 commands executed" in rest
    lines = [json.loads(line) for line in log.read_text().splitlines()]
    assert [(x["seq"], x["command"]["type"], x["result"]) for x in lines] == [
        (0, "move", "done"),
        (1, "rotate", "done"),
        (2, "pan", "done"),
        (3, "stop", "done"),
    ]
    assert lines[0]["command"]["distance_m"] == 0.5
    assert "time" in lines[0]
