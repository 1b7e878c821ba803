"""Preview images of an avatar: an orthographic Warp ray caster with simple shading.

Three small primitives, used in turn by :func:`render_view`:

- :func:`view_camera`: an orthographic :class:`tailor_warp.camera.Camera` for a named view, framed on a
  bounding box;
- :func:`cast_rays`: one ray per pixel against all meshes (merged into one mesh with a mesh index
  per face, cast by :mod:`tailor_warp.raycast`, the caster the texture views share), giving a hit
  buffer (mesh, face, depth, barycentrics, normal);
- :func:`shade`: Lambert from a key light plus ambient, a headlight and a rim, on each mesh's
  base colour or its texture looked up at the interpolated UV.

Conventions (docs/ARCHITECTURE.md): Y up, the body faces +Z, X lateral. "front" looks from +Z toward -Z
with +X on the image's right, so "back" is its mirror image. Texture coordinates follow USD
``st``: (0, 0) is the texture's bottom-left corner.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from tailor_warp.atomic import ensure_writable_dir
from tailor_warp.camera import Camera
from tailor_warp.errors import (
    InvalidMeshError,
    InvalidParameterError,
    unknown_name_error,
)
from tailor_warp.images import bilinear_at_st, write_png
from tailor_warp.mesh_arrays import checked_mesh
from tailor_warp.raycast import RayCaster
from tailor_warp.types import Body, Garment

# view name -> (direction from the subject toward the camera, the image's up direction)
VIEWS: dict[str, tuple[tuple[float, float, float], tuple[float, float, float]]] = {
    "front": ((0.0, 0.0, 1.0), (0.0, 1.0, 0.0)),
    "back": ((0.0, 0.0, -1.0), (0.0, 1.0, 0.0)),
    "side": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)),  # from +X: the body's left side, facing left
    "three_quarter": ((0.70710678, 0.0, 0.70710678), (0.0, 1.0, 0.0)),
    "top": ((0.0, 1.0, 0.0), (0.0, 0.0, -1.0)),  # from above, the body's front at the bottom
}

SKIN = (0.87, 0.72, 0.62)  # the body's preview colour until it has a texture
# garment colours when the spec names none: muted, and apart from each other and from the skin
GARMENT_PALETTE = ((0.25, 0.38, 0.62), (0.30, 0.30, 0.34), (0.62, 0.28, 0.24), (0.36, 0.52, 0.36))
BACKGROUND = (0.93, 0.93, 0.95)  # light grey, so white garments still read against it
_MARGIN = 0.05  # fraction of the framed extent left empty on each side
_CREASE_DEGREES = 35.0  # faces meeting at a sharper angle than this are not smoothed together
SUPERSAMPLE = 2  # rays per pixel along each axis, averaged: smooth silhouettes at 4x the rays


@dataclass
class PreviewMesh:
    """One mesh to draw: triangles, an sRGB base colour in [0, 1], optionally a texture.

    ``uv``/``uv_faces`` are face-varying like :class:`tailor_warp.types.Garment`'s; ``texture`` is
    an (H, W, 3) RGB array (uint8, or float in [0, 1]) that replaces ``color`` where given.
    """

    vertices: np.ndarray  # (V, 3)
    faces: np.ndarray  # (F, 3) int
    color: tuple[float, float, float] = (0.8, 0.8, 0.8)
    uv: np.ndarray | None = None  # (T, 2)
    uv_faces: np.ndarray | None = None  # (F, 3) int
    texture: np.ndarray | None = None  # (H, W, 3)


@dataclass
class RayHits:
    """What each pixel's ray hit. ``mesh`` is -1 where it missed; ``depth`` is inf there.

    ``face`` indexes the hit mesh's own faces; ``barycentric`` weighs that face's three corners;
    ``normal`` is the unit face normal turned toward the camera (garments are open sheets, seen
    from both sides).
    """

    mesh: np.ndarray  # (H, W) int32
    face: np.ndarray  # (H, W) int32
    depth: np.ndarray  # (H, W) float32, distance along the ray: from the image plane (orthographic) or the eye
    barycentric: np.ndarray  # (H, W, 3) float32
    normal: np.ndarray  # (H, W, 3) float32


def avatar_meshes(
    body: Body,
    garments: list[Garment],
    garment_colors: list[tuple[float, float, float] | None] | None = None,
    garment_textures: list[np.ndarray | None] | None = None,
) -> list[PreviewMesh]:
    """The body and its garments as preview meshes, body first.

    Garment ``i`` is drawn with ``garment_textures[i]`` (on its pattern UVs) where given, else
    ``garment_colors[i]`` (its spec's main colour, say), else a colour of :data:`GARMENT_PALETTE`.
    """
    meshes = [PreviewMesh(body.vertices, body.faces, SKIN)]
    for index, garment in enumerate(garments):
        color = garment_colors[index] if garment_colors and index < len(garment_colors) else None
        texture = garment_textures[index] if garment_textures and index < len(garment_textures) else None
        meshes.append(
            PreviewMesh(
                garment.vertices,
                garment.faces,
                tuple(color) if color is not None else GARMENT_PALETTE[index % len(GARMENT_PALETTE)],
                uv=garment.uv,
                uv_faces=garment.uv_faces,
                texture=texture,
            )
        )
    return meshes


def view_camera(bounds_min: np.ndarray, bounds_max: np.ndarray, view: str, width: int, height: int) -> Camera:
    """An orthographic camera for ``view`` that fits the box [bounds_min, bounds_max] with a margin."""
    if view not in VIEWS:
        raise unknown_name_error("preview view", view, VIEWS)
    if width < 1 or height < 1:
        raise InvalidParameterError(f"preview size {width}x{height} is invalid: expected positive width and height")
    toward, up_hint = (np.asarray(v, dtype=np.float64) for v in VIEWS[view])
    direction = -toward / np.linalg.norm(toward)
    right = np.cross(direction, up_hint)
    right /= np.linalg.norm(right)
    up = np.cross(right, direction)
    lo, hi = np.asarray(bounds_min, dtype=np.float64), np.asarray(bounds_max, dtype=np.float64)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    mid = 0.5 * (lo + hi)
    extent_x = np.ptp(corners @ right)
    extent_y = np.ptp(corners @ up)
    span = max(extent_x / width, extent_y / height, 1e-9)  # world units per pixel before the margin
    pixel_size = span / (1.0 - 2.0 * _MARGIN)
    radius = 0.5 * float(np.linalg.norm(hi - lo)) + pixel_size
    return Camera(
        position=mid - direction * (2.0 * radius),
        direction=direction,
        right=right,
        up=up,
        width=int(width),
        height=int(height),
        ortho_pixel_size=float(pixel_size),
    )


def cast_rays(meshes: list[PreviewMesh], camera: Camera, device: str | None = None) -> RayHits:
    """One ray per pixel of ``camera`` against ``meshes``: the nearest hit of each."""
    vertices, faces, face_mesh, face_offsets = _merged(meshes)
    shape = (camera.height, camera.width)
    hits = RayCaster(vertices, faces, device).cast_camera(
        camera.position, camera.direction, camera.right, camera.up, camera.pixel_size(), camera.width, camera.height,
        perspective=camera.fov_deg is not None, max_distance=camera.reach(vertices),
    )
    face_np = hits.face.reshape(shape)
    depth_np = hits.t.reshape(shape)
    bary_np = hits.barycentric.reshape(*shape, 3)
    normal_np = hits.normal.reshape(*shape, 3)
    hit = face_np >= 0
    mesh_index = np.where(hit, face_mesh[np.maximum(face_np, 0)], -1).astype(np.int32)
    local_face = np.where(hit, face_np - face_offsets[np.maximum(mesh_index, 0)], -1).astype(np.int32)
    return RayHits(mesh=mesh_index, face=local_face, depth=depth_np, barycentric=bary_np, normal=normal_np)


def shade(meshes: list[PreviewMesh], hits: RayHits, camera: Camera) -> np.ndarray:
    """(H, W, 3) uint8 sRGB image of ``hits``: smooth normals, key + ambient + headlight + rim."""
    image = np.empty((*hits.mesh.shape, 3), dtype=np.float64)
    image[:] = _to_linear(np.asarray(BACKGROUND))
    to_camera = -camera.direction
    # The key light is fixed to the camera (upper left, in front) so every view is lit alike.
    key = -0.45 * camera.right + 0.6 * camera.up + 0.66 * to_camera
    key /= np.linalg.norm(key)
    for index, mesh in enumerate(meshes):
        rows, cols = np.nonzero(hits.mesh == index)
        if rows.size == 0:
            continue
        face = hits.face[rows, cols]
        bary = hits.barycentric[rows, cols].astype(np.float64)
        normal = _smooth_normals(mesh, face, bary, to_camera)
        base = _to_linear(_base_colors(mesh, face, bary))
        facing = normal @ to_camera
        light = 0.12 + 0.68 * np.clip(normal @ key, 0.0, None) + 0.25 * np.clip(facing, 0.0, None)
        rim = 0.18 * (1.0 - np.clip(facing, 0.0, 1.0)) ** 3
        image[rows, cols] = base * light[:, None] + rim[:, None]
    return (np.clip(_to_srgb(image), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)


def render_view(
    meshes: list[PreviewMesh],
    view: str = "front",
    width: int = 512,
    height: int = 768,
    device: str | None = None,
    supersample: int = SUPERSAMPLE,
    strands: list | None = None,
) -> np.ndarray:
    """(height, width, 3) uint8 image of ``meshes`` seen from ``view``, framed on their bounds.

    ``supersample`` casts that many rays per pixel along each axis and averages them, which
    smooths silhouettes. ``strands`` (``tailor_warp.hair.preview.PreviewStrands``) are drawn over
    the meshes with a depth test against them.
    """
    cast = _cast_view(meshes, view, width, height, device, supersample, strands)
    return _finished(shade(meshes, cast.hits, cast.camera), cast, device, strands)


@dataclass
class _CastView:
    """A view's camera at the supersampled size, its hits and the size the image is averaged down to."""

    camera: Camera
    hits: RayHits
    width: int
    height: int
    supersample: int


def _cast_view(meshes: list[PreviewMesh], view: str, width: int, height: int, device: str | None, supersample: int,
               strands: list | None) -> _CastView:
    """The view's rays cast (the render's first device work), framed on the meshes and the strands."""
    if supersample < 1:
        raise InvalidParameterError(f"preview supersample={supersample} is invalid: expected an integer >= 1")
    lo, hi = mesh_bounds(meshes)
    if strands:
        from tailor_warp.hair.preview import strand_bounds

        lo, hi = strand_bounds(strands, lo, hi)
    camera = view_camera(lo, hi, view, width * supersample, height * supersample)
    return _CastView(camera, cast_rays(meshes, camera, device), width, height, supersample)


def _finished(image: np.ndarray, cast: _CastView, device: str | None, strands: list | None) -> np.ndarray:
    """The shaded image with the strands drawn over it (the render's second device work), averaged down."""
    if strands:
        from tailor_warp.hair.preview import draw_strands

        image = draw_strands(image, cast.hits.depth, cast.camera, strands, device=device)
    image = image.astype(np.float64).reshape(cast.height, cast.supersample, cast.width, cast.supersample, 3).mean(axis=(1, 3))
    return (image + 0.5).astype(np.uint8)


def render_previews(
    meshes: list[PreviewMesh],
    out_dir: Path | str,
    views: tuple[str, ...] = ("front", "side", "back"),
    width: int = 512,
    height: int = 768,
    device: str | None = None,
    strands: list | None = None,
    threads: int | None = None,
) -> list[Path]:
    """Write ``preview_<view>.png`` for each view and ``preview_sheet.png`` (all side by side).

    Returns the written paths, the contact sheet last. Every file is written atomically. The views'
    rays and strands are Warp work on this thread (a CUDA device's current stream is process state:
    :mod:`tailor_warp.devices`); their shading, whole-array numpy that releases the GIL, runs in
    ``threads`` threads at once (default: one per view, up to the CPU count).
    """
    out_dir = ensure_writable_dir(Path(out_dir))
    threads = min(len(views), os.cpu_count() or 1) if threads is None else threads
    casts = [_cast_view(meshes, view, width, height, device, SUPERSAMPLE, strands) for view in views]
    with ThreadPoolExecutor(max(threads, 1)) as pool:
        shaded = list(pool.map(lambda cast: shade(meshes, cast.hits, cast.camera), casts))
    images = [_finished(image, cast, device, strands) for image, cast in zip(shaded, casts)]
    paths = [write_png(out_dir / f"preview_{view}.png", image) for view, image in zip(views, images)]
    paths.append(write_png(out_dir / "preview_sheet.png", contact_sheet(images)))
    return paths


def contact_sheet(images: list[np.ndarray], gap: int = 8) -> np.ndarray:
    """The images side by side on the background colour, ``gap`` pixels apart and around."""
    height = max(image.shape[0] for image in images)
    width = sum(image.shape[1] for image in images) + gap * (len(images) + 1)
    sheet = np.empty((height + 2 * gap, width, 3), dtype=np.uint8)
    sheet[:] = np.round(np.asarray(BACKGROUND) * 255).astype(np.uint8)
    x = gap
    for image in images:
        sheet[gap : gap + image.shape[0], x : x + image.shape[1]] = image
        x += image.shape[1] + gap
    return sheet


def mesh_bounds(meshes: list[PreviewMesh]) -> tuple[np.ndarray, np.ndarray]:
    """The axis-aligned bounding box (min, max) of all meshes' vertices."""
    _check_meshes(meshes)
    stacked = np.concatenate([np.asarray(m.vertices, dtype=np.float64) for m in meshes])
    return stacked.min(axis=0), stacked.max(axis=0)


def _merged(meshes: list[PreviewMesh]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """All meshes as one: vertices, faces, the mesh index of each face, each mesh's first face."""
    _check_meshes(meshes)
    counts = np.array([len(m.vertices) for m in meshes])
    vertex_offsets = np.concatenate([[0], np.cumsum(counts)[:-1]])
    face_counts = np.array([len(m.faces) for m in meshes])
    face_offsets = np.concatenate([[0], np.cumsum(face_counts)[:-1]]).astype(np.int32)
    vertices = np.concatenate([np.asarray(m.vertices, dtype=np.float64) for m in meshes])
    faces = np.concatenate([np.asarray(m.faces, dtype=np.int64) + o for m, o in zip(meshes, vertex_offsets)])
    face_mesh = np.repeat(np.arange(len(meshes), dtype=np.int32), face_counts)
    return vertices, faces, face_mesh, face_offsets


def _check_meshes(meshes: list[PreviewMesh]) -> None:
    if not meshes:
        raise InvalidParameterError("preview meshes: the list is empty: expected at least one mesh to draw")
    for index, mesh in enumerate(meshes):
        _check_mesh(index, mesh)


def _check_mesh(index: int, mesh: PreviewMesh) -> None:
    name = f"preview mesh {index}"
    _vertices, faces = checked_mesh(mesh.vertices, mesh.faces, name)
    color = np.asarray(mesh.color, dtype=np.float64)
    if color.shape != (3,) or not (np.all(color >= 0.0) and np.all(color <= 1.0)):
        raise InvalidParameterError(f"{name}: color {mesh.color!r} is invalid: expected three numbers in [0, 1]")
    if mesh.texture is not None:
        texture = np.asarray(mesh.texture)
        if texture.ndim != 3 or texture.shape[2] != 3 or texture.shape[0] < 1 or texture.shape[1] < 1:
            raise InvalidParameterError(f"{name}: texture has shape {texture.shape}: expected (H, W, 3) RGB")
        if mesh.uv is None or mesh.uv_faces is None:
            raise InvalidMeshError(f"{name}: a texture is given without uv and uv_faces: expected both with it")
        uv, uv_faces = np.asarray(mesh.uv), np.asarray(mesh.uv_faces)
        if uv.ndim != 2 or uv.shape[1] != 2 or uv_faces.shape != faces.shape:
            raise InvalidMeshError(
                f"{name}: uv {uv.shape} / uv_faces {uv_faces.shape} are invalid: expected (T, 2) and {faces.shape}"
            )
        if uv_faces.min() < 0 or uv_faces.max() >= len(uv):
            raise InvalidMeshError(f"{name}: uv_faces span [{uv_faces.min()}, {uv_faces.max()}]: expected [0, {len(uv) - 1}]")


def _smooth_normals(mesh: PreviewMesh, face: np.ndarray, bary: np.ndarray, to_camera: np.ndarray) -> np.ndarray:
    """Per-corner normals interpolated at the hits, on the camera's side of each face.

    Corners average only faces within ``_CREASE_DEGREES`` of their own, so smooth surfaces shade
    smoothly while a box's edge or a folded hem stays sharp. Garments are open sheets seen from
    both sides, so a face seen from behind is lit like its front.
    """
    import igl

    vertices = np.asarray(mesh.vertices, dtype=np.float64)
    faces = np.asarray(mesh.faces, dtype=np.int64)
    corners = igl.per_corner_normals(vertices, faces, _CREASE_DEGREES).reshape(-1, 3, 3)
    normal = _unit(np.einsum("nk,nkd->nd", bary, np.nan_to_num(corners[face])))
    hit = faces[face]
    face_normal = np.cross(vertices[hit[:, 1]] - vertices[hit[:, 0]], vertices[hit[:, 2]] - vertices[hit[:, 0]])
    return normal * np.where(face_normal @ to_camera < 0.0, -1.0, 1.0)[:, None]


def _unit(vectors: np.ndarray) -> np.ndarray:
    return vectors / np.maximum(np.linalg.norm(vectors, axis=1, keepdims=True), 1e-30)


def _base_colors(mesh: PreviewMesh, face: np.ndarray, bary: np.ndarray) -> np.ndarray:
    """(N, 3) sRGB colours at the hits: the texture sampled bilinearly at the UV, else ``color``."""
    if mesh.texture is None:
        return np.broadcast_to(np.asarray(mesh.color, dtype=np.float64), (len(face), 3))
    texture = np.asarray(mesh.texture)
    texture = texture / 255.0 if np.issubdtype(texture.dtype, np.integer) else texture.astype(np.float64)
    uv = np.einsum("nk,nkd->nd", bary, np.asarray(mesh.uv, dtype=np.float64)[np.asarray(mesh.uv_faces)[face]])
    return bilinear_at_st(texture, uv)


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    srgb = np.asarray(srgb, dtype=np.float64)
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)


def _to_srgb(linear: np.ndarray) -> np.ndarray:
    linear = np.clip(linear, 0.0, None)
    return np.where(linear <= 0.0031308, linear * 12.92, 1.055 * linear ** (1.0 / 2.4) - 0.055)
