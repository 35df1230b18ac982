"""Floor textures: every texel is drawn, so a texture depends on its seed alone."""

from __future__ import annotations

from typing import Any

import numpy as np
import pytest

from floorpilot.sim import floors
from floorpilot.sim.site import FloorKind


def _texture(kind: FloorKind, fill: float, monkeypatch: pytest.MonkeyPatch) -> np.ndarray:
    """The texture of `kind` made with every `np.empty` array starting as `fill`: what a
    texel never drawn would show."""
    empty = np.empty

    def poisoned(shape: Any, dtype: Any = float, order: str = "C", **kwargs: Any) -> np.ndarray:
        out = empty(shape, dtype, order, **kwargs)
        if np.issubdtype(out.dtype, np.integer):
            out.fill(np.iinfo(out.dtype).max if fill else 0)
        else:
            out.fill(fill)
        return out

    floors.make_floor_texture.cache_clear()
    with monkeypatch.context() as m:
        m.setattr(np, "empty", poisoned)
        # 1.2 m of 4 mm texels: 256 texel rows, not a multiple of the 6 rows of planks
        texture = floors.make_floor_texture(kind, 7, period_m=1.2, texel_m=0.004)
    floors.make_floor_texture.cache_clear()
    return np.array(texture.levels[0])


@pytest.mark.parametrize("kind", list(FloorKind))
def test_every_texel_of_a_floor_is_drawn(kind, monkeypatch):
    dark = _texture(kind, 0.0, monkeypatch)
    bright = _texture(kind, 1e4, monkeypatch)
    assert dark.shape == (256, 256, 3)
    assert np.array_equal(dark, bright)
