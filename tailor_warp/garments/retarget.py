"""Move a garment from the body it was built on onto another body.

Every garment vertex is attached to its nearest point on the source body (face, barycentric
coordinates) with its offset in that face's frame (tangent, bitangent, normal). On the target
body, which shares the source's topology (every Anny body does), the same face carries the
offset to the new shape, so the garment follows the body-shape difference: a wider chest pushes
the shirt out, longer legs lengthen the trousers. Neighbouring vertices can be attached to
different limbs (an underarm to the arm and to the torso), so the carried displacements are
smoothed over the garment's own edges before use. A short collision pass then clears whatever
the new body pushes through, and skin weights are transferred from the new body.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from tailor_warp.errors import InvalidParameterError
from tailor_warp.garments.relax import body_collider, push_out
from tailor_warp.garments.skinning import nearest_faces, transfer_skin_weights
from tailor_warp.types import Body, Garment

SETTLE_PASSES = 3
MIRROR_EXACT = 1e-4  # m: mirror partners this close to each other's mirror image are kept symmetric
# weight of the garment's uniform Laplacian in the displacement smoothing, (I + w L) d' = d. The
# T-pose shirt carried raw onto the muscular male, the older female and the short heavy body had
# underarm slivers of 0.5-1.7 degrees (the fit then flipped 10-13 faces there); at 1 (about one
# ring of neighbours) the smallest angle was 15.2-17.9 degrees, 16.3 on the body it was made for
DISPLACEMENT_SMOOTHING = 1.0


def face_frames(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Orthonormal frames (F, 3, 3) of triangles: rows are the first edge, its in-plane normal, the normal."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    t = b - a
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return np.stack([t, np.cross(n, t), n], axis=1)


def retarget_points(points: np.ndarray, from_body: Body, to_body: Body) -> np.ndarray:
    """``points`` near ``from_body`` carried, with their offsets, onto ``to_body``."""
    if from_body.vertices.shape != to_body.vertices.shape or not np.array_equal(from_body.faces, to_body.faces):
        raise InvalidParameterError(
            f"bodies have {len(from_body.vertices)} and {len(to_body.vertices)} vertices (or different faces): "
            "expected two bodies of the same topology, as every Anny body is"
        )
    src = np.asarray(from_body.vertices, dtype=np.float64)
    dst = np.asarray(to_body.vertices, dtype=np.float64)
    faces = np.asarray(from_body.faces)
    face, bary = nearest_faces(points, src, faces)
    anchor_src = np.einsum("nk,nkd->nd", bary, src[faces[face]])
    local = np.einsum("nij,nj->ni", face_frames(src, faces)[face], np.asarray(points) - anchor_src)
    anchor_dst = np.einsum("nk,nkd->nd", bary, dst[faces[face]])
    return anchor_dst + np.einsum("nji,nj->ni", face_frames(dst, faces)[face], local)


def exact_mirror_pairs(garment: Garment) -> np.ndarray:
    """Boolean (V,): the vertex and its ``mirror`` partner are each other's mirror images to within
    ``MIRROR_EXACT``. Averaging the pair keeps a symmetric garment symmetric; an imported mesh's
    partners are only the nearest vertices to its mirror image (within millimetres), and averaging
    those would pull neighbouring vertices together into slivers."""
    v = np.asarray(garment.vertices, dtype=np.float64)
    mirror = np.asarray(garment.mirror)
    has = mirror >= 0
    partner = np.where(has, mirror, np.arange(len(v)))
    gap = np.linalg.norm(v - v[partner] * [-1.0, 1.0, 1.0], axis=1)
    return has & (partner[partner] == np.arange(len(v))) & (gap < MIRROR_EXACT)


def smoothed_displacement(vertices: np.ndarray, moved: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """``moved`` with its displacement from ``vertices`` smoothed over the mesh's edges:
    (I + ``DISPLACEMENT_SMOOTHING`` L) d' = d, L the uniform graph Laplacian (scipy)."""
    import igl
    from scipy.sparse import identity
    from scipy.sparse.csgraph import laplacian
    from scipy.sparse.linalg import factorized

    adjacency = igl.adjacency_matrix(np.asarray(faces, dtype=np.int64)).astype(np.float64)
    system = (identity(len(vertices)) + DISPLACEMENT_SMOOTHING * laplacian(adjacency)).tocsc()
    solve = factorized(system)
    d = np.asarray(moved, dtype=np.float64) - vertices
    return vertices + np.column_stack([solve(d[:, k]) for k in range(3)])


def retarget_garment(garment: Garment, from_body: Body, to_body: Body, device: str = "cpu") -> Garment:
    """``garment`` (built on ``from_body``) moved onto ``to_body``, outside it, skinned to it."""
    source = np.asarray(garment.vertices, dtype=np.float64)
    moved = smoothed_displacement(source, retarget_points(source, from_body, to_body), garment.faces)
    collider = body_collider(to_body, device)
    pairs = exact_mirror_pairs(garment)
    for _ in range(SETTLE_PASSES):
        moved = push_out(moved, collider)
        moved[pairs] = 0.5 * (moved[pairs] + moved[garment.mirror[pairs]] * [-1.0, 1.0, 1.0])
    moved = push_out(moved, collider)
    joints, weights = transfer_skin_weights(moved, garment.faces, to_body)
    return dataclasses.replace(garment, vertices=moved, skin_joints=joints, skin_weights=weights)
