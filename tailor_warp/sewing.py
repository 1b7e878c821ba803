"""A garment's sewing data read off its mesh: panel outlines and seams in pattern space.

A garment mesh is welded from its panels: ``faces`` index the welded 3D vertices, ``uv_faces``
index the panels' own points (one per panel corner). A mesh edge whose two triangles see it
through different uv points is where two panel edges are sewn together, so the seams are those
edges, each named by the uv points of both sides. A panel's outline is the boundary loop of its
triangles in uv space (libigl), whether the edge is sewn or left open (a hem, a neckline).
"""

from __future__ import annotations

from dataclasses import dataclass

import igl
import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from tailor_warp.types import Garment


@dataclass
class SeamEdges:
    """Every sewn mesh edge: ``a[i]`` and ``b[i]`` are its two sides as uv-point pairs.

    ``a[i, 0]`` and ``b[i, 0]`` sit on the same 3D vertex (as do ``a[i, 1]`` and ``b[i, 1]``);
    ``panel_a[i] <= panel_b[i]`` are the panels of the two sides (equal where a panel is sewn to
    itself, a sleeve closed into a tube).
    """

    a: np.ndarray  # (S, 2) int uv indices
    b: np.ndarray  # (S, 2)
    panel_a: np.ndarray  # (S,) int
    panel_b: np.ndarray  # (S,)


def seam_edges(faces: np.ndarray, uv_faces: np.ndarray, panel_of_face: np.ndarray) -> SeamEdges:
    """The sewn edges of a welded mesh (see :class:`SeamEdges`)."""
    faces = np.asarray(faces, dtype=np.int64)
    uv_faces = np.asarray(uv_faces, dtype=np.int64)
    k0, k1 = np.array([0, 1, 2]), np.array([1, 2, 0])
    v0, v1 = faces[:, k0].ravel(), faces[:, k1].ravel()
    t0, t1 = uv_faces[:, k0].ravel(), uv_faces[:, k1].ravel()
    face = np.repeat(np.arange(len(faces)), 3)
    flip = v0 > v1  # orient every half-edge from its smaller vertex so both sides compare
    lo, hi = np.where(flip, v1, v0), np.where(flip, v0, v1)
    u_lo, u_hi = np.where(flip, t1, t0), np.where(flip, t0, t1)
    order = np.lexsort((hi, lo))
    lo, hi, u_lo, u_hi, face = lo[order], hi[order], u_lo[order], u_hi[order], face[order]
    pair = np.flatnonzero((lo[:-1] == lo[1:]) & (hi[:-1] == hi[1:]))  # interior edges: two half-edges
    first, second = pair, pair + 1
    sewn = (u_lo[first] != u_lo[second]) | (u_hi[first] != u_hi[second])
    first, second = first[sewn], second[sewn]
    panel_of_face = np.asarray(panel_of_face, dtype=np.int64)
    a, b = np.stack([u_lo[first], u_hi[first]], axis=1), np.stack([u_lo[second], u_hi[second]], axis=1)
    pa, pb = panel_of_face[face[first]], panel_of_face[face[second]]
    # side a on the panel listed first, so one seam's edges all face the same way; a panel sewn to
    # itself has its two sides on two separate runs of its outline (a dart's meet at its tip, the
    # point both sides share, which therefore links neither): side a on the run found first
    own = pa == pb
    both = np.concatenate([a[own], b[own]])
    tips = np.unique(a[own][a[own] == b[own]])
    n = int(uv_faces.max()) + 1
    link = ~np.isin(both, tips).any(axis=1)
    _, run = connected_components(coo_matrix((np.ones(int(link.sum())), (both[link, 0], both[link, 1])), shape=(n, n)), directed=False)

    def run_of(edges: np.ndarray) -> np.ndarray:
        return run[np.where(np.isin(edges[:, 0], tips), edges[:, 1], edges[:, 0])]

    swap = pa > pb
    swap[own] = run_of(a[own]) > run_of(b[own])
    a[swap], b[swap] = b[swap].copy(), a[swap].copy()
    pa, pb = np.minimum(pa, pb), np.maximum(pa, pb)
    return SeamEdges(a=a, b=b, panel_a=pa, panel_b=pb)


def garment_seams(garment: Garment) -> SeamEdges:
    return seam_edges(garment.faces, garment.uv_faces, garment.panel_of_face)


def panel_outlines(uv_faces: np.ndarray, panel_of_face: np.ndarray, n_panels: int) -> list[list[np.ndarray]]:
    """Per panel, its boundary loops in uv space (uv indices; the longest, the outline, first)."""
    uv_faces = np.asarray(uv_faces, dtype=np.int64)
    out: list[list[np.ndarray]] = []
    for p in range(n_panels):
        tri = uv_faces[np.asarray(panel_of_face) == p]
        if len(tri) == 0:
            out.append([])
            continue
        used, local = np.unique(tri, return_inverse=True)
        loops = igl.boundary_loop_all(local.reshape(-1, 3).astype(np.int64))
        loops = sorted((used[np.asarray(loop, dtype=np.int64)] for loop in loops), key=len, reverse=True)
        out.append(loops)
    return out


def seam_length_mismatch(pattern_uv: np.ndarray, seams: SeamEdges) -> np.ndarray:
    """Per sewn edge, |length of side a - length of side b| in pattern space [m]."""
    uv = np.asarray(pattern_uv, dtype=np.float64)
    la = np.linalg.norm(uv[seams.a[:, 1]] - uv[seams.a[:, 0]], axis=1)
    lb = np.linalg.norm(uv[seams.b[:, 1]] - uv[seams.b[:, 0]], axis=1)
    return np.abs(la - lb)


__all__ = ["SeamEdges", "garment_seams", "panel_outlines", "seam_edges", "seam_length_mismatch"]
