"""The body's albedo texture: skin tone from the phenotype blend, eyes and mouth painted in.

Anny blends its african, asian and caucasian targets with weights proportional to those three
phenotypes; the skin tone blends three reference albedos (sRGB, picked as typical mid-range
tones of each group, not measured data) with the same weights, in linear light, with a little
low-frequency mottling. The eyeballs and the mouth share the body's UV layout; Anny's own
body-part segmentation of that layout (``anny/data/segmentation``) says which texels are
eyeball, mouth cavity or tongue. Each iris is a disc painted around the UV of the eyeball's
most forward vertex, its radius converted from millimetres to texels by the local UV scale.
"""

from __future__ import annotations

import functools
from pathlib import Path

import numpy as np

from tailor_warp.joints import dominant_in, subtree
from tailor_warp.types import Body

# sRGB albedo of the three reference tones, in Anny's phenotype order.
REFERENCE_TONES = {
    "african": (0.36, 0.24, 0.17),
    "asian": (0.82, 0.66, 0.53),
    "caucasian": (0.91, 0.75, 0.66),
}
SCLERA = (0.86, 0.84, 0.80)
MOUTH = (0.55, 0.25, 0.25)
PUPIL = (0.03, 0.03, 0.03)
DARK_IRIS, LIGHT_IRIS = (0.22, 0.13, 0.07), (0.42, 0.33, 0.20)  # brown; lighter with the caucasian weight
IRIS_RADIUS_M, PUPIL_RADIUS_M = 0.0058, 0.0022
EYE_PARTS = ("eye_front.L", "eye_back.L", "eye_front.R", "eye_back.R")
MOUTH_PARTS = ("mouth_cavity", "tongue")
TEXTURE_SIZE = 1024


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _to_srgb(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(linear, 0.0, 1.0)
    return np.where(linear <= 0.0031308, linear * 12.92, 1.055 * linear ** (1 / 2.4) - 0.055)


def _tone_weights(phenotypes: dict[str, float]) -> np.ndarray:
    weights = np.array([phenotypes.get(name, 0.5) for name in REFERENCE_TONES], dtype=np.float64)
    return weights / weights.sum() if weights.sum() > 0 else np.full(3, 1 / 3)


def skin_tone(phenotypes: dict[str, float]) -> np.ndarray:
    """sRGB skin albedo (3,) for the phenotype blend (equal thirds when all three are zero)."""
    return _to_srgb(_tone_weights(phenotypes) @ _to_linear(np.array(list(REFERENCE_TONES.values()))))


@functools.cache
def _part_of_texel(size: int) -> tuple[np.ndarray, tuple[str, ...]]:
    """(size, size) index into the part names of Anny's UV segmentation, nearest-sampled."""
    import anny
    import OpenImageIO as oiio
    import yaml

    folder = Path(anny.__file__).parent / "data" / "segmentation"
    colors = yaml.safe_load((folder / "body_parts_segmentation.yaml").read_text())["colors"]
    pixels = oiio.ImageBuf(str(folder / "body_parts_segmentation.png")).get_pixels(oiio.UINT8)[..., :3]
    rows = ((np.arange(size) + 0.5) * pixels.shape[0] / size).astype(int)
    cols = ((np.arange(size) + 0.5) * pixels.shape[1] / size).astype(int)
    sampled = pixels[rows][:, cols].astype(np.int32)
    names = tuple(colors)
    part = np.full((size, size), -1, dtype=np.int16)
    for index, name in enumerate(names):
        part[np.all(sampled == np.array(colors[name]), axis=2)] = index
    return part, names


def _vertex_uv(body: Body) -> np.ndarray:
    """One UV per vertex (the first face corner that uses it); enough to locate points in the atlas."""
    uv = np.zeros((len(body.vertices), 2), dtype=np.float64)
    uv[body.faces.reshape(-1)[::-1]] = body.uv[body.uv_faces.reshape(-1)[::-1]]
    return uv


def _paint_irises(image: np.ndarray, body: Body, iris: np.ndarray) -> None:
    """Paint iris and pupil discs; at least 2 and 1 texels across, as the eyes' UV islands are tiny."""
    size = image.shape[0]
    vertex_uv = _vertex_uv(body)
    for eye_joint in ("eye_L", "eye_R"):
        eye = np.flatnonzero(dominant_in(body.skin_joints, subtree(body.skeleton, eye_joint)))
        front = eye[np.argmax(body.vertices[eye, 2])]
        near = eye[np.linalg.norm(body.vertices[eye] - body.vertices[front], axis=1) < 0.008]
        near = near[near != front]
        metric = np.linalg.norm(body.vertices[near] - body.vertices[front], axis=1)
        texel_per_m = np.median(np.linalg.norm(vertex_uv[near] - vertex_uv[front], axis=1) / metric) * size
        iris_texels = max(IRIS_RADIUS_M * texel_per_m, 2.0)
        col, row = vertex_uv[front, 0] * size, (1.0 - vertex_uv[front, 1]) * size
        r0, c0 = max(int(row - iris_texels) - 1, 0), max(int(col - iris_texels) - 1, 0)
        window = image[r0:int(row + iris_texels) + 2, c0:int(col + iris_texels) + 2]
        rows, cols = np.mgrid[r0:r0 + window.shape[0], c0:c0 + window.shape[1]]
        distance = np.hypot(cols + 0.5 - col, rows + 0.5 - row)
        window[distance < iris_texels] = iris
        window[distance < max(PUPIL_RADIUS_M * texel_per_m, 1.0)] = PUPIL


def skin_albedo(body: Body, size: int = TEXTURE_SIZE, seed: int = 0) -> np.ndarray:
    """The body's (size, size, 3) sRGB albedo texture in [0, 1]."""
    from scipy.ndimage import zoom

    rng = np.random.default_rng(seed)
    variation = np.zeros((size, size))
    for cells, amplitude in ((8, 0.025), (32, 0.012), (128, 0.006)):
        grid = rng.standard_normal((cells, cells))
        variation += amplitude * zoom(grid, size / cells, order=1, mode="grid-wrap")[:size, :size]
    redness = 0.01 * zoom(rng.standard_normal((16, 16)), size / 16, order=1, mode="grid-wrap")[:size, :size]
    linear = _to_linear(skin_tone(body.phenotypes))[None, None, :] * (1.0 + variation[..., None])
    linear[..., 0] *= 1.0 + redness
    image = _to_srgb(linear)

    part, names = _part_of_texel(size)
    image[np.isin(part, [names.index(n) for n in EYE_PARTS])] = SCLERA
    image[np.isin(part, [names.index(n) for n in MOUTH_PARTS])] = MOUTH
    light = _tone_weights(body.phenotypes)[2]
    _paint_irises(image, body, (1.0 - light) * np.array(DARK_IRIS) + light * np.array(LIGHT_IRIS))
    return image.astype(np.float32)
