"""Refinement of a baked texture: unseen texels filled so both sides of every seam agree.

A bake (:func:`tailor_warp.texture.bake.bake`) leaves texels no view saw (weight 0). They are
filled in three steps:

1. **Seams**: texels along both sides of every sewn edge take the weighted mean of the two
   sides, sampled at matching points of the edge, so colour crosses the seam without a step, and a
   side no view saw takes the other's colour;
2. **Charts**: what is still unseen inside a chart is filled by OpenImageIO's push-pull
   (``ImageBufAlgo.fillholes_pushpull``) from that chart's own texels only, so islands never bleed
   into each other;
3. **Gutters**: texels outside every chart copy the nearest chart texel, so filtering and mip
   levels at a chart's border read the chart.

Optionally the result is upsampled 2x (OpenImageIO's Lanczos resize).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import ndimage

from tailor_warp.sewing import seam_edges
from tailor_warp.texture.bake import TexelMap
from tailor_warp.texture.pattern_space import chart_labels
from tailor_warp.texture.render import SurfaceMesh

_SAMPLES_PER_TEXEL = 2.0  # points per texel of edge length where seam sides are matched


@dataclass
class Refined:
    """The filled texture, and how much of the charts the bake saw and the fill reached."""

    texture: np.ndarray  # (S, S, C) float32 (2S with upsampling)
    seen: float  # fraction of chart texels some view saw
    coverage: float  # fraction of chart texels holding a value after the fill


def refine(texture: np.ndarray, weight: np.ndarray, surface: SurfaceMesh, texels: TexelMap, upsample: bool = False) -> Refined:
    """Fill a baked texture's unseen texels (see the module's steps)."""
    image = np.array(texture, dtype=np.float32, copy=True)
    if image.ndim == 2:
        image = image[:, :, None]
    charts = texels.charts
    known = (np.asarray(weight) > 0.0) & charts
    seen = float(known.sum() / max(charts.sum(), 1))
    known = _agree_across_seams(image, np.asarray(weight, dtype=np.float64), known, surface, texels)
    labels = chart_labels(surface)[surface.uv_faces[:, 0]]
    chart_of_texel = np.where(charts, labels[np.maximum(texels.face, 0)], -1)
    for chart in np.unique(chart_of_texel[charts]):
        inside = chart_of_texel == chart
        holes = inside & ~known
        if holes.any() and (inside & known).any():
            image[holes] = _pushpull(image, inside & known)[holes]
            known |= holes
    coverage = float((known & charts).sum() / max(charts.sum(), 1))
    if known.any():
        nearest = ndimage.distance_transform_edt(~known, return_distances=False, return_indices=True)
        image = image[nearest[0], nearest[1]]
    if upsample:
        image = _resized(image, 2 * image.shape[0])
    return Refined(image, seen, coverage)


def _agree_across_seams(image: np.ndarray, weight: np.ndarray, known: np.ndarray, surface: SurfaceMesh,
                        texels: TexelMap) -> np.ndarray:
    """Give the texels on both sides of every seam their weighted mean; returns the texels now known."""
    seams = seam_edges(surface.faces, surface.uv_faces, np.zeros(len(surface.faces), dtype=np.int64))
    if len(seams.a) == 0:
        return known
    size = texels.size
    charts = texels.charts
    nearest = ndimage.distance_transform_edt(~charts, return_distances=False, return_indices=True)
    uv = surface.uv
    length = np.linalg.norm(uv[seams.a[:, 1]] - uv[seams.a[:, 0]], axis=1) * size
    count = np.maximum(np.ceil(length * _SAMPLES_PER_TEXEL).astype(np.int64), 1)
    edge = np.repeat(np.arange(len(seams.a)), count)
    t = (np.arange(count.sum()) - np.repeat(np.cumsum(count) - count, count) + 0.5) / np.repeat(count, count)

    def texel_of(side: np.ndarray) -> np.ndarray:
        points = uv[side[edge, 0]] + t[:, None] * (uv[side[edge, 1]] - uv[side[edge, 0]])
        col = np.clip((points[:, 0] * size).astype(np.int64), 0, size - 1)
        row = np.clip(((1.0 - points[:, 1]) * size).astype(np.int64), 0, size - 1)
        return nearest[0][row, col] * size + nearest[1][row, col]

    ta, tb = texel_of(seams.a), texel_of(seams.b)
    flat = image.reshape(-1, image.shape[2])
    w = np.where(known.ravel(), np.maximum(weight.ravel(), 1e-12), 0.0)
    wa, wb = w[ta], w[tb]
    total = wa + wb
    good = total > 0.0
    mean = (wa[good, None] * flat[ta[good]] + wb[good, None] * flat[tb[good]]) / total[good, None]
    sums = np.zeros_like(flat, dtype=np.float64)
    hits = np.zeros(len(flat))
    for side in (ta[good], tb[good]):
        np.add.at(sums, side, mean)
        np.add.at(hits, side, 1.0)
    touched = hits > 0.0
    flat[touched] = (sums[touched] / hits[touched, None]).astype(np.float32)
    return known | touched.reshape(known.shape)


def _pushpull(image: np.ndarray, known: np.ndarray) -> np.ndarray:
    """The image with every texel outside ``known`` filled by push-pull from the known ones."""
    import OpenImageIO as oiio

    channels = image.shape[2]
    alpha = known.astype(np.float32)[:, :, None]
    source = oiio.ImageBuf(np.ascontiguousarray(np.concatenate([image * alpha, alpha], axis=2)))
    spec = source.spec()
    spec.alpha_channel = channels
    source.set_write_format(oiio.FLOAT)
    filled = oiio.ImageBufAlgo.fillholes_pushpull(source)
    return np.asarray(filled.get_pixels(oiio.FLOAT))[:, :, :channels]


def _resized(image: np.ndarray, size: int) -> np.ndarray:
    import OpenImageIO as oiio

    source = oiio.ImageBuf(np.ascontiguousarray(image, dtype=np.float32))
    out = oiio.ImageBufAlgo.resize(source, roi=oiio.ROI(0, size, 0, size, 0, 1, 0, image.shape[2]))
    return np.asarray(out.get_pixels(oiio.FLOAT), dtype=np.float32)
