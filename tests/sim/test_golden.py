"""Golden frames: their ground truth still matches the site, and re-rendering reproduces them."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import yaml

from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.sim.render import Renderer, RenderOptions
from floorpilot.sim.site import Pose, load_site
from floorpilot.sim.truth import frame_truth

GOLDEN = Path(__file__).resolve().parent / "golden"
NAMES = sorted(p.stem for p in GOLDEN.glob("*.jpg"))


def test_there_are_golden_frames():
    assert len(NAMES) >= 4


@pytest.mark.parametrize("name", NAMES)
def test_golden_frame_truth_and_pixels(name):
    meta = yaml.safe_load((GOLDEN / f"{name}.yaml").read_text())
    site = load_site(GOLDEN / meta["site"])
    x, y, heading_deg = meta["pose"]
    pose = Pose(x, y, math.radians(heading_deg))
    pan = math.radians(meta["pan_deg"])
    camera = CameraModel.from_config(load_config().camera)
    truth = frame_truth(site, camera.with_pan(pan), pose, meta["lux"]).to_dict()
    assert truth == meta["truth"]
    assert truth["patterns"], "a golden frame must show patterns"
    golden = cv2.imread(str(GOLDEN / f"{name}.jpg"))
    assert golden is not None
    assert golden.shape == (480, 640, 3)
    fresh = (
        Renderer(site, camera, options=RenderOptions.ip_camera())
        .render(pose, pan, meta["lux"], np.random.default_rng(meta["frame_seed"]))
        .image
    )
    diff = np.abs(fresh.astype(np.int16) - golden.astype(np.int16))
    assert float(diff.mean()) < 2.5, "the renderer no longer reproduces this golden frame"
