"""Seeded benchmark frames shared by the detection benchmarks, cached in a temp folder.

    from _frames import FrameSpec, load_frames
    frames = load_frames(FrameSpec(frames_per_cell=100))

A *cell* is one condition: a floor (clean or harsh) and one of the paper's five light
classes. Each floor has a few seeded sites (12 m × 12 m, 1–3 routes; the harsh sites are
chosen so that wood, carpet, tiles and checker all appear). A *scene* places the robot
0.5–2.5 m behind a random pattern of a random route, facing it along the pattern's axis
(outbound or inbound) with ±15° heading noise, camera pan 0 (±20° for one scene in five),
inside the site. With `seq_len` > 1 a scene is a short sequence: between frames the robot
moves 2–5 cm forward and turns by up to ±1°, so tracking between frames applies.

Frames are rendered at `FrameSpec.size_px` (640×480 unless asked; `detector_config`) with
`RenderOptions.ip_camera()` (defocus and JPEG at 75) and written as lossless PNGs plus a
pickle of the metadata, ground truth and rendering time under
``$TMPDIR/floorpilot-bench-frames/<key>/``, where the key hashes the parameters and the
simulator's sources, so the three scripts reuse each other's frames in one session and a
changed renderer is never served stale frames. Every frame has its own generator
(seed, floor, light, scene, step), so a frame does not depend on the order of rendering.
"""

from __future__ import annotations

import functools
import hashlib
import math
import pickle
import platform
import re
import shutil
import subprocess
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import cv2
import numpy as np

import floorpilot
from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.optics import LightClass, lux_for_class
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose, Site
from floorpilot.sim.truth import FrameTruth
from floorpilot.sim.world import generate_site

__all__ = [
    "DOC_PATH",
    "DOC_SECTIONS",
    "FLOORS",
    "LIGHTS",
    "BenchFrame",
    "FrameSet",
    "FrameSpec",
    "camera_for",
    "command_line",
    "detector_config",
    "detector_version",
    "load_frames",
    "machine_line",
    "md_row",
    "pan_deg_of",
    "write_doc_section",
]

_VERSION = 2  # bump when the way frames are made changes
FLOORS = ("clean", "harsh")
LIGHTS = tuple(LightClass)
_HARSH_KINDS = ("wood", "carpet", "tiles", "checker")
_ROUTES_BY_SITE = (1, 3, 2, 3)
REPO = Path(__file__).resolve().parents[1]
DOC_PATH = REPO / "docs" / "detection-benchmarks.md"
CACHE_ROOT = Path(tempfile.gettempdir()) / "floorpilot-bench-frames"


@dataclass(frozen=True)
class FrameSpec:
    """What frames to make; equal specs give bit-identical frames on one machine (OpenCV
    picks its SIMD code by CPU, and its float results differ in the last bits between
    them: another host's frames differ in some pixels after the JPEG step)."""

    frames_per_cell: int
    seq_len: int = 1
    seed: int = 2024
    floors: tuple[str, ...] = FLOORS
    lights: tuple[str, ...] = tuple(str(v) for v in LIGHTS)
    sites_per_floor: int = 4
    pan_fraction: float = 0.2  # scenes with the camera panned ±20°
    back_m: tuple[float, float] = (0.5, 2.5)
    heading_noise_deg: float = 15.0
    size_px: tuple[int, int] = (640, 480)  # the camera's resolution (`detector_config`)

    @property
    def cells(self) -> list[tuple[str, str]]:
        return [(f, lc) for f in self.floors for lc in self.lights]


@dataclass(frozen=True)
class BenchFrame:
    """Metadata and ground truth of one frame (the image is in the cache folder)."""

    index: int
    floor: str  # the condition: clean | harsh
    floor_kind: str  # the site's actual floor: clean, wood, carpet, tiles, checker
    light: str  # light class
    site: int  # index into the floor's sites
    scene: int  # sequence id, unique in the set
    step: int  # position in the sequence
    route: str  # colour of the route whose pattern the robot faces
    target_index: int  # that pattern's index along the route
    pan_rad: float
    lux: float
    truth: FrameTruth = field(repr=False)


class FrameSet:
    """A spec's frames: metadata in memory, images read from the cache folder on demand."""

    def __init__(
        self,
        spec: FrameSpec,
        frames: list[BenchFrame],
        directory: Path,
        render_s: float,
        cached: bool,
    ) -> None:
        self.spec = spec
        self.frames = frames
        self.directory = directory
        self.render_s = render_s  # wall time it took to render and write them
        self.cached = cached  # read from the cache in this run (not rendered)

    def describe(self) -> str:
        """How the frames came about, for the run-time line of a report."""
        per = 1e3 * self.render_s / max(1, len(self.frames))
        if self.cached:
            return f"frames read from the cache (rendering them took {self.render_s:.0f} s)"
        return f"rendering {len(self.frames)} frames took {self.render_s:.0f} s ({per:.1f} ms each)"

    def __len__(self) -> int:
        return len(self.frames)

    def image(self, i: int) -> np.ndarray:
        img = cv2.imread(str(self.directory / f"{i:05d}.png"), cv2.IMREAD_COLOR)
        if img is None:
            raise FileNotFoundError(self.directory / f"{i:05d}.png")
        return img

    def images(self) -> Iterator[tuple[BenchFrame, np.ndarray]]:
        for f in self.frames:
            yield f, self.image(f.index)

    def scenes(self) -> list[list[BenchFrame]]:
        """Frames grouped by scene, each in step order."""
        out: dict[int, list[BenchFrame]] = {}
        for f in self.frames:
            out.setdefault(f.scene, []).append(f)
        return [sorted(v, key=lambda f: f.step) for v in out.values()]


# ---- configuration helpers ------------------------------------------------------------------


@functools.lru_cache(maxsize=32)
def detector_config(
    mode: str = "floorpilot", pan_deg: float = 0.0, size_px: tuple[int, int] = (640, 480)
) -> Config:
    """The default configuration with `detector.mode`, the frame's camera pan and a camera of
    `size_px`: the same horizontal field of view and square pixels as the default 640 × 480
    one, so a 16:9 camera sees a band of the default's view, at more pixels per degree."""
    overrides: dict[str, Any] = {"detector.mode": mode, "camera.pan_deg": float(pan_deg)}
    base = floorpilot.load_config().camera
    (w0, h0), (w, h) = base.resolution_px, size_px
    if (w, h) != (w0, h0):
        half_v = math.atan(math.tan(math.radians(base.vfov_deg) / 2) * (h / w) / (h0 / w0))
        overrides["camera.resolution_px"] = [int(w), int(h)]
        overrides["camera.vfov_deg"] = math.degrees(2 * half_v)
    return floorpilot.load_config(overrides=overrides)


def pan_deg_of(frame: BenchFrame) -> float:
    return round(math.degrees(frame.pan_rad), 6)


@functools.lru_cache(maxsize=8)
def camera_for(pan_deg: float = 0.0, size_px: tuple[int, int] = (640, 480)) -> CameraModel:
    """The renderer's camera (`detector_config`) panned to `pan_deg`."""
    camera = detector_config(size_px=size_px).camera
    return CameraModel.from_config(camera).with_pan(math.radians(pan_deg))


# ---- generation -----------------------------------------------------------------------------


def _source_hash() -> str:
    """Hash of the sources that shape a frame: a changed renderer invalidates the cache."""
    root = Path(floorpilot.__file__).resolve().parent
    h = hashlib.sha256()
    files = [root / "config.py", *sorted((root / "sim").glob("*.py"))]
    files += sorted((root / "patterns").glob("*.py")) + sorted((root / "geometry").glob("*.py"))
    for p in files:
        h.update(p.name.encode())
        h.update(p.read_bytes())
    return h.hexdigest()[:12]


def cache_key(spec: FrameSpec) -> str:
    text = repr((sorted(asdict(spec).items()), _VERSION, _source_hash()))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _sites(spec: FrameSpec, floor: str) -> list[Site]:
    """The floor's seeded sites; harsh ones cover every harsh floor kind when there is room."""
    sites: list[Site] = []
    kinds_wanted = list(_HARSH_KINDS)
    seed = spec.seed * 1000 + (0 if floor == "clean" else 500)
    while len(sites) < spec.sites_per_floor:
        routes = _ROUTES_BY_SITE[len(sites) % len(_ROUTES_BY_SITE)]
        cfg = floorpilot.load_config(
            overrides={"simulator.floor": floor, "simulator.routes": routes, "simulator.seed": seed}
        )
        site = generate_site(cfg, np.random.default_rng(seed))
        seed += 1
        if floor == "harsh" and kinds_wanted:
            if site.floor.value not in kinds_wanted:
                continue
            kinds_wanted.remove(site.floor.value)
        sites.append(site)
    return sites


def _scene_pose(
    site: Site, spec: FrameSpec, rng: np.random.Generator
) -> tuple[Pose, str, int, float]:
    """Robot pose behind a random pattern of a random route, the route, index and pan."""
    lo, hi = spec.back_m
    noise = math.radians(spec.heading_noise_deg)
    for _ in range(1000):
        route = site.routes[int(rng.integers(len(site.routes)))]
        index = int(rng.integers(len(route.patterns)))
        layout = route.patterns[index]
        ref = layout.reference
        along = layout.pose.heading_rad + (math.pi if rng.random() < 0.5 else 0.0)
        back = rng.uniform(lo, hi)
        x, y = ref.x_m - back * math.cos(along), ref.y_m - back * math.sin(along)
        if site.contains(x, y, 0.3):
            heading = along + rng.uniform(-noise, noise)
            pan = 0.0
            if rng.random() < spec.pan_fraction:
                pan = 20.0 if rng.random() < 0.5 else -20.0
            return Pose(x, y, heading), route.colour, index, pan
    raise RuntimeError("no pose inside the site")  # pragma: no cover


def _moved(pose: Pose, rng: np.random.Generator) -> Pose:
    """The robot 2–5 cm further along its heading, turned by up to ±1°."""
    step = rng.uniform(0.02, 0.05)
    heading = pose.heading_rad + math.radians(rng.uniform(-1.0, 1.0))
    return Pose(
        pose.x_m + step * math.cos(pose.heading_rad),
        pose.y_m + step * math.sin(pose.heading_rad),
        heading,
    )


def _generate(
    spec: FrameSpec, directory: Path, advance: Callable[[int], None] | None
) -> list[BenchFrame]:
    camera = camera_for(0.0, spec.size_px)
    frames: list[BenchFrame] = []
    scenes_per_cell = math.ceil(spec.frames_per_cell / spec.seq_len)
    jobs: list[tuple[int, int, int, int]] = []  # floor, light, scene in cell, step
    for fi, _ in enumerate(spec.floors):
        for li, _ in enumerate(spec.lights):
            for s in range(scenes_per_cell):
                for k in range(spec.seq_len):
                    if s * spec.seq_len + k < spec.frames_per_cell:
                        jobs.append((fi, li, s, k))
    index = 0
    for fi, floor in enumerate(spec.floors):
        sites = _sites(spec, floor)
        for si, site in enumerate(sites):
            renderer = Renderer(site, camera, options=RenderOptions.ip_camera())
            mine = [j for j in jobs if j[0] == fi and j[2] % len(sites) == si]
            state: dict[tuple[int, int], tuple[Pose, str, int, float, float]] = {}
            for _, li, s, k in mine:
                light = LightClass(spec.lights[li])
                scene_rng = np.random.default_rng([spec.seed, fi, li, s])
                if k == 0:
                    pose, route, target, pan = _scene_pose(site, spec, scene_rng)
                    lux = lux_for_class(light, scene_rng)
                else:
                    prev = state[(li, s)]
                    pose = _moved(prev[0], np.random.default_rng([spec.seed, fi, li, s, k, 1]))
                    route, target, pan, lux = prev[1], prev[2], prev[3], prev[4]
                state[(li, s)] = (pose, route, target, pan, lux)
                frame_rng = np.random.default_rng([spec.seed, fi, li, s, k])
                rendered = renderer.render(pose, math.radians(pan), lux, frame_rng)
                cv2.imwrite(
                    str(directory / f"{index:05d}.png"),
                    rendered.image,
                    [cv2.IMWRITE_PNG_COMPRESSION, 1],
                )
                scene_id = (fi * len(spec.lights) + li) * scenes_per_cell + s
                frames.append(
                    BenchFrame(
                        index=index,
                        floor=floor,
                        floor_kind=site.floor.value,
                        light=str(light),
                        site=si,
                        scene=scene_id,
                        step=k,
                        route=route,
                        target_index=target,
                        pan_rad=math.radians(pan),
                        lux=lux,
                        truth=rendered.truth,
                    )
                )
                index += 1
                if advance is not None:
                    advance(1)
    return frames


def load_frames(
    spec: FrameSpec,
    *,
    progress: Any | None = None,
    quiet: bool = False,
) -> FrameSet:
    """The frames of `spec`, rendered on first use and then read from the cache.

    `progress`: a `rich.progress.Progress` to report rendering on (optional)."""
    directory = CACHE_ROOT / cache_key(spec)
    meta = directory / "frames.pickle"
    if meta.exists():
        try:
            with meta.open("rb") as fh:
                stored = pickle.load(fh)
            frames, render_s = stored["frames"], float(stored["render_s"])
            if not quiet:
                print(f"frames: {len(frames)} from cache {directory}")
            return FrameSet(spec, frames, directory, render_s, cached=True)
        except Exception:  # a stale or broken cache: render afresh
            shutil.rmtree(directory, ignore_errors=True)
    tmp = directory.with_name(directory.name + ".partial")
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    total = len(spec.cells) * spec.frames_per_cell
    advance = None
    if progress is not None:
        task = progress.add_task("rendering frames", total=total)

        def advance(n: int) -> None:
            progress.advance(task, n)

    cv2.setNumThreads(1)
    t0 = time.perf_counter()
    frames = _generate(spec, tmp, advance)
    render_s = time.perf_counter() - t0
    with (tmp / "frames.pickle").open("wb") as fh:
        pickle.dump({"frames": frames, "render_s": render_s}, fh)
    shutil.rmtree(directory, ignore_errors=True)
    tmp.rename(directory)
    if not quiet:
        print(f"frames: {len(frames)} rendered into {directory}")
    return FrameSet(spec, frames, directory, render_s, cached=False)


# ---- reporting helpers ----------------------------------------------------------------------


def detector_version() -> str:
    """Which detector was measured: the git commit, whether `src/floorpilot/vision` differs
    from it, and a hash of the vision sources (so sections measured apart can be compared)."""
    root = Path(floorpilot.__file__).resolve().parent
    h = hashlib.sha256()
    for p in sorted((root / "vision").glob("*.py")):
        h.update(p.name.encode())
        h.update(p.read_bytes())
    commit = "unknown commit"
    try:
        head = subprocess.run(
            ["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True, text=True
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", str(root / "vision")],
            cwd=REPO,
            capture_output=True,
            text=True,
        )
        if head.returncode == 0:
            commit = head.stdout.strip() + (" + local changes" if dirty.stdout.strip() else "")
    except OSError:
        pass
    return f"detector at {commit}, vision sources sha256 {h.hexdigest()[:12]}"


def machine_line() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        text = Path("/proc/cpuinfo").read_text()
        found = re.search(r"model name\s*:\s*(.+)", text)
        if found:
            cpu = found.group(1).strip()
    except OSError:
        pass
    return (
        f"{cpu}; Python {platform.python_version()}, NumPy {np.__version__}, "
        f"OpenCV {cv2.__version__}"
    )


DOC_SECTIONS = (
    "detect_speed",
    "detect_accuracy",
    "detect_accuracy_seeds",
    "detect_accuracy_1920x1080",
    "detect_memory",
)
_HEADER = """# Detection benchmarks

Generated by the scripts in `benchmarks/`; each refreshes its own section when run with
`--write-docs`, so do not edit between the markers by hand. Frames are rendered by the
built-in simulator (`floorpilot.sim`, IP-camera preset: defocus and JPEG at 75), seeded, and
shared between the scripts through a cache in the temp folder (`benchmarks/_frames.py`).
"""


def write_doc_section(name: str, markdown: str, path: Path = DOC_PATH) -> None:
    """Replace section `name` of the benchmarks page (creating the page when missing)."""
    if name not in DOC_SECTIONS:
        raise ValueError(f"unknown docs section {name!r}")
    old = path.read_text() if path.exists() else ""
    bodies: dict[str, str] = {}
    for s in DOC_SECTIONS:
        m = re.search(rf"<!-- BEGIN {s} -->\n(.*?)<!-- END {s} -->", old, re.S)
        bodies[s] = m.group(1) if m else f"_`benchmarks/{s}.py --write-docs` not run yet._\n"
    bodies[name] = markdown.rstrip("\n") + "\n"
    parts = [_HEADER]
    for s in DOC_SECTIONS:
        parts.append(f"<!-- BEGIN {s} -->\n{bodies[s]}<!-- END {s} -->\n")
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("\n".join(parts))


def md_row(cells: Sequence[str]) -> str:
    """One row of a markdown table."""
    return "| " + " | ".join(cells) + " |"


def command_line(script: str, argv: Sequence[str]) -> str:
    """The command as run, for the docs (repository-relative, no interpreter path)."""
    return " ".join(["python", f"benchmarks/{script}", *argv])
