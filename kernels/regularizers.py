"""Surface regularizers: Laplacian smoothness (uniform or cotangent weights) and normal consistency.

L_lap = mean_v |delta_v|^2 with delta = C X: uniform C_vj = 1/deg(v) for neighbours j (C_vv = -1),
or cotangent C_ij = (cot alpha_ij + cot beta_ij) / 2 (C_ii = -sum_j C_ij), the matrix libigl's
``cotmatrix`` returns. Cotangent weights are recomputed from the current positions and
differentiated too (the gradient is the exact one of the loss as written).

L_nc = mean over pairs of faces sharing an edge of 1 - cos(n_1, n_2), with normals taken from
each face's winding (all pairs at a non-manifold edge).

L_angle = mean over faces of sum over corners of relu(cot theta - cot theta_0)^2, with
cot theta = (a . b) / |a x b| for the corner's edge vectors a, b. Not in the paper: it is exactly
zero while every corner is at least theta_0 and grows without bound as one closes, so it acts only
on triangles the other losses squash (L_lap and L_nc see positions and normals, not angles). The
cotangent is scale-free, so the term is the same in meters and in the fit's normalized frame.
"""


import functools
from dataclasses import dataclass

import igl
import numpy as np
import torch
import warp as wp

from tailor_warp.devices import resolve_device
from tailor_warp.mesh import edge_face_pairs
from tailor_warp.mesh_arrays import checked_mesh

LAPLACIAN_KINDS = ("uniform", "cotangent")


@dataclass(frozen=True)
class SurfaceTopology:
    """Connectivity of a mesh on one device, built once (see :func:`surface_topology`)."""

    n_vertices: int
    faces: torch.Tensor  # (F, 3) int32
    edges: torch.Tensor  # (E, 2) int32, unique undirected edges
    inverse_degree: torch.Tensor  # (V,) float64, 1/deg (0 for isolated vertices)
    face_pairs: torch.Tensor  # (P, 2) int32, faces sharing an edge
    device: str


def surface_topology(vertices: np.ndarray, faces: np.ndarray, device: str | None = None) -> SurfaceTopology:
    """Edges, degrees and adjacent face pairs of the mesh ``(vertices, faces)`` on ``device``."""
    v, f = checked_mesh(vertices, faces)
    device = resolve_device(device)
    edges = igl.edges(f)
    degree = np.bincount(edges.ravel(), minlength=len(v)).astype(np.float64)
    inverse_degree = np.divide(1.0, degree, out=np.zeros_like(degree), where=degree > 0)
    face_pairs = edge_face_pairs(f)
    tdev = torch.device(device)
    return SurfaceTopology(
        n_vertices=len(v),
        faces=torch.as_tensor(f, dtype=torch.int32, device=tdev),
        edges=torch.as_tensor(edges, dtype=torch.int32, device=tdev),
        inverse_degree=torch.as_tensor(inverse_degree, device=tdev),
        face_pairs=torch.as_tensor(face_pairs, device=tdev),
        device=device,
    )


@functools.cache
def regularizer_kernels(scalar: type) -> dict[str, wp.Kernel]:
    """Warp kernels for ``scalar`` positions: the two Laplacians, the squared-norm mean, L_nc and L_angle."""
    vec3 = wp.types.vector(3, scalar)

    @wp.kernel(module="unique")
    def uniform_laplacian(
        vertices: wp.array(dtype=vec3),
        edges: wp.array(dtype=wp.vec2i),
        inverse_degree: wp.array(dtype=scalar),
        delta: wp.array(dtype=vec3),
    ):
        e = wp.tid()
        a = edges[e][0]
        b = edges[e][1]
        d = vertices[b] - vertices[a]
        wp.atomic_add(delta, a, inverse_degree[a] * d)
        wp.atomic_sub(delta, b, inverse_degree[b] * d)

    @wp.kernel(module="unique")
    def cotangent_laplacian(vertices: wp.array(dtype=vec3), faces: wp.array(dtype=wp.vec3i), delta: wp.array(dtype=vec3)):
        f = wp.tid()
        tri = faces[f]
        for k in range(3):
            # the corner k's angle weighs the opposite edge (i, j)
            c = tri[k]
            i = tri[(k + 1) % 3]
            j = tri[(k + 2) % 3]
            u = vertices[i] - vertices[c]
            w = vertices[j] - vertices[c]
            half_cot = scalar(0.5) * wp.dot(u, w) / wp.length(wp.cross(u, w))
            d = half_cot * (vertices[j] - vertices[i])
            wp.atomic_add(delta, i, d)
            wp.atomic_sub(delta, j, d)

    @wp.kernel(module="unique")
    def mean_squared_norm(delta: wp.array(dtype=vec3), scale: scalar, loss: wp.array(dtype=scalar)):
        v = wp.tid()
        wp.atomic_add(loss, 0, scale * wp.dot(delta[v], delta[v]))

    @wp.kernel(module="unique")
    def normal_consistency(
        vertices: wp.array(dtype=vec3),
        faces: wp.array(dtype=wp.vec3i),
        face_pairs: wp.array(dtype=wp.vec2i),
        scale: scalar,
        loss: wp.array(dtype=scalar),
    ):
        p = wp.tid()
        f = faces[face_pairs[p][0]]
        g = faces[face_pairs[p][1]]
        n1 = wp.normalize(wp.cross(vertices[f[1]] - vertices[f[0]], vertices[f[2]] - vertices[f[0]]))
        n2 = wp.normalize(wp.cross(vertices[g[1]] - vertices[g[0]], vertices[g[2]] - vertices[g[0]]))
        wp.atomic_add(loss, 0, scale * (scalar(1.0) - wp.dot(n1, n2)))

    @wp.kernel(module="unique")
    def angle_barrier(vertices: wp.array(dtype=vec3), faces: wp.array(dtype=wp.vec3i), cot_onset: scalar, scale: scalar,
                      loss: wp.array(dtype=scalar)):
        f = wp.tid()
        tri = faces[f]
        # |a x b| is twice the face area at every corner; the floor keeps a degenerate face finite
        twice_area = wp.max(wp.length(wp.cross(vertices[tri[1]] - vertices[tri[0]], vertices[tri[2]] - vertices[tri[0]])),
                            scalar(1.0e-12))
        total = scalar(0.0)
        for k in range(3):
            c = vertices[tri[k]]
            excess = wp.max(wp.dot(vertices[tri[(k + 1) % 3]] - c, vertices[tri[(k + 2) % 3]] - c) / twice_area - cot_onset,
                            scalar(0.0))
            total += excess * excess
        wp.atomic_add(loss, 0, scale * total)

    return {
        "angle_barrier": angle_barrier,
        "uniform": uniform_laplacian,
        "cotangent": cotangent_laplacian,
        "mean_squared_norm": mean_squared_norm,
        "normal_consistency": normal_consistency,
    }
