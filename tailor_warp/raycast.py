"""One Warp ray caster for previews and texture views: a ray per pixel against one triangle mesh.

The rays of a camera image are made in the kernel (orthographic: parallel rays from the image
plane; perspective: rays from the eye through the pixel centres). The caster returns the nearest
hit's face, ray parameter, barycentric weights of the face's three corners and the face normal
turned toward the ray's origin (cloth is an open sheet, seen from both sides). The BVH is built
once per mesh and serves any number of images.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.devices import resolve_device


@dataclass
class Hits:
    """The nearest hit of every ray; ``face`` is -1 and ``t`` inf where a ray missed."""

    face: np.ndarray  # (N,) int32
    t: np.ndarray  # (N,) float32, distance along the (unit) ray direction
    barycentric: np.ndarray  # (N, 3) float32, weights of the face's corners 0, 1, 2
    normal: np.ndarray  # (N, 3) float32, unit, against the ray direction


class RayCaster:
    """A BVH over one triangle mesh, built once on ``device``, that casts camera images at it."""

    def __init__(self, vertices: np.ndarray, faces: np.ndarray, device: str | None = None):
        self.device = resolve_device(device)
        with wp.ScopedDevice(self.device):
            self._points = wp.array(np.asarray(vertices, dtype=np.float32), dtype=wp.vec3)
            self._indices = wp.array(np.asarray(faces, dtype=np.int32).ravel(), dtype=wp.int32)
            self._mesh = wp.Mesh(points=self._points, indices=self._indices)

    @property
    def mesh_id(self) -> int:
        """The BVH's id, for kernels of other modules that query it (with :func:`camera_ray` rays)."""
        return self._mesh.id

    def cast_camera(self, position: np.ndarray, direction: np.ndarray, right: np.ndarray, up: np.ndarray,
                    pixel_size: float, width: int, height: int, perspective: bool, max_distance: float) -> Hits:
        """A ray through every pixel centre of a ``height`` x ``width`` image, row-major from the top row.

        Pixel (row, col) sits ``(col + 0.5 - W / 2, H / 2 - row - 0.5) * pixel_size`` along
        (right, up) from the image centre. Orthographic rays start there on the plane through
        ``position`` and run along ``direction``; perspective rays leave ``position`` through that
        point on the plane at unit distance (``pixel_size`` is then the size at unit depth).
        """
        count = int(width) * int(height)
        with wp.ScopedDevice(self.device):
            face = wp.empty(count, dtype=wp.int32)
            t = wp.empty(count, dtype=wp.float32)
            bary = wp.empty(count, dtype=wp.vec3)
            normal = wp.empty(count, dtype=wp.vec3)
            vec = [wp.vec3(*np.asarray(a, dtype=np.float32)) for a in (position, direction, right, up)]
            wp.launch(
                _cast_camera,
                dim=count,
                inputs=[self._mesh.id, *vec, float(pixel_size), int(width), int(height), int(bool(perspective)),
                        float(max_distance)],
                outputs=[face, t, bary, normal],
            )
            return Hits(face=face.numpy(), t=t.numpy(), barycentric=bary.numpy(), normal=normal.numpy())


@wp.func
def _store(mesh: wp.uint64, ray: int, origin: wp.vec3, direction: wp.vec3, max_distance: float,
           face: wp.array(dtype=wp.int32), t: wp.array(dtype=wp.float32),
           barycentric: wp.array(dtype=wp.vec3), normal: wp.array(dtype=wp.vec3)):
    hit = wp.mesh_query_ray(mesh, origin, direction, max_distance)
    if hit.result:
        face[ray] = hit.face
        t[ray] = hit.t
        # Warp's (u, v) weigh the face's first and second corners (see mesh_eval_position).
        barycentric[ray] = wp.vec3(hit.u, hit.v, 1.0 - hit.u - hit.v)
        n = hit.normal
        if wp.dot(n, direction) > 0.0:
            n = -n
        normal[ray] = n
    else:
        face[ray] = -1
        t[ray] = wp.inf
        barycentric[ray] = wp.vec3(0.0)
        normal[ray] = wp.vec3(0.0)


@wp.func
def camera_ray(position: wp.vec3, axis: wp.vec3, right: wp.vec3, up: wp.vec3, pixel_size: float, width: int,
               height: int, perspective: int, row: int, col: int):
    """The (origin, unit direction) of pixel (row, col)'s ray, as :meth:`RayCaster.cast_camera` documents."""
    offset = (float(col) + 0.5 - 0.5 * float(width)) * pixel_size * right + (
        0.5 * float(height) - float(row) - 0.5
    ) * pixel_size * up
    if perspective != 0:
        return position, wp.normalize(axis + offset)
    return position + offset, axis


@wp.kernel
def _cast_camera(
    mesh: wp.uint64,
    position: wp.vec3,
    axis: wp.vec3,
    right: wp.vec3,
    up: wp.vec3,
    pixel_size: float,
    width: int,
    height: int,
    perspective: int,
    max_distance: float,
    face: wp.array(dtype=wp.int32),
    t: wp.array(dtype=wp.float32),
    barycentric: wp.array(dtype=wp.vec3),
    normal: wp.array(dtype=wp.vec3),
):
    ray = wp.tid()
    row = ray / width
    origin, direction = camera_ray(position, axis, right, up, pixel_size, width, height, perspective, row, ray - row * width)
    _store(mesh, ray, origin, direction, max_distance, face, t, barycentric, normal)
