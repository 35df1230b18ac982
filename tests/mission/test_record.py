"""The mission recorder's annotated video frames."""

from __future__ import annotations

import numpy as np
import pytest

from floorpilot.config import load_config
from floorpilot.geometry.measures import Travel
from floorpilot.mission.record import MissionRecorder, StepRecord
from floorpilot.navigation.navigator import NavState
from floorpilot.sim.site import Pose


def _ink_rows(hud: np.ndarray) -> tuple[int, int]:
    rows = np.flatnonzero(hud.any(axis=(1, 2)))
    return int(rows[0]), int(rows[-1])


def test_the_status_lines_scale_with_the_frame_height(tmp_path):
    """A 1080-row frame's status band and text are 2.25 times a 480-row frame's, so the
    recorded video of an HD camera reads alike; the frame itself is kept below the band."""
    recorder = MissionRecorder(tmp_path, load_config(), video=False)
    record = StepRecord(
        step=12,
        mission_time_s=3.5,
        wall_s=1.0,
        state=next(iter(NavState)),
        travel=Travel.OUTBOUND,
        note="searching for the next pattern",
        believed=Pose(0.0, 0.0, 0.0),
        true=None,
        pan_rad=0.0,
    )
    bands = {}
    try:
        for h, w in ((480, 640), (1080, 1920)):
            frame = np.full((h, w, 3), 90, np.uint8)
            out = recorder._annotate(frame, record)
            band = out.shape[0] - h
            assert np.array_equal(out[band:], frame)
            bands[h] = (band, _ink_rows(out[:band]))
    finally:
        recorder.finish({})
    (small, (top_s, bottom_s)), (large, (top_l, bottom_l)) = bands[480], bands[1080]
    assert small == 34
    assert large == pytest.approx(2.25 * small, abs=1)
    assert bottom_l - top_l == pytest.approx(2.25 * (bottom_s - top_s), rel=0.15)
