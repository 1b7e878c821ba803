"""Signed distance to a body mesh through Warp's mesh BVH, and the collision loss.

L_coll = mean_i max(eps - d_i, 0), d_i the signed distance of sample i to the body (negative
inside). The closest point is found by a BVH query that is not differentiated; the loss is then
differentiated with that closest point held fixed, which is exact: the gradient of the distance
to a surface is the unit vector from its closest point (the closest point's own motion is
orthogonal to it), times the sign.

The sign comes from the angle-weighted pseudo-normal of the closest feature on a closed body
(exact there, and cheap), and from the generalized winding number on a body that is not closed
(holes at the eyes, mouth or neck of a scan), where the pseudo-normal is wrong near the holes;
the winding number is robust but costs about 20x more per query on the CPU.

For the loss, only points closer than eps to the body, or inside it, matter. The query is
therefore bounded: a point with no body face within the bound is tested for inside (ray parity on
a closed body, winding number otherwise) and searched further only when it is inside.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
import warp as wp

from tailor_warp.devices import resolve_device
from tailor_warp.errors import InvalidParameterError
from tailor_warp.mesh_arrays import checked_mesh

SIGN_METHODS = ("winding", "normal")
# Beyond this distance no face is searched: far larger than any body, finite so the BVH can prune.
MAX_QUERY_DISTANCE = 1.0e6


@dataclass(frozen=True)
class BodyMesh:
    """A body surface with its BVH, built once (see :func:`body_mesh`) and queried every step."""

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int32
    mesh: wp.Mesh
    device: str
    sign: str

    @property
    def winding(self) -> bool:
        return self.sign == "winding"


def is_closed(vertices: np.ndarray, faces: np.ndarray) -> bool:
    """True when every edge is shared by exactly two faces that traverse it in opposite directions."""
    mesh = trimesh.Trimesh(vertices, faces, process=False)
    return bool(mesh.is_watertight and mesh.is_winding_consistent)


def body_mesh(vertices: np.ndarray, faces: np.ndarray, device: str | None = None, sign: str = "auto") -> BodyMesh:
    """The body ``(vertices, faces)`` as a Warp BVH mesh on ``device``.

    ``sign="auto"`` picks "normal" (the angle-weighted pseudo-normal, exact on a closed,
    consistently oriented surface and cheap) when the body is closed, else "winding".
    """
    if sign not in SIGN_METHODS + ("auto",):
        raise InvalidParameterError(f"sign method {sign!r} is unknown: expected auto or one of {', '.join(SIGN_METHODS)}")
    v, f = checked_mesh(vertices, faces, "body")
    if sign == "auto":
        sign = "normal" if is_closed(v, f) else "winding"
    device = resolve_device(device)
    mesh = wp.Mesh(
        points=wp.array(v, dtype=wp.vec3, device=device),
        indices=wp.array(f.ravel(), dtype=wp.int32, device=device),
        support_winding_number=sign == "winding",
    )
    return BodyMesh(v, f, mesh, device, sign)


@wp.func_native("return wp::mesh_query_winding_number(id, p, accuracy);")
def winding_number(id: wp.uint64, p: wp.vec3, accuracy: float) -> float:
    """The fast (dipole-approximated) generalized winding number of the mesh at p."""


@wp.func
def inside_by_rays(mesh: wp.uint64, p: wp.vec3) -> bool:
    """Parity vote of three rays in generic directions (no ray grazes an edge on purpose)."""
    votes = wp.mesh_query_ray_count_intersections(mesh, p, wp.normalize(wp.vec3(1.0, 0.0137, 0.0219))) % 2
    votes += wp.mesh_query_ray_count_intersections(mesh, p, wp.normalize(wp.vec3(-0.0173, 1.0, 0.0311))) % 2
    votes += wp.mesh_query_ray_count_intersections(mesh, p, wp.normalize(wp.vec3(0.0291, -0.0157, -1.0))) % 2
    return votes >= 2


@wp.kernel
def closest_point_kernel(
    mesh: wp.uint64,
    winding: int,
    bound: float,
    points: wp.array(dtype=wp.vec3),
    closest: wp.array(dtype=wp.vec3),
    signs: wp.array(dtype=wp.float32),
):
    """Closest body point and sign (-1 inside, +1 outside) of each point; sign 0 marks a point
    outside the body and farther than ``bound`` from it, whose closest point is not searched."""
    i = wp.tid()
    p = points[i]
    max_dist = bound
    for _attempt in range(2):
        if winding != 0:
            q = wp.mesh_query_point_sign_winding_number(mesh, p, max_dist, 2.0, 0.5)
        else:
            q = wp.mesh_query_point_sign_normal(mesh, p, max_dist)
        if q.result:
            closest[i] = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
            signs[i] = q.sign
            return
        # nothing within `bound`: the point is far outside (no loss) or deep inside (search on)
        if winding != 0:
            inside = winding_number(mesh, p, 2.0) > 0.5
        else:
            inside = inside_by_rays(mesh, p)
        if not inside:
            closest[i] = p
            signs[i] = 0.0
            return
        max_dist = MAX_QUERY_DISTANCE
    closest[i] = p  # unreachable for a non-empty mesh
    signs[i] = 0.0


@wp.kernel
def collision_loss_kernel(
    points: wp.array(dtype=wp.vec3),
    closest: wp.array(dtype=wp.vec3),
    signs: wp.array(dtype=wp.float32),
    eps: float,
    scale: float,
    loss: wp.array(dtype=wp.float32),
):
    i = wp.tid()
    if signs[i] != 0.0:  # sign 0: farther outside than eps, no loss
        d = signs[i] * wp.length(points[i] - closest[i])
        wp.atomic_add(loss, 0, wp.max(eps - d, 0.0) * scale)


def query_closest(points: wp.array, body: BodyMesh, bound: float = MAX_QUERY_DISTANCE,
                  out: tuple[wp.array, wp.array] | None = None) -> tuple[wp.array, wp.array]:
    """(closest points, signs) of Warp ``points`` (vec3) on ``body``; sign 0 beyond ``bound`` outside.

    ``out`` takes the two result arrays from the caller (a CUDA graph must not allocate through Warp).
    """
    if out is None:
        out = (wp.empty(points.shape[0], dtype=wp.vec3, device=points.device),
               wp.empty(points.shape[0], dtype=wp.float32, device=points.device))
    closest, signs = out
    wp.launch(closest_point_kernel, points.shape[0], inputs=[body.mesh.id, int(body.winding), float(bound), points], outputs=[closest, signs], device=points.device)
    return closest, signs


def closest_points(points: np.ndarray, body: BodyMesh) -> tuple[np.ndarray, np.ndarray]:
    """``(closest (N, 3), signed distances (N,))`` of ``points`` (N, 3) on the mesh ``body`` (a body or a
    garment), float64, negative inside."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise InvalidParameterError(f"points have shape {p.shape} (or are not finite): expected finite (N, 3) coordinates")
    if len(p) == 0:
        return np.zeros((0, 3)), np.zeros(0)
    closest, signs = query_closest(wp.array(p, dtype=wp.vec3, device=body.device), body)
    c = closest.numpy().astype(np.float64)
    return c, signs.numpy().astype(np.float64) * np.linalg.norm(p - c, axis=1)


def signed_distance(points: np.ndarray, body: BodyMesh) -> np.ndarray:
    """Signed distances (N,) float64 of ``points`` (N, 3) to ``body``: negative inside."""
    return closest_points(points, body)[1]
