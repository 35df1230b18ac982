"""The light study: saturation falls and noise rises as the light goes."""

from __future__ import annotations

from pathlib import Path

import cv2

from floorpilot.config import load_config
from floorpilot.sim.lightstudy import (
    contact_sheet,
    light_study,
    light_table_markdown,
    plot_light_study,
)
from floorpilot.sim.optics import LightClass
from floorpilot.sim.render import RenderOptions


def test_saturation_and_noise_against_light(tmp_path: Path):
    rows = light_study(load_config(), frames=8, seed=1, options=RenderOptions.ip_camera())
    for colour in ("red", "green", "blue"):
        by = {r.light: r for r in rows if r.colour == colour}
        sat = [by[c].saturation for c in LightClass]
        noise = [by[c].noise_dn for c in LightClass]
        # auto-exposure holds the picture steady while it can (full → medium) ...
        assert max(sat[:3]) - min(sat[:3]) < 8
        # ... then saturation falls and noise rises, class by class
        assert sat[3] < min(sat[:3]) - 3
        assert sat[4] < sat[3] - 20
        assert noise[3] > 1.3 * max(noise[:3])
        assert noise[4] > 2 * noise[3]
    assert by[LightClass.DARK].gain > by[LightClass.DIM].gain > by[LightClass.FULL].gain
    table = light_table_markdown(rows)
    assert table.count("\n") == 2 + len(LightClass)
    assert cv2.imread(str(plot_light_study(rows, tmp_path / "l.png"))) is not None


def test_contact_sheet_has_every_floor_and_light(tmp_path: Path):
    path = contact_sheet(load_config(), tmp_path / "c.jpg", scale=0.25)
    image = cv2.imread(str(path))
    assert image.shape == (5 * 120, 5 * 160, 3)
