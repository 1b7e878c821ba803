"""Moving images between the rendered views and the garment's pattern-UV texture.

Baking gathers, for every texel a chart covers, the views that see its 3D point: the point is
projected into each view, and the view counts where the pixels around it show the garment at the
point's depth and near the point's own texture coordinates (so a sample never mixes the two sides
of a seam, even where one chart is sewn to itself). Its sample is the view's image interpolated bilinearly over those pixels, and its
weight is the paper's ``alpha = cos^k`` of the angle between the surface normal and the reversed
view direction (cloth is two-sided, so the cosine's magnitude), with the side views reweighted
by ``alpha_new = [1 - (alpha_front + alpha_back) / sum(alpha)] alpha`` so that the front and back
views, where a garment's detail is, dominate (Tailor, section 3.4). The texture is the weighted
mean; texels no view sees get weight 0 and are left for :mod:`tailor_warp.texture.refine`.

A bake is one Warp kernel on the device the views were rendered on: a thread per texel projects
its point into every view, gathers the samples and writes the texel (no atomics, so any device
gives the same texture), reading the renderer's buffers where they lie; only the images go in
and only the texture comes back. Since the side views' factor depends on sums over all views, the
kernel sums the front and back views apart from the side views and scales the latter at the end.

Re-projection is the inverse: each view's garment pixels look the texture up at their UV.
Textures follow USD ``st``: (0, 0) is the bottom-left corner, texel row 0 is the top row.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.errors import InvalidParameterError
from tailor_warp.images import bilinear_at_st
from tailor_warp.texture.rasterize import Raster, rasterize
from tailor_warp.texture.render import SurfaceMesh, ViewRender

DEFAULT_K = 3.0
_DEPTH_SLACK = 0.003  # m a texel's point may lie off the rendered depth and still count as seen
_AUTO = "auto"


@dataclass
class TexelMap:
    """Which garment face covers each texel centre of a ``size`` x ``size`` texture, and where that is in 3D."""

    size: int
    face: np.ndarray  # (size, size) int32, -1 outside every chart
    barycentric: np.ndarray  # (size, size, 3) float32
    texels: np.ndarray  # (N,) flat indices of the covered texels
    st: np.ndarray  # (N, 2) texture coordinates of the covered texel centres
    position: np.ndarray  # (N, 3) float32
    normal: np.ndarray  # (N, 3) float32 unit face normals

    @property
    def charts(self) -> np.ndarray:
        """(size, size) bool: texels inside a chart."""
        return self.face >= 0


def texel_map(surface: SurfaceMesh, size: int, device: str | None = None) -> TexelMap:
    """The faces under every texel centre (rasterised from the UV layout), their 3D points and normals."""
    raster = _rasterized(surface, size, device)
    face = raster.face.numpy().reshape(size, size)
    texels = np.flatnonzero(face.ravel() >= 0)
    row, col = np.divmod(texels, size)
    st = np.column_stack([(col + 0.5) / size, 1.0 - (row + 0.5) / size])
    return TexelMap(size, face, raster.barycentric.numpy().reshape(size, size, 3), texels, st,
                    raster.position.numpy()[texels], raster.normal.numpy()[texels])


def view_weights(renders: list[ViewRender], k: float = DEFAULT_K,
                 front_back: tuple[int, int] | None | str = _AUTO) -> list[np.ndarray]:
    """(H, W) float32 bake weight of every view's garment pixels (0 elsewhere), side views reweighted.

    ``front_back`` names the front and back views' indices; ``"auto"`` picks the views looking
    most nearly along -Z and +Z; ``None`` leaves every view at ``cos^k``.
    """
    front, back = _front_back(renders, front_back) or (-1, -1)
    views = _stacked(renders)
    out = []
    with wp.ScopedDevice(renders[0].device):
        for index, render in enumerate(renders):
            buffers = render.buffers
            weight = wp.empty(render.shape, dtype=wp.float32)
            wp.launch(_point_weights, dim=render.shape[0] * render.shape[1], inputs=[
                views, buffers.face.flatten(), buffers.position.flatten(), buffers.normal.flatten(), buffers.uv.flatten(),
                index, float(k), front, back], outputs=[weight.flatten()])
            out.append(weight.numpy())
    return out


def bake(images: list[np.ndarray], renders: list[ViewRender], size: int, k: float = DEFAULT_K,
         front_back: tuple[int, int] | None | str = _AUTO) -> tuple[np.ndarray, np.ndarray]:
    """Per-view (H, W, C) float images -> ((size, size, C) texture, (size, size) total weight; 0: seen by no view)."""
    if len(images) != len(renders) or not renders:
        raise InvalidParameterError(f"bake: {len(images)} images for {len(renders)} views: expected one image per view")
    flat_images, channels = [], set()
    for index, (image, render) in enumerate(zip(images, renders)):
        image = np.asarray(image, dtype=np.float32)
        if image.ndim == 2:
            image = image[:, :, None]
        if image.shape[:2] != render.shape:
            raise InvalidParameterError(f"bake: image {index} has shape {image.shape}: expected {render.shape} (+ channels)")
        flat_images.append(np.ascontiguousarray(image).reshape(-1))
        channels.add(image.shape[2])
    if len(channels) != 1:
        raise InvalidParameterError(f"bake: images have {sorted(channels)} channels: expected the same number in every view")
    channels = channels.pop()
    front, back = _front_back(renders, front_back) or (-1, -1)
    views = _stacked(renders)
    device = renders[0].device
    raster = _rasterized(renders[0].surface, size, device)
    with wp.ScopedDevice(device):
        stacked = wp.empty(sum(len(image) for image in flat_images), dtype=wp.float32)
        start = 0
        for image in flat_images:
            wp.copy(stacked, wp.array(image, dtype=wp.float32, device="cpu", copy=False), dest_offset=start, count=len(image))
            start += len(image)
        texture = wp.zeros(size * size * channels, dtype=wp.float32)
        side = wp.zeros(size * size * channels, dtype=wp.float32)
        weight = wp.zeros(size * size, dtype=wp.float32)
        wp.launch(_bake_texels, dim=size * size, inputs=[views, raster.face, raster.position, raster.normal, int(size),
                                                          stacked, int(channels), float(k), front, back],
                  outputs=[texture, side, weight])
        return texture.numpy().reshape(size, size, channels), weight.numpy().reshape(size, size)

def reproject(texture: np.ndarray, renders: list[ViewRender]) -> list[np.ndarray]:
    """The (size, size, C) texture seen from each view: (H, W, C) float32, 0 where the garment is not."""
    texture = np.asarray(texture, dtype=np.float32)
    if texture.ndim == 2:
        texture = texture[:, :, None]
    if texture.ndim != 3 or texture.shape[0] < 1 or texture.shape[1] < 1:
        raise InvalidParameterError(f"reproject: texture has shape {texture.shape}: expected (H, W, C)")
    out = []
    for render in renders:
        image = np.zeros((*render.mask.shape, texture.shape[2]), dtype=np.float32)
        image[render.mask] = sample_texture(texture, render.uv[render.mask])
        out.append(image)
    return out


def sample_texture(texture: np.ndarray, st: np.ndarray) -> np.ndarray:
    """(N, C) float32 bilinear lookups of an (H, W, C) texture at USD ``st`` (clamped to the edge texels)."""
    return bilinear_at_st(texture, st).astype(np.float32)


def _rasterized(surface: SurfaceMesh, size: int, device: str | None) -> Raster:
    """The texel raster of ``surface`` on ``device``, made once per garment, size and device."""
    if size < 1:
        raise InvalidParameterError(f"texture size {size} is invalid: expected a positive number of texels")
    from tailor_warp.devices import resolve_device

    key = ("raster", int(size), resolve_device(device))
    if key not in surface.cache:
        surface.cache[key] = rasterize(surface.uv, surface.uv_faces, surface.vertices, surface.faces, size, key[2])
    return surface.cache[key]


@wp.struct
class _Views:
    """Every view's camera, and its depth and st images concatenated (view ``v`` from pixel ``offset[v]``)."""

    count: int
    offset: wp.array(dtype=wp.int32)
    width: wp.array(dtype=wp.int32)
    height: wp.array(dtype=wp.int32)
    position: wp.array(dtype=wp.vec3)
    axis: wp.array(dtype=wp.vec3)
    right: wp.array(dtype=wp.vec3)
    up: wp.array(dtype=wp.vec3)
    pixel_size: wp.array(dtype=wp.float32)  # at unit depth for a perspective view
    perspective: wp.array(dtype=wp.int32)
    depth: wp.array(dtype=wp.float32)  # inf off the garment
    st: wp.array(dtype=wp.vec2)
    depth_slack: float
    meters_per_uv: float


def _stacked(renders: list[ViewRender]) -> _Views:
    """The views' cameras and buffers gathered on their device, once per render set (kept on the surface)."""
    surface = renders[0].surface
    if any(render.surface is not surface for render in renders):
        raise InvalidParameterError("bake: the views render different garments: expected views from one render_views call")
    cached = surface.cache.get("views")
    if cached is not None and len(cached[0]) == len(renders) and all(a is b for a, b in zip(cached[0], renders)):
        return cached[1]
    cameras = [render.camera for render in renders]
    sizes = [camera.width * camera.height for camera in cameras]
    offsets = np.cumsum([0] + sizes[:-1])
    with wp.ScopedDevice(renders[0].device):
        views = _Views()
        views.count = len(renders)
        views.offset = wp.array(offsets, dtype=wp.int32)
        views.width = wp.array([camera.width for camera in cameras], dtype=wp.int32)
        views.height = wp.array([camera.height for camera in cameras], dtype=wp.int32)
        for name, attribute in (("position", "position"), ("axis", "direction"), ("right", "right"), ("up", "up")):
            setattr(views, name, wp.array(np.array([getattr(c, attribute) for c in cameras], dtype=np.float32), dtype=wp.vec3))
        views.pixel_size = wp.array([float(camera.pixel_size(1.0)) for camera in cameras], dtype=wp.float32)
        views.perspective = wp.array([int(camera.fov_deg is not None) for camera in cameras], dtype=wp.int32)
        views.depth = wp.empty(sum(sizes), dtype=wp.float32)
        views.st = wp.empty(sum(sizes), dtype=wp.vec2)
        for render, offset, count in zip(renders, offsets, sizes):
            wp.copy(views.depth, render.buffers.depth.flatten(), dest_offset=int(offset), count=count)
            wp.copy(views.st, render.buffers.uv.flatten(), dest_offset=int(offset), count=count)
        views.depth_slack = _DEPTH_SLACK
        views.meters_per_uv = surface.meters_per_uv
    surface.cache["views"] = (tuple(renders), views)
    return views


@wp.func
def _sample(views: _Views, v: int, point: wp.vec3, normal: wp.vec3, here: wp.vec2, k: float):
    """A point's four pixels (flat, into the stacked images) and bilinear weights in view ``v``, over
    the pixels that show it at its depth and near its st, and its cos^k; alpha -1: not seen."""
    width = views.width[v]
    height = views.height[v]
    axis = views.axis[v]
    rel = point - views.position[v]
    depth = wp.dot(rel, axis)
    scale = views.pixel_size[v]
    ray = axis
    if views.perspective[v] != 0:
        scale = scale * depth
        ray = wp.normalize(rel)
    alpha = -1.0
    index = wp.vec4i(0, 0, 0, 0)
    weight = wp.vec4(0.0, 0.0, 0.0, 0.0)
    if scale > 1e-12:
        col = wp.dot(rel, views.right[v]) / scale + 0.5 * float(width) - 0.5
        row = 0.5 * float(height) - 0.5 - wp.dot(rel, views.up[v]) / scale
        c0 = int(wp.floor(col))
        r0 = int(wp.floor(row))
        fx = col - float(c0)
        fy = row - float(r0)
        cosine = wp.abs(wp.dot(normal, ray))
        slack = views.depth_slack + 2.0 * scale / wp.max(cosine, 0.25)
        st_slack = slack / views.meters_per_uv
        total = float(0.0)  # a typed local, so Warp lets the loop add to it
        for corner in range(4):
            dr = corner // 2
            dc = corner - 2 * dr
            r = r0 + dr
            c = c0 + dc
            if r >= 0 and r < height and c >= 0 and c < width:
                flat = views.offset[v] + r * width + c
                index[corner] = flat
                other = views.st[flat]
                if (wp.abs(views.depth[flat] - depth) <= slack and wp.abs(other[0] - here[0]) <= st_slack
                        and wp.abs(other[1] - here[1]) <= st_slack):
                    w = wp.where(dr == 1, fy, 1.0 - fy) * wp.where(dc == 1, fx, 1.0 - fx)
                    weight[corner] = w
                    total += w
        if total > 1e-9:
            weight = weight / total
            alpha = wp.pow(cosine, k)
    return alpha, index, weight


@wp.kernel
def _bake_texels(views: _Views, face: wp.array(dtype=wp.int32), points: wp.array(dtype=wp.vec3),
                 normals: wp.array(dtype=wp.vec3), size: int, images: wp.array(dtype=wp.float32), channels: int, k: float,
                 front: int, back: int, texture: wp.array(dtype=wp.float32), side: wp.array(dtype=wp.float32),
                 weight: wp.array(dtype=wp.float32)):
    """One texel: the front and back views' alpha-weighted samples summed into ``texture``, the side
    views' into ``side``; then side views scaled by 1 - (front + back share) and the mean taken."""
    texel = wp.tid()
    if face[texel] < 0:
        return
    row = texel / size
    col = texel - row * size
    here = wp.vec2((float(col) + 0.5) / float(size), 1.0 - (float(row) + 0.5) / float(size))
    front_back = float(0.0)  # typed locals, so Warp lets the loop add to them
    sides = float(0.0)
    for v in range(views.count):
        alpha, index, w = _sample(views, v, points[texel], normals[texel], here, k)
        if alpha >= 0.0:
            main = v == front or v == back
            for c in range(channels):
                value = (w[0] * images[index[0] * channels + c] + w[1] * images[index[1] * channels + c]
                         + w[2] * images[index[2] * channels + c] + w[3] * images[index[3] * channels + c])
                if main:
                    texture[texel * channels + c] += alpha * value
                else:
                    side[texel * channels + c] += alpha * value
            if main:
                front_back += alpha
            else:
                sides += alpha
    scale = 1.0
    if front_back + sides > 0.0:
        scale = 1.0 - front_back / (front_back + sides)
    total = front_back + scale * sides
    weight[texel] = total
    if total > 0.0:
        for c in range(channels):
            texture[texel * channels + c] = (texture[texel * channels + c] + scale * side[texel * channels + c]) / total


@wp.kernel
def _point_weights(views: _Views, face: wp.array(dtype=wp.int32), points: wp.array(dtype=wp.vec3),
                   normals: wp.array(dtype=wp.vec3), st: wp.array(dtype=wp.vec2), which: int, k: float, front: int,
                   back: int, weight: wp.array(dtype=wp.float32)):
    """A pixel's bake weight in its own view ``which``: cos^k, scaled as a side view where it is one."""
    n = wp.tid()
    weight[n] = 0.0
    if face[n] < 0:
        return
    total = float(0.0)  # typed locals, so Warp lets the loop add to them
    front_back = float(0.0)
    mine = float(-1.0)
    for v in range(views.count):
        alpha, _index, _w = _sample(views, v, points[n], normals[n], st[n], k)
        if alpha >= 0.0:
            total += alpha
            if v == front or v == back:
                front_back += alpha
            if v == which:
                mine = alpha
    if mine > 0.0:
        if which == front or which == back:
            weight[n] = mine
        else:
            weight[n] = mine * (1.0 - front_back / total)


def _front_back(renders: list[ViewRender], front_back: tuple[int, int] | None | str) -> tuple[int, int] | None:
    if front_back is None:
        return None
    if isinstance(front_back, str):
        if front_back != _AUTO:
            raise InvalidParameterError(f"front_back={front_back!r} is invalid: expected 'auto', None or two view indices")
        looks = np.array([render.camera.direction[2] for render in renders])
        front, back = int(np.argmin(looks)), int(np.argmax(looks))
        return None if front == back else (front, back)
    front, back = (int(i) for i in front_back)
    if not (0 <= front < len(renders) and 0 <= back < len(renders)) or front == back:
        raise InvalidParameterError(f"front_back={front_back!r} is invalid: expected two different view indices "
                                    f"in [0, {len(renders) - 1}]")
    return front, back
