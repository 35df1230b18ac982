"""Shared pieces of the link tests: a hang guard, a deterministic rig, socat pty pairs."""

from __future__ import annotations

import faulthandler
import re
import shutil
import subprocess
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field

import numpy as np
import pytest

from floorpilot.config import RobotConfig
from floorpilot.link import (
    BoardConfig,
    BoardRuntime,
    CommandResult,
    ExecutionRecord,
    FaultSpec,
    FaultyChannel,
    Finished,
    LinkEvent,
    LinkSimulation,
    Sender,
    SenderConfig,
    SimDriver,
)
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose


def _terminal_fd(config: pytest.Config) -> int:
    """The terminal's stderr, past pytest's fd capture (which would swallow a dump)."""
    capman = config.pluginmanager.getplugin("capturemanager")
    try:
        return int(capman._global_capturing.err.targetfd_save)
    except (AttributeError, TypeError, ValueError):
        return 2


@pytest.fixture(autouse=True)
def _hang_guard(request: pytest.FixtureRequest) -> Iterator[None]:
    """No link test may hang: dump every thread's stack and exit after 120 s."""
    faulthandler.dump_traceback_later(120, exit=True, file=_terminal_fd(request.config))
    yield
    faulthandler.cancel_dump_traceback_later()


@dataclass
class Rig:
    """A sender and a board on a simulated robot, over two faulty channels, in sim time."""

    sim: LinkSimulation
    robot: SimRobot
    records: list[ExecutionRecord] = field(default_factory=list)
    events: list[LinkEvent] = field(default_factory=list)

    @property
    def sender(self) -> Sender:
        assert isinstance(self.sim.pc, Sender)
        return self.sim.pc

    @property
    def board(self) -> BoardRuntime:
        assert isinstance(self.sim.board, BoardRuntime)
        return self.sim.board

    def results(self) -> list[CommandResult]:
        return [e.result for e in self.events if isinstance(e, Finished)]

    def collect(self, sim: LinkSimulation) -> None:
        self.events += self.sender.take_events()

    def new_board(self, seed: int, config: BoardConfig | None = None) -> BoardRuntime:
        """A board restart: new session, empty queue; the robot (and its motors) stays."""
        driver = SimDriver(self.robot)
        board = BoardRuntime(
            driver,
            np.random.default_rng([seed, 7]),
            config=config,
            on_record=self.records.append,
            start_s=self.sim.now_s,
        )
        self.sim.board = board
        return board

    def new_sender(self, seed: int, config: SenderConfig | None = None) -> Sender:
        """A PC restart: new session, new queue."""
        self.sim.pc = Sender(
            np.random.default_rng([seed, 8]), config=config, start_s=self.sim.now_s
        )
        return self.sim.pc

    def connect(self, timeout_s: float = 5.0) -> None:
        from floorpilot.link import LinkState

        assert self.sim.run_until(lambda: self.sender.state is LinkState.UP, timeout_s=timeout_s)


@pytest.fixture
def make_rig() -> Callable[..., Rig]:
    """Build a `Rig`: faults per direction, seeds, sender and board configuration."""

    def make(
        up: FaultSpec | None = None,
        down: FaultSpec | None = None,
        *,
        seed: int = 0,
        sender: SenderConfig | None = None,
        board: BoardConfig | None = None,
        robot: RobotConfig | None = None,
    ) -> Rig:
        robot_cfg = robot or RobotConfig()
        sim_robot = SimRobot(robot_cfg, Pose(0.0, 0.0, 0.0), np.random.default_rng([seed, 1]))
        up_ch = FaultyChannel(up or FaultSpec(), np.random.default_rng([seed, 2]))
        down_ch = FaultyChannel(down or FaultSpec(), np.random.default_rng([seed, 3]))
        pc = Sender(np.random.default_rng([seed, 4]), config=sender)
        records: list[ExecutionRecord] = []
        board_rt = BoardRuntime(
            SimDriver(sim_robot),
            np.random.default_rng([seed, 5]),
            config=board,
            on_record=records.append,
        )
        rig = Rig(LinkSimulation(pc, board_rt, up_ch, down_ch), sim_robot, records)
        rig.sim.after_step = rig.collect
        return rig

    return make


# ---- real serial devices -------------------------------------------------------------------
_PTY = re.compile(r"PTY is (\S+)")


@pytest.fixture
def socat_pair() -> Iterator[Callable[[], tuple[str, str]]]:
    """Start `socat` pty pairs (skip when socat is missing); each call gives two linked paths."""
    if shutil.which("socat") is None:
        pytest.skip("socat is not installed (apt-get install socat): no OS serial device pair")
    procs: list[subprocess.Popen[str]] = []

    def start() -> tuple[str, str]:
        proc = subprocess.Popen(
            ["socat", "-d", "-d", "pty,raw,echo=0", "pty,raw,echo=0"],
            stderr=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            text=True,
        )
        procs.append(proc)
        assert proc.stderr is not None
        paths: list[str] = []
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            line = proc.stderr.readline()
            if not line:
                break
            if m := _PTY.search(line):
                paths.append(m.group(1))
            if "starting data transfer loop" in line:
                break
        assert len(paths) == 2, f"socat gave {paths}"
        return paths[0], paths[1]

    yield start
    for proc in procs:
        proc.terminate()
        try:
            proc.wait(5.0)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(5.0)
        if proc.stderr is not None:
            proc.stderr.close()
