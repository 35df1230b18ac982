"""The public API of floorpilot.link: every exported name exists, once; modules stay small."""

from __future__ import annotations

import importlib
from pathlib import Path

import pytest

import floorpilot.link

MODULES = [
    "floorpilot.link",
    "floorpilot.link.board",
    "floorpilot.link.book",
    "floorpilot.link.channel",
    "floorpilot.link.client",
    "floorpilot.link.drivers",
    "floorpilot.link.frame",
    "floorpilot.link.log",
    "floorpilot.link.protocol",
    "floorpilot.link.rtt",
    "floorpilot.link.runner",
    "floorpilot.link.sender",
    "floorpilot.link.simulation",
    "floorpilot.link.transport",
    "floorpilot.link.values",
]


@pytest.mark.parametrize("name", MODULES)
def test_all_names_exist_once(name):
    module = importlib.import_module(name)
    exported = module.__all__
    assert len(set(exported)) == len(exported)
    for attr in exported:
        assert hasattr(module, attr), f"{name}.{attr}"


def test_modules_stay_under_400_lines():
    for path in Path(floorpilot.link.__file__).parent.glob("*.py"):
        assert len(path.read_text().splitlines()) < 400, path.name
