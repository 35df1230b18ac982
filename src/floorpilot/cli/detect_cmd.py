"""`floorpilot detect`: find patterns in images, folders or a live camera."""

from __future__ import annotations

import json
import math
import os
from collections.abc import Iterator
from pathlib import Path
from typing import Annotated, Any

import cv2
import typer
from rich.table import Table

from floorpilot.cli.common import (
    ConfigOpt,
    SetOpt,
    console,
    err_console,
    fail,
    load_cli_config,
)
from floorpilot.config import Config
from floorpilot.geometry.measures import Travel
from floorpilot.io import FrameStatus, SourceEvent, SourceSpecError, open_source
from floorpilot.vision import FrameIssue, FrameResult, detect
from floorpilot.vision.overlay import draw_overlay

_IMAGE_SUFFIXES = {".png", ".jpg", ".jpeg", ".bmp", ".tif", ".tiff", ".webp"}


def _images(paths: list[Path]) -> Iterator[Path | str]:
    """Each image to search, in order, or a line saying why an argument gives none."""
    for p in paths:
        if p.is_dir():
            try:
                found = sorted(q for q in p.iterdir() if q.suffix.lower() in _IMAGE_SUFFIXES)
            except OSError as exc:  # no permission to list it, ...
                yield f"{p}: {exc.strerror or exc}"
                continue
            if not found:
                yield f"{p}: no images ({', '.join(sorted(_IMAGE_SUFFIXES))}) in this folder"
            yield from found
        elif not p.exists():
            yield f"{p}: no such file or folder"
        else:
            yield p


def _report(result: FrameResult, route: str | None, travel: Travel) -> None:
    name = result.image or "frame"
    if result.issue is not FrameIssue.NONE:
        console.print(f"{name}: no search ({result.issue.value})", markup=False)
        return
    target = result.target(route, travel) if route else None
    table = Table(title=f"{name}: {len(result.patterns)} pattern(s), {result.time_ms:.2f} ms")
    for col in (
        "#",
        "kind",
        "colour",
        "dir",
        "x m",
        "y m",
        "D_L m",
        "A_L°",
        "θ_R°",
        "turn°",
        "score",
    ):
        table.add_column(
            col, justify="left" if col in ("kind", "colour", "dir") else "right", no_wrap=True
        )
    for i, p in enumerate(result.patterns):

        def deg(a: float | None) -> str:
            return "—" if a is None else f"{math.degrees(a):+.1f}"

        mark = "→" if i == target else ""
        table.add_row(
            f"{mark}{i}",
            p.kind.value,
            p.colour,
            p.direction.value[:3] if p.direction else "—",
            f"{p.position_m[0]:.2f}",
            f"{p.position_m[1]:.2f}",
            f"{p.d_l_m:.2f}",
            deg(p.a_l_rad),
            deg(p.theta_r_rad),
            deg(p.turn_rad),
            f"{p.score:.2f}",
        )
    console.print(table)


def _emit(
    frame: Any,
    result: FrameResult,
    cfg: Config,
    *,
    as_json: bool,
    overlay: Path | None,
    names: tuple[str, ...],
    route: str | None,
    travel: Travel,
) -> str | None:
    """Print the frame's result, and write its overlay as each of `names` in `overlay`;
    why, when an overlay could not be written."""
    if as_json:
        typer.echo(json.dumps(result.to_dict(route, travel)))
    else:
        _report(result, route, travel)
    searched = result.issue is FrameIssue.NONE
    # a dark or washed-out frame is still shown (no patterns on it, the status saying why):
    # a live view must not freeze on the last good frame
    shown = searched or result.issue in (FrameIssue.TOO_DARK, FrameIssue.TOO_BRIGHT)
    if overlay is None or frame is None or not shown or not names:
        return None
    target = result.target(route, travel) if route and searched else None
    ok, jpeg = cv2.imencode(".jpg", draw_overlay(frame, result, cfg, target=target))
    if not ok:
        return f"--overlay: {overlay / names[0]}: JPEG encoding failed"
    for name in names:
        try:
            _write_atomically(overlay / name, jpeg.tobytes())
        except OSError as exc:
            return f"--overlay: {overlay / name}: {exc.strerror or exc}"
    return None


def _unused(stem: str, used: set[str]) -> str:
    """`stem`.jpg, or `stem`-2.jpg, -3, ... where an earlier image took it; noted in `used`."""
    name, k = f"{stem}.jpg", 1
    while name in used:
        k += 1
        name = f"{stem}-{k}.jpg"
    used.add(name)
    return name


def _write_atomically(path: Path, data: bytes) -> None:
    """Replace `path` with `data` in one step: a viewer polling it never reads half a file."""
    tmp = path.with_name(f".{path.name}.part")
    try:
        tmp.write_bytes(data)
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)  # no half-written part left behind
        raise


def detect_command(
    images: Annotated[
        list[Path] | None, typer.Argument(help="Images or folders of images.")
    ] = None,
    config: ConfigOpt = None,
    sets: SetOpt = None,
    as_json: Annotated[bool, typer.Option("--json", help="One JSON line per frame.")] = False,
    overlay: Annotated[
        Path | None,
        typer.Option(help="Write annotated frames here (with --camera: the latest as live.jpg)."),
    ] = None,
    keep_frames: Annotated[
        bool,
        typer.Option(
            "--keep-frames",
            help="With --camera and --overlay: keep every annotated frame as well.",
        ),
    ] = False,
    camera: Annotated[
        str | None,
        typer.Option(
            help="Live source: a camera index (0) or a stream URL (http://HOST/video.cgi)."
        ),
    ] = None,
    frames: Annotated[
        int,
        typer.Option(help="With --camera: frames to process (0: until the stream ends or Ctrl-C)."),
    ] = 0,
    route: Annotated[str | None, typer.Option(help="Route colour for the target choice.")] = None,
    travel: Annotated[
        Travel, typer.Option(help="Travel direction for the target.")
    ] = Travel.OUTBOUND,
    track: Annotated[bool, typer.Option(help="Track between consecutive frames.")] = True,
) -> None:
    """Find floor patterns and print what was found (a table, or JSON lines).

    An argument that gives no readable image (or whose overlay cannot be written) is said
    on stderr and the rest are searched; the exit status is then 1."""
    cfg = load_cli_config(config, sets)
    if keep_frames and (camera is None or overlay is None):
        fail("--keep-frames: keeps the frames of --camera written to --overlay; give both")
    if route is not None and route not in cfg.patterns.colours:
        fail(f"--route: {route!r} is not configured; allowed: {', '.join(cfg.patterns.colours)}")
    if overlay is not None:
        try:
            overlay.mkdir(parents=True, exist_ok=True)
        except OSError as exc:  # a file of that name, no permission, ...
            fail(f"--overlay: {overlay}: {exc.strerror or exc}")
    if camera is not None:
        _live(
            camera,
            cfg,
            frames=frames,
            as_json=as_json,
            overlay=overlay,
            keep_frames=keep_frames,
            route=route,
            travel=travel,
            track=track,
        )
        return
    if not images:
        fail("give images or folders to search, or --camera SOURCE")
    previous, failed = None, 0
    written: set[str] = set()  # overlay names used: x.png and x.jpg, or a/x and b/x, differ
    for path in _images(images):
        frame = None if isinstance(path, str) else cv2.imread(str(path), cv2.IMREAD_COLOR)
        if isinstance(path, str) or frame is None:  # on stderr: stdout holds results alone
            failed += 1
            why = path if isinstance(path, str) else f"{path}: not a readable image"
            err_console.print(why, markup=False, soft_wrap=True)
            continue
        # the path as given or found (shots/a.jpg): a/x.jpg and b/x.jpg stay apart
        result = detect(frame, cfg, previous=previous if track else None, image=str(path))
        unwritten = _emit(
            frame,
            result,
            cfg,
            as_json=as_json,
            overlay=overlay,
            names=(_unused(path.stem, written),),
            route=route,
            travel=travel,
        )
        if unwritten is not None:
            failed += 1
            err_console.print(unwritten, markup=False, soft_wrap=True)
        previous = result
    if failed:  # every other image was searched; the status says some could not be
        raise typer.Exit(1)


def _live(
    source: str,
    cfg: Config,
    *,
    frames: int,
    as_json: bool,
    overlay: Path | None,
    keep_frames: bool,
    route: str | None,
    travel: Travel,
    track: bool,
) -> None:
    """Detect on a live source; reconnects are reported once per change, the end stops.
    With `overlay`, the latest annotated frame is `live.jpg` there (replaced in one step),
    and with `keep_frames` every one is kept too. Camera and overlay news goes to stderr,
    so that standard output holds the results alone."""
    try:
        camera = open_source(source)
    except SourceSpecError as exc:
        fail(f"--camera: {exc}")
    previous, n, last_status = None, 0, None
    last_unwritten: str | None = None
    try:
        with camera:
            while frames <= 0 or n < frames:
                got = camera.read(timeout_s=1.0)
                if isinstance(got, SourceEvent):
                    if got.terminal:
                        if got.status is FrameStatus.ENDED:
                            err_console.print("stream ended", markup=False)
                            break
                        fail(f"--camera: {got.detail or got.status.value}")
                    if got.status is not last_status:
                        news = f"camera: {got.detail or got.status.value}"
                        err_console.print(news, markup=False, soft_wrap=True)
                        last_status = got.status
                    continue
                last_status = None
                name = got.label or f"frame{got.index}"
                result = detect(got.image, cfg, previous=previous if track else None, image=name)
                names = ("live.jpg",) + ((f"frame{got.index:06d}.jpg",) if keep_frames else ())
                unwritten = _emit(
                    got.image,
                    result,
                    cfg,
                    as_json=as_json,
                    overlay=overlay,
                    names=names,
                    route=route,
                    travel=travel,
                )
                if unwritten != last_unwritten:  # said once, not every frame
                    again = unwritten or "--overlay: writing again"
                    err_console.print(again, markup=False, soft_wrap=True)
                    last_unwritten = unwritten
                previous, n = result, n + 1
    except KeyboardInterrupt:
        pass
