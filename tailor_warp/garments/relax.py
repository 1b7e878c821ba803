"""Relax a placed garment onto the body: pattern edge lengths, no penetration, mirror symmetry.

We use a position-based projection (Jacobi iterations over edge-length constraints, then
projecting vertices out of the body through the body BVH of :mod:`tailor_warp.kernels`), not a
Newton cloth simulation. Why: the placement already closes every seam and wraps each panel
isometrically around its body part, so what is left is a short, quasi-static settling with no
dynamics to resolve; a projection does that in about a second on a CPU for 10k vertices and is
deterministic, while a cloth solver would need small time steps, damping and many substeps to
converge to the same rest state. Dynamics and draping under gravity are simcheck's job (Newton
VBD). The rest lengths are the flat pattern's, so relaxed triangles keep the mesher's shape.
"""

from __future__ import annotations

import numpy as np
from rich.progress import track

from tailor_warp.kernels import BodyMesh, body_mesh
from tailor_warp.kernels.collision import query_closest
from tailor_warp.types import Body

CLEARANCE = 0.004  # m kept between cloth vertices and the body's surface
ITERATIONS = 240
COLLIDE_EVERY = 4
RELAXATION = 1.6  # Jacobi over-relaxation of the edge constraints (converges for < 2)


def body_collider(body: Body, device: str = "cpu") -> BodyMesh:
    """The body's BVH; the sign comes from the face normal (the body is closed and fast to sign)."""
    return body_mesh(body.vertices, body.faces, device=device, sign="normal")


def push_out(points: np.ndarray, collider: BodyMesh, clearance: float = CLEARANCE) -> np.ndarray:
    """``points`` with every one inside the body, or closer than ``clearance``, moved out to it."""
    import warp as wp

    p = np.asarray(points, dtype=np.float64)
    closest, signs = query_closest(wp.array(p.astype(np.float32), dtype=wp.vec3, device=collider.device), collider)
    c = closest.numpy().astype(np.float64)
    sign = signs.numpy().astype(np.float64)
    offset = p - c
    dist = np.linalg.norm(offset, axis=1)
    near = (sign * dist < clearance) & (dist > 1e-9)
    outward = offset[near] / dist[near, None] * sign[near, None]
    out = p.copy()
    out[near] = c[near] + outward * clearance
    return out


def relax(vertices: np.ndarray, edges: np.ndarray, rest: np.ndarray, mirror: np.ndarray, collider: BodyMesh,
          iterations: int = ITERATIONS, show_progress: bool = False) -> np.ndarray:
    """Vertices settled so edges take their ``rest`` lengths, outside the body, mirror symmetric."""
    x = np.asarray(vertices, dtype=np.float64).copy()
    i, j = edges[:, 0], edges[:, 1]
    n = len(x)
    degree = np.bincount(i, minlength=n) + np.bincount(j, minlength=n)
    degree = np.maximum(degree, 1).astype(np.float64)[:, None]
    has_mirror = mirror >= 0
    steps = track(range(iterations), description="relaxing garment") if show_progress else range(iterations)
    for it in steps:
        d = x[j] - x[i]
        length = np.maximum(np.linalg.norm(d, axis=1), 1e-12)
        corr = (0.5 * (length - rest) / length)[:, None] * d
        delta = np.stack([np.bincount(i, corr[:, k], n) - np.bincount(j, corr[:, k], n) for k in range(3)], axis=1)
        x += RELAXATION * delta / degree
        if it % COLLIDE_EVERY == 0 or it == iterations - 1:
            x = push_out(x, collider)
        x[has_mirror] = 0.5 * (x[has_mirror] + x[mirror[has_mirror]] * [-1.0, 1.0, 1.0])
    return push_out(x, collider)
