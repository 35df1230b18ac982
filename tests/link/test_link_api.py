"""floorpilot.link stays in small modules (its __all__ is checked in tests/test_public_api.py)."""

from __future__ import annotations

from pathlib import Path

import floorpilot.link


def test_modules_stay_under_400_lines():
    for path in Path(floorpilot.link.__file__).parent.glob("*.py"):
        assert len(path.read_text().splitlines()) < 400, path.name
