"""Light and a cheap camera's photometry: lux classes, auto-exposure, noise, colour faults.

The scene arrives as linear albedo (0–1) times irradiance; the camera turns it into an sRGB
frame the way a webcam does:

* electrons e = albedo · E_lux · irradiance · vignetting · k_e · t / t_max, where the
  auto-exposure picks the exposure time t ≤ t_max and an analogue gain g ≤ g_max that bring
  the metered mean to mid grey; in dim light t and then g saturate and the frame darkens;
* shot noise √e and read noise r (electrons), amplified by g: lower light → more noise;
* at high gain the camera's chroma suppression desaturates, and low-frequency chroma blotches
  appear (colour noise);
* a per-frame flicker of the mains-lit illuminance, a per-site white-balance cast, and
  gamma encoding (γ = 2) to 8 bits.

Random numbers come from a noise bank made once from a seeded Generator; each frame takes a
random window of it, so a seed reproduces every frame bit for bit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import Any

import cv2
import numpy as np
from numpy.typing import NDArray

__all__ = [
    "LIGHT_CLASSES",
    "CameraPhotometry",
    "Exposure",
    "LightClass",
    "PhotometricSensor",
    "lux_for_class",
]

F32 = NDArray[Any]  # float32 images; OpenCV's stubs type its results loosely
I16 = NDArray[Any]  # int16 images (the frame in 1/32 DN), typed as loosely


class LightClass(StrEnum):
    """The paper's light classes (section VI-D)."""

    FULL = "full"
    BRIGHT = "bright"
    MEDIUM = "medium"
    DIM = "dim"
    DARK = "dark"


LIGHT_CLASSES: dict[LightClass, tuple[float, float]] = {
    LightClass.FULL: (1300.0, 1600.0),
    LightClass.BRIGHT: (1060.0, 1250.0),
    LightClass.MEDIUM: (423.0, 923.0),
    LightClass.DIM: (40.0, 50.0),
    LightClass.DARK: (4.0, 10.0),
}


def lux_for_class(light: LightClass, rng: np.random.Generator) -> float:
    """A light level drawn uniformly inside the class's lux range."""
    lo, hi = LIGHT_CLASSES[light]
    return float(rng.uniform(lo, hi))


@dataclass(frozen=True)
class CameraPhotometry:
    """Sensor and image-processing parameters of a cheap webcam (DCS-930L class)."""

    electrons_per_lux: float = 8.0  # e⁻ from albedo 1 at 1 lux and the longest exposure
    full_well_e: float = 6000.0  # e⁻ that map to white at gain 1
    read_noise_e: float = 4.0
    max_gain: float = 16.0  # analogue gain limit (24 dB)
    target_mean: float = 0.18  # auto-exposure target, linear
    vignetting: float = 0.35  # relative fall-off at the image corners
    flicker: float = 0.04  # relative amplitude of illuminance flicker
    white_balance_error: float = 0.05  # 1-σ per-channel cast of the white balance
    chroma_suppression: float = 0.6  # saturation lost at full gain
    chroma_noise: float = 0.5  # low-frequency colour noise at full gain, relative to shot


@dataclass(frozen=True)
class Exposure:
    """What the auto-exposure chose for one frame."""

    lux: float  # illuminance after flicker
    exposure: float  # t / t_max, in (0, 1]
    gain: float  # analogue gain, ≥ 1


class PhotometricSensor:
    """Turns a frame of scene albedo and irradiance into a noisy sRGB frame.

    With γ = 2 encoding the clean output is c·√e = c·(albedo_sRGB/255)·√(gain map), so the
    frame is computed in the encoded domain: one multiply by a smooth per-pixel gain (built
    at low resolution), then noise whose standard deviation is a function of the clean value
    (shot noise is variance-stabilised by the square root: σ_out = (c/2)·√(1 + r²/e)),
    looked up per pixel. State: the noise banks and the vignetting map.

    The full-resolution arithmetic is 16-bit fixed point (OpenCV's int16 paths move half the
    memory of float32 and vectorise better): the frame in 1/32 DN, the gain map scaled to
    use the int16 range, σ in 1/2ᵏ DN (k as large as fits) and the normals in 1/4096. Each
    step rounds to nearest, far below the noise itself (σ ≥ 1.6 DN before any blur).
    """

    _LOW = 4  # gain maps are built at 1/4 resolution: they are smooth
    _ONE = 32  # fixed point of the frame: int16 counts per DN (up to 1023 DN, then saturated)
    _Z_ONE = 4096  # fixed point of the noise bank: counts per σ (up to ±8 σ)
    _STRIP_ROWS = 48  # rows per strip of the pointwise passes: ~1/3 MB of buffers, cache-sized

    def __init__(
        self, width_px: int, height_px: int, params: CameraPhotometry, rng: np.random.Generator
    ) -> None:
        self.params = params
        self.width_px, self.height_px = width_px, height_px
        # A flat bank of normals: each frame takes a contiguous window at a random offset.
        self._frame_size = height_px * width_px * 3
        bank = rng.standard_normal(2 * self._frame_size, dtype=np.float32) * self._Z_ONE
        self._bank = np.clip(np.rint(bank), -32767, 32767).astype(np.int16)
        small = (height_px // 16 + 4, width_px // 16 + 4, 3)
        self._chroma_bank = rng.standard_normal((8, *small), dtype=np.float32)
        self._chroma_bank -= self._chroma_bank.mean(axis=3, keepdims=True)  # colour only
        cast = 1 + params.white_balance_error * rng.standard_normal(3)
        self.white_balance = (cast / cast.mean()).astype(np.float32)  # BGR gains, mean 1
        # σ tables by encode scale: at gain 1 and at the gain limit the scale repeats
        self._sigma_tables: dict[float, tuple[NDArray[np.int16], int]] = {}
        lw, lh = width_px // self._LOW, height_px // self._LOW
        yy, xx = np.mgrid[0:lh, 0:lw].astype(np.float32)
        r2 = ((xx - (lw - 1) / 2) ** 2 + (yy - (lh - 1) / 2) ** 2) / (
            ((lw - 1) / 2) ** 2 + ((lh - 1) / 2) ** 2
        )
        self.vignette_low = (1 - params.vignetting * r2).astype(np.float32)
        # Work buffers, reused every frame: allocating (and page-faulting) fresh full-frame
        # float arrays costs as much as the arithmetic itself.
        # The pointwise passes work a strip of rows at a time in strip buffers (see capture).
        full = (height_px, width_px, 3)
        self._buffers: dict[str, NDArray[Any]] = {
            name: np.empty(full, np.int16) for name in ("gain", "out", "blur", "blotches")
        }
        strip = (min(self._STRIP_ROWS, height_px), width_px, 3)
        self._strips: dict[str, NDArray[Any]] = {
            name: np.empty(strip, np.int16) for name in ("albedo", "out", "mixed", "sigma", "noise")
        }
        self._strips["clean"] = np.empty(strip, np.uint8)
        # the strips: each one's rows and its row count (the last one shorter)
        self._row_strips = [
            (
                slice(r0, min(r0 + self._STRIP_ROWS, height_px)),
                min(self._STRIP_ROWS, height_px - r0),
            )
            for r0 in range(0, height_px, self._STRIP_ROWS)
        ]
        # the chroma suppression's mix: keep · I + (1 − keep) · (each row the BGR luma weights)
        luma = np.array([0.114, 0.587, 0.299], np.float32)
        self._identity = np.eye(3)
        self._luma_rows = np.ones((3, 1)) * luma

    @property
    def low_size(self) -> tuple[int, int]:
        """(width, height) of the low-resolution irradiance the sensor expects."""
        return (self.width_px // self._LOW, self.height_px // self._LOW)

    @property
    def nbytes(self) -> int:
        buffers = sum(b.nbytes for b in (*self._buffers.values(), *self._strips.values()))
        return int(
            self._bank.nbytes + self._chroma_bank.nbytes + self.vignette_low.nbytes + buffers
        )

    def expose(self, scene_mean: float, lux: float, rng: np.random.Generator) -> Exposure:
        """Auto-exposure for a scene whose mean albedo·irradiance is `scene_mean`."""
        p = self.params
        flickered = lux * (1 + p.flicker * math.sin(rng.uniform(0, math.tau)))
        e_mean_max = max(scene_mean * flickered * p.electrons_per_lux, 1e-9)
        needed = p.target_mean * p.full_well_e / e_mean_max  # = gain · (t / t_max)
        exposure = min(1.0, needed)
        gain = min(p.max_gain, max(1.0, needed / exposure))
        return Exposure(lux=flickered, exposure=exposure, gain=gain)

    def encode_scale(self, exposure: Exposure) -> float:
        """c: output DN per √electron."""
        return 255.0 * math.sqrt(exposure.gain / self.params.full_well_e)

    def capture(
        self,
        sqrt_albedo: NDArray[Any],
        irradiance_low: F32,
        exposure: Exposure,
        rng: np.random.Generator,
        *,
        blur: tuple[float, int] = (0.0, 0),
    ) -> NDArray[Any]:
        """`sqrt_albedo`: (H, W, 3) 255·√(linear albedo) (the sRGB DN), glare included, as
        uint8 or, where it has fractions or exceeds 255, float32; `irradiance_low`: (H/4, W/4)
        float32 relative illuminance; `blur`: (defocus σ px, motion streak px). Returns the
        sRGB uint8 frame.

        The per-pixel passes run a strip of `_STRIP_ROWS` rows at a time, so their strip
        buffers stay in the CPU cache: each is pointwise, so the frame is the same as one
        pass over the whole frame per step. Only the blur needs the whole exposed frame."""
        c = self.encode_scale(exposure)
        gain, gain_scale = self._gain_map(irradiance_low, exposure, c, sqrt_albedo.dtype)
        defocus, streak = blur
        blurred = defocus > 0 or streak >= 2
        if blurred:
            out = self._blurred(self._exposed(sqrt_albedo, gain, gain_scale), defocus, streak)
        strength = (exposure.gain - 1) / max(self.params.max_gain - 1, 1e-9)
        chroma = self._chroma_faults(c, strength, rng) if strength > 0 else None
        if c not in self._sigma_tables:
            if len(self._sigma_tables) >= 8:
                self._sigma_tables.clear()
            self._sigma_tables[c] = self._sigma_table(c)
        table, sigma_one = self._sigma_tables[c]
        offset = int(rng.integers(0, self._frame_size))
        z = self._bank[offset : offset + self._frame_size].reshape(self.height_px, self.width_px, 3)
        noise_scale = self._ONE / (self._Z_ONE * sigma_one)
        frame = np.empty((self.height_px, self.width_px, 3), np.uint8)
        s = self._strips
        for rows, n in self._row_strips:
            if blurred:
                out_rows = out[rows]
            else:
                out_rows = self._exposed_rows(
                    sqrt_albedo[rows], gain[rows], gain_scale, s["albedo"][:n], s["out"][:n]
                )
            if chroma is not None:
                mix, big = chroma
                out_rows = cv2.transform(out_rows, mix, dst=s["mixed"][:n])
                cv2.add(out_rows, big[rows], dst=out_rows)
            self._noisy_rows(out_rows, z[rows], table, noise_scale, frame[rows])
        return frame

    def _gain_map(
        self, irradiance_low: F32, exposure: Exposure, c: float, dtype: np.dtype[Any]
    ) -> tuple[NDArray[Any], float]:
        """The full-resolution per-pixel gain (vignetting, irradiance, exposure, white balance,
        encode scale c) and the scale that turns albedo · gain into the 1/32 DN int16 frame:
        for uint8 albedo an int16 map scaled to fill the int16 range, else float32."""
        p = self.params
        e_per_albedo = exposure.lux * p.electrons_per_lux * exposure.exposure
        root = cv2.sqrt(cv2.multiply(self.vignette_low, irradiance_low, scale=e_per_albedo))
        per_channel = [c * math.sqrt(w) / 255.0 for w in self.white_balance.tolist()]  # BGR
        size = (self.width_px, self.height_px)
        if dtype == np.uint8:  # the usual case: all in int16
            gain_one = 32767 / max(float(root.max()) * max(per_channel), 1e-30)
            gain_low = cv2.merge(
                [cv2.multiply(root, k * gain_one, dtype=cv2.CV_16S) for k in per_channel]
            )
            gain16 = cv2.resize(
                gain_low, size, dst=self._buffers["gain"], interpolation=cv2.INTER_LINEAR
            )
            return gain16, self._ONE / gain_one
        gain_low = cv2.merge([root * np.float32(k) for k in per_channel])
        return cv2.resize(gain_low, size, interpolation=cv2.INTER_LINEAR), float(self._ONE)

    def _exposed(self, sqrt_albedo: NDArray[Any], gain: NDArray[Any], scale: float) -> I16:
        """The clean int16 frame (1/32 DN) of the whole image, strip by strip, in the
        "out" buffer."""
        out = self._buffers["out"]
        s = self._strips
        for rows, n in self._row_strips:
            self._exposed_rows(sqrt_albedo[rows], gain[rows], scale, s["albedo"][:n], out[rows])
        return out

    @staticmethod
    def _exposed_rows(
        sqrt_albedo: NDArray[Any],
        gain: NDArray[Any],
        scale: float,
        albedo16: I16,
        dst: I16,
    ) -> I16:
        """albedo · gain · `scale`, rounded into the int16 rows `dst`; uint8 albedo goes
        through `albedo16` first (OpenCV's mixed-type multiply is several times slower)."""
        if sqrt_albedo.dtype == np.uint8:
            np.copyto(albedo16, sqrt_albedo)
            return cv2.multiply(albedo16, gain, dst=dst, scale=scale)
        return cv2.multiply(sqrt_albedo, gain, dst=dst, scale=scale, dtype=cv2.CV_16S)

    def _blurred(self, out: I16, defocus_px: float, streak_px: int) -> I16:
        """Defocus (Gaussian σ `defocus_px`, the kernel reaching 3 σ; OpenCV's default for
        float is 4 σ) and a horizontal motion streak of `streak_px`, on the int16 frame."""
        b = self._buffers
        if defocus_px > 0:
            k = 2 * math.ceil(3 * defocus_px) + 1
            out = cv2.GaussianBlur(out, (k, k), defocus_px, dst=b["blur"])
        if streak_px >= 2:
            out = cv2.blur(out, (streak_px, 1), dst=b["out"] if out is b["blur"] else b["blur"])
        return out

    def _noisy_rows(
        self,
        out: I16,
        z: I16,
        table: I16,
        noise_scale: float,
        dst: NDArray[Any],
    ) -> None:
        """Rows of the int16 frame `out` (1/32 DN) plus their noise, rounded and saturated to
        0–255 into `dst`: σ looked up from the clean value, times the bank's normals `z`."""
        s = self._strips
        n = len(out)
        one = self._ONE
        clean = cv2.convertScaleAbs(out, dst=s["clean"][:n], alpha=1 / one)
        sigma = cv2.LUT(clean, table, dst=s["sigma"][:n])
        noise = cv2.multiply(z, sigma, dst=s["noise"][:n], scale=noise_scale)
        cv2.addWeighted(out, 1 / one, noise, 1 / one, 0.0, dst=dst, dtype=cv2.CV_8U)

    def _sigma_table(self, c: float) -> tuple[NDArray[np.int16], int]:
        """σ of the encoded output for each clean output value (shot + read noise), in
        int16 counts, and the counts per DN (a power of two, as large as fits)."""
        v = np.arange(256, dtype=np.float64)
        electrons = np.maximum((v / c) ** 2, 0.25)
        sigma = 0.5 * c * np.sqrt(1 + self.params.read_noise_e**2 / electrons)
        one = 2 ** math.floor(math.log2(32767 / float(sigma.max())))
        return np.rint(sigma * one).astype(np.int16), one

    def _chroma_faults(
        self, c: float, strength: float, rng: np.random.Generator
    ) -> tuple[F32, I16]:
        """High gain: chroma suppression (desaturation) and low-frequency colour blotches, for
        the int16 frame (1/32 DN): the 3×3 colour mix to apply to each pixel, then the
        blotches to add (full resolution, int16)."""
        p = self.params
        keep = 1 - p.chroma_suppression * strength
        mix = (keep * self._identity + (1 - keep) * self._luma_rows).astype(np.float32)
        blot = self._chroma_bank[int(rng.integers(len(self._chroma_bank)))]
        oy, ox = (int(v) for v in rng.integers(0, 4, size=2))
        small = blot[oy : oy + self.height_px // 16, ox : ox + self.width_px // 16]
        scale = 0.5 * c * p.chroma_noise * strength * self._ONE
        big = cv2.resize(
            cv2.multiply(small, scale, dtype=cv2.CV_16S),  # rounded
            (self.width_px, self.height_px),
            dst=self._buffers["blotches"],
            interpolation=cv2.INTER_LINEAR,
        )
        return mix, big
