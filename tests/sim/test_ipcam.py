"""The simulated IP camera: MJPEG over HTTP of what the simulated robot sees."""

from __future__ import annotations

import math
import urllib.request

import cv2
import numpy as np
import pytest
from typer.testing import CliRunner

from floorpilot import detect
from floorpilot.cli import app
from floorpilot.config import load_config
from floorpilot.geometry.camera import CameraModel
from floorpilot.io import open_source
from floorpilot.io.frames import Frame
from floorpilot.mission import home_start_pose
from floorpilot.sim.ipcam import SimCameraServer
from floorpilot.sim.render import Renderer
from floorpilot.sim.robot import CameraPose
from floorpilot.sim.world import generate_site_seeded


@pytest.fixture
def camera():
    cfg = load_config(None, {"simulator.seed": 1})
    site = generate_site_seeded(cfg)
    start = home_start_pose(site.routes[0])
    pose = [CameraPose(start.x_m, start.y_m, start.heading_rad, 0.0)]
    renderer = Renderer(site, CameraModel.from_config(cfg.camera))
    server = SimCameraServer(
        renderer, lambda: pose[0], lux=1450, rng=np.random.default_rng(0), fps=20
    )
    with server:
        yield cfg, server, pose


def test_snapshot_and_stream_show_the_robots_view(camera):
    cfg, server, pose = camera
    with urllib.request.urlopen(server.url.replace("video.cgi", "image.jpg"), timeout=5) as r:
        assert r.headers["Content-Type"] == "image/jpeg"
        image = cv2.imdecode(np.frombuffer(r.read(), np.uint8), cv2.IMREAD_COLOR)
    assert image.shape == (480, 640, 3)
    assert detect(image, cfg).patterns  # the first path pattern is ahead of Home
    with open_source(server.url) as source:
        got = source.read(10.0)
        assert isinstance(got, Frame)
        assert got.image.shape == (480, 640, 3)
        # turn the robot round: the stream follows the pose
        p = pose[0]
        pose[0] = CameraPose(p.x_m, p.y_m, p.heading_rad + math.pi, 0.0)
        seen = []
        for _ in range(20):
            f = source.read(5.0)
            if isinstance(f, Frame):
                seen.append(len(detect(f.image, cfg).patterns))
        assert seen
        assert seen[-1] == 0
    with pytest.raises(urllib.error.HTTPError, match="404"):
        urllib.request.urlopen(server.url.replace("video.cgi", "nope"), timeout=5)


def test_board_camera_options_need_a_simulated_site(tmp_path):
    runner = CliRunner()
    result = runner.invoke(app, ["board", "--port", "loop://", "--camera-port", "0"])
    assert result.exit_code == 2
    assert "--sim" in result.output
    result = runner.invoke(app, ["board", "--port", "loop://", "--sim", "--camera-port", "0"])
    assert result.exit_code == 2
    assert "--site" in result.output
    result = runner.invoke(
        app, ["board", "--port", "loop://", "--sim", "--site", str(tmp_path / "none.yaml")]
    )
    assert result.exit_code == 2
    assert "none.yaml" in result.output
