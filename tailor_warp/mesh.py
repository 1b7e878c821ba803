"""Mesh topology and measures that neither libigl nor trimesh gives as one call, on plain arrays.

trimesh's ``face_adjacency`` drops edges shared by more than two faces, and libigl's
``triangle_triangle_adjacency`` keeps one neighbour per side; the losses and the fit report need
every pair of faces meeting at an edge, non-manifold ones included. The stretch of a triangle
against its rest shape is read by the drape's checks and by the pattern re-flattening alike; the
mesher and the waistband test points against a 2D outline, the sewing and the waistband read each
edge's length in the flat pattern.
"""

from __future__ import annotations

import igl
import numpy as np


def points_in_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Even-odd test of ``points`` (N, 2) against the closed ``polygon`` (M, 2)."""
    a = polygon
    b = np.roll(polygon, -1, axis=0)
    x, y = points[:, 0:1], points[:, 1:2]
    crosses = (a[None, :, 1] > y) != (b[None, :, 1] > y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x_at = a[None, :, 0] + (y - a[None, :, 1]) * (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
    return (np.count_nonzero(crosses & (x < x_at), axis=1) % 2) == 1


def pattern_edge_lengths(faces: np.ndarray, uv_faces: np.ndarray, uv: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unique mesh edges and their length in the flat pattern (averaged over the faces using them)."""
    _, edges, edge_of, _, _ = igl.unique_edge_map(faces)
    # igl's directed edges are the three sides opposite each corner, column by column
    t = np.concatenate([uv_faces[:, [1, 2]], uv_faces[:, [2, 0]], uv_faces[:, [0, 1]]])
    lengths = np.linalg.norm(uv[t[:, 0]] - uv[t[:, 1]], axis=1)
    rest = np.bincount(edge_of, weights=lengths, minlength=len(edges)) / np.bincount(edge_of, minlength=len(edges))
    return edges, rest


def edge_face_pairs(faces: np.ndarray) -> np.ndarray:
    """(P, 2) int32: every pair of faces sharing an edge (all pairs at a non-manifold edge)."""
    f = np.asarray(faces, dtype=np.int64)
    _, _, edge_of, _, _ = igl.unique_edge_map(f)
    face_of = np.tile(np.arange(len(f)), 3)  # igl's directed edges run column by column
    order = np.argsort(edge_of, kind="stable")
    sorted_edges, sorted_faces = edge_of[order], face_of[order]
    starts = np.flatnonzero(np.r_[True, sorted_edges[1:] != sorted_edges[:-1]])
    counts = np.diff(np.r_[starts, len(sorted_edges)])
    # every (a, b), a < b, of each edge's c faces, edge by edge: the c (c - 1) / 2 pairs of an
    # edge are laid out by one index table per distinct c (2 at every manifold edge)
    blocks, order_of = [], []
    for c in np.unique(counts[counts > 1]):
        a, b = np.triu_indices(c, 1)
        first = starts[counts == c][:, None]
        blocks.append(np.stack([sorted_faces[first + a], sorted_faces[first + b]], axis=2).reshape(-1, 2))
        order_of.append(np.repeat(first[:, 0], len(a)))
    if not blocks:
        return np.zeros((0, 2), dtype=np.int32)
    keep = np.argsort(np.concatenate(order_of), kind="stable")  # back to edge order
    return np.concatenate(blocks)[keep].astype(np.int32)


def principal_stretches(rest_corners: np.ndarray, deformed_corners: np.ndarray) -> np.ndarray:
    """The two principal stretches (F, 2) of each triangle, largest first, from its deformation gradient.

    ``rest_corners`` is (F, 3, 2) (a pattern) or (F, 3, 3), ``deformed_corners`` (F, 3, 3). Each
    rest triangle gets a 2D orthonormal frame; ``F = [d1 d2] Dm^-1`` maps it onto the deformed
    edges (3 x 2), and its singular values are the stretches along the most and the least
    stretched directions (below 1: compressed, where cloth buckles or pushes away from the body).
    """
    r = np.asarray(rest_corners, dtype=np.float64)
    if r.shape[-1] == 2:
        r = np.concatenate([r, np.zeros(r.shape[:-1] + (1,))], axis=-1)
    d = np.asarray(deformed_corners, dtype=np.float64)
    e1, e2 = r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]
    u = e1 / np.linalg.norm(e1, axis=1, keepdims=True)
    n = np.cross(e1, e2)
    w = np.cross(n / np.linalg.norm(n, axis=1, keepdims=True), u)
    dm = np.stack([np.stack([np.einsum("ij,ij->i", e1, u), np.einsum("ij,ij->i", e2, u)], -1),
                   np.stack([np.einsum("ij,ij->i", e1, w), np.einsum("ij,ij->i", e2, w)], -1)], 1)  # (F, 2, 2)
    ds = np.stack([d[:, 1] - d[:, 0], d[:, 2] - d[:, 0]], axis=-1)  # (F, 3, 2)
    deformation = ds @ np.linalg.inv(dm)
    return np.linalg.svd(deformation, compute_uv=False)


def grain_strain(pattern_corners: np.ndarray, deformed_corners: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per triangle (F,): stretch - 1 along the pattern's u axis (the weft) and its v axis (the
    grain), and the shear angle between them [degrees], from ``pattern_corners`` (F, 3, 2) to
    ``deformed_corners`` (F, 3, 3).

    Woven cloth shears far more easily than it stretches, and the largest principal stretch of
    :func:`principal_stretches` counts a shear of angle g as about g / 2 of stretch; this tells them apart.
    """
    r = np.asarray(pattern_corners, dtype=np.float64)
    d = np.asarray(deformed_corners, dtype=np.float64)
    dm = np.stack([r[:, 1] - r[:, 0], r[:, 2] - r[:, 0]], axis=-1)  # (F, 2, 2): columns are edges in (u, v)
    ds = np.stack([d[:, 1] - d[:, 0], d[:, 2] - d[:, 0]], axis=-1)  # (F, 3, 2)
    axes = ds @ np.linalg.inv(dm)  # (F, 3, 2): the pattern's u and v axes as worn
    weft, grain = np.linalg.norm(axes[:, :, 0], axis=1), np.linalg.norm(axes[:, :, 1], axis=1)
    cosine = np.einsum("ij,ij->i", axes[:, :, 0], axes[:, :, 1]) / (weft * grain)
    return weft - 1.0, grain - 1.0, np.degrees(np.arcsin(np.clip(np.abs(cosine), 0.0, 1.0)))
