"""Skin weights for a garment, transferred from the body it was built on, robust to where cloth leaves the skin.

In the spirit of Abdrashitov et al., "Robust Skin Weights Transfer via Weight Inpainting" (SIGGRAPH
Asia 2023):

1. Each garment vertex finds its closest point on the body surface, whose weights are the
   barycentric blend of that face's three vertices.
2. The match is *reliable* where the point lies within :data:`MATCH_DISTANCE_M` of the skin and the
   garment's normal there is within :data:`MATCH_ANGLE_DEG` of the skin's. Where it is not (the
   underarm of a sleeve whose closest skin is the torso, a side seam closest to the inner arm, a
   skirt spanning the gap between the legs) the closest point lies on the wrong body part.
3. Unreliable vertices get *inpainted* weights: the smoothest (least Dirichlet energy, cotangent
   Laplacian of the garment) extension of the reliable ones, with a weak pull towards their own
   closest-point weights (decaying over :data:`INPAINT_LENGTH_M`), so a region with no reliable
   vertex at all still gets weights.
4. A few passes of smoothing over the garment's own edges even out the seams between the two.
5. A garment ending above the thighs (its lowest point less than :data:`LEG_BAND_M` below the
   crotch: a top) keeps leg weights only within ``LEG_BAND_M`` above its hem, fading out, the rest
   going to the leg's parent joint: the hem follows a thigh that swings forward into it, while the
   body of the top does not swing with the legs in a walk. Garments reaching down the legs
   (trousers, skirts, dresses) keep them.

Garment normals may point either way (an imported mesh); they are turned to agree with the skin's
on the whole (the sum of the cosines over the vertices near the skin) before the angle test.
"""

from __future__ import annotations

import numpy as np
from scipy import sparse
from scipy.sparse.linalg import splu

from tailor_warp.types import Body

INFLUENCES = 4
SMOOTHING_PASSES = 3
MATCH_DISTANCE_M = 0.05
MATCH_ANGLE_DEG = 35.0
INPAINT_LENGTH_M = 0.2
LEG_BAND_M = 0.1
LEG_JOINT_PREFIXES = ("upperleg", "lowerleg", "foot", "toe")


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


def body_weights(body: Body) -> np.ndarray:
    """The body's skin weights as a dense (V, J) array."""
    dense = np.zeros((len(body.vertices), len(body.skeleton.joint_names)))
    rows = np.repeat(np.arange(len(body.vertices)), body.skin_joints.shape[1])
    np.add.at(dense, (rows, body.skin_joints.ravel()), body.skin_weights.ravel())
    return dense


def reliable_matches(points: np.ndarray, faces: np.ndarray, body: Body, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(N,) bool: the closest body point (``face``, ``bary``) is near and faces the same way as the garment there."""
    import igl

    vertices = np.asarray(body.vertices, dtype=np.float64)
    corners = body.faces[face]
    closest = np.einsum("nk,nkd->nd", bary, vertices[corners])
    skin_normal = np.einsum("nk,nkd->nd", bary, igl.per_vertex_normals(vertices, body.faces.astype(np.int64))[corners])
    skin_normal /= np.maximum(np.linalg.norm(skin_normal, axis=1, keepdims=True), 1e-12)
    normal = np.nan_to_num(igl.per_vertex_normals(points, faces.astype(np.int64)))  # a vertex on no face has none
    near = np.linalg.norm(points - closest, axis=1) <= MATCH_DISTANCE_M
    cosine = (normal * skin_normal).sum(axis=1)
    if cosine[near].sum() < 0:  # the garment's faces wind inwards
        cosine = -cosine
    return near & (cosine >= np.cos(np.radians(MATCH_ANGLE_DEG)))


def inpainted_weights(points: np.ndarray, faces: np.ndarray, weights: np.ndarray, known: np.ndarray) -> np.ndarray:
    """``weights`` (N, J) kept where ``known``, the smoothest extension of them elsewhere.

    Minimises the Dirichlet energy ``trace(W^T (-L) W)`` over the unknown rows plus
    ``trace((W - W0)^T M (W - W0)) / INPAINT_LENGTH_M^2`` (L the cotangent Laplacian, M the
    Voronoi mass matrix, W0 the given weights): the pull keeps the system solvable and fades over
    about ``INPAINT_LENGTH_M`` from the known vertices.
    """
    import igl

    unknown = ~known
    if not unknown.any():
        return weights
    laplacian = -igl.cotmatrix(points, faces.astype(np.int64)).tocsr()
    mass = igl.massmatrix(points, faces.astype(np.int64), igl.MASSMATRIX_TYPE_VORONOI).tocsr()
    pull = mass[unknown][:, unknown] / INPAINT_LENGTH_M**2
    system = (laplacian[unknown][:, unknown] + pull).tocsc()
    rhs = pull @ weights[unknown] - laplacian[unknown][:, known] @ weights[known]
    out = weights.copy()
    out[unknown] = splu(system).solve(np.ascontiguousarray(rhs))
    return np.clip(out, 0.0, None)


def smoothed_weights(weights: np.ndarray, faces: np.ndarray, passes: int = SMOOTHING_PASSES) -> np.ndarray:
    """``passes`` rounds of halfway averaging of each vertex's weights with its edge neighbours'."""
    import igl

    adjacency = igl.adjacency_matrix(faces.astype(np.int64)).tocsr().astype(np.float64)  # each edge once, both ways
    adjacency.resize((len(weights), len(weights)))  # libigl sizes it to the last vertex a face uses
    average = sparse.diags(1.0 / np.maximum(np.asarray(adjacency.sum(axis=1)).ravel(), 1.0)) @ adjacency
    for _ in range(passes):
        weights = 0.5 * weights + 0.5 * (average @ weights)
    return weights


def hem_limited_weights(weights: np.ndarray, points: np.ndarray, body: Body) -> np.ndarray:
    """``weights`` with each leg joint's share fading to 0 over ``LEG_BAND_M`` above the hem, given to its parent.

    Unchanged for a garment reaching further than ``LEG_BAND_M`` below the crotch (see the module docstring).
    """
    crotch = body.landmarks["crotch"][1]
    if points[:, 1].min() < crotch - LEG_BAND_M:
        return weights
    skeleton = body.skeleton
    legs = [j for j, name in enumerate(skeleton.joint_names) if name.startswith(LEG_JOINT_PREFIXES)]
    keep = np.clip((points[:, 1].min() + LEG_BAND_M - points[:, 1]) / LEG_BAND_M, 0.0, 1.0)
    out = weights.copy()
    for j in legs:  # parents before children: a thigh's share ends on the leg's parent
        moved = out[:, j] * (1.0 - keep)
        out[:, j] -= moved
        parent = int(skeleton.parents[j])
        while parent in legs:
            parent = int(skeleton.parents[parent])
        out[:, parent] += moved
    return out


def transfer_skin_weights(points: np.ndarray, faces: np.ndarray, body: Body) -> tuple[np.ndarray, np.ndarray]:
    """(joints (N, 4) int32, weights (N, 4) float32, rows summing to 1) for garment ``points``."""
    points = np.asarray(points, dtype=np.float64)
    faces = np.asarray(faces, dtype=np.int64)
    face, bary = nearest_faces(points, np.asarray(body.vertices, dtype=np.float64), np.asarray(body.faces))
    closest = np.einsum("nk,nkj->nj", bary, body_weights(body)[body.faces[face]])
    weights = inpainted_weights(points, faces, closest, reliable_matches(points, faces, body, face, bary))
    weights = hem_limited_weights(smoothed_weights(weights, faces), points, body)
    top = np.argsort(-weights, axis=1, kind="stable")[:, :INFLUENCES]
    top_weights = np.take_along_axis(weights, top, axis=1)
    top_weights /= np.maximum(top_weights.sum(axis=1, keepdims=True), 1e-12)
    return top.astype(np.int32), top_weights.astype(np.float32)
