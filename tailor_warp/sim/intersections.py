"""Mesh edges that cross a triangle surface, counted with a Warp BVH.

GarmentCode's intersection tests count cloth edges whose segment passes through the body mesh,
and cloth edges that pass through the cloth's own triangles. An edge crossing a triangle it
shares a vertex with is not an intersection (it is the mesh's own fold), so those pairs are
skipped. Each edge queries the BVH with its bounding box and tests every candidate triangle
exactly (segment against triangle, Moller-Trumbore), so all crossings along an edge count.
"""

from __future__ import annotations

import igl
import numpy as np
import warp as wp


@wp.func
def _segment_crosses_triangle(p: wp.vec3, q: wp.vec3, a: wp.vec3, b: wp.vec3, c: wp.vec3) -> bool:
    d = q - p
    e1 = b - a
    e2 = c - a
    h = wp.cross(d, e2)
    det = wp.dot(e1, h)
    scale = wp.length(e1) * wp.length(e2) * wp.length(d)
    if wp.abs(det) <= 1.0e-12 * scale:  # parallel (or degenerate): no transversal crossing
        return False
    inv = 1.0 / det
    s = p - a
    u = wp.dot(s, h) * inv
    if u < 0.0 or u > 1.0:
        return False
    qv = wp.cross(s, e1)
    v = wp.dot(d, qv) * inv
    if v < 0.0 or u + v > 1.0:
        return False
    t = wp.dot(e2, qv) * inv
    return t >= 0.0 and t <= 1.0


@wp.kernel
def _count_edge_crossings(
    mesh: wp.uint64,
    mesh_faces: wp.array(dtype=wp.int32),
    points: wp.array(dtype=wp.vec3),
    edges: wp.array(dtype=wp.vec2i),
    same_mesh: int,
    counts: wp.array(dtype=wp.int32),
):
    i = wp.tid()
    e = edges[i]
    p = points[e[0]]
    q = points[e[1]]
    lo = wp.min(p, q)
    hi = wp.max(p, q)
    m = wp.mesh_get(mesh)
    query = wp.mesh_query_aabb(mesh, lo, hi)
    f = int(0)
    n = int(0)
    while wp.mesh_query_aabb_next(query, f):
        i0 = mesh_faces[3 * f]
        i1 = mesh_faces[3 * f + 1]
        i2 = mesh_faces[3 * f + 2]
        if same_mesh != 0 and (i0 == e[0] or i1 == e[0] or i2 == e[0] or i0 == e[1] or i1 == e[1] or i2 == e[1]):
            continue
        if _segment_crosses_triangle(p, q, m.points[i0], m.points[i1], m.points[i2]):
            n += 1
    counts[i] = n


def edge_crossings(
    points: np.ndarray, edges: np.ndarray, surface_vertices: np.ndarray, surface_faces: np.ndarray, same_mesh: bool, device: str = "cpu"
) -> np.ndarray:
    """How many triangles of the surface each edge (E,) int crosses.

    ``points``/``edges`` are the edges' mesh; with ``same_mesh`` the surface is that same mesh
    (``surface_vertices`` is ``points``) and triangles sharing a vertex with the edge are skipped.
    """
    if len(edges) == 0 or len(surface_faces) == 0:
        return np.zeros(len(edges), dtype=np.int64)
    sv = wp.array(np.asarray(surface_vertices, dtype=np.float32), dtype=wp.vec3, device=device)
    sf = wp.array(np.asarray(surface_faces, dtype=np.int32).ravel(), dtype=wp.int32, device=device)
    mesh = wp.Mesh(points=sv, indices=sf)
    pts = sv if same_mesh else wp.array(np.asarray(points, dtype=np.float32), dtype=wp.vec3, device=device)
    e = wp.array(np.asarray(edges, dtype=np.int32), dtype=wp.vec2i, device=device)
    counts = wp.zeros(len(edges), dtype=wp.int32, device=device)
    wp.launch(_count_edge_crossings, len(edges), inputs=[mesh.id, sf, pts, e, int(same_mesh)], outputs=[counts], device=device)
    return counts.numpy().astype(np.int64)


def self_intersections(vertices: np.ndarray, faces: np.ndarray, device: str = "cpu") -> int:
    """Number of (edge, triangle) crossings of the mesh through itself, adjacent pairs excluded."""
    return int(edge_crossings(vertices, igl.edges(np.asarray(faces, dtype=np.int64)), vertices, faces, same_mesh=True, device=device).sum())


def layer_crossings(vertices: np.ndarray, faces: np.ndarray, others: list[tuple[np.ndarray, np.ndarray]], device: str = "cpu") -> int:
    """Number of the garment's edges that cross any triangle of the ``others`` (vertices, faces) meshes."""
    if not others:
        return 0
    offsets = np.cumsum([0] + [len(v) for v, _ in others[:-1]])
    surface_v = np.concatenate([v for v, _ in others])
    surface_f = np.concatenate([np.asarray(f) + o for (_, f), o in zip(others, offsets)])
    counts = edge_crossings(vertices, igl.edges(np.asarray(faces, dtype=np.int64)), surface_v, surface_f, same_mesh=False, device=device)
    return int(np.count_nonzero(counts))


def body_crossings(vertices: np.ndarray, faces: np.ndarray, body_vertices: np.ndarray, body_faces: np.ndarray, device: str = "cpu") -> int:
    """Number of the cloth's edges that cross the body surface (GarmentCode's body-collision count)."""
    counts = edge_crossings(vertices, igl.edges(np.asarray(faces, dtype=np.int64)), body_vertices, body_faces, same_mesh=False, device=device)
    return int(np.count_nonzero(counts))
