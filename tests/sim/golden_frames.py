"""Makes the golden frames in tests/sim/golden/ (run from the repo root):

    .venv/bin/python tests/sim/golden_frames.py

Each frame is a JPEG (q 92) with a YAML sidecar holding how it was rendered and its ground
truth. Tests re-render them and check the truth; detection tests read them as real inputs.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import cv2
import numpy as np
import yaml

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose, Site, load_site, save_site
from floorpilot.sim.world import generate_site

HERE = Path(__file__).resolve().parent / "golden"
QUALITY = 92

# name: (floor, routes, lux, route index to stand behind, pattern index, pan_deg)
CASES: dict[str, tuple[str, int, float, int, int, float]] = {
    "clean_full": ("clean", 1, 1450.0, 0, 0, 0.0),
    "clean_dark": ("clean", 1, 7.0, 0, 3, 0.0),
    "harsh_bright": ("harsh", 3, 1150.0, 1, 2, 0.0),
    "harsh_dim_pan": ("harsh", 3, 45.0, 2, 4, 25.0),
}


def pose_behind(site: Site, route: int, index: int, back_m: float = 0.9) -> Pose:
    """Standing on the way to pattern `index + 1`, `back_m` behind pattern `index`."""
    pats = site.routes[route].patterns
    a, b = pats[index].reference, pats[index + 1].reference
    heading = math.atan2(b.y_m - a.y_m, b.x_m - a.x_m)
    return Pose(a.x_m - back_m * math.cos(heading), a.y_m - back_m * math.sin(heading), heading)


def render_case(name: str, site: Site) -> tuple[np.ndarray, dict[str, Any]]:
    floor, routes, lux, route, index, pan_deg = CASES[name]
    cfg = load_config()
    pose = pose_behind(site, route, index)
    renderer = Renderer(
        site, CameraModel.from_config(cfg.camera), options=RenderOptions.ip_camera()
    )
    frame = renderer.render(pose, math.radians(pan_deg), lux, np.random.default_rng(42))
    meta = {
        "site": f"{floor}_{routes}.site.yaml",
        "pose": [pose.x_m, pose.y_m, math.degrees(pose.heading_rad)],
        "pan_deg": pan_deg,
        "lux": lux,
        "frame_seed": 42,
        "options": "ip_camera",
        "truth": frame.truth.to_dict(),
    }
    return frame.image, meta


def site_for(floor: str, routes: int) -> Site:
    path = HERE / f"{floor}_{routes}.site.yaml"
    if path.exists():
        return load_site(path)
    cfg = load_config(
        overrides={"simulator.floor": floor, "simulator.routes": routes, "simulator.seed": 5}
    )
    site = generate_site(cfg, np.random.default_rng(5))
    save_site(site, path)
    return load_site(path)


def main() -> None:
    HERE.mkdir(exist_ok=True)
    for name, (floor, routes, *_rest) in CASES.items():
        image, meta = render_case(name, site_for(floor, routes))
        cv2.imwrite(str(HERE / f"{name}.jpg"), image, [cv2.IMWRITE_JPEG_QUALITY, QUALITY])
        (HERE / f"{name}.yaml").write_text(yaml.safe_dump(meta, sort_keys=False))
        print(name, len(meta["truth"]["patterns"]), "patterns in view")


if __name__ == "__main__":
    main()
