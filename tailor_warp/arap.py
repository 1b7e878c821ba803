"""As-rigid-as-possible flattening of a triangle mesh into the plane, with some points pinned.

The energy is libigl's for a 2D parametrisation of a 3D triangle mesh (``igl.arap_solve`` with
``dim=2``, its per-element energy): every triangle, laid flat isometrically, should reach its place
in the plane by a rotation alone, edge by edge weighted with half the cotangent of the opposite
angle. Each iteration fits every triangle's rotation to the current layout (local step), then
solves the cotangent Laplacian for the layout those rotations ask for (global step), with the
pinned points held.

In the plane the best rotation of a triangle has a closed form: with ``a = sum w (d . e)`` and
``b = sum w (d x e)`` over its edges (``d`` the flat edge, ``e`` the layout's), it turns by
``atan2(b, a)``. Both sums and the right-hand side are linear in the layout, so an iteration is
eight sparse matrix-vector products, a normalisation and a solve with the Laplacian factored once;
that is why this exists beside libigl, whose solve costs about 3 times as much on a garment's panels
(``tests/test_arap.py`` holds the two to the same result).
"""

from __future__ import annotations

import cholespy
import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def arap_uv(points: np.ndarray, faces: np.ndarray, fixed: np.ndarray, fixed_uv: np.ndarray, start: np.ndarray,
            iterations: int) -> np.ndarray:
    """The planar layout (V, 2) of ``points`` (V, 3) after ``iterations`` local-global sweeps from
    ``start`` (V, 2), with the points ``fixed`` (B,) held at ``fixed_uv`` (B, 2).

    Every connected piece of the mesh needs a fixed point, else its layout is not unique.
    """
    points, faces = np.asarray(points, dtype=np.float64), np.asarray(faces, dtype=np.int64)
    fixed = np.asarray(fixed, dtype=np.int64)
    n, n_faces = len(points), len(faces)
    flat = _flat_triangles(points, faces)
    # corner k's edge runs from corner k+1 to corner k+2, opposite k
    tail, head = [1, 2, 0], [2, 0, 1]
    to_tail, to_head = flat[:, tail] - flat, flat[:, head] - flat
    weight = 0.5 * np.einsum("fki,fki->fk", to_tail, to_head) / np.abs(_cross(to_tail, to_head))
    edge = weight[..., None] * (flat[:, tail] - flat[:, head])  # (F, 3, 2): w (p_tail - p_head)
    i, j = faces[:, tail].ravel(), faces[:, head].ravel()
    triangle = np.repeat(np.arange(n_faces), 3)

    def spread(values: np.ndarray) -> sp.csr_matrix:  # (V, F): +value at the edge's tail, -value at its head
        return sp.csr_matrix((np.concatenate([values, -values]), (np.concatenate([i, j]), np.concatenate([triangle, triangle]))),
                             shape=(n, n_faces))

    ax, ay = spread(edge[..., 0].ravel()), spread(edge[..., 1].ravel())
    w = weight.ravel()
    laplacian = sp.csr_matrix((np.concatenate([-w, -w, w, w]), (np.concatenate([i, j, i, j]), np.concatenate([j, i, i, j]))),
                              shape=(n, n))
    free = np.ones(n, dtype=bool)
    free[fixed] = False
    pieces, piece = connected_components(laplacian, directed=False)
    if len(np.unique(piece[fixed])) < pieces:
        raise ValueError(f"ARAP flattening needs a fixed point in every connected piece: {pieces} pieces, "
                         f"{len(np.unique(piece[fixed]))} with one")
    rows = laplacian[free]
    block = rows[:, free].tocoo()
    factor = cholespy.CholeskySolverD(int(free.sum()), block.row.astype(np.int32), block.col.astype(np.int32), block.data,
                                      cholespy.MatrixType.COO)
    held = -(rows[:, fixed] @ np.asarray(fixed_uv, dtype=np.float64))
    ax_t, ay_t, ax_free, ay_free = ax.T.tocsr(), ay.T.tocsr(), ax[free], ay[free]
    uv = np.array(start, dtype=np.float64)
    uv[fixed] = fixed_uv
    solved = np.zeros((len(held), 2))
    for _ in range(iterations):
        cos = ax_t @ uv[:, 0] + ay_t @ uv[:, 1]
        sin = ax_t @ uv[:, 1] - ay_t @ uv[:, 0]
        norm = np.hypot(cos, sin)
        collapsed = norm == 0.0  # both sums zero: every rotation fits as well; take none
        norm[collapsed] = 1.0
        cos, sin = np.where(collapsed, 1.0, cos / norm), sin / norm
        rhs = np.column_stack([ax_free @ cos - ay_free @ sin, ay_free @ cos + ax_free @ sin]) + held
        factor.solve(np.ascontiguousarray(rhs), solved)
        uv[free] = solved
    return uv


def _flat_triangles(points: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each triangle laid flat isometrically (F, 3, 2): first corner at the origin, first edge along x."""
    p = points[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    length = np.linalg.norm(e1, axis=1)
    flat = np.zeros((len(faces), 3, 2))
    flat[:, 1, 0] = length
    flat[:, 2, 0] = np.einsum("ij,ij->i", e2, e1) / length
    flat[:, 2, 1] = np.linalg.norm(np.cross(e1, e2), axis=1) / length
    return flat


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]


__all__ = ["arap_uv"]
