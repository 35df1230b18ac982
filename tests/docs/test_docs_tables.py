"""The tables in docs/ are recomputed here so they cannot drift from the code."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from floorpilot.config import load_config
from floorpilot.geometry.coverage import paper_model_error, paper_model_error_markdown

DOCS = Path(__file__).resolve().parents[2] / "docs"


def table(name: str) -> str:
    text = (DOCS / "camera-models.md").read_text()
    match = re.search(rf"<!-- table: {re.escape(name)} -->\n(.*?)<!-- end table -->", text, re.S)
    assert match, name
    return match.group(1)


@pytest.mark.parametrize(
    ("name", "overrides"),
    [
        ("default", {}),
        ("h0.6-tilt30", {"camera.tilt_deg": 30, "camera.mount_height_m": 0.6}),
    ],
)
def test_paper_model_error_tables_are_current(name, overrides):
    ranges = (1.0, 2.0)
    rows = paper_model_error(load_config(overrides=overrides), ranges)
    assert table(name) == paper_model_error_markdown(rows, ranges)
