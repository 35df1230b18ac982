"""The public API: every name in __all__ exists, and the top level exports what tools use."""

from __future__ import annotations

import importlib

import pytest

PACKAGES = [
    "floorpilot",
    "floorpilot.config",
    "floorpilot.geometry",
    "floorpilot.io",
    "floorpilot.link",
    "floorpilot.navigation",
    "floorpilot.patterns",
    "floorpilot.vision",
]


@pytest.mark.parametrize("name", PACKAGES)
def test_all_names_exist_once(name):
    module = importlib.import_module(name)
    exported = module.__all__
    assert len(set(exported)) == len(exported)
    for attr in exported:
        assert hasattr(module, attr), f"{name}.{attr}"


def test_top_level_essentials():
    import floorpilot

    for attr in ("load_config", "Config", "ConfigError", "CameraModel", "layout_pattern"):
        assert attr in floorpilot.__all__
