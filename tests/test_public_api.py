"""The public API: every name in __all__ exists, and the top level exports what tools use."""

from __future__ import annotations

import importlib
import pkgutil

import pytest

import floorpilot

MODULES = sorted(
    m.name
    for m in pkgutil.walk_packages(floorpilot.__path__, "floorpilot.")
    if not m.name.endswith("__main__")
)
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
def test_packages_declare_their_api(name):
    assert hasattr(importlib.import_module(name), "__all__")


@pytest.mark.parametrize("name", MODULES)
def test_all_names_exist_once(name):
    module = importlib.import_module(name)
    exported = getattr(module, "__all__", [])
    assert len(set(exported)) == len(exported)
    for attr in exported:
        assert hasattr(module, attr), f"{name}.{attr}"


def test_top_level_essentials():
    for attr in ("load_config", "Config", "ConfigError", "CameraModel", "layout_pattern"):
        assert attr in floorpilot.__all__
