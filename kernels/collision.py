"""Signed distance to a body mesh through Warp's mesh BVH, and the collision loss.

L_coll = mean_i max(eps - d_i, 0), d_i the signed distance of sample i to the body (negative
inside). The closest point is found by a BVH query that is not differentiated; the loss is then
differentiated with that closest point held fixed, which is exact: the gradient of the distance
to a surface is the unit vector from its closest point (the closest point's own motion is
orthogonal to it), times the sign.

The sign comes from the generalized winding number by default, which is robust on bodies that
are not watertight (holes at the eyes, mouth or neck of a scan); ``sign="normal"`` uses the
closest face's normal instead, faster but wrong near holes and sharp concave creases.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.devices import resolve_device
from tailor_warp.errors import InvalidParameterError
from tailor_warp.kernels.njf import checked_mesh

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


def body_mesh(vertices: np.ndarray, faces: np.ndarray, device: str | None = None, sign: str = "winding") -> BodyMesh:
    """The body ``(vertices, faces)`` as a Warp BVH mesh on ``device``, signed by ``sign``."""
    if sign not in SIGN_METHODS:
        raise InvalidParameterError(f"sign method {sign!r} is unknown: expected one of {', '.join(SIGN_METHODS)}")
    v, f = checked_mesh(vertices, faces, "body")
    device = resolve_device(device)
    points = wp.array(v, dtype=wp.vec3, device=device)
    indices = wp.array(f.ravel(), dtype=wp.int32, device=device)
    # keep `points` and `indices` alive: wp.Mesh holds references to them
    return BodyMesh(v, f, wp.Mesh(points=points, indices=indices), device, sign)


@wp.kernel
def closest_points(
    mesh: wp.uint64,
    winding: int,
    points: wp.array(dtype=wp.vec3),
    closest: wp.array(dtype=wp.vec3),
    signs: wp.array(dtype=wp.float32),
):
    i = wp.tid()
    p = points[i]
    if winding != 0:
        q = wp.mesh_query_point_sign_winding_number(mesh, p, MAX_QUERY_DISTANCE, 2.0, 0.5)
    else:
        q = wp.mesh_query_point_sign_normal(mesh, p, MAX_QUERY_DISTANCE)
    if q.result:
        closest[i] = wp.mesh_eval_position(mesh, q.face, q.u, q.v)
        signs[i] = q.sign
    else:  # an empty mesh cannot happen (checked_mesh); keep the point outside and distance zero
        closest[i] = p
        signs[i] = 1.0


@wp.kernel
def penetration_loss(
    points: wp.array(dtype=wp.vec3),
    closest: wp.array(dtype=wp.vec3),
    signs: wp.array(dtype=wp.float32),
    eps: float,
    scale: float,
    loss: wp.array(dtype=wp.float32),
):
    i = wp.tid()
    d = signs[i] * wp.length(points[i] - closest[i])
    wp.atomic_add(loss, 0, wp.max(eps - d, 0.0) * scale)


def query_closest(points: wp.array, body: BodyMesh) -> tuple[wp.array, wp.array]:
    """(closest points, signs) of Warp ``points`` (vec3) on ``body``."""
    closest = wp.empty(points.shape[0], dtype=wp.vec3, device=points.device)
    signs = wp.empty(points.shape[0], dtype=wp.float32, device=points.device)
    wp.launch(closest_points, points.shape[0], inputs=[body.mesh.id, int(body.winding), points], outputs=[closest, signs], device=points.device)
    return closest, signs


def signed_distance(points: np.ndarray, body: BodyMesh) -> np.ndarray:
    """Signed distances (N,) float64 of ``points`` (N, 3) to ``body``: negative inside."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3 or not np.isfinite(p).all():
        raise InvalidParameterError(f"points have shape {p.shape} (or are not finite): expected finite (N, 3) coordinates")
    if len(p) == 0:
        return np.zeros(0)
    wp_points = wp.array(p, dtype=wp.vec3, device=body.device)
    closest, signs = query_closest(wp_points, body)
    return signs.numpy().astype(np.float64) * np.linalg.norm(p - closest.numpy(), axis=1)
