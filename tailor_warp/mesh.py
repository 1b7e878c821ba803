"""Mesh topology that neither libigl nor trimesh gives as one call, on plain (F, 3) arrays.

trimesh's ``face_adjacency`` drops edges shared by more than two faces, and libigl's
``triangle_triangle_adjacency`` keeps one neighbour per side; the losses and the fit report need
every pair of faces meeting at an edge, non-manifold ones included.
"""

from __future__ import annotations

import igl
import numpy as np


def edge_face_pairs(faces: np.ndarray) -> np.ndarray:
    """(P, 2) int32: every pair of faces sharing an edge (all pairs at a non-manifold edge)."""
    f = np.asarray(faces, dtype=np.int64)
    _, _, edge_of, _, _ = igl.unique_edge_map(f)
    face_of = np.tile(np.arange(len(f)), 3)  # igl's directed edges run column by column
    order = np.argsort(edge_of, kind="stable")
    sorted_edges, sorted_faces = edge_of[order], face_of[order]
    starts = np.flatnonzero(np.r_[True, sorted_edges[1:] != sorted_edges[:-1]])
    counts = np.diff(np.r_[starts, len(sorted_edges)])
    pairs = [
        (sorted_faces[s + a], sorted_faces[s + b])
        for s, c in zip(starts[counts > 1], counts[counts > 1])
        for a in range(c)
        for b in range(a + 1, c)
    ]
    return np.asarray(pairs, dtype=np.int32).reshape(-1, 2)
