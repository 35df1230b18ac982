"""Detection memory: resident-set growth over many frames, with and without tracking.

    python benchmarks/detect_memory.py [--frames N] [--write-docs]

Feeds N frames (default 10,000) through `floorpilot.detect`, cycling the few hundred seeded
640×480 frames of the speed benchmark (`benchmarks/_frames.py`, shared cache), once without
tracking and once with `previous=` the last result (tracking applies inside a scene; at a
scene change it falls back to a full search). Memory is the process's resident set from
/proc/self/statm (psutil is not a dependency), sampled every N/10 frames after one untimed
warm-up pass over the pool and a garbage collection. Goal: growth < 10 MB per phase.
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time
from pathlib import Path

import cv2
from _frames import (
    FrameSpec,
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

GOAL_MB = 10.0
PAGE = os.sysconf("SC_PAGE_SIZE")


def rss_mb() -> float:
    fields = Path("/proc/self/statm").read_text().split()
    return int(fields[1]) * PAGE / 2**20


def peak_mb() -> float:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=10_000)
    parser.add_argument("--pool", type=int, default=250, help="distinct frames cycled")
    parser.add_argument("--seed", type=int, default=2024)
    parser.add_argument("--write-docs", action="store_true", help="refresh the docs section")
    args = parser.parse_args()
    console = Console(width=max(Console().width, 160))
    cv2.setNumThreads(1)
    version = detector_version()  # the sources imported now are the ones measured
    console.print(version)
    t0 = time.perf_counter()
    per_cell = max(1, round(args.pool / 10))
    spec = FrameSpec(frames_per_cell=per_cell, seq_len=5, seed=args.seed)
    phases: list[tuple[str, float, float, list[float], float, float]] = []
    with Progress(console=console, transient=True) as progress:
        frames = load_frames(spec, progress=progress, quiet=True)
        order = [f for scene in frames.scenes() for f in scene]
        pool = [
            (frames.image(f.index), detector_config("floorpilot", pan_deg_of(f))) for f in order
        ]
        for image, cfg in pool:  # warm-up: caches, first-call allocations
            floorpilot.detect(image, cfg, previous=floorpilot.detect(image, cfg))
        for tracking in (False, True):
            name = "with tracking" if tracking else "without tracking"
            task = progress.add_task(name, total=args.frames)
            gc.collect()
            base = rss_mb()
            samples = [base]
            previous = None
            tracked = 0
            t_phase = time.perf_counter()
            step = max(1, args.frames // 10)
            for i in range(args.frames):
                image, cfg = pool[i % len(pool)]
                result = floorpilot.detect(image, cfg, previous=previous if tracking else None)
                tracked += result.tracked
                previous = result
                if (i + 1) % step == 0:
                    samples.append(rss_mb())
                    progress.advance(task, step)
            previous = result = None
            gc.collect()
            end = rss_mb()
            ms = 1e3 * (time.perf_counter() - t_phase) / args.frames
            phases.append((name, base, end, samples, 100.0 * tracked / args.frames, ms))
    wall = time.perf_counter() - t0
    table = Table(title=f"detect memory, {args.frames} frames cycling {len(pool)} (640×480)")
    head = [
        "phase",
        "RSS start MB",
        "RSS end MB",
        "growth MB",
        "max − start MB",
        "tracked %",
        "ms/frame",
        "goal < 10 MB",
    ]
    for h in head:
        table.add_column(h, justify="left" if h == "phase" else "right")
    rows = []
    for name, base, end, samples, frac, ms in phases:
        growth, spread = end - base, max(samples) - base
        ok = growth < GOAL_MB and spread < GOAL_MB
        rows.append(
            [
                name,
                f"{base:.1f}",
                f"{end:.1f}",
                f"{growth:+.1f}",
                f"{spread:.1f}",
                f"{frac:.0f}",
                f"{ms:.2f}",
                "met" if ok else "missed",
            ]
        )
        table.add_row(*rows[-1])
    console.print(table)
    for name, _, _, samples, _, _ in phases:
        console.print(
            f"{name}: RSS every {args.frames // 10} frames (MB): "
            + " ".join(f"{s:.1f}" for s in samples)
        )
    console.print(
        f"peak RSS {peak_mb():.0f} MB (frames held in memory included); run time {wall:.0f} s"
    )
    if args.write_docs:
        lines = [
            "## Memory",
            "",
            "```sh",
            command_line("detect_memory.py", sys.argv[1:]),
            "```",
            "",
            f"{args.frames} calls of `detect` per phase, cycling the {len(pool)} frames of the "
            "speed benchmark (held in memory), after one warm-up pass; resident set from "
            "/proc/self/statm after `gc.collect()`. *max − start*: the largest sample (every "
            f"{args.frames // 10} frames) above the start. Goal: < {GOAL_MB:g} MB growth.",
            "",
            f"Machine: {machine_line()}; {version}. Run time {wall:.0f} s; {frames.describe()}.",
            "",
            md_row(head),
            "|---|" + "---:|" * (len(head) - 1),
            *(md_row(r) for r in rows),
        ]
        write_doc_section("detect_memory", "\n".join(lines) + "\n")
        console.print("wrote docs/detection-benchmarks.md (memory section)")


if __name__ == "__main__":
    main()
