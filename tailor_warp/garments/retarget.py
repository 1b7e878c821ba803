"""Move a garment from the body it was built on onto another body.

Every garment vertex is attached to its nearest point on the source body (face, barycentric
coordinates) with its offset in that face's frame (tangent, bitangent, normal). On the target
body, which shares the source's topology (every Anny body does), the same face carries the
offset to the new shape, so the garment follows the body-shape difference: a wider chest pushes
the shirt out, longer legs lengthen the trousers. Neighbouring vertices can be attached to
different limbs (an underarm to the arm and to the torso), so the carried displacements are
smoothed over the garment's own edges before use. A short collision pass then clears whatever
the new body pushes through, and skin weights are transferred from the new body.

A garment modelled for one body can be too coarse for another: its triangles are refined where
they would bow into the new body's convex features (:func:`refined_for_body`).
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
# weight of the garment's uniform Laplacian in the displacement smoothing, (I + w L) d' = d: about
# one ring of neighbours, enough that a vertex attached to the arm and its neighbour attached to
# the torso no longer pull an underarm triangle into a sliver (docs/foreign_garments.md)
DISPLACEMENT_SMOOTHING = 1.0


def face_frames(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Orthonormal frames (F, 3, 3) of triangles: rows are the first edge, its in-plane normal, the normal."""
    a, b, c = (vertices[faces[:, k]] for k in range(3))
    t = b - a
    t /= np.maximum(np.linalg.norm(t, axis=1, keepdims=True), 1e-12)
    n = np.cross(b - a, c - a)
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)
    return np.stack([t, np.cross(n, t), n], axis=1)


def retarget_points(points: np.ndarray, from_vertices: np.ndarray, to_body: Body) -> np.ndarray:
    """``points`` near the body ``from_vertices`` carried, with their offsets, onto ``to_body``.

    ``from_vertices`` are another pose-free body of ``to_body``'s mesh (its faces), as every Anny body is.
    """
    if np.shape(from_vertices) != to_body.vertices.shape:
        raise InvalidParameterError(
            f"bodies have {len(from_vertices)} and {len(to_body.vertices)} vertices: "
            "expected two bodies of the same topology, as every Anny body is"
        )
    src = np.asarray(from_vertices, dtype=np.float64)
    dst = np.asarray(to_body.vertices, dtype=np.float64)
    faces = np.asarray(to_body.faces)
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


def retarget_garment(garment: Garment, from_vertices: np.ndarray, to_body: Body, device: str = "cpu") -> Garment:
    """``garment`` (built on the body ``from_vertices``, of ``to_body``'s mesh) moved onto ``to_body``,
    outside it, skinned to it."""
    source = np.asarray(garment.vertices, dtype=np.float64)
    moved = smoothed_displacement(source, retarget_points(source, from_vertices, to_body), garment.faces)
    collider = body_collider(to_body, device)
    pairs = exact_mirror_pairs(garment)
    for _ in range(SETTLE_PASSES):
        moved = push_out(moved, collider)
        moved[pairs] = 0.5 * (moved[pairs] + moved[garment.mirror[pairs]] * [-1.0, 1.0, 1.0])
    moved = push_out(moved, collider)
    joints, weights = transfer_skin_weights(moved, garment.faces, to_body)
    return dataclasses.replace(garment, vertices=moved, skin_joints=joints, skin_weights=weights)


# The drape's contact is particle against body triangle: it holds each cloth vertex a particle
# radius (3 mm, sim/drape.py DrapeSettings.particle_radius) off the body, and nothing holds a
# triangle's inside. Over a convex body feature of curvature k a triangle of circumradius r dips
# r^2 k / 2 below its corners, so where that exceeds the radius the body pokes through it (the
# T-pose shirt's 3 cm torso triangles over the older female's bust: 10 mm). Faces dipping more
# than half the radius (a margin for the curvature estimate) are split in four until none does.
SAG_LIMIT = 0.0015
REFINE_ROUNDS = 3


def triangle_sag(vertices: np.ndarray, faces: np.ndarray, body: Body) -> np.ndarray:
    """How far each triangle (F,) dips below its corners over the body under it [m]: r^2 k / 2,
    r the radius of its smallest enclosing circle, k the largest convex principal curvature (libigl) of the body within r
    of the body point nearest its centroid."""
    import igl
    from scipy.spatial import cKDTree

    bv = np.asarray(body.vertices, dtype=np.float64)
    _, _, k_max, _, _ = igl.principal_curvature(bv, np.asarray(body.faces, dtype=np.int64))
    convex = np.maximum(k_max, 0.0)  # positive: curving away from the cloth (outward normals)
    a, b, c = (np.asarray(vertices, dtype=np.float64)[faces[:, k]] for k in range(3))
    sides = np.stack([np.linalg.norm(b - c, axis=1), np.linalg.norm(c - a, axis=1), np.linalg.norm(a - b, axis=1)], axis=1)
    circum = sides.prod(axis=1) / np.maximum(2.0 * np.linalg.norm(np.cross(b - a, c - a), axis=1), 1e-18)
    longest = sides.max(axis=1)
    obtuse = 2.0 * longest**2 > (sides**2).sum(axis=1)
    r = np.where(obtuse, 0.5 * longest, circum)  # the smallest circle round the triangle
    tree = cKDTree(bv)
    _, nearest = tree.query((a + b + c) / 3.0)
    under = tree.query_ball_point(bv[nearest], r)
    k = np.array([convex[i].max() for i in under])  # the nearest vertex itself is always within r
    return 0.5 * r**2 * k


def _split(tri: np.ndarray, marked: np.ndarray, longest: np.ndarray, first_new: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Faces (F, 3) split at the midpoints of their marked local edges (F, 3; edge j runs corner j
    -> j+1; a marked face's ``longest`` edge is always among them): the split edges (their
    midpoints numbered from ``first_new``), the child faces and each child's parent face.
    Longest-edge bisection (Rivara): a face is halved across its longest edge and a half with a
    marked edge is halved again there; three marked edges give the four similar triangles of a
    midpoint split. Children keep their parent's orientation."""
    rows = np.arange(len(tri))[:, None]
    turn = (longest[:, None] + np.arange(3)) % 3  # each face rotated to start at its longest edge
    t, mk = tri[rows, turn], marked[rows, turn]
    e = np.stack([t, np.roll(t, -1, axis=1)], axis=2)
    edges, which = np.unique(np.sort(e, axis=2)[mk], axis=0, return_inverse=True)
    m = np.full(t.shape, -1, dtype=np.int64)
    m[mk] = first_new + which.ravel()
    p, q, o, ml, mq, mo = t[:, 0], t[:, 1], t[:, 2], m[:, 0], m[:, 1], m[:, 2]
    split, on_q, on_o = mk[:, 0], mk[:, 1], mk[:, 2]
    pieces = [(~split, (p, q, o)),
              (split & ~on_o, (p, ml, o)), (split & on_o, (p, ml, mo)), (split & on_o, (mo, ml, o)),
              (split & ~on_q, (ml, q, o)), (split & on_q, (ml, q, mq)), (split & on_q, (ml, mq, o))]
    faces = np.concatenate([np.stack(c, axis=1)[keep] for keep, c in pieces])
    parent = np.concatenate([np.flatnonzero(keep) for keep, _ in pieces])
    return edges, faces, parent


def refined_for_body(garment: Garment, body: Body) -> Garment | None:
    """``garment`` with the faces that dip too far over ``body`` (:func:`triangle_sag`) split,
    the faces round them by longest-edge bisection so the mesh stays conforming and keeps its
    angles; its UVs, pattern and panels split alike, new points moved outside the body. ``None``
    when no face needs it. Split edges are made mirror-symmetric through ``garment.mirror``, so a
    symmetric garment stays its own mirror image. Openings, mirror partners and skin weights are
    the caller's to recompute on the new mesh."""
    v = np.asarray(garment.vertices, dtype=np.float64)
    f, uvf = np.asarray(garment.faces, dtype=np.int64), np.asarray(garment.uv_faces, dtype=np.int64)
    uv, pattern, panel = np.asarray(garment.uv, dtype=np.float64), garment.pattern_uv, np.asarray(garment.panel_of_face)
    mirror = np.asarray(garment.mirror, dtype=np.int64)
    changed = False
    for _ in range(REFINE_ROUNDS):
        hot = triangle_sag(v, f, body) > SAG_LIMIT
        if not hot.any():
            break
        changed = True
        marked = np.repeat(hot[:, None], 3, axis=1)
        longest = _longest_edge(v, f)
        while True:
            # closure (Rivara): a face with a split edge has its longest edge split too, so it is
            # halved across that edge first; mirror images are split alike
            marked = _mirrored_marks(f, marked, mirror)
            short = marked.any(axis=1) & ~marked[np.arange(len(f)), longest]
            if not short.any():
                break
            marked[short, longest[short]] = True
        edges, f_new, parent = _split(f, marked, longest, len(v))
        uv_edges, uvf_new, _ = _split(uvf, marked, longest, len(uv))
        mirror = np.concatenate([mirror, _mirror_of_midpoints(edges, mirror, len(v))])
        v = np.concatenate([v, v[edges].mean(axis=1)])
        uv = np.concatenate([uv, uv[uv_edges].mean(axis=1)])
        if pattern is not None:
            pattern = np.concatenate([pattern, pattern[uv_edges].mean(axis=1)])
        f, uvf, panel = f_new, uvf_new, panel[parent]
    if not changed:
        return None
    v = push_out(v, body_collider(body))  # a split edge's midpoint lies on its chord, which may dip into the body
    return dataclasses.replace(garment, vertices=v, faces=f.astype(np.int32), uv=uv.astype(np.float32),
                               uv_faces=uvf.astype(np.int32), panel_of_face=panel.astype(np.int32),
                               pattern_uv=pattern, mirror=mirror.astype(np.int32))


def _longest_edge(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """The local index (F,) of each face's longest edge (edge j runs corner j -> j+1)."""
    return np.linalg.norm(vertices[np.roll(faces, -1, axis=1)] - vertices[faces], axis=2).argmax(axis=1)


def _edge_keys(edges: np.ndarray, n: int) -> np.ndarray:
    """One integer per undirected edge (E, 2) of a mesh with fewer than ``n`` vertices."""
    e = np.sort(edges, axis=1)
    return e[:, 0] * n + e[:, 1]


def _mirrored_marks(faces: np.ndarray, marked: np.ndarray, mirror: np.ndarray) -> np.ndarray:
    """``marked`` (F, 3) made a set of edges: every face's copy of a marked edge, and of an edge
    whose mirror image is marked, marked too."""
    e = np.stack([faces, np.roll(faces, -1, axis=1)], axis=2).reshape(-1, 2)
    n = len(mirror)
    has = (mirror[e] >= 0).all(axis=1)
    hot = np.unique(_edge_keys(e, n)[marked.ravel()])
    also = np.isin(_edge_keys(e, n), hot) | (has & np.isin(_edge_keys(mirror[e], n), hot))
    return marked | also.reshape(marked.shape)


def _mirror_of_midpoints(edges: np.ndarray, mirror: np.ndarray, first_new: int) -> np.ndarray:
    """The mirror partner of each new midpoint (``edges`` sorted, as np.unique gives them): the
    midpoint of its edge's mirror image, or -1."""
    n = len(mirror)
    key = _edge_keys(edges, n)
    has = (mirror[edges] >= 0).all(axis=1)
    image = _edge_keys(np.where(has[:, None], mirror[edges], edges), n)
    pos = np.minimum(np.searchsorted(key, image), len(key) - 1)
    return np.where(has & (key[pos] == image), first_new + pos, -1)
