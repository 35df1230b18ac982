"""CLI: `floorpilot detect` on images, folders and a video file as a live source."""

from __future__ import annotations

import json
from pathlib import Path

import cv2
import numpy as np
from typer.testing import CliRunner

from floorpilot.cli import app

runner = CliRunner()
GOLDEN = Path(__file__).resolve().parents[1] / "sim" / "golden"


def test_detect_json_lines_and_overlays(tmp_path: Path):
    out = tmp_path / "ov"
    result = runner.invoke(
        app, ["detect", str(GOLDEN), "--json", "--overlay", str(out), "--route", "black"]
    )
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.output.splitlines() if line.startswith("{")]
    assert len(lines) == len(list(GOLDEN.glob("*.jpg")))
    clean = next(d for d in lines if d["image"] == str(GOLDEN / "clean_full.jpg"))
    assert clean["schema"] == "floorpilot.detections/1"
    assert clean["target"] is not None
    assert {p["kind"] for p in clean["patterns"]} >= {"home", "path"}
    assert cv2.imread(str(out / "clean_full.jpg")) is not None


def test_detect_table_and_errors(tmp_path: Path):
    result = runner.invoke(app, ["detect", str(GOLDEN / "clean_full.jpg")])
    assert result.exit_code == 0
    assert "home" in result.output
    bad = tmp_path / "bad.jpg"
    bad.write_bytes(b"not a jpeg")
    result = runner.invoke(app, ["detect", str(bad)])
    assert result.exit_code == 1
    assert "not a readable image" in result.stderr
    result = runner.invoke(app, ["detect"])
    assert result.exit_code == 2
    result = runner.invoke(app, ["detect", str(bad), "--route", "pink"])
    assert result.exit_code == 2
    assert "'pink' is not configured" in result.output


def test_detect_camera_source_from_a_video_file(tmp_path: Path):
    video = tmp_path / "v.mp4"
    frame = cv2.imread(str(GOLDEN / "clean_full.jpg"))
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 10, (640, 480))
    for _ in range(5):
        writer.write(frame)
    writer.release()
    result = runner.invoke(app, ["detect", "--camera", str(video), "--json", "--frames", "3"])
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.output.splitlines() if line.startswith("{")]
    assert len(lines) == 3
    assert lines[0]["patterns"]
    result = runner.invoke(app, ["detect", "--camera", str(tmp_path / "missing.mp4")])
    assert result.exit_code == 2


def test_detect_searches_every_readable_image_and_says_which_were_not(tmp_path: Path):
    bad = tmp_path / "bad.png"
    bad.write_bytes(b"not a png")
    empty = tmp_path / "empty"
    empty.mkdir()
    missing = tmp_path / "missing.jpg"
    good = GOLDEN / "clean_full.jpg"
    args = ["detect", str(bad), str(missing), str(empty), str(good), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 1
    (line,) = result.stdout.splitlines()  # stdout: the readable image's result alone
    assert json.loads(line)["image"] == str(good)
    assert json.loads(line)["patterns"]
    said = result.stderr.splitlines()
    assert said == [
        f"{bad}: not a readable image",
        f"{missing}: no such file or folder",
        f"{empty}: no images (.bmp, .jpeg, .jpg, .png, .tif, .tiff, .webp) in this folder",
    ]
    assert runner.invoke(app, ["detect", str(good), "--json"]).exit_code == 0


def test_detect_json_names_each_image_by_its_path(tmp_path: Path):
    frame = cv2.imread(str(GOLDEN / "clean_full.jpg"))
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        cv2.imwrite(str(tmp_path / folder / "x.png"), frame)
    args = ["detect", str(tmp_path / "a"), str(tmp_path / "b" / "x.png"), "--json"]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    names = [json.loads(line)["image"] for line in result.stdout.splitlines()]
    assert names == [str(tmp_path / "a" / "x.png"), str(tmp_path / "b" / "x.png")]


def _video(path: Path, frames: list[np.ndarray]) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), 10, (640, 480))
    for f in frames:
        writer.write(f)
    writer.release()
    return path


def test_a_live_overlay_is_the_latest_frame_unless_every_one_is_kept(tmp_path: Path):
    good = cv2.imread(str(GOLDEN / "clean_full.jpg"))
    dark = np.zeros_like(good)
    video = _video(tmp_path / "v.mp4", [good, good, dark])
    live = tmp_path / "live"
    args = ["detect", "--camera", str(video), "--json", "--overlay", str(live)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0, result.output
    lines = [json.loads(line) for line in result.stdout.splitlines()]  # JSON alone
    assert [d["issue"] for d in lines] == [None, None, "too_dark"]
    assert "stream ended" in result.stderr
    assert sorted(p.name for p in live.iterdir()) == ["live.jpg"]  # no frame files, no parts
    shown = cv2.imread(str(live / "live.jpg"))
    assert shown is not None
    assert float(shown.mean()) < 10  # the dark frame, not the last good one
    kept = tmp_path / "kept"
    result = runner.invoke(app, [*args[:-1], str(kept), "--keep-frames"])
    assert result.exit_code == 0, result.output
    names = sorted(p.name for p in kept.iterdir())
    assert names == ["frame000000.jpg", "frame000001.jpg", "frame000002.jpg", "live.jpg"]


def test_an_overlay_folder_that_cannot_be_made_is_a_clear_error(tmp_path: Path):
    taken = tmp_path / "file"
    taken.write_text("not a folder")
    result = runner.invoke(app, ["detect", str(GOLDEN / "clean_full.jpg"), "--overlay", str(taken)])
    assert result.exit_code == 2
    assert "--overlay" in result.stderr


def test_overlays_of_images_with_one_name_do_not_overwrite_each_other(tmp_path: Path):
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "view.jpg").write_bytes((GOLDEN / "clean_full.jpg").read_bytes())
    out = tmp_path / "out"
    args = ["detect", str(tmp_path / "a"), str(tmp_path / "b"), "--overlay", str(out)]
    assert runner.invoke(app, args).exit_code == 0
    assert sorted(p.name for p in out.iterdir()) == ["view-2.jpg", "view.jpg"]


def test_an_overlay_that_cannot_be_written_is_said_and_the_status_is_1(tmp_path, monkeypatch):
    import floorpilot.cli.detect_cmd as detect_cmd

    def full_disk(path: Path, data: bytes) -> None:
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(detect_cmd, "_write_atomically", full_disk)
    out = tmp_path / "out"
    good = str(GOLDEN / "clean_full.jpg")
    result = runner.invoke(app, ["detect", good, good, "--json", "--overlay", str(out)])
    assert result.exit_code == 1
    assert len(result.stdout.splitlines()) == 2  # both searched
    assert result.stderr.count("No space left on device") == 2
    frame = cv2.imread(good)
    video = _video(tmp_path / "v.mp4", [frame] * 4)
    args = ["detect", "--camera", str(video), "--json", "--overlay", str(out)]
    result = runner.invoke(app, args)
    assert result.exit_code == 0  # a live run goes on
    assert result.stderr.count("No space left on device") == 1  # said once, not per frame
    assert str(out / "live.jpg") in result.stderr


def test_keep_frames_asks_for_a_camera_and_an_overlay():
    good = str(GOLDEN / "clean_full.jpg")
    result = runner.invoke(app, ["detect", good, "--keep-frames"])
    assert result.exit_code == 2
    assert "--keep-frames" in result.stderr
