"""Triangles rasterised into a texture: which face covers each texel centre, and where in it.

A Warp kernel per face walks the texels of its bounding box and claims those whose centre lies
inside (``atomic_max`` on the face index, so a texel on a shared edge always goes to the same
face, on any device); a second kernel per texel finds the barycentric weights in the winner and
the 3D point and normal of the face's triangle in the garment mesh there.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.devices import resolve_device

_EDGE_SLACK = 1e-7  # barycentric slack, so a texel centre exactly on an edge is covered


@dataclass
class Raster:
    """Per texel, as flat (size * size) Warp arrays on the device that made them, row-major from
    the top row: the face under its centre (-1: none), the barycentric weights there, and what the
    face's 3D triangle has at that point (position, unit normal); zeros where no face is."""

    size: int
    face: wp.array  # int32
    barycentric: wp.array  # vec3
    position: wp.array  # vec3
    normal: wp.array  # vec3


def rasterize(uv: np.ndarray, uv_faces: np.ndarray, vertices: np.ndarray, faces: np.ndarray, size: int,
              device: str | None = None) -> Raster:
    """The triangles ``uv_faces`` of ``uv`` rasterised at ``size`` x ``size``, carrying the 3D mesh (vertices, faces).

    Texel (row, col) has its centre at ``st = ((col + 0.5) / size, 1 - (row + 0.5) / size)``.
    """
    device = resolve_device(device)
    with wp.ScopedDevice(device):
        points = wp.array(np.asarray(uv, dtype=np.float32), dtype=wp.vec2)
        triangles = wp.array(np.asarray(uv_faces, dtype=np.int32), dtype=wp.vec3i)
        mesh_points = wp.array(np.asarray(vertices, dtype=np.float32), dtype=wp.vec3)
        mesh_triangles = wp.array(np.asarray(faces, dtype=np.int32), dtype=wp.vec3i)
        face = wp.full(size * size, -1, dtype=wp.int32)
        wp.launch(_claim, dim=len(uv_faces), inputs=[points, triangles, int(size)], outputs=[face])
        bary = wp.zeros(size * size, dtype=wp.vec3)
        position = wp.zeros(size * size, dtype=wp.vec3)
        normal = wp.zeros(size * size, dtype=wp.vec3)
        wp.launch(_weights, dim=size * size, inputs=[points, triangles, mesh_points, mesh_triangles, face, int(size)],
                  outputs=[bary, position, normal])
        return Raster(int(size), face, bary, position, normal)


@wp.func
def _barycentric(p: wp.vec2, a: wp.vec2, b: wp.vec2, c: wp.vec2) -> wp.vec3:
    area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1])
    if wp.abs(area) < 1e-20:
        return wp.vec3(-1.0, -1.0, -1.0)
    wa = ((b[0] - p[0]) * (c[1] - p[1]) - (c[0] - p[0]) * (b[1] - p[1])) / area
    wb = ((c[0] - p[0]) * (a[1] - p[1]) - (a[0] - p[0]) * (c[1] - p[1])) / area
    return wp.vec3(wa, wb, 1.0 - wa - wb)


@wp.kernel
def _claim(points: wp.array(dtype=wp.vec2), triangles: wp.array(dtype=wp.vec3i), size: int, face: wp.array(dtype=wp.int32)):
    f = wp.tid()
    tri = triangles[f]
    a, b, c = points[tri[0]], points[tri[1]], points[tri[2]]
    n = float(size)
    col0 = wp.max(int(wp.floor(wp.min(a[0], wp.min(b[0], c[0])) * n - 0.5)), 0)
    col1 = wp.min(int(wp.ceil(wp.max(a[0], wp.max(b[0], c[0])) * n - 0.5)), size - 1)
    row0 = wp.max(int(wp.floor((1.0 - wp.max(a[1], wp.max(b[1], c[1]))) * n - 0.5)), 0)
    row1 = wp.min(int(wp.ceil((1.0 - wp.min(a[1], wp.min(b[1], c[1]))) * n - 0.5)), size - 1)
    for row in range(row0, row1 + 1):
        for col in range(col0, col1 + 1):
            p = wp.vec2((float(col) + 0.5) / n, 1.0 - (float(row) + 0.5) / n)
            w = _barycentric(p, a, b, c)
            if w[0] >= -_EDGE_SLACK and w[1] >= -_EDGE_SLACK and w[2] >= -_EDGE_SLACK:
                wp.atomic_max(face, row * size + col, f)


@wp.kernel
def _weights(points: wp.array(dtype=wp.vec2), triangles: wp.array(dtype=wp.vec3i), mesh_points: wp.array(dtype=wp.vec3),
             mesh_triangles: wp.array(dtype=wp.vec3i), face: wp.array(dtype=wp.int32), size: int,
             bary: wp.array(dtype=wp.vec3), position: wp.array(dtype=wp.vec3), normal: wp.array(dtype=wp.vec3)):
    texel = wp.tid()
    f = face[texel]
    if f >= 0:
        tri = triangles[f]
        row = texel / size
        col = texel - row * size
        n = float(size)
        p = wp.vec2((float(col) + 0.5) / n, 1.0 - (float(row) + 0.5) / n)
        w = _barycentric(p, points[tri[0]], points[tri[1]], points[tri[2]])
        bary[texel] = w
        corners = mesh_triangles[f]
        a, b, c = mesh_points[corners[0]], mesh_points[corners[1]], mesh_points[corners[2]]
        position[texel] = w[0] * a + w[1] * b + w[2] * c
        normal[texel] = wp.normalize(wp.cross(b - a, c - a))
