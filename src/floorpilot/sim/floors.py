"""Procedural floor albedo textures, periodic so one tile covers any site.

Each texture is an sRGB ``uint8`` (N, N, 3) BGR image of a square floor patch of
`period_m` metres that wraps seamlessly; the renderer samples it with wrap-around and breaks
the repetition with a non-periodic low-frequency light map. Tiles and planks divide the
period exactly so grout lines and plank joints continue across the seam.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

from floorpilot.sim.site import FloorKind

__all__ = ["FloorTexture", "make_floor_texture"]

U8Image = NDArray[np.uint8]


class FloorTexture:
    """A periodic albedo texture with its mip pyramid (level k has texel 2^k · texel_m)."""

    def __init__(self, image_bgr: U8Image, period_m: float) -> None:
        if image_bgr.ndim != 3 or image_bgr.shape[0] != image_bgr.shape[1]:
            raise ValueError("FloorTexture: expected a square (N, N, 3) image")
        self.period_m = period_m
        self.texel_m = period_m / image_bgr.shape[0]
        self.levels: list[U8Image] = [image_bgr]
        while self.levels[-1].shape[0] >= 32 and self.levels[-1].shape[0] % 2 == 0:
            self.levels.append(_pyr_down_wrapped(self.levels[-1]))
        # Each level also tiled k × k (2 at full resolution, 3 below) so that a band of rows
        # usually fits without wrap-around sampling, which OpenCV does far more slowly.
        self.tiles = tuple(2 if i == 0 else 3 for i in range(len(self.levels)))
        self.tiled: list[U8Image] = [
            np.ascontiguousarray(np.tile(level, (k, k, 1)))
            for level, k in zip(self.levels, self.tiles, strict=True)
        ]

    @property
    def nbytes(self) -> int:
        return sum(t.nbytes for t in self.tiled) + sum(level.nbytes for level in self.levels)


def _pyr_down_wrapped(img: U8Image) -> U8Image:
    pad = 4
    padded = np.pad(img, ((pad, pad), (pad, pad), (0, 0)), mode="wrap")
    down = cv2.pyrDown(padded)
    return np.ascontiguousarray(down[pad // 2 : -pad // 2, pad // 2 : -pad // 2])


def _noise(
    rng: np.random.Generator, n: int, cells: int, *, octaves: int = 1, cells_x: int | None = None
) -> NDArray[np.float32]:
    """Smooth periodic value noise in [-1, 1]-ish: random grid upsampled with wrap.
    `cells_x` (default `cells`) makes it anisotropic: fewer cells along x stretch it."""
    out = np.zeros((n, n), np.float32)
    amp, total = 1.0, 0.0
    for o in range(octaves):
        c = cells * (2**o)
        cx = (cells_x or cells) * (2**o)
        grid = rng.standard_normal((c, cx)).astype(np.float32)
        tiled = np.tile(grid, (3, 3))
        up = cv2.resize(tiled, (3 * n, 3 * n), interpolation=cv2.INTER_CUBIC)
        out += amp * up[n : 2 * n, n : 2 * n]
        total += amp
        amp *= 0.5
    return out / total


def _bgr(rgb: tuple[float, float, float]) -> NDArray[np.float32]:
    return np.array([rgb[2], rgb[1], rgb[0]], np.float32)


def _finish(img: NDArray[np.float32]) -> U8Image:
    return np.clip(img, 0, 255).astype(np.uint8)


def _tiles(
    rng: np.random.Generator,
    n: int,
    period_m: float,
    tile_m: float,
    base_rgb: tuple[float, float, float],
    grout_rgb: tuple[float, float, float],
    grout_m: float,
    tile_jitter: float,
) -> tuple[NDArray[np.float32], NDArray[np.intp], NDArray[np.bool_]]:
    """Square tiles with grout lines: (image, tile index map, grout mask)."""
    per = round(period_m / tile_m)
    px = np.arange(n)
    cell = (px * per) // n  # tile index along each axis
    pos_in = (px * per) % n / n * tile_m  # metres inside the tile
    grout_1d = (pos_in < grout_m / 2) | (pos_in > tile_m - grout_m / 2)
    grout = grout_1d[:, None] | grout_1d[None, :]
    index = cell[:, None] * per + cell[None, :]
    shade = 1 + tile_jitter * rng.standard_normal(per * per).astype(np.float32)
    img = np.empty((n, n, 3), np.float32)
    img[:] = _bgr(base_rgb)
    img *= shade[index][..., None]
    img[grout] = _bgr(grout_rgb)
    return img, index, grout


@functools.lru_cache(maxsize=4)
def make_floor_texture(
    kind: FloorKind, seed: int, *, period_m: float = 4.0, texel_m: float = 0.002
) -> FloorTexture:
    """A periodic albedo texture for `kind` (sRGB BGR uint8), the same for the same seed.
    Cached: renderers of one site share it (treat it as read-only)."""
    rng = np.random.default_rng(seed)
    n = round(period_m / texel_m)
    n -= n % 64
    speck = rng.standard_normal((n, n)).astype(np.float32)
    if kind is FloorKind.CLEAN:
        img, _, grout = _tiles(rng, n, period_m, 0.5, (214, 211, 204), (160, 156, 150), 0.004, 0.02)
        img *= (1 + 0.015 * speck)[..., None]
        img *= (1 + 0.03 * _noise(rng, n, 8))[..., None]
    elif kind is FloorKind.CHECKER:
        img, index, grout = _tiles(
            rng, n, period_m, 0.4, (200, 196, 186), (120, 118, 114), 0.003, 0.02
        )
        per = round(period_m / 0.4)
        dark = ((index // per) + (index % per)) % 2 == 1
        img[dark & ~grout] *= np.float32(0.22)
        img *= (1 + 0.02 * speck)[..., None]
    elif kind is FloorKind.TILES:
        img, index, grout = _tiles(
            rng, n, period_m, 0.5, (196, 180, 150), (140, 130, 115), 0.004, 0.03
        )
        _tile_motifs(img, rng, n, period_m, 0.5)
        img *= (1 + 0.02 * speck)[..., None]
    elif kind is FloorKind.WOOD:
        img = _wood(rng, n, period_m, speck)
    elif kind is FloorKind.CARPET:
        img = _carpet(rng, n, speck)
    else:  # pragma: no cover - exhaustive over FloorKind
        raise ValueError(f"unknown floor kind {kind!r}")
    return FloorTexture(_finish(img), period_m)


def _tile_motifs(
    img: NDArray[np.float32], rng: np.random.Generator, n: int, period_m: float, tile_m: float
) -> None:
    """Decorate every tile with a motif: rosettes, rings and diamonds in muted colours."""
    per = round(period_m / tile_m)
    tp = n // per
    motif = np.zeros((tp, tp, 3), np.float32)
    mask = np.zeros((tp, tp), np.float32)
    c = tp // 2
    colours = [(150, 60, 45), (60, 90, 140), (70, 120, 80), (40, 40, 45)]
    col = colours[int(rng.integers(len(colours)))]
    cv2.circle(mask, (c, c), int(tp * 0.30), 1.0, thickness=max(2, tp // 40), lineType=cv2.LINE_AA)
    cv2.circle(mask, (c, c), int(tp * 0.08), 1.0, thickness=-1, lineType=cv2.LINE_AA)
    diamond = np.array([[c, tp // 10], [tp - tp // 10, c], [c, tp - tp // 10], [tp // 10, c]])
    cv2.polylines(mask, [diamond.astype(np.int32)], True, 1.0, max(2, tp // 50), cv2.LINE_AA)
    for qx, qy in ((0, 0), (tp, 0), (0, tp), (tp, tp)):
        cv2.circle(mask, (qx, qy), int(tp * 0.14), 1.0, thickness=-1, lineType=cv2.LINE_AA)
    motif[:] = _bgr(col)
    tiled_mask = np.tile(mask, (per, per))[:n, :n, None]
    tiled_motif = np.tile(motif, (per, per, 1))[:n, :n]
    img *= 1 - 0.85 * tiled_mask
    img += 0.85 * tiled_mask * tiled_motif


def _wood(
    rng: np.random.Generator, n: int, period_m: float, speck: NDArray[np.float32]
) -> NDArray[np.float32]:
    plank_w = 0.2
    rows = max(1, round(period_m / plank_w))
    # each row of planks from edges[r] to edges[r + 1]: together every texel row (n need
    # not be a multiple of the row count)
    edges = [r * n // rows for r in range(rows + 1)]
    img = np.empty((n, n, 3), np.float32)
    grain_noise = _noise(rng, n, 160, cells_x=6)
    y = np.arange(n, dtype=np.float32)
    for r in range(rows):
        band = slice(edges[r], edges[r + 1])
        cuts = np.sort(rng.uniform(0, n, size=int(rng.integers(2, 5)))).astype(int)
        starts = np.concatenate([[0], cuts])
        ends = np.concatenate([cuts, [n]])
        joints = []
        for k, (a, b) in enumerate(zip(starts, ends, strict=True)):
            tone = rng.uniform(0.8, 1.15)
            base = _bgr((150 * tone, 102 * tone, 62 * tone))
            freq = rng.uniform(0.08, 0.2)
            phase = rng.uniform(0, math.tau)
            rows_px = y[band] - edges[r]
            grain = np.sin(freq * rows_px[:, None] + phase + 2.5 * grain_noise[band, a:b])
            seg = base[None, None, :] * (1 + 0.10 * grain[..., None])
            img[band, a:b] = seg
            if k > 0 or a > 0:
                joints.append(a)
        for a in joints:  # once the row is filled (two cuts may fall on one texel)
            img[band, max(a - 1, 0) : a + 1] *= 0.55  # plank end joint
        img[edges[r] : edges[r] + 2] *= 0.5  # joint between rows
    img *= (1 + 0.03 * speck)[..., None]
    return img


def _carpet(rng: np.random.Generator, n: int, speck: NDArray[np.float32]) -> NDArray[Any]:
    base = _bgr((118, 112, 120)) if rng.random() < 0.5 else _bgr((150, 132, 104))
    img = np.empty((n, n, 3), np.float32)
    img[:] = base
    img *= (1 + 0.18 * speck)[..., None]
    img *= (1 + 0.08 * _noise(rng, n, 32, octaves=3))[..., None]
    flecks = rng.random((n, n)) < 0.004
    palette = np.array(
        [_bgr((180, 40, 40)), _bgr((40, 110, 170)), _bgr((200, 180, 60)), _bgr((30, 30, 30))]
    )
    img[flecks] = palette[rng.integers(len(palette), size=int(flecks.sum()))]
    return cv2.GaussianBlur(img, (3, 3), 0.6)
