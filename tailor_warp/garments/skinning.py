"""Skin weights for a garment, transferred from the body it was built on.

Each garment vertex takes the weights of its nearest point on the body surface (a barycentric
blend of that face's three vertices), then a few passes of smoothing over the garment's own edges
so that cloth spanning a gap (a skirt between the legs) follows both sides evenly instead of
tearing along where the nearest body part switches.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse

from tailor_warp.types import Body

INFLUENCES = 4
SMOOTHING_PASSES = 3


def nearest_faces(points: np.ndarray, vertices: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(face index, barycentric coordinates) of the nearest surface point for each of ``points``."""
    import igl

    _, face, closest = igl.point_mesh_squared_distance(np.asarray(points, dtype=np.float64), vertices, faces)
    face = np.asarray(face, dtype=np.int64)
    tri = vertices[faces[face]]
    bary = _barycentric(closest, tri[:, 0], tri[:, 1], tri[:, 2])
    return face, bary


def _barycentric(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    v0, v1, v2 = b - a, c - a, p - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    denom = np.where(np.abs(d00 * d11 - d01 * d01) > 1e-30, d00 * d11 - d01 * d01, 1e-30)
    v = (d11 * d20 - d01 * d21) / denom
    w = (d00 * d21 - d01 * d20) / denom
    return np.clip(np.stack([1.0 - v - w, v, w], axis=1), 0.0, 1.0)


def transfer_skin_weights(points: np.ndarray, faces: np.ndarray, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """(joints (N, 4) int32, weights (N, 4) float32, rows summing to 1) for garment ``points``."""
    joints_count = len(body.skeleton.joint_names)
    dense = np.zeros((len(body.vertices), joints_count))
    rows = np.repeat(np.arange(len(body.vertices)), body.skin_joints.shape[1])
    np.add.at(dense, (rows, body.skin_joints.ravel()), body.skin_weights.ravel())
    face, bary = nearest_faces(points, np.asarray(body.vertices, dtype=np.float64), np.asarray(body.faces))
    weights = np.einsum("nk,nkj->nj", bary, dense[body.faces[face]])
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    n = len(points)
    adjacency = sparse.csr_matrix((np.ones(len(edges)), (edges[:, 0], edges[:, 1])), shape=(n, n))
    adjacency.data[:] = 1.0  # an edge shared by two faces counts once
    average = sparse.diags(1.0 / np.maximum(np.asarray(adjacency.sum(axis=1)).ravel(), 1.0)) @ adjacency
    for _ in range(SMOOTHING_PASSES):
        weights = 0.5 * weights + 0.5 * (average @ weights)
    top = np.argsort(-weights, axis=1)[:, :INFLUENCES]
    top_weights = np.take_along_axis(weights, top, axis=1)
    top_weights /= np.maximum(top_weights.sum(axis=1, keepdims=True), 1e-12)
    return top.astype(np.int32), top_weights.astype(np.float32)
