"""Relax a placed garment onto the body: pattern edge lengths, no penetration, mirror symmetry.

We use a position-based projection (Jacobi iterations over edge-length constraints, then
projecting vertices out of the body through the body BVH of :mod:`tailor_warp.kernels`), not a
Newton cloth simulation. Why: the placement already closes every seam and wraps each panel
isometrically around its body part, so what is left is a short, quasi-static settling with no
dynamics to resolve; a projection does that in about a second on a CPU for 10k vertices and is
deterministic, while a cloth solver would need small time steps, damping and many substeps to
converge to the same rest state. Dynamics and draping under gravity are the settle's and simcheck's
job (Newton's Style3D). The rest lengths are the flat pattern's, so relaxed triangles keep the mesher's shape.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import igl
import numpy as np
import warp as wp

from tailor_warp.progress import progress_bar
from tailor_warp.types import Body

if TYPE_CHECKING:
    from tailor_warp.kernels import BodyMesh

# tailor_warp.kernels loads torch (its losses): it is imported where a collider is used, so that
# importing tailor_warp.garments (``tailor templates list``) stays light.

CLEARANCE = 0.004  # m the iterations keep between cloth vertices and the body's surface
FINAL_CLEARANCE = 0.002  # m every vertex of the relaxed garment is guaranteed (see relax)
ITERATIONS = 300
COLLIDE_EVERY = 4
# Between full collision queries (every FULL_EVERY iterations) only vertices that were within
# NEAR of the body are checked: a vertex cannot travel that far in so few iterations.
FULL_EVERY = 24
NEAR = 0.03
SNUG_DISTANCE = 0.012  # m
SNUG_PULL = 0.3  # of the way toward the body per collision round
POLISH_BELOW_DEG = 24.0
POLISH_RINGS = 5
POLISH_ITERATIONS = 300
POLISH_ROUNDS = 2
RELAXATION = 1.6  # Jacobi over-relaxation of the edge constraints (converges for < 2)


def body_collider(body: Body, device: str = "cpu") -> BodyMesh:
    """The body's BVH (signed by pseudo-normals on a closed body, by winding numbers otherwise)."""
    from tailor_warp.kernels import body_mesh

    return body_mesh(body.vertices, body.faces, device=device)


def push_out(points: np.ndarray, collider: BodyMesh, clearance: float = CLEARANCE, only: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray] | np.ndarray:
    """``points`` with every one inside the body, or closer than ``clearance``, moved out to it.

    With ``only`` (indices), just those points are checked, and their signed distances are
    returned too.
    """
    from tailor_warp.kernels import closest_points

    p = np.asarray(points, dtype=np.float64)
    idx = np.arange(len(p)) if only is None else only
    c, d = closest_points(p[idx], collider)
    hit = (d < clearance) & (np.abs(d) > 1e-9)
    outward = (p[idx][hit] - c[hit]) / d[hit, None]  # the sign turns inside offsets outward
    out = p.copy()
    out[idx[hit]] = c[hit] + outward * clearance
    return out if only is None else (out, d)


@wp.kernel
def _edge_corrections(x: wp.array(dtype=wp.vec3), i: wp.array(dtype=wp.int32), j: wp.array(dtype=wp.int32),
                      rest: wp.array(dtype=wp.float32), delta: wp.array(dtype=wp.vec3)):
    e = wp.tid()
    a, b = i[e], j[e]
    d = x[b] - x[a]
    length = wp.max(wp.length(d), 1.0e-12)
    c = d * (0.5 * (length - rest[e]) / length)
    wp.atomic_add(delta, a, c)
    wp.atomic_sub(delta, b, c)


@wp.kernel
def _apply_corrections(x: wp.array(dtype=wp.vec3), delta: wp.array(dtype=wp.vec3), scale: wp.array(dtype=wp.float32),
                       moved: wp.array(dtype=wp.vec3)):
    v = wp.tid()
    moved[v] = x[v] + delta[v] * scale[v]


@wp.kernel
def _mirrored(moved: wp.array(dtype=wp.vec3), mirror: wp.array(dtype=wp.int32), x: wp.array(dtype=wp.vec3)):
    v = wp.tid()
    m = mirror[v]
    if m >= 0:
        p = moved[m]
        x[v] = 0.5 * (moved[v] + wp.vec3(-p[0], p[1], p[2]))
    else:
        x[v] = moved[v]


def _jacobi(x: np.ndarray, edges: np.ndarray, rest: np.ndarray, movable: np.ndarray | None, collider: BodyMesh,
            mirror: np.ndarray, iterations: int, snug: np.ndarray, show_progress: bool = False) -> np.ndarray:
    """``iterations`` rounds of edge-length projection, collisions and mirroring on ``x``.

    The edge projections run as Warp kernels; collisions every ``COLLIDE_EVERY`` rounds, when the
    ``snug`` vertices are also drawn toward the body. With ``movable`` (a boolean mask) only those
    vertices move, along the edges that touch them.
    """
    from tailor_warp.kernels import closest_points

    if movable is not None:
        keep = movable[edges[:, 0]] | movable[edges[:, 1]]
        edges, rest = edges[keep], rest[keep]
    n = len(x)
    device = collider.device
    degree = np.maximum(np.bincount(edges[:, 0], minlength=n) + np.bincount(edges[:, 1], minlength=n), 1)
    scale = RELAXATION / degree * (1.0 if movable is None else movable)
    i = wp.array(edges[:, 0].astype(np.int32), dtype=wp.int32, device=device)
    j = wp.array(edges[:, 1].astype(np.int32), dtype=wp.int32, device=device)
    rest_wp = wp.array(rest.astype(np.float32), dtype=wp.float32, device=device)
    scale_wp = wp.array(scale.astype(np.float32), dtype=wp.float32, device=device)
    mirror_wp = wp.array(mirror.astype(np.int32), dtype=wp.int32, device=device)
    delta = wp.zeros(n, dtype=wp.vec3, device=device)
    moved = wp.zeros(n, dtype=wp.vec3, device=device)
    everyone = np.arange(n) if movable is None else np.flatnonzero(movable)
    near = everyone
    state = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
    with progress_bar("relaxing garment", iterations, show_progress) as advance:
        for it in range(iterations):
            delta.zero_()
            wp.launch(_edge_corrections, len(edges), inputs=[state, i, j, rest_wp], outputs=[delta], device=device)
            wp.launch(_apply_corrections, n, inputs=[state, delta, scale_wp], outputs=[moved], device=device)
            wp.launch(_mirrored, n, inputs=[moved, mirror_wp], outputs=[state], device=device)
            if it % COLLIDE_EVERY == 0:
                x = state.numpy().astype(np.float64)
                if it % FULL_EVERY == 0:
                    x, dist = push_out(x, collider, only=everyone)
                    near = everyone[dist < NEAR]
                else:
                    x, _ = push_out(x, collider, only=near)
                if len(snug):
                    c, d = closest_points(x[snug], collider)
                    far = d > SNUG_DISTANCE
                    pull = SNUG_PULL * (d[far] - SNUG_DISTANCE) / d[far]
                    x[snug[far]] += pull[:, None] * (c[far] - x[snug[far]])
                state = wp.array(x.astype(np.float32), dtype=wp.vec3, device=device)
            advance()
    return state.numpy().astype(np.float64)


def relax(vertices: np.ndarray, edges: np.ndarray, rest: np.ndarray, mirror: np.ndarray, faces: np.ndarray, collider: BodyMesh,
          snug: np.ndarray | None = None, iterations: int = ITERATIONS, show_progress: bool = False) -> np.ndarray:
    """Vertices settled so edges take their ``rest`` lengths, outside the body, mirror symmetric.

    ``snug`` vertices (a neckline, a waistband) are drawn to within ``SNUG_DISTANCE`` of the
    body, as a band's tension holds them there; the rest of the cloth hangs from them.

    Jacobi iterations converge slowly where the placement was far off (around seams that were
    pulled together); those patches, found by their misshapen triangles, get extra iterations of
    their own.

    The iterations end with edge steps after their last collision round, so some vertices drift
    about 1.5 mm into the ``CLEARANCE`` margin. The final projection lifts only vertices closer
    than ``FINAL_CLEARANCE``: lifting them back to the full margin moves them along the body
    normal with no edge constraint to follow, and where the margin cannot hold on both sides at
    once (a crotch between touching thighs) that shears the short edges next to a seam into
    slivers (21.5 to 18.9 degrees for shorts on a heavy body).
    """
    snug = np.zeros(0, dtype=np.int64) if snug is None else np.asarray(snug, dtype=np.int64)
    x = _jacobi(np.asarray(vertices, dtype=np.float64).copy(), edges, rest, None, collider, mirror, iterations, snug, show_progress)
    for _ in range(POLISH_ROUNDS):
        bad = np.degrees(igl.internal_angles(x, faces)).min(axis=1) < POLISH_BELOW_DEG
        if not bad.any():
            break
        movable = np.zeros(len(x), dtype=bool)
        movable[faces[bad].ravel()] = True
        for _ in range(POLISH_RINGS):  # grow the patch so the slack has somewhere to go
            movable[faces[movable[faces].any(axis=1)].ravel()] = True
        x = _jacobi(x, edges, rest, movable, collider, mirror, POLISH_ITERATIONS, snug[movable[snug]])
    return push_out(x, collider, FINAL_CLEARANCE)
