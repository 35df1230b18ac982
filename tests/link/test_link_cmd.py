"""`floorpilot drive` and `floorpilot board`, invoked in process."""

from __future__ import annotations

import threading
import time

import numpy as np
import typer
from typer.testing import CliRunner

from floorpilot.cli.link_cmd import board_app, drive_app
from floorpilot.link import RobotLink, SerialTransport
from floorpilot.navigation.commands import Move, Rotate

runner = CliRunner()
SIM = "sim://?speedup=50"


def test_drive_sim_prints_acceptance_and_completion_of_each_command():
    result = runner.invoke(drive_app, ["--robot", SIM, "move 0.5", "rotate -90", "pan 30", "stop"])
    assert result.exit_code == 0, result.output
    out = result.output
    assert out.startswith(f"link up to {SIM}: board session ")
    for i, text in enumerate(["move 0.5 m", "rotate -90°", "pan 30°", "stop"]):
        assert f"#{i} {text}: sent" in out
        assert f"#{i} {text}: accepted" in out
        assert f"#{i} {text}: done in " in out
    assert out.index("#0 move 0.5 m: done") < out.index("#1 rotate -90°: done")
    assert "last command done (#3)" in out
    assert "all done: 4 done, 0 failed" in out


def test_drive_refuses_a_bad_command_with_one_line():
    for words, message in [
        (["fly 3"], "error: 'fly 3': expected move M | rotate DEG | pan DEG | stop"),
        (["move 0.1", "rotate 270"], "error: rotate 270°: allowed |angle| ≤ 180°"),
        (["move x"], "error: move: 'x' is not a number"),
    ]:
        result = runner.invoke(drive_app, ["--robot", SIM, *words])
        assert result.exit_code == 2
        assert result.output.strip() == message


def test_drive_reports_failures_with_their_reason():
    result = runner.invoke(drive_app, ["--robot", "sim://", "move 2", "estop"])
    assert result.exit_code == 1, result.output
    assert "estop 1: sent" in result.output
    assert "estop 1: acknowledged, robot stopped" in result.output
    assert "#0 move 2 m: failed (aborted_estop)" in result.output


def test_drive_prompt_reads_commands_until_quit():
    result = runner.invoke(
        drive_app, ["--robot", SIM], input="move 0.2\n\nwobble\nrotate 45\nquit\n"
    )
    assert result.exit_code == 0, result.output
    out = result.output
    assert "error: 'wobble': expected move M | rotate DEG | pan DEG | stop" in out
    assert "#0 move 0.2 m: done in" in out
    assert "#1 rotate 45°: done in" in out


def test_drive_fails_when_nobody_answers_on_a_loopback_port():
    # loop:// echoes the PC's own frames: they are not a board's, so nobody answers
    result = runner.invoke(drive_app, ["--robot", "loop://", "--connect-timeout-s", "0.5", "stop"])
    assert result.exit_code == 2
    assert result.output.strip() == "error: robot at loop:// did not answer within 0.5 s"
    result = runner.invoke(drive_app, ["--robot", "/dev/floorpilot-none", "stop"])
    assert result.exit_code == 2
    assert "cannot open" in result.output


def test_board_refuses_bad_options_with_one_line():
    result = runner.invoke(board_app, ["--port", "/dev/floorpilot-none"])
    assert result.exit_code == 2
    assert result.output.startswith("error: /dev/floorpilot-none:")
    result = runner.invoke(board_app, ["--port", "loop://", "--watchdog-s", "0"])
    assert result.exit_code == 2
    assert result.output.strip() == "error: --watchdog-s: 0.0 must be a positive number of seconds"


def test_board_cli_runs_a_print_driver_and_logs_json_lines(socat_pair, tmp_path):
    pc_a, board_b = socat_pair()
    log = tmp_path / "board.jsonl"
    outcome: dict[str, object] = {}

    def pc() -> None:
        link = RobotLink(SerialTransport(pc_a), rng=np.random.default_rng(0))
        try:
            outcome["connected"] = link.wait_connected(5.0)
            link.submit(Move(0.1))
            link.submit(Rotate(0.5))
            outcome["idle"] = link.wait_idle(5.0)
        finally:
            link.close()

    thread = threading.Thread(target=pc)
    thread.start()
    started = time.monotonic()
    result = runner.invoke(
        board_app,
        ["--port", board_b, "--log", str(log), "--speedup", "10", "--duration-s", "2.5"],
    )
    thread.join(10.0)
    assert result.exit_code == 0, result.output
    assert outcome == {"connected": True, "idle": True}
    assert 2.4 < time.monotonic() - started < 8.0
    out = result.output
    assert "watchdog 0.5 s, print driver, log" in out
    assert "motors: left +0.250 m/s right +0.250 m/s for 0.040 s" in out
    assert "#0 move 0.1 m: done" in out
    assert "#1 rotate 28.65°: done" in out
    assert "board stopped: 2 commands executed" in out
    assert len(log.read_text().splitlines()) == 2


def test_apps_register_as_floorpilot_sub_commands():
    app = typer.Typer()
    app.add_typer(board_app, name="board")
    app.add_typer(drive_app, name="drive")

    @app.command()
    def other() -> None:  # a second command, as in the real `floorpilot` app
        pass

    result = runner.invoke(app, ["drive", "--robot", SIM, "stop"])
    assert result.exit_code == 0
    assert "#0 stop: done" in result.output
    result = runner.invoke(app, ["board", "--help"])
    assert result.exit_code == 0
    assert "--watchdog-s" in result.output


def test_drive_accepts_bare_words():
    from floorpilot.cli.link_cmd import _group_words

    assert _group_words(["move", "0.5", "rotate", "-90", "stop", "pan 30", "estop"]) == [
        "move 0.5",
        "rotate -90",
        "stop",
        "pan 30",
        "estop",
    ]
