"""Multi-view rendering of a garment on its body: per-pixel depth, normal, UV, face and position.

The paper's texture stage (section 3.4) renders the garment from ``N_v = 6`` views around the
equator; the diffusion backend is conditioned on those depth maps, and :mod:`tailor_warp.texture.bake`
moves images between the views and the pattern's UV texture. Rays come from the Warp caster the
previews use (:mod:`tailor_warp.raycast`), on the CPU or CUDA; one kernel per view writes every
buffer on that device (a GPU bake reads them there), and the numpy images are made on first use.

Conventions (docs/ARCHITECTURE.md): Y up, the body faces +Z. Each view is a
:class:`tailor_warp.camera.Camera`: pixel (row, col) has its centre at
``(col + 0.5 - W / 2, H / 2 - row - 0.5)`` pixels from the image centre along (right, up), row 0
at the top; ``right = direction x up`` (:meth:`Camera.looking_along`). Depth is the distance along the view axis, not along the ray.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
import warp as wp

from tailor_warp.camera import Camera
from tailor_warp.errors import InvalidMeshError, InvalidParameterError
from tailor_warp.mesh_arrays import checked_mesh
from tailor_warp.raycast import RayCaster, camera_ray

_MARGIN = 0.05  # fraction of the image left empty on each side of the framed box
_TILE = wp.constant(8)  # side in pixels of the tiles a view culls its rays by: only tiles some garment triangle may cover cast
PERSPECTIVE_FOV_DEG = 30.0


@dataclass
class SurfaceMesh:
    """The rendered garment: triangles with face-varying texture coordinates (USD ``st``)."""

    vertices: np.ndarray  # (V, 3) float64
    faces: np.ndarray  # (F, 3) int64
    uv: np.ndarray  # (T, 2) float64
    uv_faces: np.ndarray  # (F, 3) int64
    cache: dict = field(default_factory=dict, repr=False, compare=False)  # device rasters and view stacks of this garment

    @property
    def meters_per_uv(self) -> float:
        """World length of one unit of texture space, from the garment's edges (pattern UVs keep one scale)."""
        if "meters_per_uv" not in self.cache:
            a, b = self.faces, np.roll(self.faces, 1, axis=1)
            ta, tb = self.uv_faces, np.roll(self.uv_faces, 1, axis=1)
            world = np.linalg.norm(self.vertices[a] - self.vertices[b], axis=2).sum()
            flat = np.linalg.norm(self.uv[ta] - self.uv[tb], axis=2).sum()
            self.cache["meters_per_uv"] = float(world / max(flat, 1e-30))
        return self.cache["meters_per_uv"]


@dataclass
class ViewBuffers:
    """One view's per-pixel buffers as (H, W) Warp arrays on the device that rendered them."""

    face: wp.array  # int32, garment face, -1 where the garment is not the first hit
    depth: wp.array  # float32, distance along the view axis, inf where face is -1
    normal: wp.array  # vec3, world-space unit face normal, toward the camera; 0 where face is -1
    uv: wp.array  # vec2, st of the hit ((0, 0) bottom-left); 0 where face is -1
    position: wp.array  # vec3, world position of the hit; 0 where face is -1


@dataclass(eq=False)
class ViewRender:
    """What one view sees of the garment; ``mask`` is where the garment is the first hit.

    ``buffers`` stay on ``device`` (the bake reads them there); the numpy images below are copied
    from them on first use. ``surface`` is the garment that was rendered, which
    :func:`tailor_warp.texture.bake.bake` needs to find the 3D point of every texel.
    """

    camera: Camera
    buffers: ViewBuffers
    surface: SurfaceMesh
    device: str = "cpu"  # the Warp device it was rendered on, where bakes of it run too

    @property
    def shape(self) -> tuple[int, int]:
        return self.camera.height, self.camera.width

    @cached_property
    def face(self) -> np.ndarray:
        """(H, W) int32 garment face, -1 where not mask."""
        return self.buffers.face.numpy()

    @cached_property
    def mask(self) -> np.ndarray:
        """(H, W) bool."""
        return self.face >= 0

    @cached_property
    def depth(self) -> np.ndarray:
        """(H, W) float32, inf where not mask."""
        return self.buffers.depth.numpy()

    @cached_property
    def normal(self) -> np.ndarray:
        """(H, W, 3) float32 world-space unit face normal, toward the camera."""
        return self.buffers.normal.numpy()

    @cached_property
    def uv(self) -> np.ndarray:
        """(H, W, 2) float32 st of the hit ((0, 0) bottom-left)."""
        return self.buffers.uv.numpy()

    @cached_property
    def position(self) -> np.ndarray:
        """(H, W, 3) float32 world position of the hit."""
        return self.buffers.position.numpy()


def equator_cameras(
    bounds_min: np.ndarray,
    bounds_max: np.ndarray,
    count: int = 6,
    resolution: int = 1024,
    perspective: bool = False,
    top_bottom: bool = False,
) -> list[Camera]:
    """``count`` square cameras evenly spaced around the Y axis, all framing the box; optionally top and bottom.

    View ``i`` looks from the azimuth ``2 pi i / count`` measured from +Z toward +X, so view 0
    looks at the front and view ``count // 2`` (for even counts) at the back. With ``top_bottom``
    two more views look down (the front at the image's bottom) and up.
    """
    if count < 1 or resolution < 1:
        raise InvalidParameterError(f"equator cameras: count={count}, resolution={resolution}: expected positive integers")
    lo, hi = np.asarray(bounds_min, dtype=np.float64), np.asarray(bounds_max, dtype=np.float64)
    if lo.shape != (3,) or hi.shape != (3,) or np.any(hi < lo):
        raise InvalidParameterError(f"equator cameras: bounds {lo} .. {hi}: expected (3,) corners with min <= max")
    centre = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 1e-6)
    # Any view around Y sees at most the box's height and its diagonal across XZ.
    extent = max(float(hi[1] - lo[1]), float(np.hypot(*(hi - lo)[[0, 2]])), 1e-6) / (1.0 - 2.0 * _MARGIN)
    views = []
    for i in range(count):
        angle = 2.0 * np.pi * i / count
        views.append((-np.array([np.sin(angle), 0.0, np.cos(angle)]), np.array([0.0, 1.0, 0.0])))
    if top_bottom:
        views.append((np.array([0.0, -1.0, 0.0]), np.array([0.0, 0.0, -1.0])))
        views.append((np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])))
    cameras = []
    for direction, up in views:
        if perspective:
            distance = radius / np.sin(np.radians(PERSPECTIVE_FOV_DEG) / 2.0) / (1.0 - 2.0 * _MARGIN)
            cameras.append(Camera.looking_along(centre - distance * direction, direction, up, resolution, resolution,
                                                fov_deg=PERSPECTIVE_FOV_DEG))
        else:
            cameras.append(Camera.looking_along(centre - 2.0 * radius * direction, direction, up, resolution, resolution,
                                                ortho_pixel_size=extent / resolution))
    return cameras


def render_views(
    vertices: np.ndarray,
    faces: np.ndarray,
    uv: np.ndarray,
    uv_faces: np.ndarray,
    cameras: list[Camera],
    occluders: tuple | list = (),
    device: str | None = None,
) -> list[ViewRender]:
    """Render the garment (face-varying ``uv``) from each camera; ``occluders`` [(vertices, faces), ...] hide it.

    The body and other garments go in ``occluders``: where one is in front, the pixel is not in
    the garment's mask. One BVH over everything serves all views.
    """
    surface = garment_surface(vertices, faces, uv, uv_faces)
    parts = [(surface.vertices, surface.faces)]
    for index, (occ_vertices, occ_faces) in enumerate(occluders):
        parts.append(tuple(np.asarray(a) for a in checked_mesh(occ_vertices, occ_faces, f"occluder {index}")))
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    all_vertices = np.concatenate([np.asarray(v, dtype=np.float64) for v, _ in parts])
    all_faces = np.concatenate([np.asarray(f, dtype=np.int64) + o for (_, f), o in zip(parts, offsets)])
    caster = RayCaster(all_vertices, all_faces, device)
    renders = []
    with wp.ScopedDevice(caster.device):
        garment = [wp.array(np.asarray(a, dtype=np.float32), dtype=dtype) for a, dtype in
                   ((surface.vertices, wp.vec3), (surface.uv, wp.vec2))]
        corners = [wp.array(np.asarray(a, dtype=np.int32), dtype=wp.vec3i) for a in (surface.faces, surface.uv_faces)]
        for camera in cameras:
            reach = camera.reach(all_vertices)
            shape = (camera.height, camera.width)
            buffers = ViewBuffers(wp.empty(shape, dtype=wp.int32), wp.empty(shape, dtype=wp.float32),
                                  wp.empty(shape, dtype=wp.vec3), wp.empty(shape, dtype=wp.vec2), wp.empty(shape, dtype=wp.vec3))
            vec = [wp.vec3(*np.asarray(a, dtype=np.float32)) for a in (camera.position, camera.direction, camera.right, camera.up)]
            lens = [float(camera.pixel_size(1.0)), int(camera.fov_deg is not None)]
            tiles = wp.zeros((-(-camera.height // _TILE), -(-camera.width // _TILE)), dtype=wp.int32)
            wp.launch(_garment_tiles, dim=len(surface.faces), inputs=[garment[0], corners[0], *vec, *lens, camera.width,
                                                                      camera.height], outputs=[tiles])
            wp.launch(_render_view, dim=shape, inputs=[caster.mesh_id, len(surface.faces), garment[0], corners[0], garment[1],
                                                       corners[1], *vec, *lens, reach, tiles],
                      outputs=[buffers.face, buffers.depth, buffers.normal, buffers.uv, buffers.position])
            renders.append(ViewRender(camera=camera, buffers=buffers, surface=surface, device=caster.device))
    return renders


@wp.kernel
def _garment_tiles(vertices: wp.array(dtype=wp.vec3), faces: wp.array(dtype=wp.vec3i), position: wp.vec3, axis: wp.vec3,
                   right: wp.vec3, up: wp.vec3, pixel_size: float, perspective: int, width: int, height: int,
                   tiles: wp.array2d(dtype=wp.int32)):
    """Mark the tiles under one garment triangle's image bounding box (a pixel of slack; every tile
    when a corner lies behind a perspective eye): a ray outside them cannot hit the garment, since
    a triangle's image (orthographic, or perspective in front of the eye) lies inside that box."""
    f = wp.tid()
    corners = faces[f]
    lo = wp.vec2(1.0e30, 1.0e30)
    hi = wp.vec2(-1.0e30, -1.0e30)
    behind = int(0)  # a typed local, so Warp lets the loop set it
    for k in range(3):
        rel = vertices[corners[k]] - position
        depth = wp.dot(rel, axis)
        scale = pixel_size
        if perspective != 0:
            scale = pixel_size * depth
            if depth <= 1.0e-6:
                behind = 1
        if scale > 0.0:
            p = wp.vec2(wp.dot(rel, right) / scale + 0.5 * float(width) - 0.5,
                        0.5 * float(height) - 0.5 - wp.dot(rel, up) / scale)
            lo = wp.min(lo, p)
            hi = wp.max(hi, p)
    c0 = int(0)
    r0 = int(0)
    c1 = width - 1
    r1 = height - 1
    if behind == 0:
        c0 = wp.max(int(wp.floor(lo[0])) - 1, 0)
        r0 = wp.max(int(wp.floor(lo[1])) - 1, 0)
        c1 = wp.min(int(wp.ceil(hi[0])) + 1, width - 1)
        r1 = wp.min(int(wp.ceil(hi[1])) + 1, height - 1)
    for tile_row in range(r0 / _TILE, r1 / _TILE + 1):
        for tile_col in range(c0 / _TILE, c1 / _TILE + 1):
            tiles[tile_row, tile_col] = 1


@wp.func
def _no_garment(row: int, col: int, face: wp.array2d(dtype=wp.int32), depth: wp.array2d(dtype=wp.float32),
                normal: wp.array2d(dtype=wp.vec3), st: wp.array2d(dtype=wp.vec2), point: wp.array2d(dtype=wp.vec3)):
    face[row, col] = -1
    depth[row, col] = wp.inf
    normal[row, col] = wp.vec3(0.0)
    st[row, col] = wp.vec2(0.0)
    point[row, col] = wp.vec3(0.0)


@wp.kernel
def _render_view(mesh: wp.uint64, garment_faces: int, vertices: wp.array(dtype=wp.vec3), faces: wp.array(dtype=wp.vec3i),
                 uv: wp.array(dtype=wp.vec2), uv_faces: wp.array(dtype=wp.vec3i), position: wp.vec3, axis: wp.vec3,
                 right: wp.vec3, up: wp.vec3, pixel_size: float, perspective: int, max_distance: float,
                 tiles: wp.array2d(dtype=wp.int32), face: wp.array2d(dtype=wp.int32), depth: wp.array2d(dtype=wp.float32),
                 normal: wp.array2d(dtype=wp.vec3), st: wp.array2d(dtype=wp.vec2), point: wp.array2d(dtype=wp.vec3)):
    """One pixel's nearest hit among garment and occluders (the garment's faces come first in the
    BVH); a garment hit writes its face, axial depth, normal toward the camera, st and position.
    A pixel in a tile no garment triangle reaches (:func:`_garment_tiles`) casts nothing."""
    row, col = wp.tid()
    if tiles[row / _TILE, col / _TILE] == 0:
        _no_garment(row, col, face, depth, normal, st, point)
        return
    origin, direction = camera_ray(position, axis, right, up, pixel_size, face.shape[1], face.shape[0], perspective,
                                   row, col)
    hit = wp.mesh_query_ray(mesh, origin, direction, max_distance)
    if hit.result and hit.face < garment_faces:
        f = hit.face
        # Warp's (u, v) weigh the face's first and second corners (see mesh_eval_position).
        w = wp.vec3(hit.u, hit.v, 1.0 - hit.u - hit.v)
        n = hit.normal
        if wp.dot(n, direction) > 0.0:
            n = -n
        corners = faces[f]
        texture = uv_faces[f]
        face[row, col] = f
        depth[row, col] = hit.t * wp.dot(direction, axis)
        normal[row, col] = n
        st[row, col] = w[0] * uv[texture[0]] + w[1] * uv[texture[1]] + w[2] * uv[texture[2]]
        point[row, col] = w[0] * vertices[corners[0]] + w[1] * vertices[corners[1]] + w[2] * vertices[corners[2]]
    else:
        _no_garment(row, col, face, depth, normal, st, point)


def garment_surface(vertices: np.ndarray, faces: np.ndarray, uv: np.ndarray, uv_faces: np.ndarray) -> SurfaceMesh:
    """The garment's arrays checked (shapes, index ranges) as a :class:`SurfaceMesh`."""
    vertices, faces = checked_mesh(vertices, faces, "textured garment")
    uv = np.asarray(uv, dtype=np.float64)
    uv_faces = np.asarray(uv_faces, dtype=np.int64)
    if uv.ndim != 2 or uv.shape[1] != 2 or uv_faces.shape != np.shape(faces):
        raise InvalidMeshError(f"textured garment: uv {uv.shape} / uv_faces {uv_faces.shape} are invalid: "
                               f"expected (T, 2) and {np.shape(faces)}")
    if uv_faces.min() < 0 or uv_faces.max() >= len(uv):
        raise InvalidMeshError(f"textured garment: uv_faces span [{uv_faces.min()}, {uv_faces.max()}]: "
                               f"expected [0, {len(uv) - 1}]")
    return SurfaceMesh(np.asarray(vertices, dtype=np.float64), np.asarray(faces, dtype=np.int64), uv, uv_faces)
