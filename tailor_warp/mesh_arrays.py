"""Mesh arrays as every stage takes them: (V, 3) float64 vertices and (F, 3) int32 triangles."""

from __future__ import annotations

import numpy as np

from tailor_warp.errors import InvalidMeshError


def checked_mesh(vertices: np.ndarray, faces: np.ndarray, name: str = "mesh") -> tuple[np.ndarray, np.ndarray]:
    """``(vertices (V,3) float64, faces (F,3) int32)`` after checking shapes, indices and finiteness."""
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or len(v) == 0:
        raise InvalidMeshError(f"{name} vertices have shape {v.shape}: expected (V, 3) with V >= 1")
    if not np.isfinite(v).all():
        raise InvalidMeshError(f"{name} vertices contain NaN or infinity: expected finite coordinates")
    if f.ndim != 2 or f.shape[1] != 3 or len(f) == 0 or not np.issubdtype(f.dtype, np.integer):
        raise InvalidMeshError(f"{name} faces have shape {f.shape} and dtype {f.dtype}: expected (F, 3) integers with F >= 1")
    if f.min() < 0 or f.max() >= len(v):
        raise InvalidMeshError(f"{name} faces index vertices {f.min()}..{f.max()}: expected indices in [0, {len(v) - 1}]")
    return v, f.astype(np.int32)
