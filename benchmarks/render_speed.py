"""Renderer speed and memory: frames per second at 640×480 on one core.

    python benchmarks/render_speed.py [--frames N] [--seed S]

Renders N frames (default 300) of a seeded 12 m × 12 m site with three routes on a harsh
floor and on a clean one, from random poses along the routes, across the five light classes,
and prints median ms per frame, frames per second, and the ratio against a plain
`cv2.warpPerspective` of a floor texture to the same 640×480 output, run in the same process.
Peak memory is the process's resident high-water mark after building the renderer.
"""

from __future__ import annotations

import argparse
import math
import resource
import statistics
import time
from collections.abc import Callable, Iterable
from typing import Any

import cv2
import numpy as np

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.optics import LightClass, lux_for_class
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose, Site
from floorpilot.sim.world import generate_site


def poses_along_routes(site: Site, rng: np.random.Generator, n: int) -> list[tuple[Pose, float]]:
    refs = [p.reference for r in site.routes for p in r.patterns]
    out = []
    for _ in range(n):
        ref = refs[int(rng.integers(len(refs)))]
        heading = rng.uniform(-math.pi, math.pi)
        back = rng.uniform(0.5, 2.5)
        pose = Pose(
            ref.x_m - back * math.cos(heading),
            ref.y_m - back * math.sin(heading),
            heading + rng.normal(0, 0.2),
        )
        out.append((pose, float(rng.uniform(-0.5, 0.5))))
    return out


def median_ms(fn: Callable[[Any], object], items: Iterable[Any]) -> float:
    times = []
    for item in items:
        t0 = time.perf_counter()
        fn(item)
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)


def bench_row(
    floor: str, routes: int, options: RenderOptions, frames: int, seed: int
) -> tuple[str, float, float, str, float, float]:
    """(label, ms per frame, warp baseline ms, floor kind, peak RSS MB, renderer MB)."""
    cfg = load_config(
        overrides={"simulator.floor": floor, "simulator.routes": routes, "simulator.seed": seed}
    )
    rng = np.random.default_rng(seed)
    site = generate_site(cfg, rng)
    camera = CameraModel.from_config(cfg.camera)
    renderer = Renderer(site, camera, options=options)
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    lights = list(LightClass)
    items = [
        (pose, pan, lux_for_class(lights[i % len(lights)], rng))
        for i, (pose, pan) in enumerate(poses_along_routes(site, rng, frames))
    ]
    frame_rng = np.random.default_rng(seed)
    ms = median_ms(lambda it: renderer.render(it[0], it[1], it[2], frame_rng), items)
    texture = renderer.texture.levels[0]
    m = np.array([[1.3, 0.4, 200.0], [0.02, 2.6, 150.0], [0.0, 0.0008, 1.0]])
    size = (camera.width_px, camera.height_px)
    flags = cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP
    base = median_ms(lambda _: cv2.warpPerspective(texture, m, size, flags=flags), range(frames))
    extra = (
        "sun+shadows"
        if options.sun_patches
        else (f"jpeg {options.jpeg_quality}" if options.jpeg_quality else "plain")
    )
    label = f"{floor} {routes} route(s), {extra}"
    return label, ms, base, renderer.site.floor.value, rss, renderer.nbytes / 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=300)
    parser.add_argument("--seed", type=int, default=7)
    args = parser.parse_args()
    cv2.setNumThreads(1)
    rss_before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    cases = (
        ("clean", 1, RenderOptions()),
        ("harsh", 3, RenderOptions()),
        ("harsh", 3, RenderOptions(sun_patches=4, shadows=4)),
        ("harsh", 3, RenderOptions.ip_camera()),
    )
    rows = [bench_row(floor, routes, opts, args.frames, args.seed) for floor, routes, opts in cases]
    print(
        f"{args.frames} frames per row, 640×480, one thread, five light classes, seed {args.seed}"
    )
    print(
        f"{'scene':<34}{'ms/frame':>9}{'fps':>8}{'warp ms':>9}{'ratio':>7}  "
        f"{'floor':<8}{'renderer MB':>12}{'peak RSS MB':>12}"
    )
    for label, ms, base, floor_kind, rss, mb in rows:
        print(
            f"{label:<34}{ms:>9.2f}{1e3 / ms:>8.0f}{base:>9.2f}{ms / base:>7.1f}  "
            f"{floor_kind:<8}{mb:>12.0f}{rss:>12.0f}"
        )
    print(f"(process RSS before building renderers: {rss_before:.0f} MB)")


if __name__ == "__main__":
    main()
