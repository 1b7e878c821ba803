"""A differentiable normal-map renderer: orthographic cameras on a sphere around the garment.

Two orthogonal steps, as nvdiffrast splits them: *visibility* (which face each pixel sees) by
ray casting against a Warp BVH, which has no gradient; then *shading* in torch, which does. For the
face a pixel sees we recompute the ray/triangle barycentrics (Moller-Trumbore) and the area-weighted
vertex normals from the vertex positions, so the interpolated normal is differentiable with respect
to every vertex of that face and its neighbours. Silhouettes carry no gradient (there is no
antialiasing pass): the shape moves through its shading, which is what a normal map guides.

Garments are open surfaces seen from inside too, so shading is two-sided: a normal facing away from
the camera is flipped. Images are camera-space normals in [-1, 1] (x right, y up, z towards the
camera), the range a Stable Diffusion VAE encodes; pixels that see nothing take ``background``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch
import warp as wp


@dataclass(frozen=True)
class Camera:
    """An orthographic camera looking at ``center`` from direction ``eye`` (unit, target -> camera).

    The image spans ``[-half_extent, half_extent]`` in both axes; ``right``/``up`` complete the frame.
    """

    center: np.ndarray  # (3,)
    eye: np.ndarray  # (3,)
    right: np.ndarray  # (3,)
    up: np.ndarray  # (3,)
    half_extent: float


def orbit_camera(azimuth_deg: float, elevation_deg: float, half_extent: float = 1.1,
                 center: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Camera:
    """A camera on the sphere around ``center``; azimuth 0 looks at the front (+Z), Y is up."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    eye = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
    right = np.cross(np.array([0.0, 1.0, 0.0]), eye)
    right /= np.linalg.norm(right)  # elevations stay inside (-90, 90), so this never degenerates
    up = np.cross(eye, right)
    return Camera(np.asarray(center, dtype=np.float64), eye, right, up, float(half_extent))


def random_cameras(count: int, rng: np.random.Generator, elevation_deg: tuple[float, float] = (-10.0, 30.0),
                   half_extent: float = 1.1) -> list[Camera]:
    """``count`` cameras at uniformly random azimuths and elevations in ``elevation_deg``."""
    return [orbit_camera(rng.uniform(0.0, 360.0), rng.uniform(*elevation_deg), half_extent) for _ in range(count)]


def pixel_rays(camera: Camera, resolution: int) -> tuple[np.ndarray, np.ndarray]:
    """``(origins (H*W, 3), direction (3,))`` of the pixel rays, row-major from the top-left pixel.

    Origins sit on a plane outside the [-1, 1] cube (distance 4 from the center along ``eye``).
    """
    s = (np.arange(resolution) + 0.5) / resolution * 2.0 - 1.0
    x, y = np.meshgrid(s, -s)  # image rows go down, the camera's up goes up
    plane = (x.reshape(-1, 1) * camera.right + y.reshape(-1, 1) * camera.up) * camera.half_extent
    origins = camera.center + 4.0 * camera.eye + plane
    return origins, -camera.eye


@wp.kernel
def _first_hit(mesh: wp.uint64, origins: wp.array(dtype=wp.vec3), direction: wp.vec3, max_t: float,
               face: wp.array(dtype=wp.int32)):
    i = wp.tid()
    hit = wp.mesh_query_ray(mesh, origins[i], direction, max_t)
    face[i] = wp.where(hit.result, hit.face, -1)


def visible_faces(vertices: np.ndarray, faces: np.ndarray, camera: Camera, resolution: int) -> np.ndarray:
    """The face each pixel sees, ``(H*W,)`` int, -1 where the ray misses the mesh."""
    points = wp.array(np.asarray(vertices, dtype=np.float32), dtype=wp.vec3, device="cpu")
    indices = wp.array(np.asarray(faces, dtype=np.int32).reshape(-1), dtype=wp.int32, device="cpu")
    mesh = wp.Mesh(points=points, indices=indices)
    origins, direction = pixel_rays(camera, resolution)
    hit = wp.empty(len(origins), dtype=wp.int32, device="cpu")
    wp.launch(_first_hit, dim=len(origins), device="cpu",
              inputs=[mesh.id, wp.array(origins.astype(np.float32), dtype=wp.vec3, device="cpu"),
                      wp.vec3(*direction.astype(np.float32)), 100.0, hit])
    return hit.numpy()


def vertex_normals(vertices: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Area-weighted unit vertex normals ``(V, 3)``, differentiable in ``vertices``."""
    p = vertices[faces]
    face_n = torch.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], dim=1)  # length = twice the area
    n = torch.zeros_like(vertices).index_add_(0, faces.reshape(-1), face_n.repeat_interleave(3, dim=0))
    return n / n.norm(dim=1, keepdim=True).clamp_min(1e-12)


def render_normals(vertices: torch.Tensor, faces: torch.Tensor, camera: Camera, resolution: int,
                   background: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    """``(image (3, H, W), mask (H, W) bool)``: camera-space normals in [-1, 1] seen by ``camera``."""
    face_id = torch.from_numpy(visible_faces(vertices.detach().cpu().numpy(), faces.cpu().numpy(), camera, resolution))
    face_id = face_id.to(vertices.device)
    hit = face_id >= 0
    origins, direction = pixel_rays(camera, resolution)
    o = torch.as_tensor(origins, dtype=vertices.dtype, device=vertices.device)[hit]
    d = torch.as_tensor(direction, dtype=vertices.dtype, device=vertices.device)
    tri = faces[face_id[hit]]
    p0, p1, p2 = vertices[tri[:, 0]], vertices[tri[:, 1]], vertices[tri[:, 2]]
    # Moller-Trumbore barycentrics of the ray's hit point: differentiable in the three corners.
    e1, e2 = p1 - p0, p2 - p0
    pvec = torch.cross(d.expand_as(e2), e2, dim=1)
    det = (e1 * pvec).sum(1)
    tvec = o - p0
    u = (tvec * pvec).sum(1) / det
    v = (d * torch.cross(tvec, e1, dim=1)).sum(1) / det
    n_v = vertex_normals(vertices, faces)
    n = (1 - u - v)[:, None] * n_v[tri[:, 0]] + u[:, None] * n_v[tri[:, 1]] + v[:, None] * n_v[tri[:, 2]]
    n = n / n.norm(dim=1, keepdim=True).clamp_min(1e-12)
    n = torch.where(((n * d).sum(1) > 0)[:, None], -n, n)  # two-sided: always face the camera
    frame = torch.as_tensor(np.stack([camera.right, camera.up, camera.eye]), dtype=vertices.dtype, device=vertices.device)
    shaded = n @ frame.T  # camera-space components
    image = torch.full((resolution * resolution, 3), background, dtype=vertices.dtype, device=vertices.device)
    image = image.index_put((hit.nonzero()[:, 0],), shaded)
    return image.T.reshape(3, resolution, resolution), hit.reshape(resolution, resolution)
