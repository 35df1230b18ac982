"""What the vision faces: ink colour against light, and a contact sheet of floors × light.

`light_study` renders the same pattern in every light class and measures, on the large
circle's ink, the median HSV saturation and the pixel noise (standard deviation of the red
channel inside the circle, which on a flat print is all noise). `contact_sheet` renders one
view per floor kind × light class into a single image.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.config import Config
from floorpilot.geometry.camera import CameraModel
from floorpilot.patterns.layout import PatternKind, PatternPose, layout_pattern
from floorpilot.sim.optics import LIGHT_CLASSES, LightClass, lux_for_class
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import FloorKind, Pose, Route, Site

__all__ = ["LightRow", "contact_sheet", "light_study", "light_table_markdown", "plot_light_study"]

_ROBOT = Pose(1.0, 6.0, 0.0)


@dataclass(frozen=True)
class LightRow:
    light: LightClass
    lux: float
    colour: str
    saturation: float  # median HSV saturation of the ink, 0–255
    noise_dn: float  # std of the red channel inside the ink, DN
    gain: float  # the camera's analogue gain


def _demo_site(config: Config, floor: FloorKind, colours: tuple[str, ...]) -> Site:
    routes = []
    for i, colour in enumerate(colours):
        y = _ROBOT.y_m + (i - (len(colours) - 1) / 2) * 0.45
        pose = PatternPose(_ROBOT.x_m + 1.25, y, 0.0)
        routes.append(
            Route(colour, (layout_pattern(PatternKind.PATH, pose, config.patterns, colour),))
        )
    return Site((12.0, 12.0), floor, 11, tuple(routes))


def light_study(
    config: Config, *, frames: int = 8, seed: int = 0, options: RenderOptions | None = None
) -> tuple[LightRow, ...]:
    """Ink saturation and noise per light class, averaged over `frames` frames each."""
    colours = ("red", "green", "blue")
    site = _demo_site(config, FloorKind.CLEAN, colours)
    camera = CameraModel.from_config(config.camera)
    renderer = Renderer(site, camera, options=options)
    rng = np.random.default_rng(seed)
    rows = []
    for light in LightClass:
        stats: dict[str, list[tuple[float, float, float]]] = {c: [] for c in colours}
        for _ in range(frames):
            lux = lux_for_class(light, rng)
            frame = renderer.render(_ROBOT, 0.0, lux, rng)
            hsv = cv2.cvtColor(frame.image, cv2.COLOR_BGR2HSV)
            for route in site.routes:
                patch = _ink_patch(frame.image, hsv, route, camera)
                stats[route.colour].append((*patch, frame.exposure.gain))
        for colour in colours:
            s = np.array(stats[colour])
            lo, hi = LIGHT_CLASSES[light]
            rows.append(
                LightRow(
                    light,
                    (lo + hi) / 2,
                    colour,
                    float(np.mean(s[:, 0])),
                    float(np.mean(s[:, 1])),
                    float(np.mean(s[:, 2])),
                )
            )
    return tuple(rows)


def _ink_patch(
    image: NDArray[Any], hsv: NDArray[Any], route: Route, camera: CameraModel
) -> tuple[float, float]:
    large = route.patterns[0].circles[1]
    rel = np.array([[large.x_m - _ROBOT.x_m, large.y_m - _ROBOT.y_m]])
    u, v = np.round(camera.ground_to_pixel(rel).uv_px[0]).astype(int)
    sl = (slice(v - 3, v + 4), slice(u - 10, u + 11))  # well inside the ellipse
    sat = float(np.median(hsv[sl][..., 1]))
    noise = float(np.mean(np.std(image[sl].astype(np.float32), axis=(0, 1))))
    return sat, noise


def plot_light_study(rows: tuple[LightRow, ...], path: str | Path) -> Path:
    """Saturation and noise against lux (log axis), one line per ink."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(9, 3.6), dpi=110)
    ax_s, ax_n = fig.subplots(1, 2)
    for colour in dict.fromkeys(r.colour for r in rows):
        mine = [r for r in rows if r.colour == colour]
        lux = [r.lux for r in mine]
        ax_s.plot(lux, [r.saturation for r in mine], "o-", color=colour, label=colour)
        ax_n.plot(lux, [r.noise_dn for r in mine], "o-", color=colour, label=colour)
    for ax, title in ((ax_s, "median ink saturation (0–255)"), (ax_n, "pixel noise σ (DN)")):
        ax.set_xscale("log")
        ax.set_xlabel("illuminance (lux)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, alpha=0.3)
        for lo, hi in LIGHT_CLASSES.values():
            ax.axvspan(lo, hi, color="0.85", alpha=0.5, lw=0)
        ax.legend(fontsize=8)
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out)
    return out


def contact_sheet(
    config: Config,
    path: str | Path,
    *,
    seed: int = 0,
    options: RenderOptions | None = None,
    scale: float = 0.5,
) -> Path:
    """One frame per floor kind (rows) × light class (columns), labelled, as one image."""
    camera = CameraModel.from_config(config.camera)
    rng = np.random.default_rng(seed)
    rows = []
    for floor in FloorKind:
        site = _demo_site(
            config,
            floor,
            ("red", "green", "blue") if floor is not FloorKind.CLEAN else ("black", "red", "blue"),
        )
        renderer = Renderer(site, camera, options=options)
        tiles = []
        for light in LightClass:
            lux = lux_for_class(light, rng)
            img = renderer.render(Pose(_ROBOT.x_m, _ROBOT.y_m, 0.0), 0.0, lux, rng).image
            small = cv2.resize(img, None, fx=scale, fy=scale, interpolation=cv2.INTER_AREA)
            label = f"{floor.value} / {light.value} {lux:.0f} lx"
            cv2.putText(
                small, label, (6, 18), cv2.FONT_HERSHEY_SIMPLEX, 0.45, (0, 0, 0), 3, cv2.LINE_AA
            )
            cv2.putText(
                small,
                label,
                (6, 18),
                cv2.FONT_HERSHEY_SIMPLEX,
                0.45,
                (255, 255, 255),
                1,
                cv2.LINE_AA,
            )
            tiles.append(small)
        rows.append(np.hstack(tiles))
    out = Path(path)
    cv2.imwrite(str(out), np.vstack(rows), [cv2.IMWRITE_JPEG_QUALITY, 85])
    return out


def light_table_markdown(rows: tuple[LightRow, ...]) -> str:
    """The study as a Markdown table: one row per light class, saturation and noise per ink."""
    colours = list(dict.fromkeys(r.colour for r in rows))
    head = "| light | lux | gain | " + " | ".join(f"{c} sat | {c} σ DN" for c in colours) + " |"
    rule = "|---|---:|---:|" + "---:|---:|" * len(colours)
    body = []
    for light in dict.fromkeys(r.light for r in rows):
        mine = {r.colour: r for r in rows if r.light is light}
        first = next(iter(mine.values()))
        cells = " | ".join(f"{mine[c].saturation:.0f} | {mine[c].noise_dn:.1f}" for c in colours)
        body.append(f"| {light.value} | {first.lux:.0f} | {first.gain:.1f} | {cells} |")
    return "\n".join([head, rule, *body]) + "\n"
