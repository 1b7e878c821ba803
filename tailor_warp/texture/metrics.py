"""Figures of a garment texture that the report states: seam discontinuity and mirror error.

Both sample the texture bilinearly at matching points. Along every sewn edge the two sides'
texture coordinates are taken at the same fractions of the edge, nudged a texel into each side's
triangle so the lookup reads that chart and not its gutter. Under the mirror map (x -> -x) every
triangle is compared at its centroid with the mirrored triangle at its centroid. Differences are
mean absolute sRGB differences per channel, in [0, 1].
"""

from __future__ import annotations

import numpy as np

from tailor_warp.sewing import seam_edges
from tailor_warp.texture.bake import sample_texture
from tailor_warp.texture.render import SurfaceMesh

_SAMPLES_PER_EDGE = 4


def seam_discontinuity(texture: np.ndarray, surface: SurfaceMesh) -> float:
    """Mean colour difference across every seam, sampled along it (0 where the garment has no seam)."""
    seams = seam_edges(surface.faces, surface.uv_faces, np.zeros(len(surface.faces), dtype=np.int64))
    if len(seams.a) == 0:
        return 0.0
    t = (np.arange(_SAMPLES_PER_EDGE) + 0.5) / _SAMPLES_PER_EDGE
    inward = 1.0 / texture.shape[0]
    centroid = surface.uv[surface.uv_faces].mean(axis=1)

    def points(side: np.ndarray) -> np.ndarray:
        a, b = surface.uv[side[:, 0]], surface.uv[side[:, 1]]
        along = a[:, None] + t[None, :, None] * (b - a)[:, None]
        toward = centroid[_face_of_edge(surface, side)][:, None] - along
        toward /= np.maximum(np.linalg.norm(toward, axis=2, keepdims=True), 1e-12)
        return (along + inward * toward).reshape(-1, 2)

    return float(np.abs(sample_texture(texture, points(seams.a)) - sample_texture(texture, points(seams.b))).mean())


def mirror_error(texture: np.ndarray, surface: SurfaceMesh, mirror: np.ndarray) -> float:
    """Mean colour difference between every triangle and its mirror image, at their centroids."""
    mirror = np.asarray(mirror, dtype=np.int64)
    faces = surface.faces
    keys = _triple_keys(np.sort(faces, axis=1), len(surface.vertices))
    mapped = mirror[faces]
    usable = (mapped >= 0).all(axis=1)
    wanted = _triple_keys(np.sort(np.where(mapped >= 0, mapped, 0), axis=1), len(surface.vertices))
    order = np.argsort(keys)
    found = np.clip(np.searchsorted(keys, wanted, sorter=order), 0, len(keys) - 1)
    partner = order[found]
    usable &= keys[partner] == wanted
    if not usable.any():
        return 0.0
    centroid = surface.uv[surface.uv_faces].mean(axis=1)
    return float(np.abs(sample_texture(texture, centroid[usable]) - sample_texture(texture, centroid[partner[usable]])).mean())


def _triple_keys(sorted_faces: np.ndarray, count: int) -> np.ndarray:
    return (sorted_faces[:, 0] * count + sorted_faces[:, 1]) * count + sorted_faces[:, 2]


def _face_of_edge(surface: SurfaceMesh, edges: np.ndarray) -> np.ndarray:
    """The face holding each texture-coordinate edge (i, j), in either direction."""
    count = len(surface.uv)
    starts = surface.uv_faces.ravel()
    ends = np.roll(surface.uv_faces, -1, axis=1).ravel()
    keys = np.minimum(starts, ends) * count + np.maximum(starts, ends)
    order = np.argsort(keys)
    wanted = np.minimum(edges[:, 0], edges[:, 1]) * count + np.maximum(edges[:, 0], edges[:, 1])
    return order[np.searchsorted(keys, wanted, sorter=order)] // 3
