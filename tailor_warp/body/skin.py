"""The skin's albedo: a tone from the phenotype blend, with a little natural mottling.

Anny blends its african, asian and caucasian targets with weights proportional to those three
phenotypes; the skin tone blends three reference albedos (sRGB, picked as typical mid-range
tones of each group, not measured data) with the same weights, in linear light.
"""

from __future__ import annotations

import numpy as np

# sRGB albedo of the three reference tones, in Anny's phenotype order.
REFERENCE_TONES = {
    "african": (0.36, 0.24, 0.17),
    "asian": (0.82, 0.66, 0.53),
    "caucasian": (0.91, 0.75, 0.66),
}
TEXTURE_SIZE = 1024


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _to_srgb(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, linear * 12.92, 1.055 * linear ** (1 / 2.4) - 0.055)


def skin_tone(phenotypes: dict[str, float]) -> np.ndarray:
    """sRGB skin albedo (3,) for the phenotype blend (equal thirds when all three are zero)."""
    weights = np.array([phenotypes.get(name, 0.5) for name in REFERENCE_TONES], dtype=np.float64)
    weights = weights / weights.sum() if weights.sum() > 0 else np.full(3, 1 / 3)
    linear = weights @ _to_linear(np.array(list(REFERENCE_TONES.values())))
    return _to_srgb(linear)


def skin_albedo(phenotypes: dict[str, float], size: int = TEXTURE_SIZE, seed: int = 0) -> np.ndarray:
    """An (size, size, 3) sRGB albedo: the skin tone with soft low-frequency variation (about 4 %)."""
    from scipy.ndimage import zoom

    rng = np.random.default_rng(seed)
    variation = np.zeros((size, size))
    for cells, amplitude in ((8, 0.025), (32, 0.012), (128, 0.006)):
        grid = rng.standard_normal((cells, cells))
        variation += amplitude * zoom(grid, size / cells, order=1, mode="grid-wrap")[:size, :size]
    redness = 0.01 * zoom(rng.standard_normal((16, 16)), size / 16, order=1, mode="grid-wrap")[:size, :size]
    linear = _to_linear(skin_tone(phenotypes))[None, None, :] * (1.0 + variation[..., None])
    linear[..., 0] *= 1.0 + redness
    return _to_srgb(linear).astype(np.float32)
