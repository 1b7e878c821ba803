"""Strands in the preview pictures: polylines splatted into the ray-cast image with a depth test, in Warp.

Each strand segment is cut into samples about a pixel apart; a sample is drawn where it lies in
front of the mesh the ray caster hit at that pixel (and in front of every other strand sample
there), in the groom's colour lit the way hair is (Kajiya-Kay: diffuse from the sine of the angle
between the strand and the light, a tight highlight), darker toward the roots where a real groom
shadows itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import warp as wp

from tailor_warp.camera import Camera
from tailor_warp.devices import resolve_device

SAMPLE_SPACING_PX = 1.5
DEPTH_TOLERANCE_M = 0.002  # a strand this far behind the hit surface still shows (hair lies on the skin)


@dataclass
class PreviewStrands:
    """Strands to draw: (S, P, 3) points, one sRGB colour in [0, 1]."""

    points: np.ndarray
    color: tuple[float, float, float]


def preview_strands(hair) -> list[PreviewStrands]:
    """The render grooms of a ``Hair`` as strands to draw (guides are left out)."""
    return [PreviewStrands(g.points, g.color_rgb) for g in hair.grooms if g.purpose == "render" and g.strands]


def strand_bounds(strands: list[PreviewStrands], lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The box [lo, hi] grown to hold every strand point."""
    for s in strands:
        flat = s.points.reshape(-1, 3)
        lo, hi = np.minimum(lo, flat.min(axis=0)), np.maximum(hi, flat.max(axis=0))
    return lo, hi


@wp.func
def _sample(a: wp.vec3d, b: wp.vec3d, f: wp.float64, origin: wp.vec3d, right: wp.vec3d, up: wp.vec3d, direction: wp.vec3d,
            pixel: wp.float64, width: int, height: int) -> wp.vec3d:
    """(column, row, depth) of the point at ``f`` along segment ab, in the camera's pixels."""
    rel = a + f * (b - a) - origin
    return wp.vec3d(wp.floor(wp.dot(rel, right) / pixel + wp.float64(0.5) * wp.float64(width)),
                    wp.floor(wp.float64(0.5) * wp.float64(height) - wp.dot(rel, up) / pixel), wp.dot(rel, direction))


@wp.kernel
def splat_strands(a: wp.array(dtype=wp.vec3d), b: wp.array(dtype=wp.vec3d), along: wp.array(dtype=wp.float64),
                  origin: wp.vec3d, right: wp.vec3d, up: wp.vec3d, direction: wp.vec3d, pixel: wp.float64, width: int, height: int,
                  thickness: int, depth: wp.array(dtype=wp.float64), key: wp.vec3d, half: wp.vec3d, base: wp.vec3d,
                  segments_per_strand: int, shade: int, nearest: wp.array(dtype=wp.float64), out: wp.array(dtype=wp.vec3d)):
    """One segment's samples, about SAMPLE_SPACING_PX apart: with ``shade`` 0, each visible sample's
    depth into the z-buffer ``nearest``; with 1, the lit colour of each sample that is nearest at
    its pixel into ``out``."""
    i = wp.tid()
    p, q = a[i], b[i]
    length = wp.length(q - p)
    n = wp.max(1, int(wp.ceil(length / pixel / wp.float64(SAMPLE_SPACING_PX))))
    t = (q - p) / wp.max(length, wp.float64(1.0e-12))
    diffuse = wp.sqrt(wp.clamp(wp.float64(1.0) - wp.dot(t, key) * wp.dot(t, key), wp.float64(0.0), wp.float64(1.0)))
    highlight = wp.pow(wp.sqrt(wp.clamp(wp.float64(1.0) - wp.dot(t, half) * wp.dot(t, half), wp.float64(0.0), wp.float64(1.0))),
                       wp.float64(60.0))
    for k in range(n):
        f = wp.float64(k) / wp.float64(n)
        c = _sample(p, q, f, origin, right, up, direction, pixel, width, height)
        col, row, z = int(c[0]), int(c[1]), c[2]
        if row < 0 or row >= height or col < 0 or col >= width:
            continue
        if z > depth[row * width + col] + wp.float64(DEPTH_TOLERANCE_M):
            continue
        shadow = wp.float64(0.45) + wp.float64(0.55) * (along[i] + f / wp.float64(segments_per_strand))
        lit = base * (wp.float64(0.18) + wp.float64(0.75) * diffuse * shadow) + wp.vec3d(wp.float64(0.12) * highlight * shadow)
        for dr in range(thickness):
            for dc in range(thickness):
                r, cc = row + dr, col + dc
                if r < height and cc < width:
                    at = r * width + cc
                    if shade == 0:
                        wp.atomic_min(nearest, at, z)
                    elif z == nearest[at]:
                        out[at] = lit


def draw_strands(image: np.ndarray, depth: np.ndarray, camera: Camera, strands: list[PreviewStrands], thickness: int = 1,
                 device: str | None = None) -> np.ndarray:
    """``image`` (H, W, 3) uint8 with the strands drawn over it where they are in front of ``depth``.

    ``camera`` is the preview's orthographic :class:`tailor_warp.camera.Camera`; ``depth`` its
    ray hits' distances (inf where the ray missed); ``thickness`` the splat's side in pixels. Two
    passes over every strand segment on ``device`` (Warp): the nearest sample's depth per pixel
    (a z-buffer over the samples), then the nearest samples' colours (where samples tie in depth,
    the last one on the CPU, any of them on CUDA).
    """
    height, width = depth.shape
    device = resolve_device(device)
    to_camera = -camera.direction
    key = -0.45 * camera.right + 0.6 * camera.up + 0.66 * to_camera
    key /= np.linalg.norm(key)
    half = (key + to_camera) / np.linalg.norm(key + to_camera)
    out = _to_linear(image.astype(np.float64) / 255.0).reshape(-1, 3)
    grooms = []
    for strand in strands:
        p = np.asarray(strand.points, dtype=np.float64)
        segments = p.shape[1] - 1
        along = np.tile(np.arange(segments) / segments, p.shape[0])
        grooms.append((wp.array(p[:, :-1].reshape(-1, 3), dtype=wp.vec3d, device=device),
                       wp.array(p[:, 1:].reshape(-1, 3), dtype=wp.vec3d, device=device), wp.array(along, dtype=wp.float64, device=device),
                       wp.vec3d(*_to_linear(np.asarray(strand.color, dtype=np.float64))), segments))
    nearest = wp.full(height * width, np.inf, dtype=wp.float64, device=device)
    colors = wp.array(out, dtype=wp.vec3d, device=device)
    hit = wp.array(depth.reshape(-1).astype(np.float64), device=device)
    view = [wp.vec3d(*camera.position), wp.vec3d(*camera.right), wp.vec3d(*camera.up), wp.vec3d(*camera.direction),
            wp.float64(camera.pixel_size()), width, height, thickness, hit, wp.vec3d(*key), wp.vec3d(*half)]
    for shade in (0, 1):
        for a, b, along, base, segments in grooms:
            wp.launch(splat_strands, a.shape[0], inputs=[a, b, along, *view, base, segments, shade, nearest, colors], device=device)
    out = colors.numpy()
    srgb = np.where(out <= 0.0031308, out * 12.92, 1.055 * np.clip(out, 0.0, None) ** (1.0 / 2.4) - 0.055)
    return (np.clip(srgb, 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8).reshape(height, width, 3)


def _to_linear(srgb: np.ndarray) -> np.ndarray:
    return np.where(srgb <= 0.04045, srgb / 12.92, ((srgb + 0.055) / 1.055) ** 2.4)
