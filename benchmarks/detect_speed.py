"""Detection speed: median ms per frame against OpenCV's ArUco detector, one thread.

    python benchmarks/detect_speed.py [--frames N] [--write-docs]

Renders N seeded frames (default 250) spread evenly over the ten conditions (clean and harsh
floor × five light classes) as scenes of five consecutive frames, the robot moving 2–5 cm
and turning up to 1° between frames (`benchmarks/_frames.py`). Into every frame one
4×4 ArUco marker (DICT_4X4_50, 80–120 px, white quiet zone, at a seeded place clear of the
pattern circles in view and ≥ 24 px from the edges, the same within a scene) is pasted, and
every detector below runs on exactly those frames:

* floorpilot, all configured colours (`detect(frame, config)`);
* floorpilot restricted to the route's colour (`colours=[route]`);
* floorpilot tracking: `previous=` the result of the scene's previous frame (the first frame
  of a scene is searched in full and only seeds the chain); the fraction of frames actually
  served by tracking (`FrameResult.tracked`) is reported;
* paper mode (`detector.mode: paper`);
* `cv2.aruco.ArucoDetector(...).detectMarkers` on the grey frame (the BGR→grey conversion is
  timed with it), and the fraction of frames in which it finds the pasted marker.

Frames are rendered at each size: the same scenes seen by a camera of that resolution with
the same horizontal field of view and square pixels (`_frames.detector_config`; a 16:9
camera sees a band of the 640×480 view), the marker scaled with the frame's height. floorpilot
mode searches frames taller than `detector.work_height_px` (480) reduced to it.
Ratio = ArUco ms / floorpilot ms (> 1: floorpilot is faster).
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from typing import Any

import cv2
import numpy as np
from _frames import (
    BenchFrame,
    FrameSpec,
    camera_for,
    command_line,
    detector_config,
    detector_version,
    load_frames,
    machine_line,
    md_row,
    pan_deg_of,
    write_doc_section,
)
from rich.console import Console
from rich.progress import Progress
from rich.table import Table

import floorpilot
from floorpilot.sim.truth import Visibility

SEQ_LEN = 5
SIZES = ((640, 480), (1280, 720), (1920, 1080))
GOAL_FULL_MS = 1.0
GOAL_TRACK_MS = 0.3
GOAL_RATIO = 2.0
MARKER_EDGE_PX = 24
METHODS = ("full", "route colour", "tracking", "paper", "ArUco")


@dataclass
class Timings:
    ms: dict[str, list[float]] = field(default_factory=lambda: {m: [] for m in METHODS})
    patterns: dict[str, list[int]] = field(default_factory=lambda: {m: [] for m in METHODS})
    tracked: list[bool] = field(default_factory=list)
    tracked_ms: list[float] = field(default_factory=list)
    aruco_found: list[bool] = field(default_factory=list)


def _circle_boxes(
    scene: list[BenchFrame], size: tuple[int, int]
) -> list[tuple[float, float, float, float]]:
    """Image bounding boxes (u0, v0, u1, v1) of every pattern circle in view in `scene`."""
    boxes = []
    t = np.linspace(0.0, math.tau, 48, endpoint=False)
    for f in (scene[0], scene[-1]):
        camera = camera_for(pan_deg_of(f), size)
        for p in f.truth.patterns:
            if p.visibility is Visibility.OUT:
                continue
            for c in p.circles:
                x, y = c.robot_xy_m
                r = c.diameter_m / 2
                rim = np.column_stack([x + r * np.cos(t), y + r * np.sin(t)])
                uv = camera.ground_to_pixel(rim).uv_px
                uv = uv[np.all(np.isfinite(uv), axis=1)]
                if len(uv):
                    boxes.append((uv[:, 0].min(), uv[:, 1].min(), uv[:, 0].max(), uv[:, 1].max()))
    return boxes


def marker_for_scene(
    scene: list[BenchFrame], seed: int, size: tuple[int, int] = (640, 480)
) -> tuple[np.ndarray, tuple[int, int], int]:
    """A white-bordered ArUco marker image, its top-left place in a frame of `size`, its id.

    80–120 px wide in a 640×480 frame, scaled with the frame's height. The place is seeded, at
    least `MARKER_EDGE_PX` from the frame's edges (OpenCV 5.1's detector misses markers whose
    quiet zone lies 1–10 px from the edge) and, where possible, clear of every pattern circle
    in view, so no detector loses a pattern to it."""
    rng = np.random.default_rng([seed, 777, scene[0].scene])
    marker_id = int(rng.integers(50))
    side = round(int(rng.integers(80, 121)) * size[1] / 480)
    dictionary = cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50)
    marker = cv2.aruco.generateImageMarker(dictionary, marker_id, side, borderBits=1)
    quiet = max(8, side // 8)
    tile = cv2.copyMakeBorder(marker, quiet, quiet, quiet, quiet, cv2.BORDER_CONSTANT, value=255)
    tile = cv2.cvtColor(tile, cv2.COLOR_GRAY2BGR)
    h, w = tile.shape[:2]
    boxes = _circle_boxes(scene, size)
    e, gap = MARKER_EDGE_PX, 8
    best, best_overlap = (e, e), math.inf
    for _ in range(200):
        u, v = int(rng.integers(e, size[0] - w - e)), int(rng.integers(e, size[1] - h - e))
        overlap = sum(
            max(0.0, min(u + w + gap, b[2]) - max(u - gap, b[0]))
            * max(0.0, min(v + h + gap, b[3]) - max(v - gap, b[1]))
            for b in boxes
        )
        if overlap < best_overlap:
            best, best_overlap = (u, v), overlap
        if overlap == 0:
            break
    return tile, best, marker_id


def paste(image: np.ndarray, tile: np.ndarray, at: tuple[int, int]) -> np.ndarray:
    out = image.copy()
    u, v = at
    out[v : v + tile.shape[0], u : u + tile.shape[1]] = tile
    return out


def timed(fn: Callable[[], Any]) -> tuple[float, Any]:
    t0 = time.perf_counter()
    out = fn()
    return 1e3 * (time.perf_counter() - t0), out


def bench_size(frames: Any, size: tuple[int, int], seed: int, progress: Progress) -> Timings:
    aruco = cv2.aruco.ArucoDetector(
        cv2.aruco.getPredefinedDictionary(cv2.aruco.DICT_4X4_50), cv2.aruco.DetectorParameters()
    )
    scenes = frames.scenes()
    t = Timings()
    task = progress.add_task(f"{size[0]}×{size[1]}", total=len(frames))
    # warm-up: caches (camera models, configs) and first-call costs, not timed
    for scene in scenes[:2]:
        f = scene[0]
        img = frames.image(f.index)
        for mode in ("floorpilot", "paper"):
            floorpilot.detect(img, detector_config(mode, pan_deg_of(f), size))
        aruco.detectMarkers(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))
    for scene in scenes:
        tile, at, marker_id = marker_for_scene(scene, seed, size)
        previous = None
        for f in scene:
            img = paste(frames.image(f.index), tile, at)
            cfg = detector_config("floorpilot", pan_deg_of(f), size)
            pcfg = detector_config("paper", pan_deg_of(f), size)

            def run_aruco(img: np.ndarray = img) -> Any:
                return aruco.detectMarkers(cv2.cvtColor(img, cv2.COLOR_BGR2GRAY))

            ms, (_, ids, _) = timed(run_aruco)
            t.ms["ArUco"].append(ms)
            found = ids is not None and marker_id in ids.ravel().tolist()
            t.aruco_found.append(found)
            t.patterns["ArUco"].append(0 if ids is None else len(ids))
            ms, full = timed(lambda img=img, cfg=cfg: floorpilot.detect(img, cfg))
            t.ms["full"].append(ms)
            t.patterns["full"].append(len(full.patterns))
            ms, res = timed(
                lambda img=img, cfg=cfg, f=f: floorpilot.detect(img, cfg, colours=[f.route])
            )
            t.ms["route colour"].append(ms)
            t.patterns["route colour"].append(len(res.patterns))
            if previous is not None:
                ms, res = timed(
                    lambda img=img, cfg=cfg, p=previous: floorpilot.detect(img, cfg, previous=p)
                )
                t.ms["tracking"].append(ms)
                t.patterns["tracking"].append(len(res.patterns))
                t.tracked.append(res.tracked)
                if res.tracked:
                    t.tracked_ms.append(ms)
                previous = res
            else:
                previous = full  # the scene's first frame: searched in full, seeds the chain
            ms, res = timed(lambda img=img, pcfg=pcfg: floorpilot.detect(img, pcfg))
            t.ms["paper"].append(ms)
            t.patterns["paper"].append(len(res.patterns))
            progress.advance(task)
    return t


def median(xs: list[float]) -> float:
    return statistics.median(xs) if xs else math.nan


def p90(xs: list[float]) -> float:
    return float(np.percentile(xs, 90)) if xs else math.nan


def rows_for(size: tuple[int, int], t: Timings) -> list[list[str]]:
    aruco = median(t.ms["ArUco"])
    rows = []
    for m in METHODS:
        med = median(t.ms[m])
        ratio = "—" if m == "ArUco" else f"{aruco / med:.2f}"
        note = ""
        if m == "tracking":
            frac = 100 * sum(t.tracked) / max(1, len(t.tracked))
            only = median(t.tracked_ms)
            note = f"tracked {frac:.0f} % of {len(t.tracked)}; tracked only {only:.2f} ms"
        elif m == "ArUco":
            note = f"marker found in {100 * sum(t.aruco_found) / len(t.aruco_found):.1f} %"
        rows.append(
            [
                f"{size[0]}×{size[1]}",
                m,
                f"{med:.2f}",
                f"{p90(t.ms[m]):.2f}",
                ratio,
                f"{statistics.fmean(t.patterns[m]):.2f}",
                note,
            ]
        )
    return rows


HEAD = ["frame", "detector", "median ms", "p90 ms", "ArUco/ours", "found/frame", "notes"]


def goals(results: dict[tuple[int, int], Timings]) -> list[tuple[str, str, bool]]:
    out = []
    t = results.get((640, 480))
    if t is not None:
        full, track = median(t.ms["full"]), median(t.ms["tracking"])
        out.append(
            (f"full, 640×480: ≤ {GOAL_FULL_MS:g} ms", f"{full:.2f} ms", full <= GOAL_FULL_MS)
        )
        out.append(
            (
                f"tracking, 640×480: ≤ {GOAL_TRACK_MS:g} ms",
                f"{track:.2f} ms",
                track <= GOAL_TRACK_MS,
            )
        )
    for size, t in results.items():
        ratio = median(t.ms["ArUco"]) / median(t.ms["full"])
        out.append(
            (
                f"full, {size[0]}×{size[1]}: ≥ {GOAL_RATIO:g}× faster than ArUco",
                f"{ratio:.2f}×",
                ratio >= GOAL_RATIO,
            )
        )
    return out


def markdown(
    results: dict[tuple[int, int], Timings],
    n: int,
    per_cell: int,
    argv: list[str],
    wall_s: float,
    version: str,
    frames_note: str,
) -> str:
    lines = [
        "## Speed",
        "",
        "```sh",
        command_line("detect_speed.py", argv),
        "```",
        "",
        f"{n} frames ({per_cell} per condition: clean/harsh floor × five light classes, scenes "
        f"of {SEQ_LEN} consecutive frames 2–5 cm / ≤ 1° apart), one thread "
        "(`cv2.setNumThreads(1)`), every detector on the same frames with one 80–120 px "
        "DICT_4X4_50 ArUco marker (at 640×480; scaled with the frame's height) pasted in. "
        "Each size is rendered: the same scenes by a camera of that resolution with the same "
        "horizontal field of view and square pixels; floorpilot mode searches frames taller "
        "than `detector.work_height_px` (480) reduced to it. "
        "Tracking: `previous=` the scene's previous result, timed on every frame but the "
        "scene's first; its median includes frames that fell back to a full search. "
        "ArUco/ours = ArUco median ms ÷ ours (> 1: floorpilot faster); found/frame = mean "
        "patterns (ArUco: markers) found per frame. On the shared host these figures come "
        "from, absolute times differ from run to run by up to 1.7× with the host's load "
        "(ArUco's median on the same 640×480 frames from 1.6 to 2.8 ms); the ratios, every "
        "detector timed on each frame in turn, by a few per cent: compare ratios across runs.",
        "",
        f"Machine: {machine_line()}; {version}. Run time {wall_s:.0f} s; {frames_note}.",
        "",
        md_row(HEAD),
        "|---|---|---:|---:|---:|---:|---|",
    ]
    for size, t in results.items():
        for row in rows_for(size, t):
            lines.append(md_row(row))
    lines += ["", "| goal | measured | |", "|---|---:|---|"]
    for name, value, ok in goals(results):
        lines.append(f"| {name} | {value} | {'met' if ok else '**missed**'} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=250, help="frames in all (≥ 200)")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument(
        "--sizes", default="640x480,1280x720,1920x1080", help="comma-separated WxH list"
    )
    parser.add_argument("--write-docs", action="store_true", help="refresh the docs section")
    args = parser.parse_args()
    console = Console(width=max(Console().width, 160))
    if args.frames < 200:
        console.print(f"[yellow]--frames {args.frames}: below the 200 this benchmark is meant for")
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    cv2.setNumThreads(1)
    version = detector_version()  # the sources imported now are the ones measured
    console.print(version)
    t0 = time.perf_counter()
    spec = FrameSpec(frames_per_cell=0, seq_len=SEQ_LEN, seed=args.seed)
    per_cell = max(1, round(args.frames / len(spec.cells)))
    spec = FrameSpec(frames_per_cell=per_cell, seq_len=SEQ_LEN, seed=args.seed)
    results: dict[tuple[int, int], Timings] = {}
    made: list[str] = []
    with Progress(console=console, transient=True) as progress:
        for size in sizes:
            sized = replace(spec, size_px=(size[0], size[1]))
            frames = load_frames(sized, progress=progress, quiet=True)
            made.append(f"{size[0]}×{size[1]}: {frames.describe()}")
            results[(size[0], size[1])] = bench_size(
                frames, (size[0], size[1]), args.seed, progress
            )
    wall = time.perf_counter() - t0
    table = Table(
        title=f"detection speed, {len(frames)} frames ({per_cell} per condition), one thread"
    )
    for h in HEAD:
        table.add_column(h, justify="right" if "ms" in h or "/" in h else "left")
    for size, t in results.items():
        for row in rows_for(size, t):
            table.add_row(*row)
        table.add_section()
    console.print(table)
    console.print(
        "every size rendered: the same scenes, the same horizontal field of view, square pixels"
    )
    for name, value, ok in goals(results):
        mark = "[green]met" if ok else "[red]missed"
        console.print(f"goal {name}: {value} — {mark}")
    console.print(f"run time {wall:.0f} s; {'; '.join(made)}")
    if args.write_docs:
        write_doc_section(
            "detect_speed",
            markdown(results, len(frames), per_cell, sys.argv[1:], wall, version, "; ".join(made)),
        )
        console.print("wrote docs/detection-benchmarks.md (speed section)")


if __name__ == "__main__":
    main()
