"""A differentiable normal-map renderer: orthographic cameras on a sphere around the garment.

Two orthogonal steps, as nvdiffrast splits them: *visibility* (which face each pixel sees) by
the one Warp ray caster (:mod:`tailor_warp.raycast`, on a :class:`tailor_warp.camera.Camera`), which has no gradient; then *shading* in torch, which does. For the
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

import numpy as np
import torch

from tailor_warp.camera import Camera
from tailor_warp.raycast import RayCaster

PLANE_DISTANCE = 4.0  # the image plane sits this far from the center, outside the [-1, 1] cube


def orbit_camera(azimuth_deg: float, elevation_deg: float, resolution: int, half_extent: float = 1.1,
                 center: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> Camera:
    """A ``resolution`` x ``resolution`` orthographic camera on the sphere around ``center``, its
    image spanning ``[-half_extent, half_extent]``; azimuth 0 looks at the front (+Z), Y is up."""
    az, el = math.radians(azimuth_deg), math.radians(elevation_deg)
    eye = np.array([math.sin(az) * math.cos(el), math.sin(el), math.cos(az) * math.cos(el)])
    right = np.cross(np.array([0.0, 1.0, 0.0]), eye)
    right /= np.linalg.norm(right)  # elevations stay inside (-90, 90), so this never degenerates
    up = np.cross(eye, right)
    return Camera(position=np.asarray(center, dtype=np.float64) + PLANE_DISTANCE * eye, direction=-eye, right=right, up=up,
                  width=int(resolution), height=int(resolution), ortho_pixel_size=2.0 * half_extent / resolution)


def random_cameras(count: int, rng: np.random.Generator, resolution: int, elevation_deg: tuple[float, float] = (-10.0, 30.0),
                   half_extent: float = 1.1) -> list[Camera]:
    """``count`` cameras at uniformly random azimuths and elevations in ``elevation_deg``."""
    return [orbit_camera(rng.uniform(0.0, 360.0), rng.uniform(*elevation_deg), resolution, half_extent) for _ in range(count)]


def visible_faces(vertices: np.ndarray, faces: np.ndarray, camera: Camera, device: str | None = None) -> np.ndarray:
    """The face each pixel sees, ``(H*W,)`` int, -1 where the ray misses the mesh; cast on ``device``."""
    hits = RayCaster(vertices, faces, device).cast_camera(
        camera.position, camera.direction, camera.right, camera.up, camera.pixel_size(), camera.width, camera.height,
        perspective=camera.fov_deg is not None, max_distance=camera.reach(vertices),
    )
    return hits.face


def vertex_normals(vertices: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
    """Area-weighted unit vertex normals ``(V, 3)``, differentiable in ``vertices``."""
    p = vertices[faces]
    face_n = torch.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0], dim=1)  # length = twice the area
    n = torch.zeros_like(vertices).index_add_(0, faces.reshape(-1), face_n.repeat_interleave(3, dim=0))
    return n / n.norm(dim=1, keepdim=True).clamp_min(1e-12)


def render_normals(vertices: torch.Tensor, faces: torch.Tensor, camera: Camera,
                   background: float = 1.0) -> tuple[torch.Tensor, torch.Tensor]:
    """``(image (3, H, W), mask (H, W) bool)``: camera-space normals in [-1, 1] seen by ``camera``.

    The visibility rays are cast on the device the vertices live on.
    """
    device = str(vertices.device)
    faces_np = faces.cpu().numpy()
    face_id = torch.from_numpy(visible_faces(vertices.detach().cpu().numpy(), faces_np, camera, device)).to(vertices.device)
    hit = face_id >= 0
    origins = camera.pixel_origins().reshape(-1, 3)
    o = torch.as_tensor(origins, dtype=vertices.dtype, device=vertices.device)[hit]
    d = torch.as_tensor(camera.direction, dtype=vertices.dtype, device=vertices.device)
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
    frame = torch.as_tensor(np.stack([camera.right, camera.up, -camera.direction]), dtype=vertices.dtype, device=vertices.device)
    shaded = n @ frame.T  # camera-space components
    h, w = camera.height, camera.width
    image = torch.full((h * w, 3), background, dtype=vertices.dtype, device=vertices.device)
    image = image.index_put((hit.nonzero()[:, 0],), shaded)
    return image.T.reshape(3, h, w), hit.reshape(h, w)
