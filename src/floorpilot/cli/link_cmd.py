"""`floorpilot board` (the reference robot board) and `floorpilot drive` (send commands).

Two typer apps, each one command (a callback, so `floorpilot board --port ...` needs no
sub-command name): `board_app` and `drive_app`. Register them with
``app.add_typer(link_cmd.board_app, name="board")`` and likewise ``drive_app``.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from floorpilot.cli.common import ConfigOpt, SetOpt, console, fail, load_cli_config
from floorpilot.config import Config, RobotConfig
from floorpilot.geometry.camera import CameraModel
from floorpilot.link.board import BoardRuntime
from floorpilot.link.client import RobotLink
from floorpilot.link.drivers import MotorDriver, PrintDriver, SimDriver
from floorpilot.link.log import JsonLinesLog, describe_command
from floorpilot.link.protocol import ResultCode
from floorpilot.link.runner import LinkThread
from floorpilot.link.transport import SerialTransport, TransportError
from floorpilot.link.values import (
    Accepted,
    AllDone,
    BoardConfig,
    BoardRestarted,
    EstopAcknowledged,
    ExecutionRecord,
    Finished,
    LinkEvent,
    StateChanged,
    SubmitRefused,
)
from floorpilot.mission.simulated import ROBOT_MARGIN_M, home_start_pose
from floorpilot.navigation.commands import Command, CommandError, check_command, parse_command
from floorpilot.sim.ipcam import SimCameraServer
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.robot import SimRobot
from floorpilot.sim.site import Pose, SiteError, load_site

__all__ = ["board_app", "drive_app"]

board_app = typer.Typer(
    help="Run the reference robot board on a serial port.",
    add_completion=False,
    subcommand_metavar="",
)
drive_app = typer.Typer(
    help="Send commands to a robot and report each one's acceptance and completion.",
    add_completion=False,
    subcommand_metavar="",
)


def _say(text: str) -> None:
    console.print(text, markup=False, highlight=False, soft_wrap=True)


# ---- board ---------------------------------------------------------------------------------
@board_app.callback(invoke_without_command=True)
def board(
    port: Annotated[str, typer.Option("--port", help="Serial device or pyserial URL.")],
    sim: Annotated[
        bool, typer.Option("--sim", help="Execute on the simulated robot (default: print).")
    ] = False,
    log: Annotated[
        Path | None,
        typer.Option("--log", help="Append one JSON line per executed command.", dir_okay=False),
    ] = None,
    watchdog_s: Annotated[
        float | None, typer.Option("--watchdog-s", help="Hold the motors after this silence, s.")
    ] = None,
    baud: Annotated[int, typer.Option("--baud", help="Serial speed, bit/s.")] = 115200,
    speedup: Annotated[float, typer.Option(help="Commands take their time / this.")] = 1.0,
    seed: Annotated[int, typer.Option(help="Seed of the simulated robot's errors.")] = 0,
    duration_s: Annotated[
        float | None, typer.Option("--duration-s", help="Stop after this long (default: Ctrl-C).")
    ] = None,
    site_file: Annotated[
        Path | None,
        typer.Option("--site", help="--sim: start on this site's Home, inside its bounds."),
    ] = None,
    route: Annotated[
        str | None, typer.Option(help="--site: the route whose Home to start on.")
    ] = None,
    camera_port: Annotated[
        int | None,
        typer.Option(
            "--camera-port",
            help="--site: serve the simulated camera as MJPEG on http://127.0.0.1:PORT/video.cgi "
            "(0: any free port).",
        ),
    ] = None,
    lux: Annotated[float | None, typer.Option(help="--camera-port: light level, lux.")] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Listen on PORT, execute commands in order, hold the motors when the PC goes silent."""
    cfg = load_cli_config(config, sets)
    robot = cfg.robot
    watchdog = robot.watchdog_s if watchdog_s is None else watchdog_s
    for name, value in (("--watchdog-s", watchdog), ("--speedup", speedup)):
        if not (math.isfinite(value) and value > 0):
            fail(f"{name}: {value!r} must be a positive number of seconds")
    if port.startswith("sim:"):
        fail(f"--port {port}: the board runs on a serial port; use `drive --robot sim://`")
    try:
        transport = SerialTransport(port, baudrate=baud)
    except TransportError as exc:
        fail(str(exc))
    if (site_file is not None or camera_port is not None) and not sim:
        fail("--site and --camera-port need --sim (a simulated robot to place and to film)")
    if camera_port is not None and site_file is None:
        fail("--camera-port needs --site: the camera films the site's floor")
    driver: MotorDriver
    sim_robot: SimRobot | None = None
    camera: SimCameraServer | None = None
    if sim:
        sim_robot, camera = _simulated(cfg, seed, site_file, route, camera_port, lux)
        driver = SimDriver(sim_robot, speedup=speedup)
    else:
        driver = PrintDriver(robot, out=_say, speedup=speedup)
    log_file = JsonLinesLog(log) if log is not None else None

    def on_record(record: ExecutionRecord) -> None:
        if log_file is not None:
            log_file(record)
        took = record.finished_s - record.started_s
        _say(
            f"#{record.seq} {describe_command(record.command)}: "
            f"{record.result.name.lower()} ({took:.3f} s)"
        )

    runtime = BoardRuntime(
        driver,
        np.random.default_rng(),  # OS-seeded: a restarted board must have a new session id
        config=BoardConfig(watchdog_s=watchdog),
        on_record=on_record,
        start_s=time.monotonic(),
    )
    thread = LinkThread(runtime, transport, name="floorpilot-board").start()
    what = "simulated robot" if sim else "print driver"
    _say(
        f"board on {port}: session {runtime.board_session:08x}, watchdog {watchdog:g} s, "
        f"{what}" + (f", log {log}" if log else "")
    )
    if camera is not None:
        _say(f"camera on {camera.url} ({camera.lux:.0f} lx)")
    try:
        _serve(thread, transport, duration_s)
    finally:
        if camera is not None:
            camera.close()
    snap = runtime.snapshot()
    _say(
        f"board stopped: {snap.records} commands executed, {snap.watchdog_holds} watchdog "
        f"holds, {snap.estops} emergency stops, {snap.rx_bad} bad frames"
    )
    if sim_robot is not None:
        p = sim_robot.true_pose
        _say(
            f"simulated robot at x {p.x_m:.4f} m, y {p.y_m:.4f} m, heading "
            f"{math.degrees(p.heading_rad):.2f}°"
        )
    if log_file is not None:
        log_file.close()


def _simulated(
    cfg: Config,
    seed: int,
    site_file: Path | None,
    route: str | None,
    camera_port: int | None,
    lux: float | None,
) -> tuple[SimRobot, SimCameraServer | None]:
    """The board's simulated robot (on the site's Home when given) and its camera server."""
    if site_file is None:
        return SimRobot(cfg.robot, Pose(0.0, 0.0, 0.0), np.random.default_rng(seed)), None
    try:
        site = load_site(site_file)
        chosen = site.route(route) if route is not None else site.routes[0]
    except SiteError as exc:
        fail(str(exc))
    robot = SimRobot(
        cfg.robot,
        home_start_pose(chosen),
        np.random.default_rng(seed),
        bounds_m=site.size_m,
        margin_m=ROBOT_MARGIN_M,
    )
    if camera_port is None:
        return robot, None
    level = cfg.simulator.lux if lux is None else lux
    if not (math.isfinite(level) and level > 0):
        fail(f"--lux: {level!r} must be a positive number")
    renderer = Renderer(
        site, CameraModel.from_config(cfg.camera), options=RenderOptions.ip_camera()
    )
    try:
        server = SimCameraServer(
            renderer,
            robot.camera_pose,
            lux=level,
            rng=np.random.default_rng([seed, 2]),
            port=camera_port,
        )
    except OSError as exc:
        fail(f"--camera-port {camera_port}: {exc.strerror or exc}")
    return robot, server.start()


def _serve(
    thread: LinkThread[BoardRuntime], transport: SerialTransport, duration_s: float | None
) -> None:
    end_s = math.inf if duration_s is None else time.monotonic() + duration_s
    error: str | None = None

    def terminate(signum: int, frame: object) -> None:
        raise KeyboardInterrupt  # SIGTERM (a service manager, `kill`): stop as for Ctrl-C

    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, terminate)
    try:
        while (left := end_s - time.monotonic()) > 0:
            time.sleep(min(0.1, left))
            if thread.error != error:
                error = thread.error
                _say(f"board: transport {'ok again' if error is None else 'error: ' + error}")
    except KeyboardInterrupt:
        pass
    finally:
        thread.call(lambda b, now: b.driver.stop(now))  # leave the motors stopped
        thread.close()
        transport.close()


# ---- drive ---------------------------------------------------------------------------------
@drive_app.callback(invoke_without_command=True)
def drive(
    robot_url: Annotated[
        str, typer.Option("--robot", help="sim://, /dev/ttyUSB0, socket://host:port, loop://")
    ],
    commands: Annotated[
        list[str] | None,
        typer.Argument(
            help='Commands: "move M", "rotate DEG", "pan DEG", stop, estop. None: a prompt.',
            show_default=False,
        ),
    ] = None,
    baud: Annotated[int, typer.Option("--baud", help="Serial speed, bit/s.")] = 115200,
    connect_timeout_s: Annotated[
        float, typer.Option("--connect-timeout-s", help="Wait this long for the board.")
    ] = 5.0,
    timeout_s: Annotated[
        float, typer.Option("--timeout-s", help="Give up when nothing finishes for this long.")
    ] = 60.0,
    config: ConfigOpt = None,
    sets: SetOpt = None,
) -> None:
    """Send commands; print each one's acceptance and completion, or why it failed."""
    robot = load_cli_config(config, sets).robot
    words = _group_words(commands or [])
    planned = [_parse(text, robot) for text in words]  # bad command: one line, exit 2
    try:
        link = RobotLink.open(robot_url, baudrate=baud, robot=robot)
    except TransportError as exc:
        fail(str(exc))
    try:
        if not link.wait_connected(connect_timeout_s):
            fail(f"robot at {robot_url} did not answer within {connect_timeout_s:g} s")
        h = link.health()
        _say(f"link up to {robot_url}: board session {h.board_session:08x}")
        printer = _Printer(link)
        printer.start()
        if commands:
            for item in planned:
                _send(link, item)
        else:
            _prompt(link, robot)
        finished = link.wait_idle(timeout_s)
        printer.stop()
        if not finished:
            fail(f"gave up after {timeout_s:g} s: link {link.state.value}", code=1)
        h = link.health()
        rtt = f"{h.rtt_smoothed_s * 1000:.1f} ms" if h.rtt_smoothed_s is not None else "n/a"
        _say(
            f"all done: {h.done} done, {h.failed} failed; rtt {rtt}, "
            f"{h.retransmissions} retransmissions, {h.link_downs} link downs"
        )
        if printer.failed:
            raise typer.Exit(1)
    finally:
        link.close()


def _group_words(args: list[str]) -> list[str]:
    """Accept commands quoted ("move 0.5") or as bare words (move 0.5 rotate -90 stop)."""
    out: list[str] = []
    for arg in args:
        if out and out[-1].lower() in ("move", "rotate", "pan") and " " not in arg:
            out[-1] = f"{out[-1]} {arg}"
        else:
            out.append(arg)
    return out


def _parse(text: str, robot: RobotConfig) -> Command | str:
    if text.strip().lower() == "estop":
        return "estop"
    try:
        return check_command(parse_command(text), robot)
    except CommandError as exc:
        fail(str(exc))


def _send(link: RobotLink, item: Command | str) -> None:
    if item == "estop":
        _say(f"estop {link.emergency_stop()}: sent")
        return
    assert not isinstance(item, str)
    ticket = link.submit(item)
    if isinstance(ticket, SubmitRefused):
        _say(f"error: {describe_command(item)}: {ticket.reason.value} ({ticket.detail})")
    else:
        _say(f"#{ticket.ticket} {describe_command(item)}: sent")


def _prompt(link: RobotLink, robot: RobotConfig) -> None:
    interactive = sys.stdin.isatty()
    while True:
        if interactive:
            console.print("robot> ", end="", markup=False)
        line = sys.stdin.readline()
        if not line or line.strip().lower() in ("quit", "exit"):
            return
        if not line.strip():
            continue
        text = line.strip()
        if text.lower() == "estop":
            _send(link, "estop")
            continue
        try:
            _send(link, check_command(parse_command(text), robot))
        except CommandError as exc:
            _say(f"error: {exc}")


class _Printer:
    """Print link events from a thread of its own, so completions show while a prompt waits."""

    def __init__(self, link: RobotLink) -> None:
        self.link = link
        self.failed = False
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="floorpilot-drive-printer")

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(5.0)
        while (event := self.link.next_event(0.0)) is not None:
            self._print(event)

    def _run(self) -> None:
        while not self._stop.is_set():
            event = self.link.next_event(0.05)
            if event is not None:
                self._print(event)

    def _print(self, event: LinkEvent) -> None:
        if isinstance(event, Accepted):
            _say(f"#{event.ticket} {describe_command(event.command)}: accepted")
        elif isinstance(event, Finished):
            r = event.result
            what = f"#{r.ticket} {describe_command(r.command)}"
            if r.code is ResultCode.DONE:
                _say(f"{what}: done in {r.duration_s:.3f} s")
            else:
                self.failed = True
                _say(f"{what}: failed ({r.code.name.lower()})")
        elif isinstance(event, EstopAcknowledged):
            _say(f"estop {event.estop_id}: acknowledged, robot stopped")
        elif isinstance(event, StateChanged) and event.reason.value != "started":
            _say(f"link {event.state.value} ({event.reason.value})")
        elif isinstance(event, BoardRestarted):
            _say(f"board restarted (session {event.new_session:08x}); its queue was lost")
        elif isinstance(event, AllDone):
            _say(f"last command done (#{event.last_ticket})")
